#pragma once

/// @file
/// One twin and everything that happens to it within an episode: the reset
/// (with the model options of a drifted twin and the control period), the
/// disturbances it holds, applied in id order at every step, the windows
/// that belong to one episode ("now" disturbances), the undisturbed flag,
/// and the checks of every input before it reaches the integrator.
///
/// The in-process environment of the learner (agent/task/environment.h) and
/// twin_service are thin adapters over a TwinSession, so a run gives the
/// same states in-process and over DDS by construction. A program of one's
/// own uses it the same way:
///
///   sim::TwinSession session(sim::ArmModel{}, sim::TwinConfig{});
///   session.HoldScenario(sim::LoadScenario("scenarios/fig8_constant.yaml"));
///   sim::EpisodeStart start;
///   start.q0 = trajectory.points().front().q;
///   sim::TwinState state = session.Reset(start);
///   for (const sim::TrajectoryPoint& point : trajectory.points())
///     state = session.Step(controller->Torque(point, state));

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sim/arm_model.h"
#include "sim/disturbance.h"
#include "sim/ode_twin.h"
#include "sim/scenario.h"
#include "sim/twin.h"
#include "sim/types.h"

namespace armtwin::sim {

/// Episode ids from here up are for deterministic episodes (evaluations,
/// checks of the policy alone, tools' replays), apart from the training
/// episodes counted from 1.
inline constexpr std::uint32_t kEvaluationEpisodeBase = 1000000;

/// A commanded torque beyond this multiple of τmax is absurd, not merely
/// saturated: it is rejected rather than applied.
inline constexpr double kAbsurdTorqueFactor = 10.0;

/// The most ids EpisodeStart::undisturbed_except holds (the IDL's bound).
inline constexpr std::size_t kMaxUndisturbedExcept = 8;

/// How a drifted twin differs from the configured arm for one episode.
struct ModelOptions {
  /// Per-link mass scale (ArmModel::mass_scale). (dim 3)
  Vector3 mass_scale{1.0, 1.0, 1.0};
  /// Viscous joint friction in N·m·s/rad (ArmModel::viscous_friction). (dim 3)
  Vector3 viscous_friction = Vector3::Zero();
};

/// What an episode starts with.
struct EpisodeStart {
  /// Episode number: lockstep commands name it, and random_hold
  /// disturbances draw their blocks from it.
  std::uint32_t episode = 0;
  /// Initial joint angles in rad. (dim 3)
  Vector3 q0 = HangingPose();
  /// Initial joint rates in rad/s. (dim 3)
  Vector3 qd0 = Vector3::Zero();
  /// No held disturbance acts in this episode (they stay held for the next)...
  bool undisturbed = false;
  /// ...but those with these ids (held now or later in the episode), when
  /// undisturbed; at most kMaxUndisturbedExcept, and none without it.
  std::vector<std::string> undisturbed_except;
  /// Control period in s for this episode; 0 keeps the configured one (the
  /// ODE step is then at most the period).
  double control_period = 0.0;
  /// The arm with these options instead of the configured mass scale and
  /// friction; nothing: the configured arm.
  std::optional<ModelOptions> model_options;
  /// The command delay for this episode (TwinConfig::command_delay, s);
  /// nothing: the configured one.
  std::optional<double> command_delay;
};

/// One twin's episodes. Every method that takes input checks it first and
/// throws std::invalid_argument naming what is wrong, leaving the session
/// as it was.
class TwinSession {
 public:
  /// @param model, config the configured arm and integration, which every
  ///   reset starts from (validated; std::invalid_argument otherwise).
  /// Before the first Reset the twin hangs at rest and has no episode.
  TwinSession(const ArmModel& model, const TwinConfig& config);

  /// Starts `start.episode`: builds the arm with the model options and the
  /// period asked for, puts it at (q0, qd0), step 0, and drops the
  /// disturbances that belonged to the previous episode. With
  /// TwinConfig::start_held the arm is held there against gravity and the
  /// loads acting at step 0 (the state's applied_torque), and a load held
  /// or cancelled before the first step updates that torque.
  /// @throws std::invalid_argument for a non-finite or negative period, an
  ///   invalid model option, or an initial state outside the joint limits.
  TwinState Reset(const EpisodeStart& start);

