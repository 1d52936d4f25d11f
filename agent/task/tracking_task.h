#pragma once

/// @file
/// The tracking task of the paper seen from the learner: joint errors
/// against the reference trajectory, the states s1 = [e2, e3, ė2, ė3, ∫e2,
/// ∫e3] and s2 = [e1, ė1, ∫e1] (optionally scaled, optionally with the
/// reference's own joint angles and rates appended), the rewards (7) and
/// (8) as docs/architecture.md reads them, and the episode's position errors.
///
/// Conventions: errors are desired minus actual (e = θd − θ); step k's
/// observation uses state k and reference point k; the transition k → k+1
/// is rewarded from the errors at k + 1.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "agent/rl/types.h"
#include "agent/task/pair_layout.h"
#include "sim/trajectory.h"
#include "sim/twin.h"
#include "sim/types.h"
#include "util/schema.h"

namespace armtwin::agent {

/// The constants of rewards (7) and (8). With e in rad, ė in rad/s, ë in
/// rad/s², ∫e in rad·s and e_p in m:
///   E_i = −a‖e_i‖₁ − b‖ė_i‖₁ − c‖ë_i‖₁
///   r1  = max(E1, −20α) + max(−d‖∫e1‖₁, −20α)
///   r2  = −f‖e_p‖₁ + max(E2, −20β) + max(−h‖∫e2‖₁, −20β)
/// and, not in the paper, a charge on each pair's change of torque from
/// one period to the next, Δτ: max(−Σ g_j|Δτ_j|, −20α) over joints 2–3 in
/// r1, max(−g_1|Δτ_1|, −20β) in r2 (g = 0, the default, leaves the paper's
/// rewards).
/// α = 2 (pair 1 drives joints 2 and 3), β = 1 (pair 2 drives joint 1).
/// Defaults: the terms are of order 1 at the errors that matter. 1 mm at
/// the tip is about 3e-3 rad of joint error (reach 0.3 m): a = 100/rad makes
/// that −0.3 and a 0.4 rad error hit the clip −20α; f = 1000/m gives 1 mm of
/// tip error −1 (‖·‖₁ of 3 components); rate and acceleration errors at a
/// sub-millimetre track are ~1e-2 rad/s and ~1 rad/s², so b = 10 s/rad and c
/// = 0.01 s²/rad weigh them below the angle; d = h = 100 /(rad·s) weigh the
/// integral like the angle over one second.
struct RewardConfig {
  /// Weight of ‖e‖₁, 1/rad.
  double a = 100.0;
  /// Weight of ‖ė‖₁, s/rad.
  double b = 10.0;
  /// Weight of ‖ë‖₁, s²/rad.
  double c = 0.01;
  /// Weight of ‖∫e1‖₁ in r1, 1/(rad·s).
  double d = 100.0;
  /// Weight of ‖e_p‖₁ in r2, 1/m.
  double f = 1000.0;
  /// Weight of ‖∫e2‖₁ in r2, 1/(rad·s).
  double h = 100.0;
  /// Weight of |Δτ_j|, the change of joint j's applied torque over one
  /// period, 1/(N·m), per joint (joint order). A policy that alternates its
  /// torque from one period to the next pays for it, so that it does not
  /// settle into a two-period oscillation the errors alone barely charge.
  /// Joints with small torque bounds need large weights. 0: not charged.
  /// (dim 3)
  sim::Vector3 g = sim::Vector3::Zero();
  /// Weight k of a precision term −k·Σ_j ln(1 + |e_j|/ε) in each pair's
  /// error group (clipped with it), per step. Its slope k/(ε + |e|) is
  /// steepest at zero error, so a critic can tell an offset of a fraction of
  /// a milliradian from none, where the ‖e‖₁ term's slope is the same at
  /// every error. 0: off (the paper's rewards).
  double precision = 0.0;
  /// ε of the precision term, rad.
  double precision_scale = 1e-3;
  /// α and β: the clips are −20α and −20β.
  double alpha = 2.0;
  double beta = 1.0;

