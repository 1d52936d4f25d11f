#pragma once

/// @file
/// A whole training run (agent_service train): the config as given (seed
/// and --set values applied) or, on resume, as the checkpoint has it; the
/// disturbances it trains under; the sequential training episode after
/// episode into a RunDirectory (metrics, checkpoints, the best policy, how
/// each stage ended); until the last stage ends or `stop` is set. The
/// environments come from an EnvironmentProvider, so the same run trains
/// in-process or over DDS, on one twin or on a fleet in lockstep (as many
/// as the provider has: Trainer's vectorised rounds).

#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "agent/task/episode.h"
#include "agent/task/environment.h"
#include "agent/task/fleet.h"

namespace armtwin::agent {

/// What to train.
struct TrainingRunSpec {
  /// Training config YAML (agent/train/training_config.h); ignored on resume.
  std::string config_path;
  /// The run directory (agent/train/run_directory.h).
  std::string out;
  /// Continue from OUT/checkpoint.ckpt with the run's own config.
  bool resume = false;
  /// Overrides the config's seed (recorded in the run's config.yaml).
  std::optional<std::uint64_t> seed;
  /// KEY=VALUE changes to the config (WithValue), in order. On resume only
  /// the stages' keys (stage1.*, stage2.*: the curriculum from the
  /// checkpoint on) may change; the rest made the networks and the run so
  /// far. The resumed run's checkpoint and config.yaml then carry them.
  std::vector<std::string> set;
  /// Disturbance scenario to train under; empty: on resume the run's own.
  std::string scenario;
  /// Start only once the twin holds at least this many disturbances
  /// (published by others, e.g. disturbance_service); each twin of a fleet.
  int wait_disturbances = 0;
  /// A vectorised training's twins with their own scenarios and model
  /// options (agent/task/fleet.h), one per twin of the provider's fleet, in
  /// order; empty: plain twins (on resume, the run's fleet.yaml if it has
  /// one).
  std::vector<FleetMember> fleet;
  /// When a twin stops answering (EnvironmentLost), how long to wait for it
  /// to answer again, s; the round of episodes it broke is then undone (its
  /// transitions dropped, the learner as it was before the round) and run
  /// again from its resets. 0: give up at once (the error propagates).
  double reconnect_timeout = 60.0;
  /// Every episode's command delay, s (StageConfig::command_delays of both
  /// stages, recorded in the run's config.yaml); nothing: the config's.
  std::optional<double> command_delay;
};

/// Where a run stands after an episode.
struct TrainingProgress {
  /// Seconds since this process started training, and env steps per second
  /// over them (training and checks).
  double elapsed_seconds = 0.0;
  double steps_per_second = 0.0;
  /// The stage's remaining episodes at the current pace, s: an upper
  /// bound, since a stage may end on its threshold first.
  double remaining_seconds = 0.0;
};

/// What a run tells its caller.
struct TrainingHooks {
  /// Plain messages (the run's start, stage endings, the end).
  std::function<void(const std::string&)> info;
  /// A stage that ended on its episode limit, not its threshold; a twin lost
  /// and waited for.
  std::function<void(const std::string&)> warn;
  /// After every episode (progress lines, metrics topics).
  std::function<void(const EpisodeReport&, const TrainingProgress&)> episode;
};

/// How a run ended.
enum class TrainingOutcome {
  /// Every stage ended.
  kFinished,
  /// `stop` was set; OUT/checkpoint.ckpt resumes it.
  kStopped,
};

/// Runs the training. @throws std::invalid_argument for a bad config or
/// option (naming the key), and whatever the environment throws.
TrainingOutcome RunTraining(const TrainingRunSpec& spec, EnvironmentProvider& environments,
                            const TrainingHooks& hooks, const std::atomic<bool>& stop);

/// One line on an episode: "stage 1 episode 3 (3 in stage): RMSE 4.296 mm,
/// return -1.5, 2367 env steps/s, elapsed 0m07s, at most 1m10s left".
std::string ProgressLine(const EpisodeReport& report, const TrainingProgress& progress);

}  // namespace armtwin::agent
