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
  /// Joint i's increment bound a whole period late, where entry i is
  /// positive (and increment(i) too): the increment's change is scaled by
  /// 1 + (entry/increment(i) − 1)·min(λ, 1), with λ the lateness the task
  /// measures (observation.command_lateness, in periods): increment(i) on
  /// time, this entry a period late or more, linear between. A loop that
  /// is an integrator on a delay wants less gain the later it acts; the
  /// lateness is measured from the torques, so this is a gain schedule on
  /// a measured quantity, not a model. 0 (the default): the same bound at
  /// every lateness. (dim 3)
  sim::Vector3 increment_late = sim::Vector3::Zero();
  /// Joint i's increment carries on the last one, where entry i is
  /// positive (and increment(i) too): the torque is the base plus the
  /// actor's change plus entry·(the last change of the actor's torque),
  /// the actor's torque being each command less its fixed feedback. A
  /// load that moves (a sine, a ramp) asks for the same change period
  /// after period; an increment that answers only what the last period
  /// showed follows it a period behind, and the actor cannot learn to
  /// repeat its last change itself: its anchor (π(s) − π(s̄)) cancels any
  /// term of the torque features alone. With this the extrapolation is in
  /// the map (1: linear, 0.5: half of it) and the actor learns what is
  /// left. A history of the policy's own commands, no model. 0 (the
  /// default): none. In [0, 1). (dim 3)
  sim::Vector3 increment_momentum = sim::Vector3::Zero();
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
  /// A fixed feedback on the tracking errors the actors see, added to
  /// their torque: kp∘(θd − θ) + kd∘(θ̇d − θ̇), N·m per rad and per rad/s;
  /// the sum is held within ±scale. 0 (the default): none. A PD without
  /// gravity and without a model: the actor learns what holds the arm and
  /// its loads, the feedback keeps the fast part of the loop at a gain a
  /// delay of a period tolerates. With it, an increment adds to the actor's
  /// own last part (the last command less its feedback), whatever
  /// increment_base says. (dim 3 each)
  sim::Vector3 feedback_kp = sim::Vector3::Zero();
  sim::Vector3 feedback_kd = sim::Vector3::Zero();

  bool has_feedback() const { return !feedback_kp.isZero() || !feedback_kd.isZero(); }

  /// Its keys in `task:` (util/schema.h).
  template <typename Archive>
  void Serialize(Archive* a) {
    using util::Range;
    a->Visit("action_scale", &scale, Range::Above(0.0, "N*m"));
    a->Visit("action_linear_fraction", &linear_fraction, Range::OpenClosed(0.0, 1.0));
    a->Visit("action_increment", &increment, Range::AtLeast(0.0, "N*m"));
    a->Visit("action_increment_late", &increment_late, Range::AtLeast(0.0, "N*m"));
    a->Visit("action_increment_momentum", &increment_momentum, Range::ClosedOpen(0.0, 1.0));
    a->Visit("termination_error", &termination_error, Range::AtLeast(0.0, "rad"));
    a->Visit("action_increment_base", &increment_base, Range::Closed(0.0, 1.0));
    a->Visit("feedback_kp", &feedback_kp, Range::AtLeast(0.0, "N*m/rad"));
    a->Visit("feedback_kd", &feedback_kd, Range::AtLeast(0.0, "N*m*s/rad"));
  }
};

/// The actors' output bound per joint (joint order): increment where it is
/// positive, scale elsewhere, N·m.
sim::Vector3 ActorScale(const ActionConfig& config);

/// The actors' outputs (joint order, each within ±ActorScale()) through
/// config.linear_fraction's cubic map, unchanged where it is 1: the torque
/// (N·m), or at the joints of config.increment the torque's change.
sim::Vector3 ShapedTorque(const ActionConfig& config, const sim::Vector3& actor_output);

/// The factor per joint on the increment's change at lateness `lateness`
/// (periods; ActionConfig::increment_late): 1 where increment_late is 0.
sim::Vector3 IncrementGain(const ActionConfig& config, double lateness);

/// The torque (N·m) to command for the actors' outputs (joint order), given
/// the torque applied during the last period: at the joints of
/// config.increment, the last torque plus ShapedTorque()'s change (times
/// IncrementGain() at `lateness`) plus increment_momentum times
/// `last_change` (the actor's torque's last change), held within ±scale; at
/// the others, ShapedTorque().
sim::Vector3 CommandTorque(const ActionConfig& config, const sim::Vector3& actor_output,
                           const sim::Vector3& last_torque, double lateness = 0.0,
                           const sim::Vector3& last_change = sim::Vector3::Zero());

/// The torque the increments add to (ActionConfig::increment_base), from
/// the torque that acted during the last period and the last command.
inline sim::Vector3 IncrementBase(const ActionConfig& config, const sim::Vector3& applied,
                                  const sim::Vector3& commanded) {
  if (config.increment_base == 0.0) return applied;  // bit for bit the default
  return applied + config.increment_base * (commanded - applied);
}

/// ActionConfig's fixed feedback for the errors `e` (rad) and `ed` (rad/s).
inline sim::Vector3 Feedback(const ActionConfig& config, const sim::Vector3& e, const sim::Vector3& ed) {
  return config.feedback_kp.cwiseProduct(e) + config.feedback_kd.cwiseProduct(ed);
}

/// The torque to command for the actors' outputs: CommandTorque on
/// IncrementBase (`applied`, `commanded`), bit for bit, without a feedback;
/// with one, CommandTorque on the actor's last part (`commanded` less
/// `commanded_feedback`, the feedback it carried) plus `feedback`, held
/// within ±scale. `lateness`: the measured lateness the increments'
/// gain follows (IncrementGain()). `before`, `before_feedback`: the
/// command before the last and its feedback, for increment_momentum (the
/// actor's last change is (commanded − commanded_feedback) − (before −
/// before_feedback)); unused without it.
sim::Vector3 ActionTorque(const ActionConfig& config, const sim::Vector3& actor_output, const sim::Vector3& applied,
                          const sim::Vector3& commanded, const sim::Vector3& commanded_feedback,
                          const sim::Vector3& feedback, double lateness = 0.0,
                          const sim::Vector3& before = sim::Vector3::Zero(),
                          const sim::Vector3& before_feedback = sim::Vector3::Zero());

/// The first joint whose tracking error (rad, dim 3) is beyond
/// config.termination_error, as a training episode's terminal state.
std::optional<sim::LimitViolation> TrackingFailure(const ActionConfig& config, const sim::Vector3& joint_error);

/// What a terminal transition is charged on top of its reward: the worst
/// per-step reward for ever after, r_min γ / (1 − γ). A failed episode must
/// not look better than a long one that keeps paying negative rewards.
inline double TerminalPenalty(double worst_reward, double gamma) { return worst_reward * gamma / (1.0 - gamma); }

}  // namespace armtwin::agent
