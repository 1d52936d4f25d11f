#include "agent/experiments/suite.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <optional>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "agent/experiments/goals.h"
#include "agent/experiments/twin_pool.h"
#include "sim/csv.h"
#include "sim/scenario.h"
#include "util/file.h"
#include "util/schema_json.h"
#include "util/schema_yaml.h"

namespace armtwin::agent {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// The frequency sweep's largest N (Figs. 9-10 go to 16).
constexpr int kMaxCycles = 20;
// An error under this is "tracking" (the paper's 3D goal), m.
constexpr double kGoal = 1e-3;

// The scenario's disturbance windows, in its order.
std::vector<ScenarioWindow> Windows(const std::string& scenario_path) {
  std::vector<ScenarioWindow> windows;
  for (const sim::NamedDisturbance& d : sim::LoadScenario(scenario_path)) {
    const bool open = d.profile.end_step == sim::kOpenEnded;
    windows.push_back({d.id, d.profile.start_step, open ? std::nullopt : std::optional<std::int64_t>(d.profile.end_step)});
  }
  return windows;
}

// The last finite window [start, end) of `windows` (the one that ends
// last; {-1, -1} when none ends).
std::pair<std::int64_t, std::int64_t> LastWindow(const std::vector<ScenarioWindow>& windows) {
  std::pair<std::int64_t, std::int64_t> window{-1, -1};
  for (const ScenarioWindow& w : windows) {
    if (w.end_step && *w.end_step > window.second) window = {w.start_step, *w.end_step};
  }
  return window;
}

double Rms(double sum_sq, std::int64_t n) { return n > 0 ? std::sqrt(sum_sq / static_cast<double>(n)) : 0.0; }

}  // namespace

WindowFigures MeasureWindow(const std::vector<std::pair<std::int64_t, double>>& errors, std::int64_t start,
                            std::int64_t end, double goal, int hold) {
  WindowFigures f;
  double outside_sq = 0.0;
  std::int64_t outside = 0;
  std::optional<std::int64_t> under_since;  // first step of the current run under the goal
  int run = 0;
  for (const auto& [step, error] : errors) {
    if (step > start && step <= end) {
      f.peak_in_window = std::max(f.peak_in_window, error);
    } else {
      outside_sq += error * error;
      ++outside;
    }
    if (step < end || f.recovery_points) continue;
    if (error < goal) {
      if (!under_since) under_since = step;
      if (++run >= hold) f.recovery_points = *under_since - end;
    } else {
      under_since.reset();
      run = 0;
    }
  }
  f.rmse_outside_window = Rms(outside_sq, outside);
  return f;
}

std::vector<SuiteCase> PaperSuite() {
  std::vector<SuiteCase> cases = {
      {"circle2d", "tracking", "circle2d", "", std::nullopt, 0, false},
      {"helix3d", "tracking", "helix3d", "", std::nullopt, 0, false},
      {"circle3d", "shapes", "circle3d", "", std::nullopt, 0, false},
      {"curve3d", "shapes", "curve3d", "", std::nullopt, 0, false},
      {"curve2d", "shapes", "curve2d", "", std::nullopt, 0, false},
      {"impulse", "disturbance", "helix3d", "fig7_impulse.yaml", std::nullopt, 0, true},
      {"constant", "disturbance", "helix3d", "fig8_constant.yaml", std::nullopt, 0, false, 500},
      {"mismatch", "mismatch", "helix3d", "", sim::Vector3::Constant(1.2), 0, false},
  };
  for (int n = 1; n <= kMaxCycles; ++n) {
    cases.push_back({"cycles_" + std::to_string(n), "frequency", "cycles:" + std::to_string(n), "", std::nullopt, n,
                     false});
  }
  return cases;
}

std::vector<SuiteCase> LateSuite() {
  const std::vector<SuiteCase> paper = PaperSuite();
  std::vector<SuiteCase> cases;
  for (const char* name : {"helix3d", "circle2d", "circle3d", "curve3d", "curve2d", "constant"}) {
    cases.push_back(*std::find_if(paper.begin(), paper.end(), [&](const SuiteCase& c) { return c.name == name; }));
  }
  return cases;
}

std::vector<SuiteCase> SuiteByName(const std::string& name) {
  if (name == "paper") return PaperSuite();
  if (name == "late") return LateSuite();
  throw std::invalid_argument("--suite: the suites of cases are 'paper' and 'late', got '" + name + "'");
}