  /// The keys of `task.reward:` and their checks (util/schema.h).
  template <typename Archive>
  void Serialize(Archive* ar) {
    using util::Range;
    ar->Visit("a", &a, Range::AtLeast(0.0, "1/rad"));
    ar->Visit("b", &b, Range::AtLeast(0.0, "s/rad"));
    ar->Visit("c", &c, Range::AtLeast(0.0, "s^2/rad"));
    ar->Visit("d", &d, Range::AtLeast(0.0, "1/(rad*s)"));
    ar->Visit("f", &f, Range::AtLeast(0.0, "1/m"));
    ar->Visit("h", &h, Range::AtLeast(0.0, "1/(rad*s)"));
    ar->Visit("g", &g, Range::AtLeast(0.0, "1/(N*m)"));
    ar->Visit("precision", &precision, Range::AtLeast(0.0));
    ar->Visit("precision_scale", &precision_scale, Range::Above(0.0, "rad"));
    ar->Visit("alpha", &alpha, Range::Above(0.0));
    ar->Visit("beta", &beta, Range::Above(0.0));
  }
};

/// How a feature is made of x / scale: linear keeps it, symlog squashes it
/// (ObservationConfig::transform).
enum class ObservationTransform { kLinear, kSymlog };
/// Their words in configs: "linear", "symlog".
constexpr std::array<util::EnumName<ObservationTransform>, 2> Names(ObservationTransform) {
  return {{{ObservationTransform::kLinear, "linear"}, {ObservationTransform::kSymlog, "symlog"}}};
}

/// How observations are built from the errors.
struct ObservationConfig {
  /// Joint angle errors are divided by this (rad); 1 keeps the paper's raw
  /// units. A small scale lets a sub-millimetre error reach the network as
  /// a number of order one.
  double error_scale = 1.0;
  /// Joint rate errors are divided by this (rad/s).
  double rate_scale = 1.0;
  /// Integral errors are divided by this (rad·s).
  double integral_scale = 1.0;
  /// Pair 1's own error_scale, rate_scale and integral_scale (joints 2 and
  /// 3); 0 takes the common one. Joints whose actions are torque increments
  /// (ActionConfig::increment, agent/task/action_map.h) want other scales than one whose
  /// action is the torque itself: there the error acts as the integral
  /// term, the rate as the proportional one and the acceleration as the
  /// derivative one, and a network's weights of order one should mean
  /// gains of the order that holds the arm, not a hundred times more.
  double pair1_error_scale = 0.0;
  double pair1_rate_scale = 0.0;
  double pair1_integral_scale = 0.0;

