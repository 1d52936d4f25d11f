#include "agent/experiments/evaluation.h"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <stdexcept>
#include <vector>

#include <nlohmann/json.hpp>

#include "agent/train/checkpoint.h"
#include "agent/train/trainer.h"
#include "agent/train/training_config.h"
#include "sim/csv.h"
#include "sim/scenario.h"
#include "sim/trajectory.h"
#include "sim/twin_session.h"
#include "util/file.h"
#include "util/format.h"
#include "util/schema_json.h"
#include "util/schema_yaml.h"

namespace armtwin::agent {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr char kTraceHeader[] = "step,xd,yd,zd,x,y,z,position_error_m,e1,e2,e3,tau1,tau2,tau3,dist1,dist2,dist3";

constexpr char kDeployedColumns[] = ",command_step,command_latency_s,command_stale";

// The command timing a deployed evaluation adds, over its rows.
struct DeployedRows {
  std::vector<double> latencies;  // the known ones
  std::int64_t stale = 0;
  std::int64_t rows = 0;
  std::int64_t last_step = 0;

  void Add(const TraceRow& row) {
    if (row.command.latency >= 0.0) latencies.push_back(row.command.latency);
    if (row.command.stale) ++stale;
    ++rows;
    last_step = row.step;
  }
  EvaluationResult::CommandFigures Figures() {
    EvaluationResult::CommandFigures f;
    std::sort(latencies.begin(), latencies.end());
    const auto at = [this](double q) {
      if (latencies.empty()) return -1.0;
      return latencies[std::min(latencies.size() - 1, static_cast<std::size_t>(q * static_cast<double>(latencies.size())))];
    };
    f.latency_p50 = at(0.50);
    f.latency_p99 = at(0.99);
    f.latency_max = at(1.0);
    f.stale_periods = stale;
    // Every state of the trajectory is a row, unless it never arrived.
    f.states_missed = last_step - rows;
    return f;
  }
};

// What the twin reported holding, as summary.json records it: brought
// when `own` (the evaluation's scenario) has its id.
std::vector<DisturbanceRecord> Records(const std::vector<HeldLoad>& held,
                                       const std::vector<sim::NamedDisturbance>& own) {
  std::vector<DisturbanceRecord> records;
  for (const HeldLoad& h : held) {
    DisturbanceRecord r;
    r.id = h.id;
    r.kind = util::NameOf(h.profile.target);
    r.shape = util::NameOf(h.profile.shape);
    r.start_step = h.profile.start_step;
    r.end_step = h.profile.end_step;
    r.values = std::vector<double>(h.profile.values.data(), h.profile.values.data() + h.profile.values.size());
    r.publisher = h.publisher;
    r.brought = std::any_of(own.begin(), own.end(), [&](const sim::NamedDisturbance& d) { return d.id == h.id; });
    records.push_back(r);
  }
  return records;
}

}  // namespace

std::vector<DisturbanceRecord> Foreign(const std::vector<DisturbanceRecord>& records) {
  std::vector<DisturbanceRecord> foreign;
  std::copy_if(records.begin(), records.end(), std::back_inserter(foreign),
               [](const DisturbanceRecord& r) { return !r.brought; });
  return foreign;
}

std::string Listed(const std::vector<DisturbanceRecord>& records) {
  std::string text;
  for (const DisturbanceRecord& r : records) {
    text += (text.empty() ? "'" : ", '") + r.id + "' " + r.kind + " " + r.shape + " steps [" +
            std::to_string(r.start_step) + ", " + (r.end_step == sim::kOpenEnded ? std::string("end") : std::to_string(r.end_step)) +
            ")" + (r.publisher.empty() ? "" : " from " + r.publisher);
  }
  return text;
}

namespace {

void WriteTraceRow(std::ostream& t, const TraceRow& row, bool deployed) {
  t << row.step;
  for (const sim::Vector3* v : {&row.p_desired, &row.p_actual}) {
    for (int i = 0; i < 3; ++i) t << ',' << util::FormatDouble((*v)(i));
  }
  t << ',' << util::FormatDouble((row.p_desired - row.p_actual).norm());
  for (const sim::Vector3* v : {&row.joint_error, &row.torque, &row.disturbance}) {
    for (int i = 0; i < 3; ++i) t << ',' << util::FormatDouble((*v)(i));
  }
  if (deployed) {
    t << ',' << row.command.step << ',' << util::FormatDouble(row.command.latency) << ','
      << (row.command.stale ? 1 : 0);
  }
  t << '\n';
}

void CheckOptions(const EvaluationSpec& spec) {
  const std::string command = spec.deployed ? "deploy: " : "evaluate: ";
  const bool learned = spec.controller == "policy";
  if (learned && spec.policy.empty()) throw std::invalid_argument(command + "--controller policy needs --policy FILE");
  if (!learned && !spec.policy.empty()) {
    throw std::invalid_argument(command + "--policy is for --controller policy, not " + spec.controller);
  }
  if (learned && !spec.gains_path.empty()) {
    throw std::invalid_argument(command + "--gains is for the baselines (--controller pd|pid|ctc|ctc-dob)");
  }
  if (spec.trajectory.empty() == spec.trajectory_file.empty()) {
    throw std::invalid_argument(command + "give one of --trajectory or --trajectory-file");
  }
}

}  // namespace

