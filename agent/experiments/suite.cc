#include "agent/experiments/suite.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <filesystem>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <thread>

#include <nlohmann/json.hpp>

#include "agent/experiments/goals.h"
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

// The scenario's last finite window [start, end) ({-1, -1} when none).
std::pair<std::int64_t, std::int64_t> LastWindow(const std::string& scenario_path) {
  std::pair<std::int64_t, std::int64_t> window{-1, -1};
  for (const sim::NamedDisturbance& d : sim::LoadScenario(scenario_path)) {
    if (d.profile.end_step > window.second) window = {d.profile.start_step, d.profile.end_step};
  }
  return window;
}

// The scenario's disturbance windows, in its order: id, start_step and
// end_step (null: open to the episode's end).
nlohmann::json Windows(const std::string& scenario_path) {
  nlohmann::json windows = nlohmann::json::array();
  for (const sim::NamedDisturbance& d : sim::LoadScenario(scenario_path)) {
    const bool open = d.profile.end_step == sim::kOpenEnded;
    windows.push_back({{"id", d.id},
                       {"start_step", d.profile.start_step},
                       {"end_step", open ? nlohmann::json(nullptr) : nlohmann::json(d.profile.end_step)}});
  }
  return windows;
}

double Rms(double sum_sq, std::int64_t n) { return n > 0 ? std::sqrt(sum_sq / static_cast<double>(n)) : 0.0; }

nlohmann::json Triple(const sim::Vector3& v) { return {v(0), v(1), v(2)}; }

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

