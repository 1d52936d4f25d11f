#include "services/twin_view/http_server.h"

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include <spdlog/spdlog.h>

#include "services/process.h"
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

}  // namespace

void ServeTwinView(const TwinViewOptions& options, const HttpOptions& http) {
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
  const auto period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / http.max_rate));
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

  if (!server.bind_to_port(http.bind, http.port)) {
    done = true;
    dds.join();
    throw std::runtime_error("cannot serve on " + http.bind + ":" + std::to_string(http.port) + " (in use, or no such address)");
  }
  const auto& security = ProcessSecurity();
  spdlog::info("serving http://{}:{}/ for DDS domain {} ({})", http.bind, http.port, options.domain,
               security ? "DDS Security on, files in '" + security->dir + "'" : std::string("DDS Security off"));
  std::thread stopper([&] {
    while (!StopRequested().load()) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    done = true;
    server.stop();
  });
  server.listen_after_bind();
  stopper.join();
  dds.join();
}

}  // namespace armtwin::services