  /// Throws std::invalid_argument when `torque` (N·m) cannot be commanded:
  /// no episode yet, a non-finite value, or beyond kAbsurdTorqueFactor·τmax.
  void CheckTorque(const Vector3& torque) const;

  /// Throws std::invalid_argument unless (episode, step) is the command
  /// the lockstep twin expects next: the current episode and step.
  void CheckLockstepOrder(std::uint32_t episode, std::int64_t step) const;

  /// Advances one control period under `torque` (checked as CheckTorque
  /// does; saturated to ±τmax) and the disturbances held for this step, in
  /// id order. Returns the new state (a copy: it does not change with later
  /// steps).
  /// @throws std::invalid_argument for a rejected torque or a sum of
  ///   disturbances beyond ArmModel::max_disturbance, std::runtime_error
  ///   when the integration diverged (the state is restored then).
  TwinState Step(const Vector3& torque);

  /// Holds `profile` under `id` from now on, replacing one of the same id.
  /// `this_episode_only`: it is dropped at the next reset (a "now"
  /// disturbance). `source_time_ns` (the publisher's clock; 0 for none)
  /// orders it against CancelAllBefore.
  /// @return false, holding nothing, when a cancel-all stamped at or after
  ///   `source_time_ns` came first (CancelledBefore).
  /// @throws std::invalid_argument for an invalid id or profile, or values
  ///   beyond the arm's max_disturbance.
  bool Hold(const std::string& id, const DisturbanceProfile& profile, bool this_episode_only = false,
            std::int64_t source_time_ns = 0);
  /// Holds every disturbance of a scenario (Hold for each; all or none).
  void HoldScenario(const std::vector<NamedDisturbance>& scenario);
  /// Stops holding `id`; false when it was not held.
  bool Cancel(const std::string& id);
  /// Stops holding every disturbance stamped at or before `source_time_ns`,
  /// and refuses any such that arrives later: a cancel-all published after a
  /// disturbance wins, in whatever order the two arrive.
  void CancelAllBefore(std::int64_t source_time_ns);
  /// True when a disturbance stamped `source_time_ns` is already cancelled.
  bool CancelledBefore(std::int64_t source_time_ns) const;
  /// How many disturbances are held.
  std::size_t held_disturbances() const { return held_.size(); }
  /// One held disturbance, as a status lists it.
  struct HeldDisturbance {
    std::string id;
    DisturbanceProfile profile;
    /// Dropped at the next reset (a "now" window).
    bool this_episode_only = false;
  };
  /// The disturbances held, in id order.
  std::vector<HeldDisturbance> HeldNow() const;

  /// The held disturbances' sum at `step` of the current episode (zero in an
  /// undisturbed episode).
  DisturbanceSum DisturbanceAt(std::int64_t step) const;

  /// The state: step 0 right after a reset.
  const TwinState& state() const { return twin_->state(); }
  /// The arm of the current episode (the configured one with its options).
  const ArmModel& model() const { return twin_->model(); }
  /// The integration of the current episode.
  const TwinConfig& config() const { return twin_->config(); }
  /// The current episode, once one has started.
  bool has_episode() const { return has_episode_; }
  std::uint32_t episode() const { return episode_; }
  /// Whether the current episode ignores the held disturbances.
  bool undisturbed() const { return undisturbed_; }

 private:
  struct Held {
    DisturbanceProfile profile;
    bool this_episode_only = false;
    std::int64_t source_time_ns = 0;
  };

  // Throws as Hold documents.
  void CheckDisturbance(const std::string& id, const DisturbanceProfile& profile) const;
  // Rebuilds in_id_order_ from held_.
  void HeldChanged();

  ArmModel base_model_;
  TwinConfig base_config_;
  std::unique_ptr<OdeTwin> twin_;
  bool has_episode_ = false;
  std::uint32_t episode_ = 0;
  bool undisturbed_ = false;
  // The profiles that act in an undisturbed episode (undisturbed_except's
  // held ones, in id order).
  std::vector<DisturbanceProfile> acting_when_undisturbed_;
  std::vector<std::string> undisturbed_except_;
  // Ordered by id: the order the sum is taken in, the same everywhere.
  std::map<std::string, Held> held_;
  // held_'s profiles in its order, for the sum at each step.
  std::vector<DisturbanceProfile> in_id_order_;
  std::optional<std::int64_t> cancel_all_before_ns_;
};

}  // namespace armtwin::sim
