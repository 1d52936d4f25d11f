#include "services/agent_service/agent_wiring.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include <spdlog/spdlog.h>

#include "services/protocol/convert.h"
#include "services/protocol/security.h"
#include "services/process.h"
#include "sim/controllers.h"
#include "sim/id.h"

namespace armtwin::services {

std::string RunTarget::MetricsId(int twin) const {
  if (!in_process) return Ids().at(static_cast<std::size_t>(twin));
  return Size() == 1 ? twin_id : twin_id + "-" + std::to_string(twin);
}

void CheckTarget(RunTarget* target, const std::string& command) {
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

std::vector<agent::Environment*> DdsProvider::GetFleet(const sim::ArmModel&, const sim::TwinConfig& config) {
  if (envs_.empty()) {
    for (const std::string& id : ids_) {
      envs_.push_back(std::make_unique<DdsEnvironment>(participant_, id, target_.Timeout(), config.control_period));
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

AgentWiring::AgentWiring(const RunTarget& target)
    : participant(target.domain, "agent_service:" + target.Ids().front()) {
  if (target.in_process) {
    provider = std::make_unique<agent::InProcessProvider>(target.Size());
  } else {
    provider = std::make_unique<DdsProvider>(participant, target, target.Ids());
  }
}

std::vector<agent::EnvironmentProvider*> AgentWiring::PerTwin(const RunTarget& target) {
  if (target.Size() == 1) return {provider.get()};
  std::vector<agent::EnvironmentProvider*> twins;
  for (std::size_t k = 0; k < target.Size(); ++k) {
    if (target.in_process) {
      per_twin.push_back(std::make_unique<agent::InProcessProvider>());
    } else {
      per_twin.push_back(std::make_unique<DdsProvider>(participant, target, std::vector{target.Ids()[k]}, true));
    }
    twins.push_back(per_twin.back().get());
  }
  return twins;
}

void AddTargetOptions(CLI::App* command, RunTarget* target, const char* in_process_help, const char* fleet_help) {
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

CLI::Option* AddEvaluationOptions(CLI::App* command, agent::EvaluationSpec* spec, const char* controller_help,
                                  const char* twin_config_help) {
  std::vector<std::string> controllers = sim::ControllerNames();
  controllers.insert(controllers.begin(), "policy");
  command->add_option("--controller", spec->controller, controller_help)
      ->check(CLI::IsMember(controllers))
      ->capture_default_str();
  command->add_option("--policy", spec->policy, "policy file (runs/NAME/policy.ckpt), for --controller policy");
  command->add_option("--gains", spec->gains_path,
                      "YAML with a controller: section (the baselines' gains; sim/controllers.h)");
  command->add_option("--twin-config", spec->twin_config_path, twin_config_help);
  auto* trajectory =
      command->add_option("--trajectory", spec->trajectory, "trajectory name (circle2d, helix3d, cycles:N...)");
  trajectory->excludes(command->add_option("--trajectory-file", spec->trajectory_file, "CSV of t,x,y,z"));
  command->add_option("--scenario", spec->scenario, "disturbance scenario YAML");
  command->add_option("--command-delay", spec->command_delay,
                      "seconds each command acts late (0 to two control periods, a multiple of the ODE step; the "
                      "twin's twin.command_delay; default: the twin's own)")
      ->check(CLI::NonNegativeNumber);
  command->add_option("--out", spec->out, "output directory")->required();
  command->add_flag("--require-calm", spec->require_calm,
                    "refuse to run when the twin holds a disturbance this run did not bring (left by another "
                    "client); without it such loads are recorded in summary.json and named on the last line");
  return trajectory;
}

void AddTrainingOptions(CLI::App* command, agent::TrainingRunSpec* spec, CLI::Option* resume) {
  command->add_option("--seed", spec->seed, "override the config's seed (the run's config.yaml records it)")
      ->excludes(resume);
  command->add_option("--set", spec->set,
                      "KEY=VALUE: change the config (stage1.max_episodes=50; repeatable; the run's config.yaml has "
                      "it); with --resume only stage1.* and stage2.* keys, from the checkpoint on");
  command->add_option("--command-delay", spec->command_delay,
                      "seconds every episode's commands act late (stage1/stage2.command_delays: [S]; the run's "
                      "config.yaml has it)")
      ->check(CLI::NonNegativeNumber)
      ->excludes(resume);
  command->add_option("--scenario", spec->scenario,
                      "disturbance scenario YAML to train under (in-process: applied; DDS: published to the twin)");
  command->add_option("--reconnect-timeout", spec->reconnect_timeout,
                      "DDS: when a twin stops answering, wait this many seconds for it to answer again, then run the "
                      "interrupted episodes again from their resets (0: exit 2 at once)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  command->add_option("--wait-disturbances", spec->wait_disturbances,
                      "DDS: start only once the twin holds at least N disturbances (e.g. disturbance_service's)")
      ->check(CLI::NonNegativeNumber);
}

int RunEnvelope(const agent::EvaluationSpec& spec, agent::EnvelopeSpec envelope,
                const std::vector<agent::EnvironmentProvider*>& twins) {
  envelope.policy = spec.policy;
  envelope.gains_path = spec.gains_path;
  envelope.twin_config_path = spec.twin_config_path;
  envelope.out = spec.out;
  envelope.command_delay = spec.command_delay;
  if (!spec.trajectory.empty()) envelope.trajectory = spec.trajectory;
  const agent::EnvelopeReport r = agent::RunEnvelopeSuite(envelope, twins, PrintEvaluation);
  std::printf("envelope: %d scenarios of seed %llu on %s\n", r.scenarios,
              static_cast<unsigned long long>(r.seed), r.trajectory.c_str());
  for (const auto& [controller, f] : r.controllers) {
    std::printf("envelope %-8s median %.3f mm, p90 %.3f mm, worst %.3f mm, %d scenario(s) outside the limits\n",
                controller.c_str(), f.median * 1e3, f.p90 * 1e3, f.worst * 1e3, f.limit_violation_scenarios);
  }
  if (r.policy_better_than_pid_fraction) {
    std::printf("envelope: the policy is better than PID+g on %.1f %% of the scenarios\n",
                *r.policy_better_than_pid_fraction * 100.0);
  }
  agent::GoalsReport goals;
  goals.goals = r.goals;
  goals.all_met = r.all_met;
  if (!r.goals.empty()) {
    for (const std::string& line : agent::GoalLines(goals)) std::printf("%s\n", line.c_str());
  }
  std::printf("suite envelope -> %s/envelope.json\n", envelope.out.c_str());
  return 0;
}

agent::SuiteSpec SuiteSpecFor(const agent::EvaluationSpec& spec, agent::SuiteSpec suite_spec) {
  suite_spec.policy = spec.policy;
  suite_spec.gains_path = spec.gains_path;
  suite_spec.twin_config_path = spec.twin_config_path;
  suite_spec.out = spec.out;
  suite_spec.command_delay = spec.command_delay;
  return suite_spec;
}

void PrintEvaluation(const agent::EvaluationSpec& spec, const agent::EvaluationResult& result) {
  const agent::EpisodeReport& r = result.report;
  // A suite's case by its name, with its trajectory: "evaluate impulse:
  // helix3d (pid) ...".
  const std::string what = spec.label.empty() || spec.label == result.trajectory
                               ? result.trajectory
                               : spec.label + ": " + result.trajectory;
  // Loads the evaluation did not bring acted on it: said on its line.
  const std::vector<agent::DisturbanceRecord> foreign = agent::Foreign(result.disturbances);
  const std::string under = foreign.empty() ? std::string()
                                            : ", under " + std::to_string(foreign.size()) +
                                                  " disturbance(s) it did not bring (" + agent::Listed(foreign) + ")";
  std::printf("evaluate %s (%s) on the %s: RMSE %.4f mm, max %.4f mm over %lld steps%s -> %s\n",
              what.c_str(), spec.controller.c_str(), result.environment.c_str(), r.position_rmse * 1e3,
              r.max_position_error * 1e3, static_cast<long long>(r.steps), under.c_str(), spec.out.c_str());
  std::fflush(stdout);
}

void PrintDeployment(const agent::EvaluationSpec& spec, const agent::EvaluationResult& result) {
  PrintEvaluation(spec, result);
  const agent::EvaluationResult::CommandFigures& c = *result.commands;
  std::printf("deploy: command latency p50 %.3f ms, p99 %.3f ms; %lld stale periods, %lld states missed\n",
              c.latency_p50 * 1e3, c.latency_p99 * 1e3, static_cast<long long>(c.stale_periods),
              static_cast<long long>(c.states_missed));
  std::fflush(stdout);
}

agent::EvaluationResult RunDeployment(const agent::EvaluationSpec& spec, const RunTarget& target,
                                      const util::RealtimeRequest& realtime) {
  ApplyAndLogRealtime(realtime);  // before the participant
  Participant participant(target.domain, "agent_service:" + target.twin_id);
  {
    // Deploying resets the twin into realtime mode: a lockstep twin is
    // someone's training or evaluation, and is left as it is.
    TwinStatuses twin(participant, target.twin_id);
    twin.Await(std::chrono::steady_clock::now() + target.Timeout(), [](const msg::ServiceStatus&) { return true; });
    if (twin.last() && twin.last()->mode() != msg::TWIN_MODE_REALTIME) {
      throw std::invalid_argument("deploy: twin '" + target.twin_id + "' on DDS domain " +
                                  std::to_string(target.domain) + " runs in " + ToString(twin.last()->mode()) +
                                  " mode, and deploy runs on a realtime twin's clock; it was left as it is (start "
                                  "one with twin_service --mode realtime, or use evaluate for a lockstep twin)");
    }
  }
  DdsProvider provider(participant, target, {target.twin_id});
  provider.SetRealtime(std::chrono::microseconds(static_cast<long long>(std::llround(spec.agent_delay * 1e6))));
  InstallStopSignals();
  // A line a simulated second or so: a deployment runs on the clock, 40 s
  // for helix3d.
  const auto started = std::chrono::steady_clock::now();
  double squared = 0.0;
  std::int64_t rows = 0, stale = 0;
  const auto progress = [&](const agent::TraceRow& row) {
    squared += (row.p_actual - row.p_desired).squaredNorm();
    ++rows;
    if (row.command.stale) ++stale;
    if (row.step > 0 && row.step % 500 == 0) {
      std::printf("deploy: step %lld, RMSE so far %.4f mm, %lld stale so far, elapsed %.0f s\n",
                  static_cast<long long>(row.step), std::sqrt(squared / static_cast<double>(rows)) * 1e3,
                  static_cast<long long>(stale),
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count());
      std::fflush(stdout);
    }
  };
  const agent::EvaluationResult result = agent::Evaluate(spec, provider, progress);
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
  return result;
}

msg::EpisodeMetrics ToMetricsMessage(const std::string& twin_id, const agent::EpisodeReport& r,
                                     const agent::TrainingProgress& p) {
  msg::EpisodeMetrics m;
  m.twin_id(twin_id);
  m.stage(static_cast<std::uint32_t>(r.stage));
  m.episode(static_cast<std::uint32_t>(r.episode));
  m.steps(r.steps);
  m.position_rmse(r.position_rmse);
  m.episode_return(r.return1 + r.return2);
  m.wall_time(p.elapsed_seconds);
  return m;
}

}  // namespace armtwin::services
