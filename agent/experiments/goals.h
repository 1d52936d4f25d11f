#pragma once

/// @file
/// The goals a trained policy is judged by, from a suite's figures
/// (suite.json, agent/experiments/suite.h) with a policy in them, and where the
/// classical baselines do better. Every goal is the policy's:
///
///   id                figure (controller "policy")                        goal
///   helix3d           helix3d position_rmse_m                             <= 0.5 mm
///   shapes            circle2d, circle3d, curve3d, curve2d
///                     position_rmse_m, each (the worst is reported)       <= 1 mm
///   constant          constant position_rmse_m (the whole episode)        <= 0.8 mm
///   impulse_recovery  impulse recovery_points (null: never, not met)      <= 100 points
///   impulse_peak      impulse peak_in_window_m                            <= PID+g's in the same suite
///   frequency         largest_cycles_under_1mm.policy                     >= 16 cycles
///   mismatch          mismatch position_rmse_m                            <= 0.8 mm
///   beats_pd          impulse, constant, mismatch: position_rmse_m over
///                     PD+g's, each (the largest ratio is reported)        < 1
///
/// The late suite (suite.json's suite "late", every case command_delay_s
/// late) has goals of its own:
///
///   late_helix3d      helix3d position_rmse_m                             <= 0.5 mm
///   late_shapes       circle2d, circle3d, curve3d, curve2d, each          <= 1 mm
///   late_constant     constant position_rmse_m (the whole episode)        <= 1 mm
///
/// and, for every disturbed or drifted case (groups "disturbance" and
/// "mismatch"), each of PID+g, CTC and CTC+DOB whose RMSE is smaller than
/// the policy's, with how much smaller.
///
/// OUT/goals.json, beside OUT/suite.json:
///
///   goals[]           id, description (a sentence), figure (what is
///                     measured), comparison ("<=", "<" or ">="), value
///                     and threshold in `unit` (value null: never),
///                     unit ("mm", "points", "cycles" or "ratio"), met,
///                     margin (threshold − value for "<=" and "<", value −
///                     threshold for ">="; >= 0 when met, null with the
///                     value), detail (the figure against the goal in
///                     words), cases[] (shapes and beats_pd: case, value,
///                     met, each)
///   all_met           every goal met
///   better_baselines[] case, controller, policy_rmse_m, baseline_rmse_m,
///                     ratio (policy's RMSE / the baseline's: > 1),
///                     difference_mm (policy's − the baseline's), sentence

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "agent/experiments/suite_report.h"

namespace armtwin::agent {

/// helix3d: the policy's position RMSE at most this, m.
inline constexpr double kGoalHelixRmse = 0.5e-3;
/// circle2d, circle3d, curve3d, curve2d: each RMSE at most this, m.
inline constexpr double kGoalShapeRmse = 1e-3;
/// The Fig. 8 constant load: the whole episode's RMSE at most this, m.
inline constexpr double kGoalConstantRmse = 0.8e-3;
/// The Fig. 7 impulse: back under 1 mm (for good) within this many points.
inline constexpr std::int64_t kGoalRecoveryPoints = 100;
/// The frequency sweep: under 1 mm for every cycles:N up to at least this N.
inline constexpr int kGoalCycles = 16;
/// The drifted twin (links 20 % heavier): RMSE at most this, m.
inline constexpr double kGoalMismatchRmse = 0.8e-3;
/// The late suite (one period late): helix3d at most kGoalHelixRmse, each
/// shape at most kGoalShapeRmse, and the Fig. 8 constant load at most this, m.
inline constexpr double kGoalLateConstantRmse = 1e-3;

/// The baselines a disturbed or drifted case's better_baselines compares
/// the policy with, in order.
inline constexpr const char* kComparedBaselines[] = {"pid", "ctc", "ctc-dob"};

/// One case of a goal judged case by case (shapes, beats_pd).
struct GoalCase {
  std::string name;
  /// In the goal's unit.
  double value = 0.0;
  bool met = false;

  /// Its keys in goals.json (util/schema.h).
  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("case", &name);
    a->Visit("value", &value);
    a->Visit("met", &met);
  }
};