std::string DefaultScenariosDir() {
  if (const std::optional<std::string> bin = util::ExecutableDir()) {
    for (const char* relative : {"../share/armtwin/scenarios", "../scenarios"}) {
      const fs::path dir = fs::path(*bin) / relative;
      if (fs::is_directory(dir)) return fs::weakly_canonical(dir).string();
    }
  }
  return ARMTWIN_SCENARIOS_SOURCE_DIR;
}

namespace {

// One evaluation of the suite: a case under one controller.
struct Job {
  std::size_t case_index;
  std::string controller;
  EvaluationSpec run;
  // The scenario's last finite window, for cases measuring it ({-1, -1}: none).
  std::pair<std::int64_t, std::int64_t> window{-1, -1};
  CaseResult result;
  std::string environment;
  std::size_t twin = 0;  // which twin ran it
};

// Everything to run, made before any twin runs: the cases, the report's
// entries (results to come), the evaluations in the suite's order.
struct SuitePlan {
  std::vector<SuiteCase> cases;
  SuiteReport report;
  std::vector<Job> jobs;
};

// The suite's cases, or those of spec.cases in the suite's order.
std::vector<SuiteCase> SelectCases(const SuiteSpec& spec) {
  std::vector<SuiteCase> cases = SuiteByName(spec.suite);
  if (spec.cases.empty()) return cases;
  for (const std::string& name : spec.cases) {
    if (std::none_of(cases.begin(), cases.end(), [&](const SuiteCase& c) { return c.name == name; })) {
      std::string names;
      for (const SuiteCase& c : cases) names += (names.empty() ? "" : ", ") + c.name;
      throw std::invalid_argument("--cases: the " + spec.suite + " suite has no case '" + name + "' (it has " +
                                  names + ")");
    }
  }
  cases.erase(std::remove_if(cases.begin(), cases.end(),
                             [&](const SuiteCase& c) {
                               return std::find(spec.cases.begin(), spec.cases.end(), c.name) == spec.cases.end();
                             }),
              cases.end());
  return cases;
}

// Plans the suite and writes each case's scenario file as it will run.
SuitePlan PlanSuite(const SuiteSpec& spec) {
  SuitePlan plan;
  plan.cases = SelectCases(spec);
  const std::string scenarios_dir = spec.scenarios_dir.empty() ? DefaultScenariosDir() : spec.scenarios_dir;
  plan.report.suite = spec.suite;
  plan.report.policy = spec.policy;
  plan.report.controllers = sim::ControllerNames();
  if (!spec.policy.empty()) plan.report.controllers.insert(plan.report.controllers.begin(), "policy");
  fs::create_directories(fs::path(spec.out) / "scenarios");
  for (std::size_t i = 0; i < plan.cases.size(); ++i) {
    const SuiteCase& c = plan.cases[i];
    SuiteCaseReport entry;
    entry.name = c.name;
    entry.group = c.group;
    entry.trajectory = c.trajectory;
    entry.mass_scale = c.mass_scale;
    EvaluationSpec run;
    run.trajectory = c.trajectory;
    run.mass_scale = c.mass_scale;
    run.command_delay = spec.command_delay;
    run.twin_config_path = spec.twin_config_path;
    run.label = c.name;
    // A case is judged only under the loads it asks for.
    run.require_calm = true;
    std::pair<std::int64_t, std::int64_t> window{-1, -1};
    if (!c.scenario_file.empty()) {
      // The file as it ran, beside the results.
      run.scenario = (fs::path(spec.out) / "scenarios" / (c.name + ".yaml")).string();
      util::AtomicFile copy(run.scenario);
      copy.stream() << util::ReadTextFile((fs::path(scenarios_dir) / c.scenario_file).string());
      copy.Commit();
      entry.scenario = run.scenario;
      entry.windows = Windows(run.scenario);
      if (c.measure_recovery) window = LastWindow(*entry.windows);
    }
    plan.report.cases.push_back(entry);
    for (const std::string& controller : plan.report.controllers) {
      run.controller = controller;
      run.policy = controller == "policy" ? spec.policy : std::string();
      run.gains_path = controller == "policy" ? std::string() : spec.gains_path;
      run.out = (fs::path(spec.out) / "cases" / c.name / controller).string();
      plan.jobs.push_back({i, controller, run, window, {}, "", 0});
    }
  }
  return plan;
}

// Runs one evaluation and measures the case's own figures on it.
EvaluationResult RunJob(const SuiteCase& c, Job& job, EnvironmentProvider& environments) {
  std::vector<std::pair<std::int64_t, double>> errors;
  const auto observe = [&](const TraceRow& row) { errors.emplace_back(row.step, (row.p_desired - row.p_actual).norm()); };
  EvaluationResult result = Evaluate(job.run, environments, observe);
  job.environment = result.environment;
  job.result.episode = result.report;
  job.result.dir = job.run.out;
  if (c.measure_recovery && job.window.second >= 0) {
    job.result.window = MeasureWindow(errors, job.window.first, job.window.second, kGoal);
  }
  if (c.rmse_from_step >= 0) {
    double sum_sq = 0.0;
    std::int64_t n = 0;
    for (const auto& [step, error] : errors) {
      if (step < c.rmse_from_step) continue;
      sum_sq += error * error;
      ++n;
    }
    job.result.from_step = RmseFromStep{Rms(sum_sq, n), c.rmse_from_step};
  }
  return result;
}

// The results into the report in the suite's order, whichever twin ran
// them; the frequency sweep's largest N; the twins that ran, each once.
void Aggregate(SuitePlan& plan, std::size_t twins) {
  SuiteReport& report = plan.report;
  for (const std::string& controller : report.controllers) report.largest_cycles_under_1mm[controller] = 0;
  std::vector<std::string> environments(twins);
  for (Job& job : plan.jobs) {
    const SuiteCase& c = plan.cases[job.case_index];
    const EpisodeReport& e = job.result.episode;
    int& largest = report.largest_cycles_under_1mm[job.controller];
    // Every N' <= N under the goal: the sweep runs in increasing N.
    if (c.cycles > 0 && !e.terminated && e.position_rmse < kGoal && largest == c.cycles - 1) largest = c.cycles;
    report.cases[job.case_index].results[job.controller] = std::move(job.result);
    environments[job.twin] = job.environment;
  }
  report.environment = DescribeTwins(environments);
}

}  // namespace

