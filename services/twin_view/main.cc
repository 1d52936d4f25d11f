// twin_view: every twin of a DDS domain, live, in a browser (docs/twin_view.md).
//   twin_view [--domain N] [--port 8080] [--bind 127.0.0.1] [--security DIR] [--config FILE]
// Serves one page and its scripts (three.js from Debian's libjs-three), the
// twins' list, a server-sent-events stream of one twin's states (at most
// --max-rate a second, the latest only: frames are dropped, never queued),
// its disturbances and training curves, and takes the page's disturbances.
// Exit codes: 0 stopped by a signal; 1 an error (the message says which).

#include <atomic>
#include <chrono>
#include <exception>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include "services/process.h"
#include "services/twin_view/twin_view.h"
#include "sim/id.h"
#include "util/file.h"

// Last: it includes <resolv.h>, whose macro _res would rewrite Eigen's
// parameters of that name in any header after it.
#include <httplib.h>

namespace armtwin::services {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

// Where three.js is (Debian's libjs-three).
constexpr char kThreeDir[] = "/usr/share/javascript/three";

// The page's own files: next to the executables (build/share/armtwin/
// twin_view), else the source tree's.
std::string WebDir() {
  if (const std::optional<std::string> bin = util::ExecutableDir()) {
    const auto next_to_binaries = std::filesystem::path(*bin).parent_path() / "share/armtwin/twin_view";
    if (std::filesystem::exists(next_to_binaries / "index.html")) return next_to_binaries.string();
  }
  return ARMTWIN_TWIN_VIEW_SOURCE_DIR;
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read '" + path + "'");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string Event(const char* name, const json& data) {
  return std::string("event: ") + name + "\ndata: " + data.dump() + "\n\n";
}

void Reply(httplib::Response& res, int status, const json& body) {
  res.status = status;
  res.set_content(body.dump(), "application/json");
}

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
  const std::string web = WebDir();
  const std::string index = ReadFile(web + "/index.html"), script = ReadFile(web + "/app.js");
  std::string three, orbit;
  try {
    three = ReadFile(std::string(kThreeDir) + "/three.min.js");
    orbit = ReadFile(std::string(kThreeDir) + "/examples/js/controls/OrbitControls.js");
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(std::string(e.what()) + ": three.js is Debian's libjs-three (scripts/install-deps.sh)");
  }
  InstallStopSignals();
  TwinView view(options);
  std::atomic<bool> done{false};
  std::thread dds([&] { view.Run(done); });

  httplib::Server server;
  // Each open page holds one thread for its event stream.
  server.new_task_queue = [] { return new httplib::ThreadPool(32); };
  const auto serve = [&](const char* path, const std::string& body, const char* type) {
    server.Get(path, [&body, type](const httplib::Request&, httplib::Response& res) {
      res.set_header("Cache-Control", "no-cache");
      res.set_content(body, type);
    });
  };
  serve("/", index, "text/html; charset=utf-8");
  serve("/index.html", index, "text/html; charset=utf-8");
  serve("/app.js", script, "text/javascript");
  serve("/three.min.js", three, "text/javascript");
  serve("/OrbitControls.js", orbit, "text/javascript");
  server.Get("/api/twins", [&](const httplib::Request&, httplib::Response& res) { Reply(res, 200, view.Twins()); });
  const auto period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / max_rate));
  server.Get("/api/events", [&](const httplib::Request& req, httplib::Response& res) {
    const std::string twin = req.get_param_value("twin");
    try {
      sim::CheckId(twin, "twin");
    } catch (const std::invalid_argument& e) {
      Reply(res, 400, {{"error", e.what()}});
      return;
    }
    res.set_header("Cache-Control", "no-cache");
    // Called again and again while the page listens: sends the latest
    // state when there is a new one (at most every `period`), the list and
    // the disturbances every 0.5 s, the metrics every second.
    auto next = Clock::now();
    auto slow = Clock::now() - std::chrono::seconds(1), slower = slow;
    std::uint64_t seq = 0, reference_seq = 0;
    res.set_chunked_content_provider(
        "text/event-stream",
        [&, twin, next, slow, slower, seq, reference_seq](std::size_t, httplib::DataSink& sink) mutable {
          std::this_thread::sleep_until(next);
          next = std::max(next + period, Clock::now());
          if (done.load()) {
            sink.done();
            return false;
          }
          std::string out;
          if (const auto path = view.ReferenceAfter(twin, &reference_seq)) out += Event("reference", *path);
          if (const auto state = view.StateAfter(twin, &seq)) out += Event("state", *state);
          const auto now = Clock::now();
          if (now - slow >= std::chrono::milliseconds(500)) {
            out += Event("twins", view.Twins()) + Event("disturbances", view.Disturbances(twin));
            slow = now;
          }
          if (now - slower >= std::chrono::seconds(1)) {
            out += Event("metrics", view.Metrics(twin));
            slower = now;
          }
          return out.empty() || sink.write(out.data(), out.size());
        });
  });
  // The twin's verdict, as the page shows it: 200 taken (or 202 sent to a
  // twin not heard from yet), 422 the twin's reason for refusing, 504 no
  // answer (within 5 s); 400 for what the twin's rules refuse before
  // anything is sent.
  const auto post = [&](const char* path, auto act) {
    server.Post(path, [&view, act](const httplib::Request& req, httplib::Response& res) {
      try {
        const TwinView::Sent sent = act(view, json::parse(req.body));
        if (!sent.verdict) {
          Reply(res, 202, {{"ok", true}, {"id", sent.id}, {"verdict", "sent"}});
          return;
        }
        switch (sent.verdict->outcome) {
          case DisturbanceVerdict::Outcome::kAccepted:
            Reply(res, 200, {{"ok", true}, {"id", sent.id}, {"verdict", "accepted"},
                             {"active", sent.verdict->status->active_disturbances()}});
            return;
          case DisturbanceVerdict::Outcome::kRejected:
            Reply(res, 422, {{"error", "the twin rejected '" + sent.id + "': " + sent.verdict->reason}});
            return;
          case DisturbanceVerdict::Outcome::kNoAnswer:
            Reply(res, 504, {{"error", sent.verdict->reason}});
            return;
        }
      } catch (const json::exception& e) {
        Reply(res, 400, {{"error", std::string("not JSON: ") + e.what()}});
      } catch (const std::invalid_argument& e) {
        Reply(res, 400, {{"error", e.what()}});
      } catch (const std::exception& e) {
        Reply(res, 500, {{"error", e.what()}});
      }
    });
  };
  post("/api/disturb", [](TwinView& v, const json& body) { return v.Disturb(body, std::chrono::seconds(5)); });
  post("/api/cancel", [](TwinView& v, const json& body) { return v.Cancel(body, std::chrono::seconds(5)); });

  if (!server.bind_to_port(bind, port)) {
    done = true;
    dds.join();
    throw std::runtime_error("cannot serve on " + bind + ":" + std::to_string(port) + " (in use, or no such address)");
  }
  const auto& security = ProcessSecurity();
  spdlog::info("serving http://{}:{}/ for DDS domain {} ({})", bind, port, domain,
               security ? "DDS Security on, files in '" + security->dir + "'" : std::string("DDS Security off"));
  std::thread stopper([&] {
    while (!StopRequested().load()) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    done = true;
    server.stop();
  });
  server.listen_after_bind();
  stopper.join();
  dds.join();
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