/// One goal, judged.
struct Goal {
  std::string id;
  /// What the goal asks, as a sentence.
  std::string description;
  /// What is measured: "helix3d position_rmse_m".
  std::string figure;
  /// "<=", "<" or ">=": value against threshold.
  std::string comparison;
  /// The figure in `unit`; nothing when there is none (recovery: never).
  std::optional<double> value;
  double threshold = 0.0;
  /// "mm", "points", "cycles" or "ratio".
  std::string unit;
  bool met = false;
  /// How far inside the goal the value is, in `unit` (negative: outside).
  std::optional<double> margin;
  /// The figure against the goal in words: "0.412 mm <= 0.5 mm".
  std::string detail;
  /// The cases of a goal judged case by case, each; empty otherwise.
  std::vector<GoalCase> cases;

  /// Its keys in goals.json (util/schema.h).
  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("id", &id);
    a->Visit("description", &description);
    a->Visit("figure", &figure);
    a->Visit("comparison", &comparison);
    a->Visit("value", &value);
    a->Visit("threshold", &threshold);
    a->Visit("unit", &unit);
    a->Visit("met", &met);
    a->Visit("margin", &margin);
    a->Visit("detail", &detail);
    a->Visit("cases", &cases);
  }
};

/// A baseline whose RMSE on a disturbed or drifted case is below the policy's.
struct BetterBaseline {
  std::string case_name;
  std::string controller;
  double policy_rmse = 0.0;    // m
  double baseline_rmse = 0.0;  // m
  /// policy_rmse / baseline_rmse (> 1); +inf when the baseline's is 0.
  double ratio = 0.0;
  /// policy_rmse − baseline_rmse, mm.
  double difference_mm = 0.0;
  /// "constant: CTC+DOB is better than the policy: 0.480 mm RMSE against
  /// 37.573 mm, 78.3 times smaller, 37.093 mm less".
  std::string sentence;

  /// Its keys in goals.json (util/schema.h).
  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("case", &case_name);
    a->Visit("controller", &controller);
    a->Visit("policy_rmse_m", &policy_rmse);
    a->Visit("baseline_rmse_m", &baseline_rmse);
    a->Visit("ratio", &ratio);
    a->Visit("difference_mm", &difference_mm);
    a->Visit("sentence", &sentence);
  }
};

/// Every goal of a suite, and the better baselines.
struct GoalsReport {
  std::vector<Goal> goals;
  bool all_met = false;
  std::vector<BetterBaseline> better_baselines;

  /// goals.json (util/schema.h; GoalsJson writes it).
  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("goals", &goals);
    a->Visit("all_met", &all_met);
    a->Visit("better_baselines", &better_baselines);
  }
};

/// Judges the goals from a suite's results; `source` names it in errors.
/// @throws std::runtime_error naming what is missing (no policy, a case, a
/// controller's results, a case's window figures).
GoalsReport JudgeGoals(const SuiteReport& suite, const std::string& source = "suite.json");

/// The same from a suite.json document (ReadSuiteReport: a key missing or
/// of the wrong type is named with its path).
GoalsReport JudgeGoals(const nlohmann::json& suite);

/// The same from a suite.json file; errors start with its path.
GoalsReport JudgeGoalsFile(const std::string& suite_json_path);

/// goals.json's document (the format above).
nlohmann::json GoalsJson(const GoalsReport& report);

/// Writes goals.json's document to `path`, whole or not at all.
void WriteGoals(const GoalsReport& report, const std::string& path);

/// Judges DIR/suite.json and writes DIR/goals.json when it is absent or
/// says something else (stale: an older suite, older goals).
GoalsReport UpdateGoals(const std::string& suite_dir);

/// One line per goal, "goal helix3d: met    (0.412 mm <= 0.5 mm)", then one
/// per better baseline, "better: constant: CTC+DOB ...".
std::vector<std::string> GoalLines(const GoalsReport& report);

/// A goal judged: `value` (in `unit`; nothing: none, never met) against
/// `threshold` by `comparison` ("<=", "<" or ">="), with met, margin and
/// detail filled as every goal's are.
Goal JudgeGoal(std::string id, std::string description, std::string figure, std::string comparison,
               double threshold, std::string unit, std::optional<double> value);

/// A figure in its unit as reports print it: "0.412 mm", "0.233" (a ratio),
/// "35 points", "16 cycles".
std::string FormatGoalValue(double value, const std::string& unit);

/// A threshold in its unit with the fewest digits that say it: "0.5 mm",
/// "40.728 mm", "100 points", "1" (a ratio).
std::string FormatGoalThreshold(double threshold, const std::string& unit);

/// The label a report gives a controller: "PD+g", "PID+g", "CTC", "CTC+DOB",
/// "policy"; the name itself otherwise.
std::string ControllerLabel(const std::string& controller);

}  // namespace armtwin::agent
