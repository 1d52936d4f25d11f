#include "agent/experiments/goals.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <optional>
#include <stdexcept>
#include <utility>

#include <nlohmann/json.hpp>

#include "agent/experiments/suite_report.h"
#include "sim/controllers.h"
#include "util/file.h"
#include "util/schema_json.h"

namespace armtwin::agent {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// The shapes goal's cases, in the suite's order.
constexpr const char* kShapeCases[] = {"circle2d", "circle3d", "curve3d", "curve2d"};
// The cases the policy must beat PD+g on: groups "disturbance" and "mismatch".
constexpr const char* kBeatsPdCases[] = {"impulse", "constant", "mismatch"};

// A suite's figures, and its name for the errors: "suite.json" or a path.
struct Source {
  const SuiteReport& suite;
  std::string name;

  [[noreturn]] void Missing(const std::string& what) const { throw std::runtime_error(name + ": " + what); }

  const SuiteCaseReport& Case(const std::string& case_name) const {
    for (const SuiteCaseReport& c : suite.cases) {
      if (c.name == case_name) return c;
    }
    Missing("no case '" + case_name + "'");
  }

  const CaseResult& Result(const std::string& case_name, const std::string& controller) const {
    const SuiteCaseReport& c = Case(case_name);
    const auto found = c.results.find(controller);
    if (found == c.results.end()) {
      Missing("case '" + case_name + "' has no results for controller '" + controller + "'");
    }
    return found->second;
  }

  // The case's window figures (impulse).
  const WindowFigures& Window(const std::string& case_name, const std::string& controller) const {
    const CaseResult& r = Result(case_name, controller);
    if (!r.window) {
      Missing("case '" + case_name + "', controller '" + controller +
              "': no window figures (peak_in_window_m, rmse_outside_window_m, recovery_points)");
    }
    return *r.window;
  }

