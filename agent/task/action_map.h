#pragma once

/// @file
/// The task's action side: how the actors' outputs become the joint torques
/// a command carries (the scale, the cubic map, the increment form), when a
/// training episode ends on its tracking error, and what a terminal
/// transition is charged. The trainer and every policy that acts (the
/// evaluation's, the deployed one's) go through these functions, so a
/// policy acts the same wherever it runs.

#include <optional>

#include "sim/twin.h"
#include "sim/types.h"
#include "util/schema.h"

namespace armtwin::agent {

/// The action fields of a training config's `task:` section.
struct ActionConfig {
  /// Bound of the actors' outputs per joint, N·m (at most the twin's τmax).
  sim::Vector3 scale{2.0, 2.0, 2.0};
  /// Joint i's torque is S·(κu + (1−κ)u³) for the actor's output u·S, with
  /// S = scale(i) and κ this entry, in (0, 1]: slope κS at zero, S at the
  /// bound. Where increment(i) is set, the same map shapes the increment,
  /// with S = increment(i): fine changes near zero, the whole step for a
  /// sudden load. κ < 1 gives a policy the torque to hold a large
  /// disturbance without coarsening the small torques that tracking needs
  /// (the cubic is monotone, so every torque in [−S, S] stays reachable).
  /// 1: linear, the paper's actor. (dim 3)
  sim::Vector3 linear_fraction{1.0, 1.0, 1.0};
  /// Joint i's action is a change of torque where entry i is positive: the
  /// actor's output, within ±entry (N·m a period), is added to the torque
  /// applied during the last period (TrackingTask::last_torque; zero at the
  /// start), and the sum is held within ±scale(i). 0: the output is the
  /// torque itself, the paper's actor. In the increment form a torque that
  /// holds the arm up against gravity and a load stays where it is at no
  /// cost to the network: the actor learns only how to change it, from the
  /// errors, the accelerations asked for and the ones the last torque
  /// produced (the structure of time-delay control, with no model in it).
  /// Needs observation.load (the last torque is then in s1), and at joint 1
  /// observation.load_pair2 too (its last torque in s2). (dim 3)
  sim::Vector3 increment = sim::Vector3::Zero();
  /// Training episodes also end, as the owning pair's terminal state, when
  /// joint i's tracking error |θd − θ| exceeds entry i (rad); 0: that joint
  /// ends them only at its limits. Early termination keeps the replay buffer
  /// near the reference, where the critic has to be precise, instead of
  /// filling it with a base that has spun away. Evaluations never stop on
  /// it. (dim 3)
  sim::Vector3 termination_error = sim::Vector3::Zero();
  /// Where an increment is added, between the torque that acted during the
  /// last period (0, the default) and the last command (1): the base is
  /// applied + b · (command − applied). The two are one without a delay;
  /// a period late the torque that acted is the command before the last.
  double increment_base = 0.0;

  /// Its keys in `task:` (util/schema.h).
  template <typename Archive>
  void Serialize(Archive* a) {
    using util::Range;
    a->Visit("action_scale", &scale, Range::Above(0.0, "N*m"));
    a->Visit("action_linear_fraction", &linear_fraction, Range::OpenClosed(0.0, 1.0));
    a->Visit("action_increment", &increment, Range::AtLeast(0.0, "N*m"));
    a->Visit("termination_error", &termination_error, Range::AtLeast(0.0, "rad"));
    a->Visit("action_increment_base", &increment_base, Range::Closed(0.0, 1.0));
  }
};

/// The actors' output bound per joint (joint order): increment where it is
/// positive, scale elsewhere, N·m.
sim::Vector3 ActorScale(const ActionConfig& config);

/// The actors' outputs (joint order, each within ±ActorScale()) through
/// config.linear_fraction's cubic map, unchanged where it is 1: the torque
/// (N·m), or at the joints of config.increment the torque's change.
sim::Vector3 ShapedTorque(const ActionConfig& config, const sim::Vector3& actor_output);

/// The torque (N·m) to command for the actors' outputs (joint order), given
/// the torque applied during the last period: at the joints of
/// config.increment, the last torque plus ShapedTorque()'s change, held
/// within ±scale; at the others, ShapedTorque().
sim::Vector3 CommandTorque(const ActionConfig& config, const sim::Vector3& actor_output,
                           const sim::Vector3& last_torque);

/// The torque the increments add to (ActionConfig::increment_base), from
/// the torque that acted during the last period and the last command.
inline sim::Vector3 IncrementBase(const ActionConfig& config, const sim::Vector3& applied,
                                  const sim::Vector3& commanded) {
  if (config.increment_base == 0.0) return applied;  // bit for bit the default
  return applied + config.increment_base * (commanded - applied);
}

/// The first joint whose tracking error (rad, dim 3) is beyond
/// config.termination_error, as a training episode's terminal state.
std::optional<sim::LimitViolation> TrackingFailure(const ActionConfig& config, const sim::Vector3& joint_error);

/// What a terminal transition is charged on top of its reward: the worst
/// per-step reward for ever after, r_min γ / (1 − γ). A failed episode must
/// not look better than a long one that keeps paying negative rewards.
inline double TerminalPenalty(double worst_reward, double gamma) { return worst_reward * gamma / (1.0 - gamma); }

}  // namespace armtwin::agent
