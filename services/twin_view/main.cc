// twin_view: every twin of a DDS domain, live, in a browser (docs/twin_view.md).
//   twin_view [--domain N] [--port 8080] [--bind 127.0.0.1] [--allow-host NAME]... [--token-file FILE]
//             [--security DIR] [--config FILE]
// What it serves and how: services/twin_view/http_server.h; the DDS side:
// twin_view.h. This file parses the command line and wires them.
// Exit codes: 0 stopped by a signal; 1 an error (the message says which).

#include <algorithm>
#include <cctype>
#include <exception>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include "services/cli.h"
#include "services/twin_view/http_guard.h"
#include "services/twin_view/http_server.h"
#include "services/twin_view/twin_view.h"
#include "util/file.h"

namespace armtwin::services {
namespace {

// The secret in `path`, surrounding white space removed: 16 or more
// characters that can stand in a header and a cookie.
std::string ReadAccessToken(const std::string& path) {
  std::string token = util::ReadTextFile(path);
  const auto first = token.find_first_not_of(" \t\r\n");
  token = first == std::string::npos ? "" : token.substr(first, token.find_last_not_of(" \t\r\n") - first + 1);
  const bool safe = std::all_of(token.begin(), token.end(), [](unsigned char c) {
    return std::isalnum(c) || c == '-' || c == '_' || c == '.' || c == '~' || c == '+' || c == '/' || c == '=';
  });
  if (token.size() < 16 || !safe) {
    throw std::invalid_argument("--token-file '" + path +
                                "': must hold one secret of 16 or more letters, digits or -_.~+/= (e.g. openssl "
                                "rand -hex 16), got " + std::to_string(token.size()) + " characters" +
                                (safe ? "" : " with others among them"));
  }
  return token;
}

int Run(int argc, char** argv) {
  CLI::App app{"twin_view: every twin of a DDS domain, live, in a browser"};
  int domain = 0, port = 8080;
  std::string bind = "127.0.0.1", security_dir, config_path;
  double max_rate = 100.0;
  app.add_option("--domain", domain, "DDS domain id")->capture_default_str();
  app.add_option("--port", port, "HTTP port")->check(CLI::Range(1, 65535))->capture_default_str();
  app.add_option("--bind", bind, "address to serve on (0.0.0.0: every interface; beyond the loopback address "
                                 "it needs --token-file)")
      ->capture_default_str();
  std::vector<std::string> allowed_hosts;
  app.add_option("--allow-host", allowed_hosts,
                 "a name the page may be reached by besides localhost, 127.0.0.1 and the bind address (the Host "
                 "header's name; repeat for more)");
  std::string token_file;
  app.add_option("--token-file", token_file,
                 "a file holding a secret of 16 or more characters that every request must carry (open "
                 "/?token=SECRET once, or send Authorization: Bearer SECRET)")
      ->check(CLI::ExistingFile);
  app.add_option("--security", security_dir,
                 "DDS Security directory (scripts/make-pki.sh; default $ARMTWIN_SECURITY): its viewer role reads "
                 "what the page shows and sends the form's disturbances");
  app.add_option("--config", config_path, "YAML with an arm: section (the arm the twins run)");
  app.add_option("--max-rate", max_rate, "states a second sent to each page, at most")
      ->check(CLI::Range(1.0, 1000.0))
      ->capture_default_str();
  if (const auto code = ParseCommandLine(app, argc, argv)) return *code;
  spdlog::set_pattern("[%H:%M:%S.%e] [twin_view] [%l] %v");

  HttpOptions http{bind, port, max_rate, allowed_hosts, {}};
  if (!token_file.empty()) http.guard.access_token = ReadAccessToken(token_file);
  if (!IsLoopback(bind) && http.guard.access_token.empty()) {
    throw std::invalid_argument("--bind " + bind +
                                " serves beyond this host, and the page can inject disturbances: give --token-file "
                                "FILE (a secret every request must carry), or tunnel the port (docs/twin_view.md)");
  }
  SetProcessSecurity(SecurityFor(Role::kViewer, security_dir));
  TwinViewOptions options;
  options.domain = domain;
  if (!config_path.empty()) options.model = sim::LoadArmModel(config_path);
  ServeTwinView(options, http);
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
