#include "agent/experiments/envelope_suite.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "agent/task/envelope.h"
#include "agent/experiments/suite.h"
#include "agent/experiments/sweep.h"
#include "agent/experiments/twin_pool.h"
#include "sim/trajectory.h"
#include "util/file.h"
#include "util/schema_json.h"

namespace armtwin::agent {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

std::string Index(int i) {
  char text[16];
  std::snprintf(text, sizeof(text), "%03d", i);
  return text;
}

std::vector<Goal> EnvelopeGoals(const EnvelopeReport& r) {
  const EnvelopeFigures& p = r.controllers.at("policy");
  const auto mm = [](double m) { return m * 1e3; };
  std::vector<Goal> goals;
  goals.push_back(JudgeGoal("envelope_median", "The median RMSE over the envelope's scenarios is at most 0.5 mm.",
                            "envelope median_m", "<=", mm(kGoalEnvelopeMedian), "mm", mm(p.median)));
  goals.push_back(JudgeGoal("envelope_p90", "The 90th percentile of the RMSE over the envelope is at most 1.5 mm.",
                            "envelope p90_m", "<=", mm(kGoalEnvelopeP90), "mm", mm(p.p90)));
  goals.push_back(JudgeGoal("envelope_worst", "No scenario of the envelope has an RMSE over 3 mm.", "envelope worst_m",
                            "<=", mm(kGoalEnvelopeWorst), "mm", mm(p.worst)));
  goals.push_back(JudgeGoal("envelope_limits", "No scenario of the envelope has a step outside the twin's limits.",
                            "envelope limit_violation_scenarios", "<=", 0.0, "scenarios",
                            static_cast<double>(p.limit_violation_scenarios)));
  goals.push_back(JudgeGoal("envelope_beats_pid",
                            "The policy's RMSE is below PID+g's on at least 90 % of the envelope's scenarios.",
                            "envelope policy_better_than_pid_fraction", ">=", kGoalEnvelopeBeatsPid, "ratio",
                            r.policy_better_than_pid_fraction));
  return goals;
}

}  // namespace

double EnvelopeMedian(std::vector<double> values) {
  if (values.empty()) throw std::invalid_argument("a median of no values");
  // The sweep's median (of an even count the mean of the two middle ones).
  return *SweepMedian(std::vector<std::optional<double>>(values.begin(), values.end()), "<=");
}

double EnvelopeP90(std::vector<double> values) {
  if (values.empty()) throw std::invalid_argument("a percentile of no values");
  std::sort(values.begin(), values.end());
  const auto rank = static_cast<std::size_t>(std::ceil(0.9 * static_cast<double>(values.size())));
  return values[std::max<std::size_t>(rank, 1) - 1];
}

EnvelopeReport AggregateEnvelope(std::vector<EnvelopeRow> rows, const std::vector<std::string>& controllers,
                                 bool with_policy) {
  EnvelopeReport r;
  std::map<int, std::map<std::string, double>> by_scenario;
  for (const std::string& controller : controllers) {
    std::vector<double> rmse;
    EnvelopeFigures f;
    for (const EnvelopeRow& row : rows) {
      if (row.controller != controller) continue;
      rmse.push_back(row.position_rmse);
      by_scenario[row.scenario][controller] = row.position_rmse;
      if (row.limit_violation_steps > 0) ++f.limit_violation_scenarios;
    }
    if (rmse.empty()) continue;
    f.median = EnvelopeMedian(rmse);
    f.p90 = EnvelopeP90(rmse);
    f.worst = *std::max_element(rmse.begin(), rmse.end());
    r.controllers[controller] = f;
  }
  r.scenarios = static_cast<int>(by_scenario.size());
  if (with_policy && r.scenarios > 0) {
    int better = 0;
    for (const auto& [scenario, rmse] : by_scenario) {
      if (rmse.count("policy") && rmse.count("pid") && rmse.at("policy") < rmse.at("pid")) ++better;
    }
    r.policy_better_than_pid_fraction = static_cast<double>(better) / static_cast<double>(r.scenarios);
    r.goals = EnvelopeGoals(r);
    r.all_met = std::all_of(r.goals.begin(), r.goals.end(), [](const Goal& g) { return g.met; });
  }
  r.rows = std::move(rows);
  return r;
}

