// twin_view: every twin of a DDS domain, live, in a browser (docs/twin_view.md).
//   twin_view [--domain N] [--port 8080] [--bind 127.0.0.1] [--security DIR] [--config FILE]
// What it serves and how: services/twin_view/http_server.h; the DDS side:
// twin_view.h. This file parses the command line and wires them.
// Exit codes: 0 stopped by a signal; 1 an error (the message says which).

#include <exception>
#include <string>

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include "services/twin_view/http_server.h"
#include "services/twin_view/twin_view.h"

namespace armtwin::services {
namespace {

int Run(int argc, char** argv) {
  CLI::App app{"twin_view: every twin of a DDS domain, live, in a browser"};
  int domain = 0, port = 8080;
  std::string bind = "127.0.0.1", security_dir, config_path;
  double max_rate = 100.0;
  app.add_option("--domain", domain, "DDS domain id")->capture_default_str();
  app.add_option("--port", port, "HTTP port")->check(CLI::Range(1, 65535))->capture_default_str();
  app.add_option("--bind", bind, "address to serve on (0.0.0.0: every interface)")->capture_default_str();
  app.add_option("--security", security_dir,
                 "DDS Security directory (scripts/make-pki.sh; default $ARMTWIN_SECURITY): read as the observer "
                 "role, send the form's disturbances as the injector");
  app.add_option("--config", config_path, "YAML with an arm: section (the arm the twins run)");
  app.add_option("--max-rate", max_rate, "states a second sent to each page, at most")
      ->check(CLI::Range(1.0, 1000.0))
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  spdlog::set_pattern("[%H:%M:%S.%e] [twin_view] [%l] %v");

  SetProcessSecurity(SecurityFor(Role::kObserver, security_dir));
  TwinViewOptions options;
  options.domain = domain;
  if (!config_path.empty()) options.model = sim::LoadArmModel(config_path);
  ServeTwinView(options, {bind, port, max_rate});
  spdlog::info("stopped");
  return 0;
}

}  // namespace
}  // namespace armtwin::services

int main(int argc, char** argv) {
  try {
    return armtwin::services::Run(argc, argv);
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
