#pragma once

/// @file
/// The paper suite's results as types: what OUT/suite.json holds, each key
/// named once in a Serialize (util/schema.h), written by util/schema_json.h
/// and described by util/json_schema.h (docs/schema/suite.schema.json).
/// The suite writes a SuiteReport; the goals and the sweep read one.

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "agent/task/episode.h"
#include "sim/types.h"
#include "util/schema.h"

namespace armtwin::agent {

/// One disturbance window of a case's scenario, as it ran.
struct ScenarioWindow {
  std::string id;
  std::int64_t start_step = 0;
  /// Nothing: open to the episode's end.
  std::optional<std::int64_t> end_step;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("id", &id);
    a->Visit("start_step", &start_step);
    a->Visit("end_step", &end_step);
  }
};

/// A disturbance window's figures from an evaluation's tip errors.
struct WindowFigures {
  /// Largest error of the states the window acted on, steps (start, end], m.
  double peak_in_window = 0.0;
  /// RMSE of the other states, m.
  double rmse_outside_window = 0.0;
  /// Points after the window's end until the error is under `goal` and
  /// stays under it for `hold` points; nothing when it never does.
  std::optional<std::int64_t> recovery_points;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("peak_in_window_m", &peak_in_window);
    a->Visit("rmse_outside_window_m", &rmse_outside_window);
    a->Visit("recovery_points", &recovery_points);
  }
};

/// The RMSE over the states from a step on (the Fig. 8 load once settled).
struct RmseFromStep {
  double rmse = 0.0;  // m
  std::int64_t step = 0;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("rmse_from_step_m", &rmse);
    a->Visit("rmse_from_step", &step);
  }
};

/// One controller's figures on one case.
struct CaseResult {
  /// The episode's figures, as summary.json has them.
  EpisodeReport episode;
  /// Its evaluation's directory (OUT/cases/CASE/CONTROLLER).
  std::string dir;
  /// Cases measuring their scenario's last window (impulse).
  std::optional<WindowFigures> window;
  /// Cases measuring from a step on (constant).
  std::optional<RmseFromStep> from_step;

  template <typename Archive>
  void Serialize(Archive* a) {
    episode.Serialize(a);
    a->Visit("dir", &dir);
    a->Inline("peak_in_window_m", &window);
    a->Inline("rmse_from_step", &from_step);
  }
};

/// One case and every controller's result on it.
struct SuiteCaseReport {
  std::string name;
  /// "tracking", "shapes", "disturbance", "mismatch" or "frequency".
  std::string group;
  std::string trajectory;
  /// The scenario file as it ran (OUT/scenarios/CASE.yaml) and its windows,
  /// for disturbed cases.
  std::optional<std::string> scenario;
  std::optional<std::vector<ScenarioWindow>> windows;
  /// A drifted twin's link mass factors.
  std::optional<sim::Vector3> mass_scale;
  /// By controller: "policy", "pd", "pid", "ctc", "ctc-dob".
  std::map<std::string, CaseResult> results;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("name", &name);
    a->Visit("group", &group);
    a->Visit("trajectory", &trajectory);
    a->Present("scenario", &scenario);
    a->Present("windows", &windows);
    a->Present("mass_scale", &mass_scale);
    a->Visit("results", &results);
  }
};

/// OUT/suite.json.
struct SuiteReport {
  std::string suite;
  /// The policy's checkpoint; empty: baselines only.
  std::string policy;
  /// The twins that ran it, each described once ("; " between).
  std::string environment;
  /// In the order they ran on each case.
  std::vector<std::string> controllers;
  std::vector<SuiteCaseReport> cases;
  /// The frequency sweep: the largest N with every N' <= N under 1 mm, by
  /// controller.
  std::map<std::string, int> largest_cycles_under_1mm;
  double wall_seconds = 0.0;
  /// Every evaluation's command delay, s, when the suite set one (the late
  /// suite, --command-delay); absent: the twins' own.
  std::optional<double> command_delay;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("suite", &suite);
    a->Visit("policy", &policy);
    a->Visit("environment", &environment);
    a->Visit("controllers", &controllers);
    a->Visit("cases", &cases);
    a->Visit("largest_cycles_under_1mm", &largest_cycles_under_1mm);
    a->Visit("wall_seconds", &wall_seconds);
    a->Present("command_delay_s", &command_delay);
  }
};

/// suite.json's document.
nlohmann::json SuiteJson(const SuiteReport& report);

/// A suite.json document read: every key the types name must be there (but
/// those only some cases carry), keys added by a newer writer are passed
/// over. @throws std::runtime_error "SOURCE: KEY PATH: what is wrong".
SuiteReport ReadSuiteReport(const nlohmann::json& document, const std::string& source);

/// The same from a file; errors start with its path.
SuiteReport ReadSuiteReportFile(const std::string& path);

/// Writes suite.json to `path`, whole or not at all.
void WriteSuiteReport(const SuiteReport& report, const std::string& path);

}  // namespace armtwin::agent
