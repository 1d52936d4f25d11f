// agent_service: trains the two actor-critic pairs (Algorithm 1) against a
// twin over DDS or in-process, evaluates a trained policy or a baseline (one
// episode, or the paper suite), deploys one against a realtime twin, and
// judges and sweeps suites: train, evaluate, deploy, goals, sweep (their
// options: --help, docs/tools.md). The work is agent/'s, the wiring and the
// option groups the subcommands share services/agent_service/agent_wiring.h's; this
// file declares one struct per subcommand.
// Exit codes: 0 done; 1 an error (the message says which); 2 the twin
// stopped answering; 4 goals --require with a goal missed; 130 stopped by a
// signal (train: resume with --resume).

#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include "agent/experiments/evaluation.h"
#include "agent/experiments/goals.h"
#include "agent/experiments/suite.h"
#include "agent/experiments/sweep.h"
#include "agent/train/training_run.h"
#include "services/cli.h"
#include "services/agent_service/agent_wiring.h"
#include "services/process.h"
#include "util/realtime.h"
#include "util/schema_cli.h"

namespace armtwin::services {
namespace {

// goals --require: a goal was missed.
constexpr int kGoalsMissed = 4;

struct TrainCommand {
  agent::TrainingRunSpec spec;
  RunTarget target;
  CLI::App* app = nullptr;

  void Add(CLI::App& parent) {
    app = parent.add_subcommand("train", "train both actor-critic pairs (Algorithm 1)");
    app->add_option("--config", spec.config_path,
                    "training config YAML, e.g. configs/default.yaml (required, but for --resume: the run's own)");
    AddTargetOptions(app, &target, "train against an in-process twin instead of DDS",
                     "train on these DDS twins at once, in lockstep (a vectorised environment)");
    app->add_option("--fleet", target.fleet_path,
                    "YAML of the twins, each with its id and its own scenario and model options (docs/fleet.md)")
        ->excludes("--twins")
        ->excludes("--twin")
        ->excludes("--envs");
    app->add_option("--out", spec.out, "run directory (runs/NAME)")->required();
    AddTrainingOptions(app, &spec, app->add_flag("--resume", spec.resume, "continue from OUT/checkpoint.ckpt"));
  }

  int Run() {
    if (spec.config_path.empty() && !spec.resume) throw std::invalid_argument("train: --config is required");
    CheckTarget(&target, "train");
    spec.fleet = target.fleet;
    if (target.in_process && spec.wait_disturbances > 0) {
      throw std::invalid_argument("train: --wait-disturbances is for a DDS twin, not --in-process");
    }
    AgentWiring wiring(target);
    MetricsWriter metrics(wiring.participant);
    agent::TrainingHooks hooks;
    hooks.info = [](const std::string& text) { spdlog::info("{}", text); };
    hooks.warn = [](const std::string& text) { spdlog::warn("{}", text); };
    hooks.episode = [&](const agent::EpisodeReport& r, const agent::TrainingProgress& p) {
      std::printf("%s\n", agent::ProgressLine(r, p).c_str());
      std::fflush(stdout);
      metrics.Write(ToMetricsMessage(target.MetricsId(r.twin), r, p));
    };
    InstallStopSignals();
    const agent::TrainingOutcome outcome = agent::RunTraining(spec, *wiring.provider, hooks, StopRequested());
    return outcome == agent::TrainingOutcome::kStopped ? 130 : 0;
  }
};

struct EvaluateCommand {
  agent::EvaluationSpec spec;
  agent::SuiteSpec suite_spec;
  agent::EnvelopeSpec envelope;
  std::string suite;
  RunTarget target;
  CLI::App* app = nullptr;

  void Add(CLI::App& parent) {
    app = parent.add_subcommand("evaluate", "run one deterministic episode of a policy or a baseline");
    AddEvaluationOptions(
        app, &spec,
        "policy (a trained one), pd (PD + gravity), pid (PID + gravity), ctc (computed torque) or "
        "ctc-dob (computed torque with a disturbance observer)",
        "YAML with arm: and twin: sections for the in-process twin and the trajectory (e.g. mass_scale)");
    auto* named = app->add_option("--suite", suite,
                                  "run the named suite: paper (every case), envelope (loads drawn from "
                                  "scenarios/envelope.yaml) or late (helix3d, the shapes and the constant load, "
                                  "one control period late unless --command-delay), for the policy (if given) "
                                  "and the four baselines")
                      ->check(CLI::IsMember({"paper", "envelope", "late"}));
    app->add_option("--count", envelope.count, "--suite envelope: scenarios to draw")->capture_default_str();
    app->add_option("--seed", envelope.seed, "--suite envelope: the draw's seed (held out: no training uses it)")
        ->capture_default_str();
    app->add_option("--envelope", envelope.envelope_path, "--suite envelope: the envelope file");
    app->add_option("--scenarios", suite_spec.scenarios_dir,
                    "--suite: the directory of the cases' scenario files (default: the installed or source scenarios/)")
        ->needs(named);
    app->add_option("--cases", suite_spec.cases,
                    "--suite: only these cases (comma-separated names, e.g. impulse,constant); no goals.json then")
        ->delimiter(',')
        ->needs(named);
    AddTargetOptions(app, &target, "evaluate on an in-process twin", "--suite: spread the cases over these DDS twins");
  }