  /// error_scale, rate_scale and integral_scale per joint (joint order),
  /// pair 1's own where set.
  sim::Vector3 ErrorScales() const { return PerJoint(error_scale, pair1_error_scale); }
  sim::Vector3 RateScales() const { return PerJoint(rate_scale, pair1_rate_scale); }
  sim::Vector3 IntegralScales() const { return PerJoint(integral_scale, pair1_integral_scale); }
  /// |∫e| is held within this (rad·s) per joint (anti-windup); 0: no limit.
  double integral_limit = 0.0;
  /// linear: a feature is x / scale. symlog: sign(x)·ln(1 + |x|/scale)
  /// (DreamerV3's input squashing): slope 1/scale at zero, so a small scale
  /// resolves a fraction of a millimetre, yet a fall of a radian is only
  /// about ln(1/scale), not thousands; one feature serves both the fine
  /// tracking and the recovery from far away.
  ObservationTransform transform = ObservationTransform::kLinear;
  /// The scaled errors, rates and integrals are held within ±clip; 0: no
  /// clip. Far from the reference (a base spun half a turn away is e1 =
  /// 300 at error_scale 0.01) a network's inputs would otherwise leave
  /// every range it was trained on.
  double clip = 0.0;
  /// Append the reference's joint angles (as sin and cos) and rates at
  /// step k + 1 to both states: what the next period's feed-forward needs
  /// (the gravity torque of the pose, the acceleration). Not in the paper.
  bool desired = false;
  /// With `desired`, whether s2 gets the reference features too. The yaw
  /// carries no gravity and its feed-forward is nearly zero; given the
  /// pitch joints' features its policy can learn a torque that follows the
  /// circle's phase instead of its own error.
  bool desired_pair2 = true;
  /// Append to s1 what the last period did at joints 2 and 3: the torque
  /// applied (after saturation) and the joint accelerations it produced,
  /// each scaled (and squashed, with `transform`) like the errors. With the
  /// pose (`desired`) this is what a disturbance observer uses, M·q̈ + g − τ:
  /// a sustained load becomes visible in one step instead of only through
  /// the slow growth of ∫e. Not in the paper.
  bool load = false;
  /// Scale of the applied torques in the `load` features, N·m.
  double torque_scale = 0.1;
  /// Scale of the accelerations in the `load` features, rad/s².
  double acceleration_scale = 10.0;
  /// Append to s1 the reference's accelerations at joints 2 and 3 for the
  /// period about to be commanded (point k + 1), scaled by
  /// acceleration_scale. With `load`, the difference between the
  /// acceleration asked for and the one the last torque produced is what a
  /// time-delay controller corrects the torque by. Not in the paper.
  bool desired_acceleration = false;
  /// With `load`: whether pair 1's actor sees the applied-torque features
  /// (its critic always does). The increment form's torque is the last one
  /// plus the actor's output, so the critic needs it to judge an action;
  /// an actor without it computes the increment from errors, rates and
  /// accelerations alone, which a steady load does not shift (time-delay
  /// control's law has no torque in it), so a load it never felt cannot
  /// move where its output crosses zero. Not in the paper.
  bool actor_torque = true;
  /// With `load`: s2 gets the same for joint 1, the yaw: its last torque and
  /// acceleration, and with `desired_acceleration` the reference's
  /// acceleration; `actor_torque` applies to pair 2's actor too. What the
  /// increment form at joint 1 needs (task.action_increment[0]): a load
  /// about the base axis (a torque about z, a sideways push at the tip) is
  /// held by the yaw alone. Not in the paper.
  bool load_pair2 = false;
  /// With `load`: append to s1 (and with load_pair2 to s2) the torque
  /// commanded last minus the one that acted in the last period, scaled by
  /// torque_scale: the part of the last command still to act. Zero without
  /// a command delay; one period late it is the increment in flight, which
  /// the torque and accelerations the state shows have not felt yet. Not in
  /// the paper.
  bool pending_command = false;
  /// With `load`: append to s1 (and with load_pair2 to s2) how late the
  /// last command acted, in periods, as the torque that acted shows it:
  /// the period's torque is the mean of the commands over it, so its share
  /// between the last command and the one before (or the two before that)
  /// is the lateness, from 0 (on time) to 2. Measured, not told: the same
  /// reading holds on a realtime twin (0 on time, 1 a period stale).
  /// TrackingTask::lateness. Not in the paper.
  bool command_lateness = false;
  /// With `load`: append to s1 (and with load_pair2 to s2) the load block
  /// one period further back: the last change of the torque that acted
  /// (τ(k−1) − τ(k−2), scaled by torque_scale) and the acceleration of the
  /// period before the last (scaled by acceleration_scale). Two periods of
  /// what acted and what moved show a load's trend: an increment that
  /// answers only the last period's load follows a moving one (a sine) a
  /// period behind. The change of a torque is not the torque, so a steady
  /// load still cannot shift where the actor's output crosses zero (its
  /// actor sees it whatever actor_torque says). Not in the paper.
  bool load_trend = false;
  /// With `load_trend`: whether s1 gets its block (s2 gets one with
  /// load_pair2 either way). Off: the trend of the yaw alone, whose
  /// critic needs it with task.action_increment_momentum at joint 1.
  bool load_trend_pair1 = true;

  /// The keys of `task.observation:` and their checks (util/schema.h).
  template <typename Archive>
  void Serialize(Archive* a) {
    using util::Range;
    a->Visit("error_scale", &error_scale, Range::Above(0.0, "rad"));
    a->Visit("rate_scale", &rate_scale, Range::Above(0.0, "rad/s"));
    a->Visit("integral_scale", &integral_scale, Range::Above(0.0, "rad*s"));
    a->Visit("pair1_error_scale", &pair1_error_scale, Range::AtLeast(0.0, "rad").Says(">= 0 (0: error_scale)"));
    a->Visit("pair1_rate_scale", &pair1_rate_scale, Range::AtLeast(0.0, "rad/s").Says(">= 0 (0: rate_scale)"));
    a->Visit("pair1_integral_scale", &pair1_integral_scale,
             Range::AtLeast(0.0, "rad*s").Says(">= 0 (0: integral_scale)"));
    a->Visit("integral_limit", &integral_limit, Range::AtLeast(0.0, "rad*s"));
    a->Visit("clip", &clip, Range::AtLeast(0.0));
    a->Visit("transform", &transform);
    a->Visit("desired_pair2", &desired_pair2);
    a->Visit("load", &load);
    a->Visit("torque_scale", &torque_scale, Range::Above(0.0, "N*m"));
    a->Visit("acceleration_scale", &acceleration_scale, Range::Above(0.0, "rad/s^2"));
    a->Visit("desired_acceleration", &desired_acceleration);
    a->Visit("actor_torque", &actor_torque);
    a->Visit("load_pair2", &load_pair2);
    a->Visit("pending_command", &pending_command);
    a->Visit("command_lateness", &command_lateness);
    a->Visit("load_trend", &load_trend);
    a->Visit("load_trend_pair1", &load_trend_pair1);
    a->Visit("desired", &desired);
  }

