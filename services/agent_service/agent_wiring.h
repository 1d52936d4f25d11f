#pragma once

/// @file
/// What agent_service wires around agent/'s runs: where a command runs (one
/// twin or a fleet, over DDS or in-process), the environment providers that
/// give its runs their twins, the option groups its subcommands share, a
/// deployment, and the metrics it publishes per episode.

#include <chrono>
#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "agent/experiments/evaluation.h"
#include "agent/task/environment.h"
#include "agent/task/episode.h"
#include "agent/task/fleet.h"
#include "agent/experiments/envelope_suite.h"
#include "agent/experiments/suite.h"
#include "agent/train/training_run.h"
#include "services/protocol/participant.h"
#include "services/protocol/dds_environment.h"
#include "services/protocol/topics.h"
#include "util/realtime.h"

namespace armtwin::services {

/// Where a command runs: the options train, evaluate and deploy share.
struct RunTarget {
  std::string twin_id = "arm0";
  int domain = 0;
  bool in_process = false;
  /// s to wait for a twin, and for each of its answers.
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
  std::size_t Size() const { return in_process ? static_cast<std::size_t>(envs > 1 ? envs : 1) : Ids().size(); }
  /// The id a twin's metrics carry: its DDS id; in-process the --twin id,
  /// with "-K" for each of several.
  std::string MetricsId(int twin) const;
  std::chrono::milliseconds Timeout() const {
    return std::chrono::milliseconds(static_cast<long>(timeout * 1000));
  }
};

/// Joins the agent role's security, reads the fleet file into `target`,
/// and checks the ids. @throws std::invalid_argument naming `command` and
/// the problem (a fleet twin without an id, a twin named twice, a bad id).
void CheckTarget(RunTarget* target, const std::string& command);

/// The DDS twins of a command, created on first use and kept for the rest
/// (one discovery, however many evaluations).
class DdsProvider final : public agent::EnvironmentProvider {
 public:
  /// `threaded`: one of a suite's twins, used from its own thread.
  DdsProvider(Participant& participant, const RunTarget& target, std::vector<std::string> ids,
              bool threaded = false)
      : participant_(participant), target_(target), ids_(std::move(ids)), threaded_(threaded) {}
  /// Deploy: the twins are realtime ones (DdsEnvironment::SetRealtime).
  void SetRealtime(std::chrono::microseconds agent_delay) { realtime_delay_ = agent_delay; }
  /// The first twin's environment, once Get made it.
  DdsEnvironment* first() { return envs_.empty() ? nullptr : envs_.front().get(); }
  agent::Environment& Get(const sim::ArmModel& model, const sim::TwinConfig& config) override {
    return *GetFleet(model, config).front();
  }
  std::vector<agent::Environment*> GetFleet(const sim::ArmModel& model, const sim::TwinConfig& config) override;
  std::size_t fleet_size() const override { return ids_.size(); }

 private:
  Participant& participant_;
  RunTarget target_;
  std::vector<std::string> ids_;
  bool threaded_;
  std::optional<std::chrono::microseconds> realtime_delay_;
  std::vector<std::unique_ptr<DdsEnvironment>> envs_;
};

/// A command's participant (it exists in both modes: metrics go to
/// armtwin/metrics) and its environments: in-process, or its DDS twins.
struct AgentWiring {
  explicit AgentWiring(const RunTarget& target);
  /// One provider a twin, for a suite spread over them.
  std::vector<agent::EnvironmentProvider*> PerTwin(const RunTarget& target);

  Participant participant;
  std::unique_ptr<agent::EnvironmentProvider> provider;
  std::vector<std::unique_ptr<agent::EnvironmentProvider>> per_twin;
};

/// The options train and evaluate share: --twin, --domain, --in-process,
/// --timeout, --security, --twins, --envs.
void AddTargetOptions(CLI::App* command, RunTarget* target, const char* in_process_help, const char* fleet_help);
/// What to evaluate, the options evaluate and deploy share: --controller,
/// --policy, --gains, --twin-config, --trajectory (returned) and
/// --trajectory-file, --scenario, --command-delay, --out.
CLI::Option* AddEvaluationOptions(CLI::App* command, agent::EvaluationSpec* spec, const char* controller_help,
                                  const char* twin_config_help);
/// How to train, beside the target and --config/--out/--resume: --seed,
/// --set, --scenario, --reconnect-timeout, --wait-disturbances,
/// --command-delay (those that change the config exclude `resume`).
void AddTrainingOptions(CLI::App* command, agent::TrainingRunSpec* spec, CLI::Option* resume);
/// The suite `suite_spec` (its suite and cases already set) with what
/// `spec`, evaluate's options, says of the policy, the baselines' gains,
/// the command delay and the output.
agent::SuiteSpec SuiteSpecFor(const agent::EvaluationSpec& spec, agent::SuiteSpec suite_spec);
/// evaluate --suite envelope: `envelope` (its count, seed and file set) with
/// evaluate's policy, gains, trajectory (helix3d unless given), command
/// delay and output, on `twins`; prints each evaluation, then each
/// controller's figures, the policy's goals and where envelope.json is.
/// Returns the exit code (0).
int RunEnvelope(const agent::EvaluationSpec& spec, agent::EnvelopeSpec envelope,
                const std::vector<agent::EnvironmentProvider*>& twins);
/// The evaluation's line: "evaluate helix3d (policy) on the DDS twin 'arm0'
/// on domain 0: RMSE 0.2436 mm, max ... -> OUT".
void PrintEvaluation(const agent::EvaluationSpec& spec, const agent::EvaluationResult& result);

/// The evaluation's line, then the deployment's command timing: "deploy:
/// command latency p50 ... ms, p99 ... ms; N stale periods, M states missed".
void PrintDeployment(const agent::EvaluationSpec& spec, const agent::EvaluationResult& result);

/// deploy: `spec` against the realtime twin `target.twin_id` on its clock,
/// this process's realtime settings asked for first (before the
/// participant, whose threads inherit them). The twin is left at rest
/// after: reset to the hanging pose, which needs no torque, rather than
/// holding the last command of the trajectory.
agent::EvaluationResult RunDeployment(const agent::EvaluationSpec& spec, const RunTarget& target,
                                      const util::RealtimeRequest& realtime);

/// A training episode as armtwin/metrics carries it, for the twin `twin_id`.
msg::EpisodeMetrics ToMetricsMessage(const std::string& twin_id, const agent::EpisodeReport& report,
                                     const agent::TrainingProgress& progress);

}  // namespace armtwin::services