  int Run() {
    CheckTarget(&target, "evaluate");
    if (suite.empty() && target.Size() > 1) {
      throw std::invalid_argument("evaluate: --twins and --envs are for --suite (one evaluation runs on one twin)");
    }
    AgentWiring wiring(target);
    if (suite.empty()) {
      PrintEvaluation(spec, agent::Evaluate(spec, *wiring.provider));
      return 0;
    }
    if (!spec.trajectory_file.empty() || !spec.scenario.empty() || (suite != "envelope" && !spec.trajectory.empty())) {
      throw std::invalid_argument("evaluate --suite: the suite sets the trajectories and scenarios itself");
    }
    if (suite == "envelope") return RunEnvelope(spec, envelope, wiring.PerTwin(target));
    suite_spec.suite = suite;
    suite_spec = SuiteSpecFor(spec, suite_spec);
    agent::RunSuite(suite_spec, wiring.PerTwin(target), PrintEvaluation);
    std::printf("suite %s -> %s/suite.json\n", suite_spec.suite.c_str(), suite_spec.out.c_str());
    return 0;
  }
};

// The policy or controller against a realtime twin, on its clock.
struct DeployCommand {
  agent::EvaluationSpec spec;
  RunTarget target;
  std::optional<util::ConfigFlags<util::RealtimeRequest>> realtime;
  CLI::App* app = nullptr;

  void Add(CLI::App& parent) {
    spec.deployed = true;
    app = parent.add_subcommand(
        "deploy", "run a policy or a baseline against a realtime twin on its clock (zero-order hold, docs/deploy.md)");
    AddEvaluationOptions(app, &spec, "policy (a trained one), pd, pid, ctc or ctc-dob, as for evaluate",
                         "YAML with arm: and twin: sections for the trajectory (default: the policy's own)");
    app->add_option("--twin", target.twin_id, "the realtime twin's id")->required();
    app->add_option("--domain", target.domain, "DDS domain id")->capture_default_str();
    app->add_option("--timeout", target.timeout, "seconds to wait for the twin, and for each state")
        ->capture_default_str();
    app->add_option("--security", target.security,
                    "DDS Security directory (scripts/make-pki.sh; default $ARMTWIN_SECURITY): join as the agent role");
    app->add_option("--agent-delay", spec.agent_delay,
                    "for testing: wait this many seconds before sending each command, as a slower agent would")
        ->check(CLI::Range(0.0, 10.0))
        ->capture_default_str();
    realtime.emplace(app, std::vector<util::FlagSpec>{
                              {"priority", "--realtime-priority",
                               "SCHED_FIFO priority 1-99 for the agent (0: the normal scheduler)"},
                              {"lock_memory", "--lock-memory", "lock the agent's memory (mlockall)"},
                              {"cpu", "--cpu", "pin the agent to this CPU (-1: any)"}});
  }

  int Run() {
    CheckTarget(&target, "deploy");
    PrintDeployment(spec, RunDeployment(spec, target, realtime->Applied({})));
    return 0;
  }
};

struct GoalsCommand {
  std::string dir;
  bool require = false;
  CLI::App* app = nullptr;

  void Add(CLI::App& parent) {
    app = parent.add_subcommand("goals", "judge a suite's policy against its goals (writes DIR/goals.json)");
    app->add_option("dir", dir, "suite directory (holds suite.json)")->required();
    app->add_flag("--require", require, "exit 4 when any goal is missed");
  }
  int Run() const {
    const agent::GoalsReport report = agent::UpdateGoals(dir);
    for (const std::string& line : agent::GoalLines(report)) std::printf("%s\n", line.c_str());
    return require && !report.all_met ? kGoalsMissed : 0;
  }
};

struct SweepCommand {
  std::vector<std::string> dirs;
  std::string out;
  CLI::App* app = nullptr;

  void Add(CLI::App& parent) {
    app = parent.add_subcommand("sweep", "one table of several seeds' suites: goals, training cost, median seed");
    app->add_option("suites", dirs, "suite directories, one a seed (RUN/suite, training in RUN/train)")->required();
    app->add_option("--out", out, "where sweep.json and sweep.md go")->required();
  }
  int Run() const {
    const agent::SweepTable table = agent::RunSweep(dirs, out);
    std::printf("sweep: %zu seed(s), median seed %s -> %s/sweep.json, %s/sweep.md\n", table.seeds.size(),
                table.seeds[table.median_seed].name.c_str(), out.c_str(), out.c_str());
    return 0;
  }
};

// The subcommand that runs, for main's last word on a lost twin.
std::string running;

int Run(int argc, char** argv) {
  CLI::App app{"agent_service: sequential DDPG training and evaluation against the arm twin"};
  app.require_subcommand(1);
  TrainCommand train;
  EvaluateCommand evaluate;
  DeployCommand deploy;
  GoalsCommand goals;
  SweepCommand sweep;
  train.Add(app);
  evaluate.Add(app);
  deploy.Add(app);
  goals.Add(app);
  sweep.Add(app);
  if (const auto code = ParseCommandLine(app, argc, argv)) return *code;
  spdlog::set_pattern("[%H:%M:%S.%e] [agent_service] [%l] %v");
  running = app.get_subcommands().front()->get_name();
  if (*train.app) return train.Run();
  if (*goals.app) return goals.Run();
  if (*sweep.app) return sweep.Run();
  if (*deploy.app) return deploy.Run();
  return evaluate.Run();
}

}  // namespace
}  // namespace armtwin::services

int main(int argc, char** argv) {
  try {
    return armtwin::services::Run(argc, argv);
  } catch (const armtwin::services::TwinUnavailable& e) {
    // Only a training goes on after a loss (it waits, then retrains the
    // round); past --reconnect-timeout, as every other subcommand at once,
    // it stops.
    spdlog::error("{} — stopping{}", e.what(),
                  armtwin::services::running == "train" ? "; nothing was trained on a stale state"
                                                        : "; no result was written");
    return 2;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
