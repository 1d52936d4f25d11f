// agent_service: trains the two actor–critic pairs (Algorithm 1) against a
// twin over DDS or in-process, and evaluates a trained policy.
//   agent_service train --config FILE --twin arm0 [--domain N] [--in-process] --out runs/NAME [--resume]
//   agent_service evaluate [--controller policy|pd|ctc] [--policy runs/NAME/policy.ckpt] [--gains FILE.yaml]
//                          (--trajectory NAME | --trajectory-file FILE.csv) [--twin-config FILE.yaml]
//                          [--scenario FILE.yaml] [--twin arm0 | --in-process] [--domain N] --out DIR

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <spdlog/fmt/fmt.h>
#include <spdlog/spdlog.h>

#include "agent/checkpoint.h"
#include "agent/environment.h"
#include "agent/trainer.h"
#include "agent/training_config.h"
#include "services/dds/convert.h"
#include "services/dds/dds.h"
#include "services/dds/dds_environment.h"
#include "services/dds/twin_client.h"
#include "sim/arm_model.h"
#include "sim/controllers.h"
#include "sim/csv.h"
#include "sim/scenario.h"
#include "sim/twin.h"
#include "sim/yaml_fields.h"

namespace armtwin::services {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr char kMetricsHeader[] =
    "stage,episode,stage_episode,steps,total_steps,position_rmse_m,max_position_error_m,return1,return2,"
    "terminated,episode_seconds,wall_seconds,evaluation_rmse_m,evaluation_steps";

struct Options {
  std::string config_path, twin_id = "arm0", out, policy, trajectory, trajectory_file, scenario;
  std::string controller = "policy", gains_path, twin_config_path, suite;
  // Set by the suite: the twin's links are this much heavier (a drifted
  // twin; over DDS the resets ask the twin_service for it).
  std::optional<sim::Vector3> mass_scale;
  int domain = 0;
  // train: wait until the twin holds at least this many disturbances (from
  // disturbance_service) before the first episode.
  int wait_disturbances = 0;
  bool in_process = false, resume = false;
  std::optional<std::uint64_t> seed;
  std::vector<std::string> set;  // train --set KEY=VALUE
  double timeout = 10.0;
};

// The environment a command runs against: in-process, or the DDS twin.
struct World {
  std::unique_ptr<Participant> participant;
  std::unique_ptr<agent::Environment> env;
};

World MakeWorld(const Options& o, const sim::ArmModel& model, const sim::TwinConfig& config,
                std::vector<sim::NamedDisturbance> disturbances) {
  World w;
  // The participant exists in both modes: metrics go to armtwin/metrics.
  w.participant = std::make_unique<Participant>(o.domain, "agent_service:" + o.twin_id);
  if (o.in_process) {
    w.env = std::make_unique<agent::InProcessEnvironment>(model, config, std::move(disturbances));
  } else {
    w.env = std::make_unique<DdsEnvironment>(*w.participant, o.twin_id,
                                             std::chrono::milliseconds(static_cast<long>(o.timeout * 1000)),
                                             config.control_period);
  }
  return w;
}

std::string Duration(double seconds) {
  char text[32];
  const int s = static_cast<int>(seconds);
  std::snprintf(text, sizeof(text), "%dm%02ds", s / 60, s % 60);
  return text;
}

// Publishes `disturbances` to the DDS twin and waits (up to `timeout_s`)
// until it holds them all.
void PublishScenario(DdsEnvironment& env, DisturbanceWriter& writer, const std::string& twin_id,
                     const std::vector<sim::NamedDisturbance>& disturbances, double timeout_s) {
  const std::uint64_t accepted = env.client().last_status().disturbances_accepted();
  for (const auto& d : disturbances) writer.Write(ToDisturbanceMessage(twin_id, d.id, d.profile));
  const auto deadline = Clock::now() + std::chrono::duration<double>(timeout_s);
  while (env.client().last_status().disturbances_accepted() < accepted + disturbances.size()) {
    if (Clock::now() > deadline) throw TwinUnavailable("the twin did not acknowledge the scenario's disturbances");
    env.client().WaitForRejection(~std::uint64_t{0}, std::chrono::milliseconds(50));
  }
}

// Withdraws what PublishScenario published.
void WithdrawScenario(DisturbanceWriter& writer, const std::string& twin_id,
                      const std::vector<sim::NamedDisturbance>& disturbances) {
  for (const auto& d : disturbances) {
    msg::Disturbance cancel;
    cancel.twin_id(twin_id);
    cancel.disturbance_id(d.id);
    cancel.cancel(true);
    writer.Write(cancel);
  }
}

// Waits until the DDS twin's status says it holds `count` disturbances, or
// at least `count` when `at_least` (TwinUnavailable naming both otherwise).
void WaitForActiveDisturbances(DdsEnvironment& env, std::uint32_t count, bool at_least, double timeout_s,
                               const std::string& why) {
  const auto deadline = Clock::now() + std::chrono::duration<double>(timeout_s);
  auto done = [&] {
    const std::uint32_t active = env.client().last_status().active_disturbances();
    return at_least ? active >= count : active == count;
  };
  while (!done()) {
    if (Clock::now() > deadline) {
      throw TwinUnavailable(fmt::format("{}: the twin holds {} disturbance(s) after {} s, expected {}{}", why,
                                        env.client().last_status().active_disturbances(), timeout_s,
                                        at_least ? "at least " : "", count));
    }
    env.client().WaitForRejection(~std::uint64_t{0}, std::chrono::milliseconds(50));
  }
}

int Train(const Options& o) {
  fs::create_directories(o.out);
  const std::string checkpoint = (fs::path(o.out) / "checkpoint.ckpt").string();
  const std::string policy = (fs::path(o.out) / "policy.ckpt").string();
  const std::string metrics_path = (fs::path(o.out) / "metrics.csv").string();
  // On resume the run's own config wins: it is what the networks were made from.
  std::string config_text = o.resume ? agent::ReadCheckpointConfig(checkpoint) : sim::ReadTextFile(o.config_path);
  // The run's config.yaml and checkpoints carry the seed it ran with.
  if (o.seed) config_text = agent::WithSeed(config_text, *o.seed);
  for (const std::string& assignment : o.set) config_text = agent::WithValue(config_text, assignment);
  const agent::TrainingConfig config = agent::ParseTrainingConfig(config_text);
  const sim::ArmModel model = sim::ParseArmModel(config_text);
  const sim::TwinConfig twin_config = sim::ParseTwinConfig(config_text);
  if (!o.resume) {
    // A fresh run in a used directory: nothing of the old run may pass for this one's.
    // (scenario.yaml is replaced below when --scenario is given, perhaps by itself.)
    for (const char* stale : {"best.ckpt", "best.json"}) fs::remove(fs::path(o.out) / stale);
    if (o.scenario.empty()) fs::remove(fs::path(o.out) / "scenario.yaml");
    std::ofstream(fs::path(o.out) / "config.yaml") << config_text;
    sim::AtomicFile header(metrics_path);
    header.stream() << kMetricsHeader << "\n";
    header.Commit();
  }
  // The training disturbances: --scenario (kept in the run as scenario.yaml,
  // which a resumed run reads again), and over DDS whatever else the twin
  // holds, e.g. disturbance_service's (--wait-disturbances).
  const std::string run_scenario = (fs::path(o.out) / "scenario.yaml").string();
  std::string scenario_path = o.scenario;
  if (scenario_path.empty() && o.resume && fs::exists(run_scenario)) scenario_path = run_scenario;
  std::vector<sim::NamedDisturbance> disturbances;
  if (!scenario_path.empty()) {
    disturbances = sim::LoadScenario(scenario_path, model.max_disturbance);
    if (!fs::exists(run_scenario) || !fs::equivalent(scenario_path, run_scenario)) {
      fs::copy_file(scenario_path, run_scenario, fs::copy_options::overwrite_existing);
    }
  }
  World world = MakeWorld(o, model, twin_config, o.in_process ? disturbances : std::vector<sim::NamedDisturbance>{});
  std::unique_ptr<DisturbanceWriter> disturbance_writer;
  if (!o.in_process) {
    auto& dds_env = static_cast<DdsEnvironment&>(*world.env);
    if (!disturbances.empty()) {
      disturbance_writer = std::make_unique<DisturbanceWriter>(*world.participant, kDisturbanceTopic, "disturbance_writer");
      PublishScenario(dds_env, *disturbance_writer, o.twin_id, disturbances, o.timeout);
    }
    if (o.wait_disturbances > 0) {
      WaitForActiveDisturbances(dds_env, static_cast<std::uint32_t>(o.wait_disturbances), true, o.timeout,
                                "--wait-disturbances");
    }
    spdlog::info("the twin holds {} disturbance(s)", dds_env.client().last_status().active_disturbances());
  } else if (o.wait_disturbances > 0) {
    throw std::invalid_argument("train: --wait-disturbances is for a DDS twin, not --in-process");
  }
  MetricsWriter metrics(*world.participant, kMetricsTopic, "metrics_writer");
  agent::Trainer trainer(config, model, *world.env);
  if (o.resume) {
    agent::LoadCheckpoint(checkpoint, trainer);
    spdlog::info("resumed from {} at stage {}, episode {}", checkpoint, trainer.stage(), trainer.episodes());
  }
  spdlog::info("training on the {} ({} mode, seed {}), output in {}", world.env->Describe(), config.mode,
               config.seed, o.out);
  // OUT/best.ckpt: the policy of the last stage's best check of the policy
  // alone (evaluate_every), should training end on its episode limit past
  // it; OUT/best.json says which check. On resume the best so far comes
  // back from best.json.
  const std::string best_path = (fs::path(o.out) / "best.ckpt").string();
  const int last_stage_of_run = 2;
  double best_rmse = std::numeric_limits<double>::infinity();
  const std::string best_json = (fs::path(o.out) / "best.json").string();
  if (o.resume && fs::exists(best_path) && fs::exists(best_json)) {
    best_rmse = nlohmann::json::parse(sim::ReadTextFile(best_json)).at("evaluation_rmse_m").get<double>();
  }
  std::ofstream csv(metrics_path, std::ios::app);
  InstallStopSignals();
  const auto start = Clock::now();
  std::int64_t steps_since_start = 0;
  int last_stage = trainer.stage();
  while (!trainer.finished() && !StopRequested().load()) {
    const agent::EpisodeReport r = trainer.TrainEpisode();
    steps_since_start += r.steps + r.evaluation_steps;
    const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
    const double rate = static_cast<double>(steps_since_start) / std::max(elapsed, 1e-9);
    // The stage's remaining episodes at the current pace: an upper bound,
    // since the stage may end on its threshold first.
    const agent::StageConfig& sc = r.stage == 1 ? config.stage1 : config.stage2;
    const double remaining = static_cast<double>(sc.max_episodes - r.stage_episode) * r.seconds +
                             (r.stage == 1 ? static_cast<double>(config.stage2.max_episodes) * r.seconds * 4 : 0.0);
    const std::string evaluation =
        r.evaluation_rmse >= 0.0 ? fmt::format(", policy alone {:.3f} mm", r.evaluation_rmse * 1e3) : "";
    std::printf("stage %d episode %d (%d in stage): RMSE %.3f mm%s, return %.1f, %.0f env steps/s, elapsed %s, "
                "at most %s left%s\n",
                r.stage, r.episode, r.stage_episode, r.position_rmse * 1e3, evaluation.c_str(),
                r.stage == 1 ? r.return1 : r.return1 + r.return2, rate, Duration(elapsed).c_str(),
                Duration(remaining).c_str(), r.terminated ? (" (ended at " + r.termination + ")").c_str() : "");
    std::fflush(stdout);
    csv << r.stage << ',' << r.episode << ',' << r.stage_episode << ',' << r.steps << ',' << r.total_steps << ','
        << sim::FormatDouble(r.position_rmse) << ',' << sim::FormatDouble(r.max_position_error) << ','
        << sim::FormatDouble(r.return1) << ',' << sim::FormatDouble(r.return2) << ',' << (r.terminated ? 1 : 0)
        << ',' << sim::FormatDouble(r.seconds) << ',' << sim::FormatDouble(elapsed) << ','
        << (r.evaluation_rmse >= 0.0 ? sim::FormatDouble(r.evaluation_rmse) : std::string()) << ','
        << r.evaluation_steps << '\n';
    csv.flush();
    msg::EpisodeMetrics m;
    m.twin_id(o.twin_id);
    m.stage(static_cast<std::uint32_t>(r.stage));
    m.episode(static_cast<std::uint32_t>(r.episode));
    m.steps(r.steps);
    m.position_rmse(r.position_rmse);
    m.episode_return(r.return1 + r.return2);
    m.wall_time(elapsed);
    metrics.Write(m);
    if (trainer.stage() != last_stage) {
      const std::string& why = trainer.stage_endings().back();
      if (why == "threshold") {
        spdlog::info("stage {} reached its threshold ({} mm) after {} episodes", last_stage, sc.threshold * 1e3,
                     r.stage_episode);
      } else {
        spdlog::warn("stage {} stopped on its episode limit ({}) without reaching {} mm (last RMSE {:.3f} mm)",
                     last_stage, sc.max_episodes, sc.threshold * 1e3, r.position_rmse * 1e3);
      }
      last_stage = trainer.stage();
    }
    // A check that ended on a limit is no candidate, however small its error.
    if (r.stage == last_stage_of_run && r.evaluation_rmse >= 0.0 && !r.evaluation_terminated &&
        r.evaluation_rmse < best_rmse) {
      best_rmse = r.evaluation_rmse;
      agent::SaveCheckpoint(best_path, trainer, config_text, agent::CheckpointKind::kPolicy);
      sim::AtomicFile best(best_json);
      best.stream() << nlohmann::json{{"evaluation_rmse_m", best_rmse}, {"episode", r.episode},
                                      {"stage_episode", r.stage_episode}}
                           .dump(2)
                    << "\n";
      best.Commit();
    }
    if (r.episode % config.checkpoint_every == 0 || trainer.finished()) {
      agent::SaveCheckpoint(checkpoint, trainer, config_text, agent::CheckpointKind::kFull);
      agent::SaveCheckpoint(policy, trainer, config_text, agent::CheckpointKind::kPolicy);
    }
  }
  agent::SaveCheckpoint(checkpoint, trainer, config_text, agent::CheckpointKind::kFull);
  agent::SaveCheckpoint(policy, trainer, config_text, agent::CheckpointKind::kPolicy);
  if (disturbance_writer) WithdrawScenario(*disturbance_writer, o.twin_id, disturbances);
  if (StopRequested().load()) {
    spdlog::info("stopped by signal after episode {}; resume with --resume", trainer.episodes());
    return 130;
  }
  spdlog::info("finished: {} episodes, {} env steps; policy in {}", trainer.episodes(), trainer.total_steps(), policy);
  return 0;
}

// What a run of evaluations over DDS shares: one participant, one twin
// client, one disturbance writer (discovery once, not per case).
struct DdsSession {
  World world;
  std::unique_ptr<DisturbanceWriter> disturbances;
};

// One evaluation: writes OUT/summary.json and OUT/trace.csv. Over DDS it
// uses `session` when given (the suite), else a participant of its own.
agent::EpisodeReport EvaluateOnce(const Options& o, DdsSession* session = nullptr) {
  const bool learned = o.controller == "policy";
  if (learned && o.policy.empty()) throw std::invalid_argument("evaluate: --controller policy needs --policy FILE");
  if (!learned && !o.policy.empty()) {
    throw std::invalid_argument("evaluate: --policy is for --controller policy, not " + o.controller);
  }
  if (learned && !o.gains_path.empty()) throw std::invalid_argument("evaluate: --gains is for --controller pd|ctc");
  // The twin (in-process) and the trajectory's model: --twin-config, else the
  // policy's own config, else Table I.
  const std::string config_text = learned ? agent::ReadCheckpointConfig(o.policy) : std::string();
  const std::string twin_text = o.twin_config_path.empty() ? config_text : sim::ReadTextFile(o.twin_config_path);
  sim::ArmModel model = sim::ParseArmModel(twin_text);
  if (o.mass_scale) model.mass_scale = *o.mass_scale;
  const sim::TwinConfig twin_config = sim::ParseTwinConfig(twin_text);
  std::vector<sim::NamedDisturbance> disturbances;
  if (!o.scenario.empty()) disturbances = sim::LoadScenario(o.scenario, model.max_disturbance);
  const bool shared = !o.in_process && session != nullptr;
  World own;
  if (!shared) {
    own = MakeWorld(o, model, twin_config, o.in_process ? disturbances : std::vector<sim::NamedDisturbance>{});
  } else if (!session->world.env) {
    session->world = MakeWorld(o, model, twin_config, {});
    // Every case sets its own disturbances: the twin must start without any.
    WaitForActiveDisturbances(static_cast<DdsEnvironment&>(*session->world.env), 0, false, o.timeout,
                              "the suite needs a twin without disturbances (twinctl cancel --all removes them)");
  }
  World& world = shared ? session->world : own;
  if (!o.in_process) {
    auto* dds_env = static_cast<DdsEnvironment*>(world.env.get());
    if (o.mass_scale) {
      dds_env->SetModelDrift(std::make_pair(model.mass_scale, model.viscous_friction));
    } else {
      dds_env->SetModelDrift(std::nullopt);
    }
  }
  // Over DDS the scenario is published to the twin (and withdrawn after).
  std::unique_ptr<DisturbanceWriter> own_writer;
  DisturbanceWriter* disturbance_writer = nullptr;
  std::uint32_t held_before = 0;
  if (!o.in_process && !disturbances.empty()) {
    if (session != nullptr) {
      if (!session->disturbances) {
        session->disturbances =
            std::make_unique<DisturbanceWriter>(*world.participant, kDisturbanceTopic, "disturbance_writer");
      }
      disturbance_writer = session->disturbances.get();
    } else {
      own_writer = std::make_unique<DisturbanceWriter>(*world.participant, kDisturbanceTopic, "disturbance_writer");
      disturbance_writer = own_writer.get();
    }
    auto& dds_env = static_cast<DdsEnvironment&>(*world.env);
    held_before = dds_env.client().last_status().active_disturbances();
    PublishScenario(dds_env, *disturbance_writer, o.twin_id, disturbances, o.timeout);
  }
  sim::TrajectoryOptions options;
  options.control_period = world.env->control_period();
  const sim::Trajectory trajectory = o.trajectory_file.empty()
                                         ? sim::MakeTrajectory(model, o.trajectory, options)
                                         : sim::LoadTrajectoryCsv(model, o.trajectory_file, options);
  fs::create_directories(o.out);
  sim::AtomicFile trace((fs::path(o.out) / "trace.csv").string());
  std::ofstream& t = trace.stream();
  t << "step,xd,yd,zd,x,y,z,position_error_m,e1,e2,e3,tau1,tau2,tau3,dist1,dist2,dist3\n";
  const auto start = Clock::now();
  const auto write_row = [&](const agent::TraceRow& row) {
    t << row.step;
    for (const sim::Vector3* v : {&row.p_desired, &row.p_actual}) {
      for (int i = 0; i < 3; ++i) t << ',' << sim::FormatDouble((*v)(i));
    }
    t << ',' << sim::FormatDouble((row.p_desired - row.p_actual).norm());
    for (const sim::Vector3* v : {&row.joint_error, &row.torque, &row.disturbance}) {
      for (int i = 0; i < 3; ++i) t << ',' << sim::FormatDouble((*v)(i));
    }
    t << '\n';
  };
  agent::EpisodeReport r;
  if (learned) {
    const agent::TrainingConfig config = agent::ParseTrainingConfig(config_text);
    agent::Trainer trainer(config, model, *world.env);
    agent::LoadCheckpoint(o.policy, trainer);
    r = trainer.Evaluate(trajectory, write_row);
  } else {
    // The baselines know the arm as Table I has it, whatever the twin is.
    const sim::ControllerGains gains =
        o.gains_path.empty() ? sim::ControllerGains{} : sim::ParseControllerGains(sim::ReadTextFile(o.gains_path));
    const std::unique_ptr<sim::Controller> controller = sim::MakeController(o.controller, sim::ArmModel{}, gains);
    const agent::Actor act = [&](const agent::TrackingTask& task, const sim::TwinState& state) {
      return controller->Torque(trajectory.points()[static_cast<std::size_t>(task.step())], state);
    };
    r = agent::RunEvaluation(*world.env, model, agent::TaskConfig{}, trajectory, 1000000, act, write_row);
  }
  trace.Commit();
  if (disturbance_writer) {
    WithdrawScenario(*disturbance_writer, o.twin_id, disturbances);
    // The next evaluation must start on a twin without them.
    WaitForActiveDisturbances(static_cast<DdsEnvironment&>(*world.env), held_before, false, o.timeout,
                              "withdrawing the scenario");
  }
  nlohmann::json summary = {
      {"position_rmse_m", r.position_rmse},
      {"max_position_error_m", r.max_position_error},
      {"steps", r.steps},
      {"terminated", r.terminated},
      {"trajectory", trajectory.name()},
      {"scenario", o.scenario},
      {"environment", world.env->Describe()},
      {"controller", o.controller},
      {"policy", o.policy},
      {"mass_scale", {model.mass_scale(0), model.mass_scale(1), model.mass_scale(2)}},
      {"wall_seconds", std::chrono::duration<double>(Clock::now() - start).count()},
  };
  sim::AtomicFile out((fs::path(o.out) / "summary.json").string());
  out.stream() << summary.dump(2) << "\n";
  out.Commit();
  std::printf("evaluate %s (%s) on the %s: RMSE %.4f mm, max %.4f mm over %lld steps -> %s\n",
              trajectory.name().c_str(), o.controller.c_str(), world.env->Describe().c_str(), r.position_rmse * 1e3, r.max_position_error * 1e3,
              static_cast<long long>(r.steps), o.out.c_str());
  std::fflush(stdout);
  return r;
}

int Evaluate(const Options& o) {
  EvaluateOnce(o);
  return 0;
}

// The suite's disturbances: the same as scenarios/fig7_impulse.yaml and
// scenarios/fig8_constant.yaml (a test checks), kept here so that the suite
// needs no file from the source tree.
constexpr char kImpulseScenario[] =
    "disturbances:\n"
    "  - {id: fig7_impulse, kind: ee_wrench, shape: impulse, values: [0, 0, 0, 0, 1.0, 0], start_step: 500, "
    "end_step: 550}\n";
constexpr char kConstantScenario[] =
    "disturbances:\n"
    "  - {id: fig8_constant, kind: ee_wrench, shape: constant, values: [0, 0, 0, 0, 0.5, 0], start_step: 0}\n";
constexpr int kImpulseEnd = 550;
constexpr int kMaxCycles = 20;

// Points after the impulse's end until the tip is back under 1 mm (-1: never).
int RecoveryPoints(const std::string& trace_path) {
  const Eigen::MatrixXd rows = sim::ReadCsvColumns(trace_path, {"step", "position_error_m"});
  for (Eigen::Index k = 0; k < rows.rows(); ++k) {
    if (rows(k, 0) >= kImpulseEnd && rows(k, 1) < 1e-3) return static_cast<int>(rows(k, 0)) - kImpulseEnd;
  }
  return -1;
}

// agent_service evaluate --suite paper: every case for the policy (when
// given) and both baselines, each in OUT/cases/CASE/CONTROLLER/, and the
// numbers in OUT/suite.json.
int Suite(const Options& o) {
  if (o.suite != "paper") throw std::invalid_argument("--suite: the only suite is 'paper', got '" + o.suite + "'");
  struct Case {
    std::string name, group, trajectory, scenario;
    std::optional<sim::Vector3> mass_scale;
  };
  std::vector<Case> cases = {
      {"circle2d", "tracking", "circle2d", "", std::nullopt},
      {"helix3d", "tracking", "helix3d", "", std::nullopt},
      {"circle3d", "shapes", "circle3d", "", std::nullopt},
      {"curve3d", "shapes", "curve3d", "", std::nullopt},
      {"curve2d", "shapes", "curve2d", "", std::nullopt},
      {"impulse", "disturbance", "helix3d", kImpulseScenario, std::nullopt},
      {"constant", "disturbance", "helix3d", kConstantScenario, std::nullopt},
      {"mismatch", "mismatch", "helix3d", "", sim::Vector3::Constant(1.2)},
  };
  for (int n = 1; n <= kMaxCycles; ++n) {
    cases.push_back({"cycles_" + std::to_string(n), "frequency", "cycles:" + std::to_string(n), "", std::nullopt});
  }
  std::vector<std::string> controllers = {"pd", "ctc"};
  if (!o.policy.empty()) controllers.insert(controllers.begin(), "policy");
  DdsSession session;
  fs::create_directories(fs::path(o.out) / "scenarios");
  const auto start = Clock::now();
  nlohmann::json results = nlohmann::json::array();
  nlohmann::json largest_n = nlohmann::json::object();
  for (const std::string& controller : controllers) largest_n[controller] = 0;
  for (const Case& c : cases) {
    nlohmann::json entry = {{"name", c.name}, {"group", c.group}, {"trajectory", c.trajectory}};
    Options run = o;
    run.trajectory = c.trajectory;
    run.trajectory_file.clear();
    run.mass_scale = c.mass_scale;
    if (!c.scenario.empty()) {
      run.scenario = (fs::path(o.out) / "scenarios" / (c.name + ".yaml")).string();
      sim::AtomicFile file(run.scenario);
      file.stream() << c.scenario;
      file.Commit();
      entry["scenario"] = run.scenario;
    }
    if (c.mass_scale) entry["mass_scale"] = {(*c.mass_scale)(0), (*c.mass_scale)(1), (*c.mass_scale)(2)};
    for (const std::string& controller : controllers) {
      run.controller = controller;
      run.policy = controller == "policy" ? o.policy : std::string();
      run.gains_path = controller == "policy" ? std::string() : o.gains_path;
      run.out = (fs::path(o.out) / "cases" / c.name / controller).string();
      const agent::EpisodeReport r = EvaluateOnce(run, &session);
      nlohmann::json one = {{"position_rmse_m", r.position_rmse},
                            {"max_position_error_m", r.max_position_error},
                            {"steps", r.steps},
                            {"terminated", r.terminated},
                            {"dir", run.out}};
      if (c.name == "impulse") one["recovery_points"] = RecoveryPoints(run.out + "/trace.csv");
      if (c.group == "frequency" && !r.terminated && r.position_rmse < 1e-3) {
        largest_n[controller] = std::max(largest_n[controller].get<int>(), std::stoi(c.trajectory.substr(7)));
      }
      entry["results"][controller] = one;
    }
    results.push_back(entry);
  }
  const nlohmann::json suite = {
      {"suite", o.suite},
      {"policy", o.policy},
      {"environment", o.in_process ? "in-process ODE twin" : "DDS twin '" + o.twin_id + "' on domain " +
                                                                 std::to_string(o.domain)},
      {"controllers", controllers},
      {"cases", results},
      {"largest_cycles_under_1mm", largest_n},
      {"wall_seconds", std::chrono::duration<double>(Clock::now() - start).count()},
  };
  sim::AtomicFile out((fs::path(o.out) / "suite.json").string());
  out.stream() << suite.dump(2) << "\n";
  out.Commit();
  std::printf("suite %s: %zu cases x %zu controllers -> %s/suite.json\n", o.suite.c_str(), cases.size(),
              controllers.size(), o.out.c_str());
  return 0;
}

int Run(int argc, char** argv) {
  CLI::App app{"agent_service: sequential DDPG training and evaluation against the arm twin"};
  app.require_subcommand(1);
  Options train_o, eval_o;
  CLI::App* train = app.add_subcommand("train", "train both actor-critic pairs (Algorithm 1)");
  train->add_option("--config", train_o.config_path, "training config YAML (configs/tuned.yaml)");
  train->add_option("--twin", train_o.twin_id, "twin id")->capture_default_str();
  train->add_option("--domain", train_o.domain, "DDS domain id")->capture_default_str();
  train->add_flag("--in-process", train_o.in_process, "train against an in-process twin instead of DDS");
  train->add_option("--out", train_o.out, "run directory (runs/NAME)")->required();
  auto* resume = train->add_flag("--resume", train_o.resume, "continue from OUT/checkpoint.ckpt");
  train->add_option("--seed", train_o.seed, "override the config's seed (the run's config.yaml records it)")
      ->excludes(resume);
  train->add_option("--set", train_o.set,
                    "KEY=VALUE: change the config (stage1.max_episodes=50; repeatable; the run's config.yaml has it)")
      ->excludes(resume);
  train->add_option("--timeout", train_o.timeout, "seconds to wait for the twin")->capture_default_str();
  train->add_option("--scenario", train_o.scenario,
                    "disturbance scenario YAML to train under (in-process: applied; DDS: published to the twin)");
  train->add_option("--wait-disturbances", train_o.wait_disturbances,
                    "DDS: start only once the twin holds at least N disturbances (e.g. disturbance_service's)")
      ->check(CLI::NonNegativeNumber);
  CLI::App* evaluate = app.add_subcommand("evaluate", "run one deterministic episode of a policy or a baseline");
  evaluate->add_option("--controller", eval_o.controller, "policy (a trained one), pd (PD + gravity) or ctc (computed torque)")
      ->check(CLI::IsMember({"policy", "pd", "ctc"}))
      ->capture_default_str();
  evaluate->add_option("--policy", eval_o.policy, "policy file (runs/NAME/policy.ckpt), for --controller policy");
  evaluate->add_option("--gains", eval_o.gains_path, "YAML with a controller: section (pd/ctc gains; sim/controllers.h)");
  evaluate->add_option("--twin-config", eval_o.twin_config_path,
                       "YAML with arm: and twin: sections for the in-process twin and the trajectory (e.g. mass_scale)");
  auto* suite = evaluate->add_option("--suite", eval_o.suite,
                                     "run the named suite (paper): every case for the policy (if given) and both baselines");
  auto* tr = evaluate->add_option("--trajectory", eval_o.trajectory, "trajectory name (circle2d, helix3d, cycles:N...)");
  tr->excludes(suite);
  auto* tf = evaluate->add_option("--trajectory-file", eval_o.trajectory_file, "CSV of t,x,y,z");
  tr->excludes(tf);
  evaluate->add_option("--scenario", eval_o.scenario, "disturbance scenario YAML");
  evaluate->add_option("--twin", eval_o.twin_id, "twin id")->capture_default_str();
  evaluate->add_option("--domain", eval_o.domain, "DDS domain id")->capture_default_str();
  evaluate->add_flag("--in-process", eval_o.in_process, "evaluate on an in-process twin");
  evaluate->add_option("--out", eval_o.out, "output directory")->required();
  evaluate->add_option("--timeout", eval_o.timeout, "seconds to wait for the twin")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  spdlog::set_pattern("[%H:%M:%S.%e] [agent_service] [%l] %v");
  if (*train) {
    if (train_o.config_path.empty() && !train_o.resume) throw std::invalid_argument("train: --config is required");
    if (!train_o.in_process) CheckId(train_o.twin_id, "--twin");
    return Train(train_o);
  }
  if (!eval_o.suite.empty()) {
    if (!eval_o.trajectory_file.empty() || !eval_o.scenario.empty()) {
      throw std::invalid_argument("evaluate --suite: the suite sets the trajectories and scenarios itself");
    }
    if (!eval_o.in_process) CheckId(eval_o.twin_id, "--twin");
    return Suite(eval_o);
  }
  if (eval_o.trajectory.empty() == eval_o.trajectory_file.empty()) {
    throw std::invalid_argument("evaluate: give one of --trajectory or --trajectory-file");
  }
  return Evaluate(eval_o);
}

}  // namespace
}  // namespace armtwin::services

int main(int argc, char** argv) {
  try {
    return armtwin::services::Run(argc, argv);
  } catch (const armtwin::services::TwinUnavailable& e) {
    spdlog::error("{} — stopping; nothing was trained on a stale state", e.what());
    return 2;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