 private:
  static sim::Vector3 PerJoint(double common, double pair1) {
    const double p = pair1 > 0.0 ? pair1 : common;
    return sim::Vector3(common, p, p);
  }
};

/// Everything the task needs.
struct TaskConfig {
  RewardConfig reward;
  ObservationConfig observation;

  /// The `reward:` and `observation:` sections of `task:`.
  template <typename Archive>
  void Serialize(Archive* a) {
    a->Section("reward", &reward);
    a->Section("observation", &observation);
  }
};

/// Throws std::invalid_argument naming the key ("task.reward.a") when a
/// constant is negative or not finite, or a scale is not positive.
void Validate(const TaskConfig& config);

/// Rewards of one transition.
struct Rewards {
  double r1 = 0.0;
  double r2 = 0.0;
};

/// Running state of one episode of tracking.
class TrackingTask {
 public:
  /// @param trajectory the reference, one point a control period.
  TrackingTask(const TaskConfig& config, const sim::Trajectory& trajectory);

  /// Size of s1 and s2 for this configuration.
  int state1_size() const { return layout1_.size; }
  /// The rows of s1 that pair 1's actor sees, in order: all of them unless
  /// observation.actor_torque is off (then all but the torque features).
  std::vector<int> actor1_inputs() const;
  /// The same for pair 2's actor and s2; empty: all of s2.
  std::vector<int> actor2_inputs() const;
  int state2_size() const { return layout2_.size; }
  /// The anchor maps of the pairs' actors (DdpgConfig::anchor), over their
  /// inputs (actor1_inputs(), all of s2): x̄_i = x_{map[i]}, or 0 at −1. The
  /// errors, error rates and integrals go to zero; the measured
  /// accelerations to the reference's (with desired_acceleration; to zero
  /// without it); the reference and torque features stay.
  std::vector<int> actor1_anchor() const;
  std::vector<int> actor2_anchor() const;

  /// Starts an episode from `state` (step 0): zero integrals, errors at
  /// point 0.
  void Begin(const sim::TwinState& state);

  /// Records the state after a step (at step k + 1) and returns the
  /// transition's rewards. The integrals advance by e·dt.
  Rewards Advance(const sim::TwinState& state);

  /// Current states s1 and s2 (float, for the networks).
  const Vector& state1() const { return s1_; }
  const Vector& state2() const { return s2_; }

  /// Index of the current point (the step of the last state seen).
  std::int64_t step() const { return step_; }
  /// True once the last point of the trajectory has been reached.
  bool done() const { return step_ + 1 >= static_cast<std::int64_t>(trajectory_.size()); }

  /// Joint errors at the current point, rad, and their rates, rad/s (dim 3).
  const sim::Vector3& joint_error() const { return e_; }
  const sim::Vector3& rate_error() const { return ed_; }
  /// The errors of the state the last command answered (zero before the
  /// first): what a fixed feedback in that command was computed from
  /// (ActionConfig::feedback_kp).
  const sim::Vector3& commanded_joint_error() const { return commanded_e_; }
  const sim::Vector3& commanded_rate_error() const { return commanded_ed_; }
  /// The same for the command before the last (zero before the second).
  const sim::Vector3& commanded_joint_error_before() const { return commanded_e_before_; }
  const sim::Vector3& commanded_rate_error_before() const { return commanded_ed_before_; }
  /// The torque applied during the last period (before the first, what
  /// held the start: sim::TwinConfig::start_held),
  /// N·m: what an incremental action adds to (TrainingConfig::
  /// action_increment). With a command late by a period (a delay, a
  /// realtime deadline missed) it is an older command than the last one,
  /// and the increment between them is dropped: that halves the loop's
  /// gain and keeps a late incremental policy stable (adding to the last
  /// command instead took the default policy deployed 6 ms late from 6.5
  /// to 76.6 mm; docs/experiments.md). (dim 3)
  const sim::Vector3& last_torque() const { return torque_; }
  /// The torque last commanded (RecordCommand; before the first, what held
  /// the start), N·m:
  /// with last_torque() the part still to act (observation.pending_command).
  const sim::Vector3& last_command() const { return command_; }
  /// The command before the last one (before the second, what held the
  /// start): with last_command() the last change (ActionConfig::
  /// increment_momentum).
  const sim::Vector3& command_before_last() const { return commands_before_[0]; }
  /// The torque just sent to the twin for the period about to start.
  void RecordCommand(const sim::Vector3& torque) {
    commands_before_[1] = commands_before_[0];
    commands_before_[0] = command_;
    command_ = torque;
  }
  /// How late the last command acted, in periods (observation.
  /// command_lateness): the share of the last period the command before it
  /// acted (0 to 1), or 1 plus that of the one before the two (to 2); the
  /// last reading when the commands were too alike to tell.
  double lateness() const { return lateness_; }
  /// Position error vector p_d − p at the current point, m (dim 3).
  const sim::Vector3& position_error() const { return e_p_; }

