// agent_service: trains the two actor–critic pairs (Algorithm 1) against a
// twin over DDS or in-process, and evaluates a trained policy or a baseline.
//   agent_service train --config FILE (--twin arm0 | --twins arm0,arm1,... | --fleet FILE.yaml) [--domain N]
//                       [--in-process [--envs N]] --out runs/NAME [--resume]
//   agent_service evaluate [--controller policy|pd|pid|ctc|ctc-dob] [--policy runs/NAME/policy.ckpt] [--gains FILE.yaml]
//                          (--trajectory NAME | --trajectory-file FILE.csv | --suite paper) [--twin-config FILE.yaml]
//                          [--scenario FILE.yaml] [--twin arm0 | --in-process] [--domain N] --out DIR
//                          (--suite: also --twins arm0,arm1,... or --in-process --envs N, the cases spread over them)
//   agent_service deploy [--controller policy|pd|pid|ctc|ctc-dob] [--policy P] [--gains FILE.yaml]
//                        (--trajectory NAME | --trajectory-file FILE.csv) [--twin-config FILE.yaml]
//                        [--scenario FILE.yaml] --twin ID [--domain N] --out DIR [--agent-delay S]
//                        [--realtime-priority N] [--lock-memory] [--cpu N]
//                        (against a realtime twin, on its clock: docs/deploy.md)
//   train, evaluate and deploy also take [--timeout S] [--security DIR] (docs/security.md)
//   agent_service goals SUITE_DIR [--require]
//   agent_service sweep SUITE_DIR... --out DIR
// The work is agent/'s (training_run.h, evaluation.h, suite.h, goals.h,
// sweep.h); this file parses the command line and wires the environment:
// in-process, or a twin over DDS.
// Exit codes: 0 done; 1 an error (the message says which); 2 the twin
// stopped answering; 4 goals --require with a goal missed; 130 stopped by a
// signal (train: resume with --resume).

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include "agent/experiments/evaluation.h"
#include "agent/experiments/goals.h"
#include "agent/experiments/suite.h"
#include "agent/experiments/sweep.h"
#include "agent/task/fleet.h"
#include "agent/train/training_run.h"
#include "services/dds/convert.h"
#include "services/dds/dds.h"
#include "services/dds/dds_environment.h"
#include "services/dds/twin_client.h"
#include "sim/id.h"
#include "util/realtime.h"
#include "util/schema_cli.h"

namespace armtwin::services {
namespace {

// goals --require: a goal was missed.
constexpr int kGoalsMissed = 4;

// Where a command runs: the options every subcommand shares.
struct Target {
  std::string twin_id = "arm0";
  int domain = 0;
  bool in_process = false;
  double timeout = 10.0;
  /// A fleet: DDS twin ids (--twins, or the fleet file's), or in-process
  /// the number of twins (--envs); one twin when both are empty/0.
  std::vector<std::string> twins;
  int envs = 0;
  /// The twins' own settings (--fleet).
  std::string fleet_path;
  std::vector<agent::FleetMember> fleet;
  /// --security DIR (else ARMTWIN_SECURITY): the agent role's files.
  std::string security;

  /// The DDS ids of the twins, in order: --twins, the fleet's, or --twin.
  std::vector<std::string> Ids() const { return twins.empty() ? std::vector<std::string>{twin_id} : twins; }
  /// How many twins: --envs in-process, else the ids.
  std::size_t Size() const { return in_process ? static_cast<std::size_t>(std::max(envs, 1)) : Ids().size(); }
  /// The id a twin's metrics carry: its DDS id; in-process the --twin id,
  /// with "-K" for each of several.
  std::string MetricsId(int twin) const {
    if (!in_process) return Ids().at(static_cast<std::size_t>(twin));
    return Size() == 1 ? twin_id : twin_id + "-" + std::to_string(twin);
  }
};

// The DDS twins of a command, created on first use and kept for the rest
// (one discovery, however many evaluations).
class DdsProvider final : public agent::EnvironmentProvider {
 public:
  /// `threaded`: one of a suite's twins, used from its own thread.
  DdsProvider(Participant& participant, const Target& target, std::vector<std::string> ids, bool threaded = false)
      : participant_(participant), target_(target), ids_(std::move(ids)), threaded_(threaded) {}
  /// Deploy: the twins are realtime ones (DdsEnvironment::SetRealtime).
  void SetRealtime(std::chrono::microseconds agent_delay) { realtime_delay_ = agent_delay; }
  /// The first twin's environment, once Get made it.
  DdsEnvironment* first() { return envs_.empty() ? nullptr : envs_.front().get(); }
  agent::Environment& Get(const sim::ArmModel& model, const sim::TwinConfig& config) override {
    return *GetFleet(model, config).front();
  }
  std::vector<agent::Environment*> GetFleet(const sim::ArmModel&, const sim::TwinConfig& config) override {
    if (envs_.empty()) {
      for (const std::string& id : ids_) {
        envs_.push_back(std::make_unique<DdsEnvironment>(
            participant_, id, std::chrono::milliseconds(static_cast<long>(target_.timeout * 1000)),
            config.control_period));
        // Made now, on this thread: a suite's threads then only use the
        // participant's entities, never create one.
        if (threaded_) envs_.back()->PrepareDisturbances();
        if (realtime_delay_) envs_.back()->SetRealtime(*realtime_delay_);
      }
    }
    std::vector<agent::Environment*> envs;
    for (const auto& env : envs_) envs.push_back(env.get());
    return envs;
  }
  std::size_t fleet_size() const override { return ids_.size(); }