void RunSuite(const SuiteSpec& spec, EnvironmentProvider& environments,
              const std::function<void(const EvaluationSpec&, const EvaluationResult&)>& progress) {
  RunSuite(spec, std::vector<EnvironmentProvider*>{&environments}, progress);
}

void RunSuite(const SuiteSpec& spec, const std::vector<EnvironmentProvider*>& twins,
              const std::function<void(const EvaluationSpec&, const EvaluationResult&)>& progress) {
  if (twins.empty()) throw std::invalid_argument("the suite needs at least one twin");
  SuitePlan plan = PlanSuite(spec);
  const auto start = Clock::now();
  // Every case sets its own disturbances: each twin must start without any.
  const EvaluationTwin first = TwinOf(plan.jobs.front().run);
  // The late suite's delay: one control period of the twin, unless given.
  plan.report.command_delay = spec.command_delay;
  if (spec.suite == "late" && !spec.command_delay) plan.report.command_delay = first.config.control_period;
  for (Job& job : plan.jobs) job.run.command_delay = plan.report.command_delay;
  RequireCalmTwins(twins, first.model, first.config, "the suite");
  std::vector<EvaluationResult> ended(plan.jobs.size());
  ForEachOnTwins(
      plan.jobs.size(), twins.size(),
      [&](std::size_t j, std::size_t t) {
        Job& job = plan.jobs[j];
        job.twin = t;
        ended[j] = RunJob(plan.cases[job.case_index], job, *twins[t]);
      },
      [&](std::size_t j) {
        if (progress) progress(plan.jobs[j].run, ended[j]);
        ended[j] = EvaluationResult{};  // a trace's worth of memory per job is not kept
      });
  Aggregate(plan, twins.size());
  plan.report.wall_seconds = std::chrono::duration<double>(Clock::now() - start).count();
  WriteSuiteReport(plan.report, (fs::path(spec.out) / "suite.json").string());
  if (!spec.policy.empty() && spec.cases.empty()) {
    WriteGoals(JudgeGoals(plan.report), (fs::path(spec.out) / "goals.json").string());
  }
}

nlohmann::json SuiteJson(const SuiteReport& report) { return util::ToJsonObject(report); }

SuiteReport ReadSuiteReport(const nlohmann::json& document, const std::string& source) {
  SuiteReport report;
  try {
    util::ReadFields(document, "", &report, util::JsonReadRules{true, true});
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(source + ": " + e.what());
  }
  return report;
}

SuiteReport ReadSuiteReportFile(const std::string& path) {
  nlohmann::json document;
  try {
    document = nlohmann::json::parse(util::ReadTextFile(path));
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(path + ": not JSON: " + e.what());
  }
  return ReadSuiteReport(document, path);
}

void WriteSuiteReport(const SuiteReport& report, const std::string& path) {
  util::AtomicFile out(path);
  out.stream() << SuiteJson(report).dump(2) << "\n";
  out.Commit();
}

}  // namespace armtwin::agent
