#pragma once

/// @file
/// A seed sweep's table (agent_service sweep, scripts/seed-sweep.sh): the
/// goals (agent/experiments/goals.h) of several suites, one a seed, side by side, with
/// each goal's median, worst and how many seeds meet it; how many seeds
/// meet every goal; each seed's training (wall time, env steps, how each
/// stage ended); and the median seed.
///
/// One seed is a suite directory SUITE: SUITE/suite.json, and goals.json
/// beside it (written when absent or stale, UpdateGoals); the goals of the
/// envelope suite of SUITE/../envelope/envelope.json follow them when it is
/// there. Its training run,
/// when there is one, is SUITE/../train (agent/train/run_directory.h): the
/// layout of scripts/run.sh's and scripts/seed-sweep.sh's output. A seed
/// is named by its training run's seed ("seed 3"), or by SUITE's parent
/// directory without one.
///
/// Aggregation, per goal over the seeds' values (a null value, recovery
/// never, counts as the worst possible):
///
///   median  the middle value; the mean of the two middle ones for an even
///           count (null if either is null)
///   worst   the largest for "<=" and "<" goals, the smallest for ">="
///   met     how many seeds meet the goal, of how many
///
/// The median seed: the seeds ranked by goals met (more first), then by
/// helix3d RMSE (smaller first), then by name; the median seed is the one
/// at rank ⌈n/2⌉ (of two seeds the better, of three the second).
///
/// OUT/sweep.json: a SweepTable, under the keys its Serialize names
/// (docs/schema/sweep.schema.json): seeds[] (name, seed, suite, goals_met
/// of goals_of, all_met, training), goals[] (each goal's values, median,
/// worst, met of `of`), all_goals {met, of}, median_seed and its rule. A
/// value that is none (recovery: never) or not finite is null.
///
/// OUT/sweep.md: the same as Markdown tables.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "agent/experiments/goals.h"

namespace armtwin::agent {

/// How one stage of a seed's training ended.
struct SweepStage {
  int stage = 0;
  /// Training episodes in the stage (metrics.csv).
  int episodes = 0;
  /// "threshold", "episode limit", "skipped (joint mode)"; empty: not
  /// recorded (no stages.json, or the stage did not end).
  std::optional<std::string> ending;
  bool reached_threshold = false;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("stage", &stage);
    a->Visit("episodes", &episodes);
    a->Visit("ending", &ending);
    a->Visit("reached_threshold", &reached_threshold);
  }
};

/// What one seed's training cost.
struct SweepTraining {
  /// The run directory.
  std::string run;
  /// Training wall time, s (metrics.csv's wall_seconds, summed over resumes).
  double wall_seconds = 0.0;
  /// Env steps of the training episodes and of the checks of the policy
  /// alone (metrics.csv's steps and evaluation_steps).
  std::int64_t training_steps = 0;
  std::int64_t check_steps = 0;
  std::vector<SweepStage> stages;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("run", &run);
    a->Visit("wall_seconds", &wall_seconds);
    a->Visit("training_steps", &training_steps);
    a->Visit("check_steps", &check_steps);
    a->Visit("stages", &stages);
  }
};

/// One seed of a sweep.
struct SweepSeed {
  /// "seed 3", or the suite's parent directory's name.
  std::string name;
  /// The training run's seed; nothing without a run.
  std::optional<std::uint64_t> seed;
  /// The suite directory.
  std::string suite;
  GoalsReport goals;
  /// Goals met, of how many (AggregateSweep counts them).
  int goals_met = 0;
  int goals_of = 0;
  std::optional<SweepTraining> training;

  /// sweep.json's keys for a seed: its goals only counted.
  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("name", &name);
    a->Visit("seed", &seed);
    a->Visit("suite", &suite);
    a->Visit("goals_met", &goals_met);
    a->Visit("goals_of", &goals_of);
    a->Visit("all_met", &goals.all_met);
    a->Visit("training", &training);
  }
};

/// One goal across the seeds.
struct SweepRow {
  std::string id;
  std::string description;
  std::string comparison;
  std::string unit;
  /// One per seed, in the seeds' order.
  std::vector<double> thresholds;
  std::vector<std::optional<double>> values;
  std::vector<bool> seed_met;
  std::optional<double> median;
  std::optional<double> worst;
  /// Seeds meeting the goal, of how many.
  int met = 0;
  int of = 0;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("id", &id);
    a->Visit("description", &description);
    a->Visit("comparison", &comparison);
    a->Visit("unit", &unit);
    a->Visit("thresholds", &thresholds);
    a->Visit("values", &values);
    a->Visit("seeds_met", &seed_met);
    a->Visit("median", &median);
    a->Visit("worst", &worst);
    a->Visit("met", &met);
    a->Visit("of", &of);
  }
};

/// How the median seed is chosen, in words (sweep.json, sweep.md).
inline constexpr char kMedianSeedRule[] =
    "the seeds ranked by goals met (more first), then by helix3d RMSE (smaller first), then by name; the median "
    "seed is the one at rank ceil(n/2)";

/// The whole table.
struct SweepTable {
  std::vector<SweepSeed> seeds;
  /// One per goal, in goals.json's order.
  std::vector<SweepRow> rows;
  /// Seeds meeting every goal.
  int all_met = 0;
  /// Index in `seeds` of the median seed, its name, and the rule.
  std::size_t median_seed = 0;
  std::string median_seed_name;
  std::string median_seed_rule = kMedianSeedRule;

  /// sweep.json (util/schema.h).
  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("seeds", &seeds);
    a->Visit("goals", &rows);
    a->Group("all_goals", [this](auto* g) {
      g->Visit("met", &all_met);
      g->Visit("of", &seed_count);
    });
    a->Visit("median_seed", &median_seed_name);
    a->Visit("median_seed_rule", &median_seed_rule);
  }

  /// How many seeds.
  int seed_count = 0;
};

/// Median, as defined above, of values to be compared by `comparison`.
std::optional<double> SweepMedian(const std::vector<std::optional<double>>& values, const std::string& comparison);

/// Worst, as defined above.
std::optional<double> SweepWorst(const std::vector<std::optional<double>>& values, const std::string& comparison);

/// Index of the median seed, as defined above.
std::size_t MedianSeed(const std::vector<SweepSeed>& seeds);

/// The table of `seeds` (at least one; every seed with the same goals, in
/// the same order). @throws std::invalid_argument otherwise.
SweepTable AggregateSweep(std::vector<SweepSeed> seeds);

/// One seed from its suite directory (above). @throws std::runtime_error
/// naming the file that is missing or malformed.
SweepSeed ReadSweepSeed(const std::string& suite_dir);

/// sweep.json's document, and sweep.md's text.
nlohmann::json SweepJson(const SweepTable& table);
std::string SweepMarkdown(const SweepTable& table);

/// Reads every suite directory, aggregates them, writes OUT/sweep.json and
/// OUT/sweep.md (each whole or not at all).
SweepTable RunSweep(const std::vector<std::string>& suite_dirs, const std::string& out);

}  // namespace armtwin::agent