std::vector<SuiteCase> SuiteByName(const std::string& name) {
  if (name == "paper") return PaperSuite();
  throw std::invalid_argument("--suite: the only suite is 'paper', got '" + name + "'");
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

void RunSuite(const SuiteSpec& spec, EnvironmentProvider& environments,
              const std::function<void(const EvaluationSpec&, const EvaluationResult&)>& progress) {
  RunSuite(spec, std::vector<EnvironmentProvider*>{&environments}, progress);
}

void RunSuite(const SuiteSpec& spec, const std::vector<EnvironmentProvider*>& twins,
              const std::function<void(const EvaluationSpec&, const EvaluationResult&)>& progress) {
  if (twins.empty()) throw std::invalid_argument("the suite needs at least one twin");
  std::vector<SuiteCase> cases = SuiteByName(spec.suite);
  if (!spec.cases.empty()) {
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
  }
  const std::string scenarios_dir = spec.scenarios_dir.empty() ? DefaultScenariosDir() : spec.scenarios_dir;
  std::vector<std::string> controllers = sim::ControllerNames();
  if (!spec.policy.empty()) controllers.insert(controllers.begin(), "policy");
  fs::create_directories(fs::path(spec.out) / "scenarios");
  const auto start = Clock::now();

  // Every evaluation, in the suite's order: the cases' files are written
  // and the options made here, before any twin runs.
  struct Job {
    std::size_t case_index;
    std::string controller;
    EvaluationSpec run;
    std::pair<std::int64_t, std::int64_t> window{-1, -1};
    nlohmann::json figures;
    std::string environment;
    std::size_t twin = 0;  // which of `twins` ran it
  };
  std::vector<Job> jobs;
  std::vector<nlohmann::json> entries;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const SuiteCase& c = cases[i];
    nlohmann::json entry = {{"name", c.name}, {"group", c.group}, {"trajectory", c.trajectory}};
    EvaluationSpec run;
    run.trajectory = c.trajectory;
    run.mass_scale = c.mass_scale;
    std::pair<std::int64_t, std::int64_t> window{-1, -1};
    if (!c.scenario_file.empty()) {
      // The file as it ran, beside the results.
      run.scenario = (fs::path(spec.out) / "scenarios" / (c.name + ".yaml")).string();
      util::AtomicFile copy(run.scenario);
      copy.stream() << util::ReadTextFile((fs::path(scenarios_dir) / c.scenario_file).string());
      copy.Commit();
      entry["scenario"] = run.scenario;
      entry["windows"] = Windows(run.scenario);
      if (c.measure_recovery) window = LastWindow(run.scenario);
    }
    if (c.mass_scale) entry["mass_scale"] = Triple(*c.mass_scale);
    entries.push_back(entry);
    for (const std::string& controller : controllers) {
      run.controller = controller;
      run.policy = controller == "policy" ? spec.policy : std::string();
      run.gains_path = controller == "policy" ? std::string() : spec.gains_path;
      run.out = (fs::path(spec.out) / "cases" / c.name / controller).string();
      jobs.push_back({i, controller, run, window, nullptr, ""});
    }
  }
  // Every case sets its own disturbances: each twin must start without any.
  const EvaluationTwin first = TwinOf(jobs.front().run);
  for (EnvironmentProvider* twin : twins) {
    twin->Get(first.model, first.config)
        .AwaitHeldDisturbances(0, false,
                               "the suite needs a twin without disturbances (twinctl cancel --all removes them)");
  }

  const auto evaluate = [&](EnvironmentProvider& environments, Job& job) {
    const SuiteCase& c = cases[job.case_index];
    std::vector<std::pair<std::int64_t, double>> errors;
    const auto observe = [&](const TraceRow& row) { errors.emplace_back(row.step, (row.p_desired - row.p_actual).norm()); };
    const EvaluationResult result = Evaluate(job.run, environments, observe);
    const EpisodeReport& r = result.report;
    job.environment = result.environment;
    nlohmann::json one = util::ToJsonObject(r);
    one["dir"] = job.run.out;
    if (c.measure_recovery && job.window.second >= 0) {
      const WindowFigures f = MeasureWindow(errors, job.window.first, job.window.second, kGoal);
      one["peak_in_window_m"] = f.peak_in_window;
      one["rmse_outside_window_m"] = f.rmse_outside_window;
      one["recovery_points"] = f.recovery_points ? nlohmann::json(*f.recovery_points) : nlohmann::json(nullptr);
    }
    if (c.rmse_from_step >= 0) {
      double sum_sq = 0.0;
      std::int64_t n = 0;
      for (const auto& [step, error] : errors) {
        if (step < c.rmse_from_step) continue;
        sum_sq += error * error;
        ++n;
      }
      one["rmse_from_step_m"] = Rms(sum_sq, n);
      one["rmse_from_step"] = c.rmse_from_step;
    }
    job.figures = std::move(one);
    return result;
  };

  if (twins.size() == 1) {
    for (Job& job : jobs) {
      const EvaluationResult result = evaluate(*twins.front(), job);
      if (progress) progress(job.run, result);
    }
  } else {
    // One thread a twin, each taking the next job; the first error stops
    // them all (each after its current evaluation) and is rethrown here.
    std::atomic<std::size_t> next{0};
    std::atomic<bool> failed{false};
    std::exception_ptr error;
    std::mutex mutex;
    std::vector<std::thread> workers;
    for (std::size_t t = 0; t < twins.size(); ++t) {
      workers.emplace_back([&, t] {
        try {
          for (std::size_t j = next++; j < jobs.size() && !failed.load(); j = next++) {
            jobs[j].twin = t;
            const EvaluationResult result = evaluate(*twins[t], jobs[j]);
            const std::lock_guard<std::mutex> lock(mutex);
            if (progress) progress(jobs[j].run, result);
          }
        } catch (...) {
          const std::lock_guard<std::mutex> lock(mutex);
          if (!error) error = std::current_exception();
          failed = true;
        }
      });
    }
    for (std::thread& w : workers) w.join();
    if (error) std::rethrow_exception(error);
  }

  // The results in the suite's order, whichever twin ran them.
  nlohmann::json largest_n = nlohmann::json::object();
  for (const std::string& controller : controllers) largest_n[controller] = 0;
  // The twins that ran a job, in the twins' order.
  std::vector<std::string> environments(twins.size());
  for (const Job& job : jobs) {
    const SuiteCase& c = cases[job.case_index];
    const nlohmann::json& one = job.figures;
    // Every N' <= N under the goal: the sweep runs in increasing N.
    if (c.cycles > 0 && !one["terminated"].get<bool>() && one["position_rmse_m"].get<double>() < kGoal &&
        largest_n[job.controller].get<int>() == c.cycles - 1) {
      largest_n[job.controller] = c.cycles;
    }
    entries[job.case_index]["results"][job.controller] = one;
    environments[job.twin] = job.environment;
  }
  // Each named once: in-process twins all describe themselves alike.
  std::string environment;
  std::vector<std::string> named;
  for (const std::string& e : environments) {
    if (e.empty() || std::find(named.begin(), named.end(), e) != named.end()) continue;
    environment += (environment.empty() ? "" : "; ") + e;
    named.push_back(e);
  }
  nlohmann::json results = nlohmann::json::array();
  for (nlohmann::json& entry : entries) results.push_back(std::move(entry));
  const nlohmann::json suite = {
      {"suite", spec.suite},
      {"policy", spec.policy},
      {"environment", environment},
      {"controllers", controllers},
      {"cases", results},
      {"largest_cycles_under_1mm", largest_n},
      {"wall_seconds", std::chrono::duration<double>(Clock::now() - start).count()},
  };
  util::AtomicFile out((fs::path(spec.out) / "suite.json").string());
  out.stream() << suite.dump(2) << "\n";
  out.Commit();
  if (!spec.policy.empty() && spec.cases.empty()) {
    WriteGoals(JudgeGoals(suite), (fs::path(spec.out) / "goals.json").string());
  }
}

}  // namespace armtwin::agent
