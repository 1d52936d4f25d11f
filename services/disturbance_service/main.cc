// disturbance_service: publishes a scenario's disturbances to a twin (or to
// each twin of a fleet), reliably and transient-local, and keeps them
// available (a twin that starts later still receives them) until stopped.
//   disturbance_service --scenario FILE.yaml [--twin arm0 | --twins arm0,arm1,...] [--domain N] [--config FILE]
//                       [--security DIR]
//   disturbance_service --scenario FILE.yaml --check   (prints its count; no DDS)
// Secured, it joins as the injector role, which publishes disturbances only:
// it then publishes no status of its own.

#include <chrono>
#include <exception>
#include <iostream>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include "services/cli.h"
#include "services/protocol/convert.h"
#include "services/protocol/participant.h"
#include "services/protocol/twin_client.h"
#include "services/process.h"
#include "sim/id.h"
#include "sim/arm_model.h"
#include "sim/scenario.h"

int main(int argc, char** argv) {
  using namespace armtwin;
  CLI::App app{"disturbance_service: publish a disturbance scenario to a twin over DDS"};
  std::string scenario_path, twin_id = "arm0", config_path;
  int domain = 0;
  app.add_option("--scenario", scenario_path, "YAML file with a 'disturbances:' list")->required();
  std::vector<std::string> twins;
  auto* twin = app.add_option("--twin", twin_id, "twin id the disturbances are for")->capture_default_str();
  app.add_option("--twins", twins, "several twins (comma-separated ids): each gets the whole scenario")
      ->delimiter(',')
      ->excludes(twin);
  app.add_option("--domain", domain, "DDS domain id")->capture_default_str();
  app.add_option("--config", config_path, "YAML with an arm: section (for arm.max_disturbance)");
  std::string security_dir;
  app.add_option("--security", security_dir,
                 "DDS Security directory (scripts/make-pki.sh; default $ARMTWIN_SECURITY): join as the injector role");
  bool check = false;
  app.add_flag("--check", check,
               "only read and check the scenario, print how many disturbances each twin gets, and exit (no DDS)");
  if (const auto code = services::ParseCommandLine(app, argc, argv)) return *code;
  spdlog::set_pattern("[%H:%M:%S.%e] [disturbance_service] [%l] %v");
  try {
    services::SetProcessSecurity(services::SecurityFor(services::Role::kInjector, security_dir));
    if (twins.empty()) twins.push_back(twin_id);
    for (const std::string& id : twins) sim::CheckId(id, twins.size() > 1 ? "--twins" : "--twin");
    const sim::ArmModel model = config_path.empty() ? sim::ArmModel{} : sim::LoadArmModel(config_path);
    const auto scenario = sim::LoadScenario(scenario_path, model.max_disturbance);
    if (check) {
      std::cout << scenario.size() << "\n";
      return 0;
    }
    services::InstallStopSignals();
    services::Participant participant(domain, "disturbance_service:" + twins.front());
    services::DisturbanceWriter writer(participant);
    // The injector role may publish disturbances only: a secured service
    // publishes no status (the twins' statuses show what they hold).
    const auto& security = services::ProcessSecurity();
    std::optional<services::StatusWriter> status_writer;
    if (!security || security->MayPublish(services::StatusTopic::kName)) {
      status_writer.emplace(participant);
    }
    spdlog::info("scenario '{}' ({} disturbances) for twin(s) '{}' on domain {}, QoS profiles {}, {}", scenario_path,
                 scenario.size(), fmt::join(twins, "', '"), domain, services::LoadQosProfiles(),
                 security ? "DDS Security on (the injector role's files in '" + security->dir +
                                "'; no status of its own)"
                          : std::string("DDS Security off"));
    std::vector<msg::ServiceStatus> statuses;
    for (const std::string& id : twins) {
      for (const auto& d : scenario) {
        writer.Write(services::ToDisturbanceMessage(id, d.id, d.profile));
        spdlog::info("published '{}' for '{}': {} {} values [{}] steps [{}, {})", d.id, id,
                     util::NameOf(d.profile.target), util::NameOf(d.profile.shape),
                     fmt::join(d.profile.values.data(), d.profile.values.data() + 6, ", "), d.profile.start_step,
                     d.profile.end_step == sim::kOpenEnded ? std::string("end") : std::to_string(d.profile.end_step));
      }
      msg::ServiceStatus status;
      status.twin_id(id);
      status.service("disturbance_service");
      status.health(msg::HEALTH_OK);
      status.disturbances_accepted(scenario.size());
      status.active_disturbances(static_cast<std::uint32_t>(scenario.size()));
      if (status_writer) status_writer->Write(status);
      statuses.push_back(status);
    }
    int matched = 0;
    auto last_status = std::chrono::steady_clock::now();
    while (!services::StopRequested().load()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      const int now_matched = writer.MatchedReaders();
      if (now_matched != matched) {
        spdlog::info("{} reader(s) of {} matched", now_matched, services::DisturbanceTopic::kName);
        matched = now_matched;
      }
      if (std::chrono::steady_clock::now() - last_status > std::chrono::seconds(1)) {
        if (status_writer) {
          for (const msg::ServiceStatus& status : statuses) status_writer->Write(status);
        }
        last_status = std::chrono::steady_clock::now();
      }
    }
    spdlog::info("stopped");
    return 0;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