EnvelopeReport RunEnvelopeSuite(const EnvelopeSpec& spec, const std::vector<EnvironmentProvider*>& twins,
                                const std::function<void(const EvaluationSpec&, const EvaluationResult&)>& progress) {
  if (twins.empty()) throw std::invalid_argument("the envelope suite needs at least one twin");
  if (spec.count < 1) throw std::invalid_argument("--count: must be >= 1, got " + std::to_string(spec.count));
  const std::string envelope_path =
      spec.envelope_path.empty() ? (fs::path(DefaultScenariosDir()) / "envelope.yaml").string() : spec.envelope_path;
  const EnvelopeConfig envelope = LoadEnvelope(envelope_path);
  std::vector<std::string> controllers = sim::ControllerNames();
  if (!spec.policy.empty()) controllers.insert(controllers.begin(), "policy");
  // The trajectory as the evaluations make it: its length places the windows.
  EvaluationSpec probe;
  probe.controller = spec.policy.empty() ? controllers.front() : "policy";
  probe.policy = spec.policy;
  probe.twin_config_path = spec.twin_config_path;
  const EvaluationTwin twin = TwinOf(probe);
  sim::TrajectoryOptions options;
  options.control_period = twin.config.control_period;
  const sim::Trajectory trajectory = sim::MakeTrajectory(twin.model, spec.trajectory, options);
  const std::vector<EnvelopeScenario> scenarios =
      DrawEnvelope(envelope, spec.seed, spec.count, static_cast<std::int64_t>(trajectory.size()) - 1,
                   twin.config.control_period);

  fs::create_directories(fs::path(spec.out) / "scenarios");
  util::AtomicFile copy((fs::path(spec.out) / "envelope.yaml").string());
  copy.stream() << util::ReadTextFile(envelope_path);
  copy.Commit();
  std::vector<EvaluationSpec> jobs;
  std::vector<EnvelopeRow> rows;
  for (const EnvelopeScenario& s : scenarios) {
    const std::string file = (fs::path(spec.out) / "scenarios" / (Index(s.index) + ".yaml")).string();
    util::AtomicFile out(file);
    out.stream() << ScenarioText(s, spec.seed);
    out.Commit();
    for (const std::string& controller : controllers) {
      EvaluationSpec run;
      run.controller = controller;
      run.policy = controller == "policy" ? spec.policy : std::string();
      run.gains_path = controller == "policy" ? std::string() : spec.gains_path;
      run.twin_config_path = spec.twin_config_path;
      run.trajectory = spec.trajectory;
      run.scenario = file;
      run.command_delay = spec.command_delay;
      run.out = (fs::path(spec.out) / "cases" / Index(s.index) / controller).string();
      run.label = "envelope " + Index(s.index);
      run.require_calm = true;  // judged only under its own loads
      jobs.push_back(run);
      EnvelopeRow row;
      row.scenario = s.index;
      row.file = file;
      row.loads = s.Describe();
      row.controller = controller;
      row.dir = run.out;
      rows.push_back(row);
    }
  }
  // Every scenario sets its own loads: each twin must start without any.
  RequireCalmTwins(twins, twin.model, twin.config, "the envelope suite");
  const auto start = Clock::now();
  std::vector<EvaluationResult> ended(jobs.size());
  std::vector<std::string> environments(twins.size());
  ForEachOnTwins(
      jobs.size(), twins.size(),
      [&](std::size_t j, std::size_t t) {
        ended[j] = Evaluate(jobs[j], *twins[t]);
        const EpisodeReport& e = ended[j].report;
        rows[j].position_rmse = e.position_rmse;
        rows[j].max_position_error = e.max_position_error;
        rows[j].limit_violation_steps = e.limit_violation_steps;
        environments[t] = ended[j].environment;
      },
      [&](std::size_t j) {
        if (progress) progress(jobs[j], ended[j]);
        ended[j] = EvaluationResult{};
      });
  EnvelopeReport report = AggregateEnvelope(std::move(rows), controllers, !spec.policy.empty());
  report.seed = spec.seed;
  report.trajectory = spec.trajectory;
  report.policy = spec.policy;
  report.command_delay = spec.command_delay;
  report.environment = DescribeTwins(environments);
  report.wall_seconds = std::chrono::duration<double>(Clock::now() - start).count();
  util::AtomicFile out((fs::path(spec.out) / "envelope.json").string());
  out.stream() << util::ToJsonObject(report).dump(2) << "\n";
  out.Commit();
  return report;
}

}  // namespace armtwin::agent