EpisodeReport EvaluateController(Environment& env, const sim::ArmModel& model, const sim::Trajectory& trajectory,
                                 sim::Controller& controller, const EpisodeStart& start,
                                 const std::function<void(const TraceRow&)>& trace) {
  controller.Reset();
  // Held within the actuators' limits, as a real arm's drive holds it: the
  // twin saturates there anyway, and a law that diverges (PID+g a period
  // late) is then a result, not a command the twin refuses as absurd.
  const Actor act = [&](const TrackingTask& task, const sim::TwinState& state) {
    return model.Saturated(controller.Torque(trajectory.points()[static_cast<std::size_t>(task.step())], state));
  };
  return RunEvaluation(env, model, TaskConfig{}, trajectory, start, act, trace);
}

EvaluationTwin TwinOf(const EvaluationSpec& spec) {
  const bool needs_policy = spec.twin_config_path.empty() && spec.controller == "policy";
  return TwinOf(spec, needs_policy ? ReadCheckpointConfig(spec.policy) : std::string());
}

EvaluationTwin TwinOf(const EvaluationSpec& spec, const std::string& policy_config) {
  const std::string twin_text =
      spec.twin_config_path.empty() ? policy_config : util::ReadTextFile(spec.twin_config_path);
  return {sim::ParseArmModel(twin_text), sim::ParseTwinConfig(twin_text)};
}

EvaluationResult Evaluate(const EvaluationSpec& spec, EnvironmentProvider& environments,
                          const std::function<void(const TraceRow&)>& observe) {
  CheckOptions(spec);
  const bool learned = spec.controller == "policy";
  const std::string policy_config = learned ? ReadCheckpointConfig(spec.policy) : std::string();
  const EvaluationTwin twin = TwinOf(spec, policy_config);
  sim::ArmModel model = twin.model;
  EpisodeStart start;
  start.command_delay = spec.command_delay;
  if (spec.mass_scale) {
    model.mass_scale = *spec.mass_scale;
    start.model_options = sim::ModelOptions{model.mass_scale, model.viscous_friction};
  }
  std::vector<sim::NamedDisturbance> disturbances;
  if (!spec.scenario.empty()) disturbances = sim::LoadScenario(spec.scenario, model.max_disturbance);
  // A baseline's gains are read before the twin is touched.
  const sim::ControllerGains gains = learned || spec.gains_path.empty()
                                         ? sim::ControllerGains{}
                                         : sim::ParseControllerGains(util::ReadTextFile(spec.gains_path));
  Environment& env = environments.Get(twin.model, twin.config);
  // The baselines know the arm as Table I has it, whatever the twin is.
  const std::unique_ptr<sim::Controller> controller =
      learned ? nullptr : sim::MakeController(spec.controller, sim::ArmModel{}, gains, env.control_period());
  env.HoldDisturbances(disturbances);
  // Loads another client left on the twin act on this episode too: a
  // calm evaluation refuses them, every other one records them.
  if (spec.require_calm) {
    const std::vector<DisturbanceRecord> foreign = Foreign(Records(env.LoadsHeld(false), disturbances));
    if (!foreign.empty()) {
      env.ReleaseDisturbances(disturbances);
      throw std::invalid_argument(env.Describe() + " holds " + std::to_string(foreign.size()) +
                                  " disturbance(s) this evaluation did not bring (" + Listed(foreign) +
                                  "), and it was asked to run calm: cancel them (twinctl cancel --all) and run it "
                                  "again");
    }
  }
  sim::TrajectoryOptions options;
  options.control_period = env.control_period();
  const sim::Trajectory trajectory = spec.trajectory_file.empty()
                                         ? sim::MakeTrajectory(model, spec.trajectory, options)
                                         : sim::LoadTrajectoryCsv(model, spec.trajectory_file, options);
  fs::create_directories(spec.out);
  util::AtomicFile trace((fs::path(spec.out) / "trace.csv").string());
  trace.stream() << kTraceHeader << (spec.deployed ? kDeployedColumns : "") << "\n";
  DeployedRows deployed;
  const auto start_time = Clock::now();
  const auto write_row = [&](const TraceRow& row) {
    WriteTraceRow(trace.stream(), row, spec.deployed);
    deployed.Add(row);
    if (observe) observe(row);
  };
  EvaluationResult result;
  if (learned) {
    Trainer trainer(ParseTrainingConfig(policy_config), model, env);
    LoadCheckpoint(spec.policy, trainer);
    result.report = trainer.Evaluate(trajectory, write_row, start);
  } else {
    start.episode = sim::kEvaluationEpisodeBase;
    result.report = EvaluateController(env, model, trajectory, *controller, start, write_row);
  }
  trace.Commit();
  result.disturbances = Records(env.LoadsHeld(true), disturbances);
  // The next evaluation must start on a twin without them.
  env.ReleaseDisturbances(disturbances);
  result.trajectory = trajectory.name();
  result.environment = env.Describe();
  const EpisodeReport& r = result.report;
  EvaluationSummary summary;
  summary.episode = r;
  summary.trajectory = result.trajectory;
  summary.scenario = spec.scenario;
  summary.environment = result.environment;
  summary.controller = spec.controller;
  summary.policy = spec.policy;
  summary.mass_scale = model.mass_scale;
  summary.wall_seconds = std::chrono::duration<double>(Clock::now() - start_time).count();
  summary.disturbances = result.disturbances;
  summary.foreign_disturbances = static_cast<int>(Foreign(result.disturbances).size());
  if (spec.deployed) {
    result.commands = deployed.Figures();
    summary.deployment = DeploymentSummary{true, env.control_period(), spec.agent_delay, *result.commands};
  }
  util::AtomicFile out((fs::path(spec.out) / "summary.json").string());
  out.stream() << util::ToJsonObject(summary).dump(2) << "\n";
  out.Commit();
  return result;
}

}  // namespace armtwin::agent