  double Rmse(const std::string& case_name, const std::string& controller) const {
    return Result(case_name, controller).episode.position_rmse;
  }
};

std::string Format(const char* format, double x) {
  char text[64];
  std::snprintf(text, sizeof(text), format, x);
  return text;
}

// The comparison that holds between value and threshold when a goal is missed.
std::string Negation(const std::string& comparison) {
  if (comparison == "<=") return ">";
  if (comparison == "<") return ">=";
  return "<";
}

bool Holds(double value, const std::string& comparison, double threshold) {
  if (comparison == "<=") return value <= threshold;
  if (comparison == "<") return value < threshold;
  return value >= threshold;
}

// Fills value, met, margin and detail's comparison ("VALUE <= THRESHOLD").
void Judge(Goal& g, std::optional<double> value, const std::string& value_text = "") {
  g.value = value;
  if (value) {
    g.met = Holds(*value, g.comparison, g.threshold);
    g.margin = g.comparison == ">=" ? *value - g.threshold : g.threshold - *value;
  } else {
    g.met = false;
    g.margin.reset();
  }
  const std::string shown = !value_text.empty() ? value_text : value ? FormatGoalValue(*value, g.unit) : "none";
  g.detail = shown + " " + (g.met ? g.comparison : Negation(g.comparison)) + " " +
             FormatGoalThreshold(g.threshold, g.unit);
}

// A goal not yet judged.
Goal MakeGoal(std::string id, std::string description, std::string figure, std::string comparison, double threshold,
              std::string unit) {
  Goal g;
  g.id = std::move(id);
  g.description = std::move(description);
  g.figure = std::move(figure);
  g.comparison = std::move(comparison);
  g.threshold = threshold;
  g.unit = std::move(unit);
  return g;
}

// A goal on one case's RMSE: `case_name` position_rmse_m <= `limit` m.
Goal RmseGoal(const Source& s, const std::string& id, const std::string& case_name, double limit,
              const std::string& description) {
  Goal g = MakeGoal(id, description, case_name + " position_rmse_m", "<=", limit * 1e3, "mm");
  Judge(g, s.Rmse(case_name, "policy") * 1e3);
  return g;
}

Goal ShapesGoal(const Source& s, const std::string& id = "shapes", const std::string& when = "") {
  Goal g = MakeGoal(id,
                    (when.empty() ? "The tip" : when + "the tip") + " stays within " +
                        FormatGoalThreshold(kGoalShapeRmse * 1e3, "mm") +
                        " RMSE on each of circle2d, circle3d, curve3d and curve2d.",
                    "circle2d, circle3d, curve3d, curve2d position_rmse_m (each; the worst)", "<=",
                    kGoalShapeRmse * 1e3, "mm");
  const GoalCase* worst = nullptr;
  std::string all;
  for (const char* name : kShapeCases) {
    const double v = s.Rmse(name, "policy") * 1e3;
    g.cases.push_back({name, v, v <= g.threshold});
  }
  for (const GoalCase& c : g.cases) {
    if (!worst || c.value > worst->value) worst = &c;
    all += (all.empty() ? "" : ", ") + c.name + " " + FormatGoalValue(c.value, "mm");
  }
  Judge(g, worst->value, worst->name + " " + FormatGoalValue(worst->value, "mm"));
  g.detail += "; " + all;
  return g;
}

Goal RecoveryGoal(const Source& s) {
  Goal g = MakeGoal("impulse_recovery",
                    "After the Fig. 7 impulse the error is back under 1 mm, for 50 points, within " +
                        std::to_string(kGoalRecoveryPoints) + " points of the window's end.",
                    "impulse recovery_points", "<=", static_cast<double>(kGoalRecoveryPoints), "points");
  const std::optional<std::int64_t> recovery = s.Window("impulse", "policy").recovery_points;
  const std::optional<double> points = recovery ? std::optional<double>(static_cast<double>(*recovery)) : std::nullopt;
  Judge(g, points, points ? "" : "never back under 1 mm for 50 points");
  return g;
}

Goal PeakGoal(const Source& s) {
  const double pid = s.Window("impulse", "pid").peak_in_window * 1e3;
  Goal g = MakeGoal("impulse_peak",
                    "The Fig. 7 impulse's peak error in its window is no larger than PID+g's in the same suite.",
                    "impulse peak_in_window_m (PID+g's is the threshold)", "<=", pid, "mm");
  Judge(g, s.Window("impulse", "policy").peak_in_window * 1e3);
  g.detail += " (PID+g's)";
  return g;
}

Goal FrequencyGoal(const Source& s) {
  Goal g = MakeGoal("frequency",
                    "The tip stays under 1 mm RMSE on every cycles:N up to at least N = " +
                        std::to_string(kGoalCycles) + ".",
                    "largest_cycles_under_1mm.policy", ">=", static_cast<double>(kGoalCycles), "cycles");
  const auto largest = s.suite.largest_cycles_under_1mm.find("policy");
  if (largest == s.suite.largest_cycles_under_1mm.end()) s.Missing("no number largest_cycles_under_1mm.policy");
  Judge(g, static_cast<double>(largest->second));
  return g;
}

Goal BeatsPdGoal(const Source& s) {
  Goal g = MakeGoal("beats_pd",
                    "On every disturbed or drifted case (impulse, constant, mismatch) the policy's RMSE is smaller "
                    "than PD+g's.",
                    "impulse, constant, mismatch position_rmse_m of the policy over PD+g's (each; the largest)", "<",
                    1.0, "ratio");
  const GoalCase* worst = nullptr;
  std::string all;
  for (const char* name : kBeatsPdCases) {
    const double policy = s.Rmse(name, "policy");
    const double pd = s.Rmse(name, "pd");
    const double ratio = pd > 0.0 ? policy / pd : std::numeric_limits<double>::infinity();
    g.cases.push_back({name, ratio, policy < pd});
    all += std::string(all.empty() ? "" : ", ") + name + " " + FormatGoalValue(policy * 1e3, "mm") + " against " +
           FormatGoalValue(pd * 1e3, "mm");
  }
  for (const GoalCase& c : g.cases) {
    if (!worst || c.value > worst->value) worst = &c;
  }
  Judge(g, worst->value, worst->name + " " + FormatGoalValue(worst->value, "ratio"));
  g.detail += " of PD+g's RMSE; " + all;
  return g;
}

std::vector<BetterBaseline> BetterBaselines(const Source& s) {
  std::vector<BetterBaseline> out;
  for (const SuiteCaseReport& c : s.suite.cases) {
    if (c.group != "disturbance" && c.group != "mismatch") continue;
    const std::string& name = c.name;
    const double policy = s.Rmse(name, "policy");
    for (const char* controller : kComparedBaselines) {
      const double baseline = s.Rmse(name, controller);
      if (!(baseline < policy)) continue;
      BetterBaseline b;
      b.case_name = name;
      b.controller = controller;
      b.policy_rmse = policy;
      b.baseline_rmse = baseline;
      b.ratio = baseline > 0.0 ? policy / baseline : std::numeric_limits<double>::infinity();
      b.difference_mm = (policy - baseline) * 1e3;
      b.sentence = name + ": " + ControllerLabel(controller) + " is better than the policy: " +
                   FormatGoalValue(baseline * 1e3, "mm") + " RMSE against " + FormatGoalValue(policy * 1e3, "mm") +
                   ", " + Format("%.1f", b.ratio) + " times smaller, " +
                   FormatGoalValue((policy - baseline) * 1e3, "mm") + " less";
      out.push_back(b);
    }
  }
  return out;
}

// The late suite's goals: the tracking goals, one period late.
GoalsReport JudgeLate(const Source& s) {
  if (!s.suite.command_delay) s.Missing("a late suite without command_delay_s");
  const std::string when = "With every command " + Format("%.4g", *s.suite.command_delay) + " s late, ";
  GoalsReport r;
  r.goals.push_back(RmseGoal(s, "late_helix3d", "helix3d", kGoalHelixRmse,
                             when + "the tip tracks helix3d within " +
                                 FormatGoalThreshold(kGoalHelixRmse * 1e3, "mm") + " RMSE."));
  r.goals.push_back(ShapesGoal(s, "late_shapes", when));
  r.goals.push_back(RmseGoal(s, "late_constant", "constant", kGoalLateConstantRmse,
                             when + "under the Fig. 8 constant load the whole episode's RMSE is at most " +
                                 FormatGoalThreshold(kGoalLateConstantRmse * 1e3, "mm") + "."));
  r.all_met = std::all_of(r.goals.begin(), r.goals.end(), [](const Goal& g) { return g.met; });
  return r;
}

GoalsReport JudgeAll(const Source& s) {
  const std::vector<std::string>& controllers = s.suite.controllers;
  if (std::find(controllers.begin(), controllers.end(), "policy") == controllers.end()) {
    s.Missing("no policy among its controllers (the goals are the policy's: evaluate --suite with --policy)");
  }
  if (s.suite.suite == "late") return JudgeLate(s);
  GoalsReport r;
  r.goals.push_back(RmseGoal(s, "helix3d", "helix3d", kGoalHelixRmse,
                             "The tip tracks helix3d within " + FormatGoalThreshold(kGoalHelixRmse * 1e3, "mm") +
                                 " RMSE."));
  r.goals.push_back(ShapesGoal(s));
  r.goals.push_back(RmseGoal(s, "constant", "constant", kGoalConstantRmse,
                             "Under the Fig. 8 constant load the whole episode's RMSE is at most " +
                                 FormatGoalThreshold(kGoalConstantRmse * 1e3, "mm") + "."));
  r.goals.push_back(RecoveryGoal(s));
  r.goals.push_back(PeakGoal(s));
  r.goals.push_back(FrequencyGoal(s));
  r.goals.push_back(RmseGoal(s, "mismatch", "mismatch", kGoalMismatchRmse,
                             "On the drifted twin (links 20 % heavier) the RMSE is at most " +
                                 FormatGoalThreshold(kGoalMismatchRmse * 1e3, "mm") + "."));
  r.goals.push_back(BeatsPdGoal(s));
  r.all_met = std::all_of(r.goals.begin(), r.goals.end(), [](const Goal& g) { return g.met; });
  r.better_baselines = BetterBaselines(s);
  return r;
}


}  // namespace

