#pragma once

/// @file
/// The envelope suite (agent_service evaluate --suite envelope): COUNT
/// scenarios drawn from the load envelope (agent/task/envelope.h)
/// with a seed no training uses, each evaluated for the policy (when given)
/// and the four baselines on one trajectory, spread over the twins like the
/// paper suite. It writes:
///
///   OUT/scenarios/NNN.yaml        each drawn scenario, as it ran
///   OUT/cases/NNN/CONTROLLER/     each evaluation (summary.json, trace.csv)
///   OUT/envelope.json             an EnvelopeReport (below;
///                                 docs/schema/envelope.schema.json)
///
/// The figures per controller over the scenarios: the median RMSE (of an
/// even count the mean of the two middle ones), the 90th percentile (the
/// value at rank ceil(0.9 n) in increasing order), the worst, and how many
/// scenarios had a step outside the twin's limits. With a policy: the
/// share of scenarios on which its RMSE is below PID+g's, and the goals.

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "agent/experiments/evaluation.h"
#include "agent/experiments/goals.h"

namespace armtwin::agent {

/// The envelope suite's goals for the policy, m and shares.
inline constexpr double kGoalEnvelopeMedian = 0.5e-3;
inline constexpr double kGoalEnvelopeP90 = 1.5e-3;
inline constexpr double kGoalEnvelopeWorst = 3e-3;
inline constexpr double kGoalEnvelopeBeatsPid = 0.9;

/// The seed the suite draws with unless told: no training uses it.
inline constexpr std::uint64_t kEnvelopeSeed = 1000;

/// What to run.
struct EnvelopeSpec {
  /// The envelope file; empty: envelope.yaml of DefaultScenariosDir().
  std::string envelope_path;
  int count = 64;
  std::uint64_t seed = kEnvelopeSeed;
  std::string trajectory = "helix3d";
  /// A trained policy beside the baselines; empty: baselines only.
  std::string policy;
  /// The baselines' gains (EvaluationSpec::gains_path).
  std::string gains_path;
  /// The twin's arm: and twin: sections (EvaluationSpec::twin_config_path).
  std::string twin_config_path;
  std::optional<double> command_delay;
  std::string out;
};

/// One controller on one scenario.
struct EnvelopeRow {
  int scenario = 0;
  /// Its scenario file, and its loads in words.
  std::string file;
  std::string loads;
  std::string controller;
  double position_rmse = 0.0;       // m
  double max_position_error = 0.0;  // m
  std::int64_t limit_violation_steps = 0;
  std::string dir;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("scenario", &scenario);
    a->Visit("file", &file);
    a->Visit("loads", &loads);
    a->Visit("controller", &controller);
    a->Visit("position_rmse_m", &position_rmse);
    a->Visit("max_position_error_m", &max_position_error);
    a->Visit("limit_violation_steps", &limit_violation_steps);
    a->Visit("dir", &dir);
  }
};

/// One controller over the scenarios.
struct EnvelopeFigures {
  double median = 0.0, p90 = 0.0, worst = 0.0;  // m
  int limit_violation_scenarios = 0;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("median_m", &median);
    a->Visit("p90_m", &p90);
    a->Visit("worst_m", &worst);
    a->Visit("limit_violation_scenarios", &limit_violation_scenarios);
  }
};

/// OUT/envelope.json.
struct EnvelopeReport {
  int scenarios = 0;
  std::uint64_t seed = 0;
  std::string trajectory;
  std::string policy;
  std::optional<double> command_delay;
  std::string environment;
  std::map<std::string, EnvelopeFigures> controllers;
  /// The share of scenarios with the policy's RMSE below PID+g's; nothing
  /// without a policy.
  std::optional<double> policy_better_than_pid_fraction;
  std::vector<Goal> goals;
  bool all_met = false;
  std::vector<EnvelopeRow> rows;
  double wall_seconds = 0.0;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("scenarios", &scenarios);
    a->Visit("seed", &seed);
    a->Visit("trajectory", &trajectory);
    a->Visit("policy", &policy);
    a->Visit("command_delay_s", &command_delay);
    a->Visit("environment", &environment);
    a->Visit("controllers", &controllers);
    a->Visit("policy_better_than_pid_fraction", &policy_better_than_pid_fraction);
    a->Visit("goals", &goals);
    a->Visit("all_met", &all_met);
    a->Visit("rows", &rows);
    a->Visit("wall_seconds", &wall_seconds);
  }
};

/// Median and 90th percentile as defined above (of at least one value).
double EnvelopeMedian(std::vector<double> values);
double EnvelopeP90(std::vector<double> values);

/// The figures of `rows` per controller, the share and the goals.
EnvelopeReport AggregateEnvelope(std::vector<EnvelopeRow> rows, const std::vector<std::string>& controllers,
                                 bool with_policy);

/// Runs the suite on `twins` (one provider each; each must hold no
/// disturbance), writes its files, and returns the report. `progress` is
/// told of every evaluation as it ends (one thread at a time).
EnvelopeReport RunEnvelopeSuite(const EnvelopeSpec& spec, const std::vector<EnvironmentProvider*>& twins,
                                const std::function<void(const EvaluationSpec&, const EvaluationResult&)>& progress =
                                    nullptr);

}  // namespace armtwin::agent
