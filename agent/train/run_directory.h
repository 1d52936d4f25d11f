#pragma once

/// @file
/// A training run's directory, and what each file in it means:
///
///   config.yaml      the config the run was made from (seed and --set
///                    values applied); a resumed run reads its
///                    checkpoint's copy instead
///   metrics.csv      one row per training episode (kMetricsHeader; twin:
///                    which twin of a vectorised training ran it, 0 alone)
///   timing.json      where the last process's training time went, at
///                    its end: twins, wall_seconds, lockstep_steps,
///                    env_steps, seconds {act, send, update, receive,
///                    observe} (agent::TrainerTimes), updates {pair1, pair2}
///   fleet.yaml       a vectorised training's twins (agent/task/fleet.h), with
///                    their own scenarios in fleet/, read again on resume
///   checkpoint.ckpt  everything to resume (every checkpoint_every episodes
///                    and at the end)
///   policy.ckpt      the networks alone, written with checkpoint.ckpt
///   best.ckpt        the policy of the last stage's best check of the
///                    policy alone (StageConfig::evaluate_every), should
///                    training end on its episode limit past it
///   best.json        which check that was: evaluation_rmse_m, episode,
///                    stage_episode
///   scenario.yaml    the disturbances it trains under (--scenario), read
///                    again on resume
///   stages.json      how each stage that ended so far ended: finished
///                    (every stage ended), stages[] {stage, ending
///                    ("threshold", "episode limit" or "skipped (joint
///                    mode)"), reached_threshold, threshold_m,
///                    max_episodes}, in order; written at every stage's
///                    end and when the run stops
///
/// After a crash. Every file but metrics.csv is written whole or not at all
/// (util::AtomicFile: a synced temporary renamed over it), so a process
/// killed at any moment, even while writing a checkpoint, leaves each file
/// with its old content or its new. metrics.csv is appended a flushed row an
/// episode and synced before each checkpoint, so that it holds at least the
/// rows the checkpoint covers. The rule on resume (Resume): the directory is
/// brought back to its checkpoint. metrics.csv keeps its header and the rows
/// of the episodes the checkpoint covers, and drops every row after them,
/// a torn last line included: the resumed run trains those episodes again
/// and writes their rows again, so no episode is missing or written twice.
/// best.ckpt and best.json stay only as a pair whose check the checkpoint
/// covers; policy.ckpt and stages.json are written again from the
/// checkpoint; the temporaries a killed writer left are removed.

#include <fstream>
#include <string>

#include "agent/task/episode.h"
#include "agent/train/trainer.h"

namespace armtwin::agent {

/// metrics.csv's header: its columns, in order.
inline constexpr char kMetricsHeader[] =
    "stage,episode,stage_episode,steps,total_steps,position_rmse_m,max_position_error_m,return1,return2,"
    "terminated,episode_seconds,wall_seconds,evaluation_rmse_m,evaluation_steps,twin";

/// The files of one run.
class RunDirectory {
 public:
  /// Creates `dir` when it does not exist.
  explicit RunDirectory(std::string dir);

  const std::string& dir() const { return dir_; }
  /// DIR/name.
  std::string File(const std::string& name) const;
  std::string checkpoint() const { return File("checkpoint.ckpt"); }
  std::string policy() const { return File("policy.ckpt"); }
  std::string best() const { return File("best.ckpt"); }
  std::string best_json() const { return File("best.json"); }
  std::string metrics() const { return File("metrics.csv"); }
  std::string scenario() const { return File("scenario.yaml"); }
  std::string stages() const { return File("stages.json"); }

  /// A fresh run in a possibly used directory: nothing of an old run may
  /// pass for this one's, not even after this one is killed before its first
  /// checkpoint. Drops checkpoint.ckpt, policy.ckpt, best.ckpt, best.json,
  /// stages.json, timing.json, fleet.yaml, (unless the run has a scenario of
  /// its own) scenario.yaml and stale temporaries; writes config.yaml and the
  /// metrics header.
  void StartFresh(const std::string& config_text, bool has_scenario);

  /// What Resume changed.
  struct Resumed {
    /// metrics.csv rows past the checkpoint (or torn), dropped.
    int dropped_metrics_rows = 0;
    /// best.ckpt and best.json were dropped: not a pair, or from a check
    /// after the checkpoint.
    bool dropped_best = false;
    /// Temporaries of killed writers, removed.
    int removed_temporaries = 0;
  };

  /// A resumed run, `trainer` just restored from checkpoint.ckpt (built from
  /// `config_text`, `config`): brings the directory back to that checkpoint
  /// by the rule above, before anything else is written. Idempotent, so a
  /// process killed in the middle of it is resumed the same way.
  /// @throws std::runtime_error naming metrics.csv when it has no header.
  Resumed Resume(Trainer& trainer, const std::string& config_text, const TrainingConfig& config);
  /// A resumed run whose config changed (`train --resume --set`), `trainer`
  /// just restored from checkpoint.ckpt: writes the checkpoint again with
  /// `config_text`, then config.yaml, each atomically, before Resume.
  void Reconfigure(Trainer& trainer, const std::string& config_text);

  /// The scenario file the run trains under: `given`, copied into the run as
  /// scenario.yaml; else, on resume, the run's own scenario.yaml if there is
  /// one; else "" (none).
  std::string AdoptScenario(const std::string& given, bool resume);

  /// The best check so far on resume (best.json, when best.ckpt is there
  /// too); +inf otherwise.
  double BestRmse(bool resume) const;

  /// Appends one metrics row; `wall_seconds` since the run (re)started.
  void AppendMetrics(const EpisodeReport& report, double wall_seconds);

  /// Writes best.ckpt and best.json for the check of `report`.
  void SaveBest(Trainer& trainer, const std::string& config_text, const EpisodeReport& report);

  /// Writes stages.json: the stages `trainer` has ended so far, judged by
  /// `config`'s thresholds and limits.
  void SaveStages(const Trainer& trainer, const TrainingConfig& config);

  /// Syncs metrics.csv, then writes checkpoint.ckpt and policy.ckpt (in
  /// that order: policy.ckpt is never ahead of checkpoint.ckpt).
  void SaveCheckpoints(Trainer& trainer, const std::string& config_text);

 private:
  /// Cuts metrics.csv back to its header and the rows of episodes 1 to
  /// `episodes`; returns how many rows were dropped.
  int KeepMetricsUpTo(int episodes);

  std::string dir_;
  std::ofstream metrics_;
};

}  // namespace armtwin::agent