Goal JudgeGoal(std::string id, std::string description, std::string figure, std::string comparison,
               double threshold, std::string unit, std::optional<double> value) {
  Goal g = MakeGoal(std::move(id), std::move(description), std::move(figure), std::move(comparison), threshold,
                    std::move(unit));
  Judge(g, value);
  return g;
}

std::string FormatGoalValue(double value, const std::string& unit) {
  if (unit == "mm") return Format("%.3f", value) + " mm";
  if (unit == "ratio") return Format("%.3f", value);
  return Format("%.0f", value) + " " + unit;
}

std::string FormatGoalThreshold(double threshold, const std::string& unit) {
  std::string text = Format("%.3f", threshold);
  while (text.back() == '0') text.pop_back();
  if (text.back() == '.') text.pop_back();
  return unit == "ratio" ? text : text + " " + unit;
}

std::string ControllerLabel(const std::string& controller) {
  const std::optional<sim::Baseline> baseline = util::ValueOf<sim::Baseline>(controller);
  return baseline ? sim::Label(*baseline) : controller;
}

GoalsReport JudgeGoals(const SuiteReport& suite, const std::string& source) {
  return JudgeAll(Source{suite, source});
}

GoalsReport JudgeGoals(const nlohmann::json& suite) {
  return JudgeGoals(ReadSuiteReport(suite, "suite.json"), "suite.json");
}

GoalsReport JudgeGoalsFile(const std::string& suite_json_path) {
  return JudgeGoals(ReadSuiteReportFile(suite_json_path), suite_json_path);
}

nlohmann::json GoalsJson(const GoalsReport& report) { return util::ToJsonObject(report); }

void WriteGoals(const GoalsReport& report, const std::string& path) {
  util::AtomicFile out(path);
  out.stream() << GoalsJson(report).dump(2) << "\n";
  out.Commit();
}

GoalsReport UpdateGoals(const std::string& suite_dir) {
  const GoalsReport report = JudgeGoalsFile((fs::path(suite_dir) / "suite.json").string());
  const std::string path = (fs::path(suite_dir) / "goals.json").string();
  bool current = false;
  if (fs::exists(path)) {
    try {
      current = json::parse(util::ReadTextFile(path)) == GoalsJson(report);
    } catch (const json::exception&) {
      current = false;  // unreadable: written again
    }
  }
  if (!current) WriteGoals(report, path);
  return report;
}

std::vector<std::string> GoalLines(const GoalsReport& report) {
  std::vector<std::string> lines;
  for (const Goal& g : report.goals) {
    char line[1024];
    std::snprintf(line, sizeof(line), "goal %s: %-6s (%s)", g.id.c_str(), g.met ? "met" : "MISSED", g.detail.c_str());
    lines.emplace_back(line);
  }
  int met = 0;
  for (const Goal& g : report.goals) met += g.met ? 1 : 0;
  lines.push_back("goals: " + std::to_string(met) + " of " + std::to_string(report.goals.size()) + " met");
  for (const BetterBaseline& b : report.better_baselines) lines.push_back("better: " + b.sentence);
  return lines;
}

}  // namespace armtwin::agent
