// twin_service: one ODE twin of the arm on Fast DDS.
//   twin_service [--twin arm0] [--domain N] [--mode lockstep|realtime] [--config FILE]
//                [--no-content-filter] [--security DIR]
//                [--realtime-priority N] [--lock-memory] [--cpu N] [--wake-ahead S] [--command-deadline F]

#include <exception>
#include <string>

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include "services/cli.h"
#include "services/protocol/convert.h"
#include "services/protocol/participant.h"
#include "services/process.h"
#include "services/twin_service/twin_server.h"
#include "sim/arm_model.h"
#include "sim/id.h"
#include "sim/twin.h"
#include "util/schema_cli.h"

int main(int argc, char** argv) {
  using namespace armtwin;
  CLI::App app{"twin_service: the arm twin on Fast DDS (topics armtwin/*)"};
  services::TwinServerOptions options;
  std::string mode = "lockstep", config_path;
  app.add_option("--twin", options.twin_id, "twin id: the key of the samples it answers")
      ->capture_default_str();
  app.add_option("--domain", options.domain, "DDS domain id")->capture_default_str();
  app.add_option("--mode", mode, "lockstep (one period per command) or realtime (wall clock)")
      ->check(CLI::IsMember({"lockstep", "realtime"}))
      ->capture_default_str();
  app.add_option("--config", config_path, "YAML with arm: and twin: sections (config/twin.yaml)");
  bool no_content_filter = false;
  app.add_flag("--no-content-filter", no_content_filter,
               "take every twin's commands, resets and disturbances and drop the others' after reading them "
               "(the path before content filtering; for benchmarks, docs/results.md)");
  std::string security_dir;
  app.add_option("--security", security_dir,
                 "DDS Security directory (scripts/make-pki.sh; default $ARMTWIN_SECURITY): join as the twin role");
  // The realtime settings (twin.realtime in the config); a flag given
  // overrides the config's key.
  const util::ConfigFlags<sim::TwinConfig> realtime_flags(
      &app, {{"realtime.priority", "--realtime-priority",
              "SCHED_FIFO priority 1-99 for the whole process (0: the normal scheduler)"},
             {"realtime.lock_memory", "--lock-memory", "lock the process's memory, mlockall"},
             {"realtime.cpu", "--cpu", "pin the process to this CPU (-1: any)"},
             {"realtime.wake_ahead", "--wake-ahead", "s before each realtime deadline spun instead of slept"},
             {"realtime.command_deadline", "--command-deadline",
              "when in a realtime period its command must have arrived, as a fraction of the period after its "
              "state was written"}});
  if (const auto code = services::ParseCommandLine(app, argc, argv)) return *code;
  spdlog::set_pattern("[%H:%M:%S.%e] [twin_service] [%l] %v");
  try {
    services::SetProcessSecurity(services::SecurityFor(services::Role::kTwin, security_dir));
    if (!config_path.empty()) {
      options.model = sim::LoadArmModel(config_path);
      options.config = sim::LoadTwinConfig(config_path);
    }
    realtime_flags.ApplyTo(&options.config);
    const sim::RealtimeSettings& rt = options.config.realtime;
    sim::Validate(options.config);
    // Before the participant exists: its threads inherit the scheduler and
    // the CPU.
    if (services::ApplyAndLogRealtime(rt).outcomes.empty()) {
      spdlog::info("realtime settings: none asked for (twin.realtime: priority 0, lock_memory false, cpu -1): "
                   "the normal scheduler, memory pageable, any CPU");
    }
    options.mode = mode == "realtime" ? msg::TWIN_MODE_REALTIME : msg::TWIN_MODE_LOCKSTEP;
    options.content_filter = !no_content_filter;
    sim::CheckId(options.twin_id, "--twin");
    services::InstallStopSignals();
    services::TwinServer server(options);
    const auto& security = services::ProcessSecurity();
    spdlog::info("twin '{}' on domain {}, {} mode, control period {} s, ODE step {} s, command deadline {} of the "
                 "period, QoS profiles {}, {}, {}",
                 options.twin_id, options.domain, services::ToString(options.mode),
                 options.config.control_period, options.config.ode_step, rt.command_deadline, services::LoadQosProfiles(),
                 options.content_filter ? "content filter on the twin id"
                                        : "no content filter (every twin's samples taken)",
                 security ? "DDS Security on (the twin role's files in '" + security->dir + "')"
                          : std::string("DDS Security off"));
    server.Run(services::StopRequested());
    spdlog::info("stopped");
    return 0;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