 private:
  Participant& participant_;
  Target target_;
  std::vector<std::string> ids_;
  bool threaded_;
  std::optional<std::chrono::microseconds> realtime_delay_;
  std::vector<std::unique_ptr<DdsEnvironment>> envs_;
};

// The participant exists in both modes: training metrics go to armtwin/metrics.
struct Wiring {
  explicit Wiring(const Target& target)
      : participant(target.domain, "agent_service:" + target.Ids().front()) {
    if (target.in_process) {
      provider = std::make_unique<agent::InProcessProvider>(target.Size());
    } else {
      provider = std::make_unique<DdsProvider>(participant, target, target.Ids());
    }
  }
  /// One provider a twin, for a suite spread over them.
  std::vector<agent::EnvironmentProvider*> PerTwin(const Target& target) {
    if (target.Size() == 1) return {provider.get()};
    std::vector<agent::EnvironmentProvider*> twins;
    for (std::size_t k = 0; k < target.Size(); ++k) {
      if (target.in_process) {
        per_twin.push_back(std::make_unique<agent::InProcessProvider>());
      } else {
        per_twin.push_back(
            std::make_unique<DdsProvider>(participant, target, std::vector{target.Ids()[k]}, true));
      }
      twins.push_back(per_twin.back().get());
    }
    return twins;
  }
  Participant participant;
  std::unique_ptr<agent::EnvironmentProvider> provider;
  std::vector<std::unique_ptr<agent::EnvironmentProvider>> per_twin;
};

int Train(const agent::TrainingRunSpec& spec, const Target& target) {
  Wiring wiring(target);
  MetricsWriter metrics(wiring.participant);
  agent::TrainingHooks hooks;
  hooks.info = [](const std::string& text) { spdlog::info("{}", text); };
  hooks.warn = [](const std::string& text) { spdlog::warn("{}", text); };
  hooks.episode = [&](const agent::EpisodeReport& r, const agent::TrainingProgress& p) {
    std::printf("%s\n", agent::ProgressLine(r, p).c_str());
    std::fflush(stdout);
    msg::EpisodeMetrics m;
    m.twin_id(target.MetricsId(r.twin));
    m.stage(static_cast<std::uint32_t>(r.stage));
    m.episode(static_cast<std::uint32_t>(r.episode));
    m.steps(r.steps);
    m.position_rmse(r.position_rmse);
    m.episode_return(r.return1 + r.return2);
    m.wall_time(p.elapsed_seconds);
    metrics.Write(m);
  };
  InstallStopSignals();
  return agent::RunTraining(spec, *wiring.provider, hooks, StopRequested()) == agent::TrainingOutcome::kStopped ? 130
                                                                                                               : 0;
}

void PrintEvaluation(const agent::EvaluationSpec& spec, const agent::EvaluationResult& result) {
  const agent::EpisodeReport& r = result.report;
  std::printf("evaluate %s (%s) on the %s: RMSE %.4f mm, max %.4f mm over %lld steps -> %s\n",
              result.trajectory.c_str(), spec.controller.c_str(), result.environment.c_str(), r.position_rmse * 1e3,
              r.max_position_error * 1e3, static_cast<long long>(r.steps), spec.out.c_str());
  std::fflush(stdout);
}

int Evaluate(const agent::EvaluationSpec& spec, const Target& target) {
  Wiring wiring(target);
  PrintEvaluation(spec, agent::Evaluate(spec, *wiring.provider));
  return 0;
}

// The policy or controller against a realtime twin, on its clock. The
// twin is left at rest: reset to the hanging pose, which needs no torque,
// rather than holding the last command of the trajectory.
int Deploy(const agent::EvaluationSpec& spec, const Target& target, const util::RealtimeRequest& realtime) {
  ApplyAndLogRealtime(realtime);  // before the participant
  Participant participant(target.domain, "agent_service:" + target.twin_id);
  DdsProvider provider(participant, target, {target.twin_id});
  provider.SetRealtime(std::chrono::microseconds(static_cast<long long>(std::llround(spec.agent_delay * 1e6))));
  InstallStopSignals();
  const agent::EvaluationResult result = agent::Evaluate(spec, provider);
  if (DdsEnvironment* env = provider.first()) {
    msg::EpisodeReset rest;
    rest.mode(msg::TWIN_MODE_REALTIME);
    rest.q0(ToArray(sim::EpisodeStart{}.q0));
    try {
      env->client().Reset(rest);
    } catch (const std::exception& e) {
      spdlog::warn("the twin was not reset to rest after the deployment: {}", e.what());
    }
  }
  PrintEvaluation(spec, result);
  const agent::EvaluationResult::CommandFigures& c = *result.commands;
  std::printf("deploy: command latency p50 %.3f ms, p99 %.3f ms; %lld stale periods, %lld states missed\n",
              c.latency_p50 * 1e3, c.latency_p99 * 1e3, static_cast<long long>(c.stale_periods),
              static_cast<long long>(c.states_missed));
  std::fflush(stdout);
  return 0;
}

int Suite(const agent::SuiteSpec& spec, const Target& target) {
  Wiring wiring(target);
  agent::RunSuite(spec, wiring.PerTwin(target), PrintEvaluation);
  std::printf("suite %s -> %s/suite.json\n", spec.suite.c_str(), spec.out.c_str());
  return 0;
}

int Goals(const std::string& suite_dir, bool require) {
  const agent::GoalsReport report = agent::UpdateGoals(suite_dir);
  for (const std::string& line : agent::GoalLines(report)) std::printf("%s\n", line.c_str());
  return require && !report.all_met ? kGoalsMissed : 0;
}

int Sweep(const std::vector<std::string>& suite_dirs, const std::string& out) {
  const agent::SweepTable table = agent::RunSweep(suite_dirs, out);
  std::printf("sweep: %zu seed(s), median seed %s -> %s/sweep.json, %s/sweep.md\n", table.seeds.size(),
              table.seeds[table.median_seed].name.c_str(), out.c_str(), out.c_str());
  return 0;
}

void AddTargetOptions(CLI::App* command, Target* target, const char* in_process_help, const char* fleet_help) {
  auto* twin = command->add_option("--twin", target->twin_id, "twin id")->capture_default_str();
  command->add_option("--domain", target->domain, "DDS domain id")->capture_default_str();
  auto* in_process = command->add_flag("--in-process", target->in_process, in_process_help);
  command->add_option("--timeout", target->timeout, "seconds to wait for the twin")->capture_default_str();
  command->add_option("--security", target->security,
                      "DDS Security directory (scripts/make-pki.sh; default $ARMTWIN_SECURITY): join as the agent role");
  auto* twins = command->add_option("--twins", target->twins, fleet_help)->delimiter(',')->excludes(twin)->excludes(in_process);
  command->add_option("--envs", target->envs, "with --in-process: this many in-process twins at once (as --twins)")
      ->check(CLI::PositiveNumber)
      ->needs(in_process)
      ->excludes(twins);
}

// The fleet options' checks, the fleet file read into `target`, and the
// security its participant joins with.
void CheckTarget(Target* target, const std::string& command) {
  SetProcessSecurity(SecurityFor(Role::kAgent, target->security));
  if (const auto& security = ProcessSecurity()) {
    spdlog::info("DDS Security on: the agent role's files in '{}'", security->dir);
  }
  if (!target->fleet_path.empty()) {
    target->fleet = agent::LoadFleet(target->fleet_path);
    if (target->in_process) {
      target->envs = static_cast<int>(target->fleet.size());  // --envs is refused beside --fleet
    } else {
      for (std::size_t k = 0; k < target->fleet.size(); ++k) {
        if (target->fleet[k].id.empty()) {
          throw std::invalid_argument(command + ": the fleet file '" + target->fleet_path + "': twins[" +
                                      std::to_string(k) + "] has no id (each DDS twin needs one)");
        }
        target->twins.push_back(target->fleet[k].id);
      }
    }
  }
  if (target->in_process) return;
  std::vector<std::string> seen;
  for (const std::string& id : target->Ids()) {
    sim::CheckId(id, target->twins.empty() ? "--twin" : "--twins");
    if (std::find(seen.begin(), seen.end(), id) != seen.end()) {
      throw std::invalid_argument(command + ": twin '" + id + "' is named twice");
    }
    seen.push_back(id);
  }
}

int Run(int argc, char** argv) {
  CLI::App app{"agent_service: sequential DDPG training and evaluation against the arm twin"};
  app.require_subcommand(1);
  agent::TrainingRunSpec train_spec;
  agent::EvaluationSpec eval_spec;
  agent::SuiteSpec suite_spec;
  Target train_target, eval_target;
  CLI::App* train = app.add_subcommand("train", "train both actor-critic pairs (Algorithm 1)");
  train->add_option("--config", train_spec.config_path, "training config YAML (configs/tuned.yaml)");
  AddTargetOptions(train, &train_target, "train against an in-process twin instead of DDS",
                   "train on these DDS twins at once, in lockstep (a vectorised environment)");
  train
      ->add_option("--fleet", train_target.fleet_path,
                   "YAML of the twins, each with its id and its own scenario and model options (docs/fleet.md)")
      ->excludes("--twins")
      ->excludes("--twin")
      ->excludes("--envs");
  train->add_option("--out", train_spec.out, "run directory (runs/NAME)")->required();
  auto* resume = train->add_flag("--resume", train_spec.resume, "continue from OUT/checkpoint.ckpt");
  train->add_option("--seed", train_spec.seed, "override the config's seed (the run's config.yaml records it)")
      ->excludes(resume);
  train->add_option("--set", train_spec.set,
                    "KEY=VALUE: change the config (stage1.max_episodes=50; repeatable; the run's config.yaml has it)")
      ->excludes(resume);
  train->add_option("--scenario", train_spec.scenario,
                    "disturbance scenario YAML to train under (in-process: applied; DDS: published to the twin)");
  train
      ->add_option("--reconnect-timeout", train_spec.reconnect_timeout,
                   "DDS: when a twin stops answering, wait this many seconds for it to answer again, then run the "
                   "interrupted episodes again from their resets (0: exit 2 at once)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  train->add_option("--wait-disturbances", train_spec.wait_disturbances,
                    "DDS: start only once the twin holds at least N disturbances (e.g. disturbance_service's)")
      ->check(CLI::NonNegativeNumber);
  CLI::App* evaluate = app.add_subcommand("evaluate", "run one deterministic episode of a policy or a baseline");
  evaluate
      ->add_option("--controller", eval_spec.controller,
                   "policy (a trained one), pd (PD + gravity), pid (PID + gravity), ctc (computed torque) or "
                   "ctc-dob (computed torque with a disturbance observer)")
      ->check(CLI::IsMember({"policy", "pd", "pid", "ctc", "ctc-dob"}))
      ->capture_default_str();
  evaluate->add_option("--policy", eval_spec.policy, "policy file (runs/NAME/policy.ckpt), for --controller policy");
  evaluate->add_option("--gains", eval_spec.gains_path,
                       "YAML with a controller: section (the baselines' gains; sim/controllers.h)");
  evaluate->add_option("--twin-config", eval_spec.twin_config_path,
                       "YAML with arm: and twin: sections for the in-process twin and the trajectory (e.g. mass_scale)");
  std::string suite_name;
  auto* suite = evaluate->add_option("--suite", suite_name,
                                     "run the named suite (paper): every case for the policy (if given) and the four baselines");
  evaluate->add_option("--scenarios", suite_spec.scenarios_dir,
                       "--suite: the directory of the cases' scenario files (default: the installed or source scenarios/)")
      ->needs(suite);
  evaluate
      ->add_option("--cases", suite_spec.cases,
                   "--suite: only these cases (comma-separated names, e.g. impulse,constant); no goals.json then")
      ->delimiter(',')
      ->needs(suite);
  auto* tr = evaluate->add_option("--trajectory", eval_spec.trajectory, "trajectory name (circle2d, helix3d, cycles:N...)");
  tr->excludes(suite);
  auto* tf = evaluate->add_option("--trajectory-file", eval_spec.trajectory_file, "CSV of t,x,y,z");
  tr->excludes(tf);
  evaluate->add_option("--scenario", eval_spec.scenario, "disturbance scenario YAML");
  AddTargetOptions(evaluate, &eval_target, "evaluate on an in-process twin",
                   "--suite: spread the cases over these DDS twins");
  evaluate->add_option("--out", eval_spec.out, "output directory")->required();
  agent::EvaluationSpec deploy_spec;
  deploy_spec.deployed = true;
  Target deploy_target;
  CLI::App* deploy = app.add_subcommand(
      "deploy", "run a policy or a baseline against a realtime twin on its clock (zero-order hold, docs/deploy.md)");
  deploy
      ->add_option("--controller", deploy_spec.controller,
                   "policy (a trained one), pd, pid, ctc or ctc-dob, as for evaluate")
      ->check(CLI::IsMember({"policy", "pd", "pid", "ctc", "ctc-dob"}))
      ->capture_default_str();
  deploy->add_option("--policy", deploy_spec.policy, "policy file (runs/NAME/policy.ckpt), for --controller policy");
  deploy->add_option("--gains", deploy_spec.gains_path, "YAML with a controller: section (the baselines' gains)");
  deploy->add_option("--twin-config", deploy_spec.twin_config_path,
                     "YAML with arm: and twin: sections for the trajectory (default: the policy's own)");
  auto* dtr = deploy->add_option("--trajectory", deploy_spec.trajectory, "trajectory name (circle2d, helix3d, ...)");
  dtr->excludes(deploy->add_option("--trajectory-file", deploy_spec.trajectory_file, "CSV of t,x,y,z"));
  deploy->add_option("--scenario", deploy_spec.scenario, "disturbance scenario YAML");
  deploy->add_option("--twin", deploy_target.twin_id, "the realtime twin's id")->required();
  deploy->add_option("--domain", deploy_target.domain, "DDS domain id")->capture_default_str();
  deploy->add_option("--timeout", deploy_target.timeout, "seconds to wait for the twin, and for each state")
      ->capture_default_str();
  deploy->add_option("--security", deploy_target.security,
                     "DDS Security directory (scripts/make-pki.sh; default $ARMTWIN_SECURITY): join as the agent role");
  deploy->add_option("--out", deploy_spec.out, "output directory")->required();
  deploy
      ->add_option("--agent-delay", deploy_spec.agent_delay,
                   "for testing: wait this many seconds before sending each command, as a slower agent would")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  const util::ConfigFlags<util::RealtimeRequest> deploy_realtime(
      deploy, {{"priority", "--realtime-priority", "SCHED_FIFO priority 1-99 for the agent (0: the normal scheduler)"},
               {"lock_memory", "--lock-memory", "lock the agent's memory (mlockall)"},
               {"cpu", "--cpu", "pin the agent to this CPU (-1: any)"}});
  std::string goals_dir;
  bool require_goals = false;
  CLI::App* goals = app.add_subcommand("goals", "judge a suite's policy against its goals (writes DIR/goals.json)");
  goals->add_option("dir", goals_dir, "suite directory (holds suite.json)")->required();
  goals->add_flag("--require", require_goals, "exit 4 when any goal is missed");
  std::vector<std::string> sweep_dirs;
  std::string sweep_out;
  CLI::App* sweep =
      app.add_subcommand("sweep", "one table of several seeds' suites: goals, training cost, median seed");
  sweep->add_option("suites", sweep_dirs, "suite directories, one a seed (RUN/suite, training in RUN/train)")
      ->required();
  sweep->add_option("--out", sweep_out, "where sweep.json and sweep.md go")->required();
  CLI11_PARSE(app, argc, argv);
  spdlog::set_pattern("[%H:%M:%S.%e] [agent_service] [%l] %v");
  if (*train) {
    if (train_spec.config_path.empty() && !train_spec.resume) throw std::invalid_argument("train: --config is required");
    CheckTarget(&train_target, "train");
    train_spec.fleet = train_target.fleet;
    if (train_target.in_process && train_spec.wait_disturbances > 0) {
      throw std::invalid_argument("train: --wait-disturbances is for a DDS twin, not --in-process");
    }
    return Train(train_spec, train_target);
  }
  if (*goals) return Goals(goals_dir, require_goals);
  if (*sweep) return Sweep(sweep_dirs, sweep_out);
  if (*deploy) {
    CheckTarget(&deploy_target, "deploy");
    return Deploy(deploy_spec, deploy_target, deploy_realtime.Applied({}));
  }
  CheckTarget(&eval_target, "evaluate");
  if (suite_name.empty() && eval_target.Size() > 1) {
    throw std::invalid_argument("evaluate: --twins and --envs are for --suite (one evaluation runs on one twin)");
  }
  if (!suite_name.empty()) {
    if (!eval_spec.trajectory_file.empty() || !eval_spec.scenario.empty()) {
      throw std::invalid_argument("evaluate --suite: the suite sets the trajectories and scenarios itself");
    }
    suite_spec.suite = suite_name;
    suite_spec.policy = eval_spec.policy;
    suite_spec.gains_path = eval_spec.gains_path;
    suite_spec.out = eval_spec.out;
    return Suite(suite_spec, eval_target);
  }
  return Evaluate(eval_spec, eval_target);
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
