#pragma once

/// @file
/// One episode as the learner and the evaluations see it: what it did
/// (EpisodeReport), what each step of a deterministic one looked like
/// (TraceRow), and the loop of a deterministic episode under any actor, a
/// trained policy or a classical controller.

#include <chrono>
#include <cstdint>
#include <functional>
#include <string>

#include "agent/task/environment.h"
#include "agent/task/tracking_task.h"
#include "sim/arm_model.h"
#include "sim/trajectory.h"
#include "sim/twin.h"
#include "util/schema.h"

namespace armtwin::agent {

/// What one episode did.
struct EpisodeReport {
  /// 1 or 2 (training stages), 0 for an evaluation.
  int stage = 0;
  /// Episodes trained so far in the run (1-based), and within the stage.
  int episode = 0;
  int stage_episode = 0;
  /// Which twin of a vectorised training ran it (0 … twins − 1; 0 alone).
  int twin = 0;
  /// Steps of this episode, and of the run so far.
  std::int64_t steps = 0;
  std::int64_t total_steps = 0;
  /// Position RMSE and largest error over the episode, m.
  double position_rmse = 0.0;
  double max_position_error = 0.0;
  /// Sums of r1 and r2.
  double return1 = 0.0;
  double return2 = 0.0;
  /// The deterministic episode after this one (StageConfig::evaluate_every):
  /// its RMSE (m; −1 when none ran) and steps.
  double evaluation_rmse = -1.0;
  std::int64_t evaluation_steps = 0;
  /// Whether that check ended on a limit before the trajectory's end.
  bool evaluation_terminated = false;
  /// True when the episode ended on a joint limit (terminal).
  bool terminated = false;
  /// Which limit, when terminated ("joint 3 rate 21.2 rad/s beyond ...").
  std::string termination;
  /// A training episode's loads drawn from the envelope, in words
  /// (EnvelopeScenario::Describe); "" when it drew none.
  std::string loads;
  /// Deterministic episodes: the steps whose state was outside the twin's
  /// position or rate limits, the first of them (−1: none), what it broke,
  /// and the largest |q̇| of each joint over the episode, rad/s. (dim 3)
  std::int64_t limit_violation_steps = 0;
  std::int64_t first_limit_violation_step = -1;
  std::string first_limit_violation;
  sim::Vector3 max_joint_rate = sim::Vector3::Zero();
  /// Wall time of the episode, s.
  double seconds = 0.0;

  /// The figures every result file carries for an episode, under their
  /// keys (summary.json; each result of suite.json): util/schema.h, written
  /// by util/schema_json.h. Only these fields: the rest is the training's.
  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("position_rmse_m", &position_rmse);
    a->Visit("max_position_error_m", &max_position_error);
    a->Visit("steps", &steps);
    a->Visit("terminated", &terminated);
    a->Visit("limit_violation_steps", &limit_violation_steps);
    a->Visit("first_limit_violation_step", &first_limit_violation_step);
    // suite.json gained it after summary.json: older suites lack it.
    a->Visit("first_limit_violation", &first_limit_violation, util::MayBeAbsent{});
    a->Visit("max_joint_rate_rad_s", &max_joint_rate);
  }
};

/// What a deterministic episode does when the arm leaves the twin's limits.
enum class AtLimits {
  /// Count it and run on: an evaluation always runs the whole trajectory.
  kReport,
  /// End the episode there (terminated): the training's checks of the
  /// policy alone, a training choice.
  kEnd,
};

/// One step of an evaluation, for traces.
struct TraceRow {
  std::int64_t step = 0;
  sim::Vector3 p_desired = sim::Vector3::Zero();
  sim::Vector3 p_actual = sim::Vector3::Zero();
  sim::Vector3 joint_error = sim::Vector3::Zero();
  sim::Vector3 torque = sim::Vector3::Zero();
  sim::Vector3 disturbance = sim::Vector3::Zero();
  /// The command the period applied, as a deployed twin reports it.
  sim::CommandTiming command;
};

/// What acts in a deterministic episode: the joint torque (N·m) for the
/// period starting at `state`, given the task's current errors and states
/// (`task.step()` is the state's step). A trained policy, or a classical
/// controller (sim/controllers.h) on the reference point of that step.
using Actor = std::function<sim::Vector3(const TrackingTask& task, const sim::TwinState& state)>;

/// The start of an episode on `trajectory`: `start` (its id, the
/// undisturbed flag, the model options) at the trajectory's first point,
/// at rest or moving as the reference does.
EpisodeStart StartOf(const sim::Trajectory& trajectory, EpisodeStart start);

/// Copies the task's figures (RMSE, largest error, returns) into `report`,
/// and the wall time since `start_time`.
void Summarise(const TrackingTask& task, std::chrono::steady_clock::time_point start_time, EpisodeReport* report);

/// One deterministic episode on `trajectory` through `env`: no exploration,
/// no learning. It runs to the trajectory's end, counting the steps outside
/// the joint limits of `model`, or with AtLimits::kEnd ends on the first.
/// `start` gives the reset's id, the undisturbed flag and the model options
/// (StartOf puts it on the trajectory). `trace` receives every step when
/// given. The report's stage is 0 and its total_steps 0.
EpisodeReport RunEvaluation(Environment& env, const sim::ArmModel& model, const TaskConfig& task_config,
                            const sim::Trajectory& trajectory, const EpisodeStart& start, const Actor& act,
                            const std::function<void(const TraceRow&)>& trace = nullptr,
                            AtLimits at_limits = AtLimits::kReport);

}  // namespace armtwin::agent