  /// sqrt(mean ‖e_p‖²) over the points after the start (1..k), m.
  double position_rmse() const;
  /// Largest ‖e_p‖ over those points, m.
  double max_position_error() const { return max_error_; }
  /// Sum of r1 and of r2 over the episode so far.
  double return1() const { return return1_; }
  double return2() const { return return2_; }

  const sim::Trajectory& trajectory() const { return trajectory_; }

 private:
  void Measure(const sim::TwinState& state);
  void BuildStates();

  TaskConfig config_;
  const sim::Trajectory& trajectory_;
  StateLayout layout1_, layout2_;
  bool symlog_;  // transform, decided once
  std::int64_t step_ = 0;
  sim::Vector3 e_ = sim::Vector3::Zero(), ed_ = sim::Vector3::Zero(), edd_ = sim::Vector3::Zero();
  sim::Vector3 commanded_e_ = sim::Vector3::Zero(), commanded_ed_ = sim::Vector3::Zero();
  sim::Vector3 commanded_e_before_ = sim::Vector3::Zero(), commanded_ed_before_ = sim::Vector3::Zero();
  sim::Vector3 integral_ = sim::Vector3::Zero();
  sim::Vector3 qdd_ = sim::Vector3::Zero(), torque_ = sim::Vector3::Zero();  // the last period's
  sim::Vector3 qdd_before_ = sim::Vector3::Zero(), torque_before_ = sim::Vector3::Zero();  // the one before
  sim::Vector3 command_ = sim::Vector3::Zero();  // the last commanded torque
  // The two commands before it, the latest first.
  std::array<sim::Vector3, 2> commands_before_{sim::Vector3::Zero(), sim::Vector3::Zero()};
  double lateness_ = 0.0;
  // Reads lateness_ from the torque that acted (torque_) and the commands.
  void MeasureLateness();
  sim::Vector3 e_p_ = sim::Vector3::Zero();
  double sum_sq_ = 0.0, max_error_ = 0.0;
  std::int64_t counted_ = 0;
  double return1_ = 0.0, return2_ = 0.0;
  Vector s1_, s2_;
};

/// The lowest per-step rewards (7) and (8) can pay when the tip stays within
/// `reach` (m) of the shoulder, as does every reference point: r1 ≥ −40α (two
/// clipped terms) and r2 ≥ −f·2√3·reach − 40β, since ‖e_p‖₁ ≤ √3‖e_p‖₂ ≤
/// 2√3·reach (and the torque-change terms, when charged, −20α and −20β
/// more). The trainer charges a terminal transition this reward for
/// ever after, so that ending an episode on a limit never pays better than
/// staying in it.
Rewards WorstRewards(const RewardConfig& config, double reach);

/// The rewards (7) and (8) for given errors (free function, for tests).
/// @param e, ed, edd, integral joint errors (dim 3); pair 1 uses joints 2–3,
///   pair 2 joint 1. @param e_p position error, m (dim 3). @param
///   torque_change the applied torque's change over the period, N·m (dim 3).
Rewards ComputeRewards(const RewardConfig& config, const sim::Vector3& e, const sim::Vector3& ed,
                       const sim::Vector3& edd, const sim::Vector3& integral, const sim::Vector3& e_p,
                       const sim::Vector3& torque_change = sim::Vector3::Zero());

}  // namespace armtwin::agent
