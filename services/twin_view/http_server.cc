#include "services/twin_view/http_server.h"

#include <atomic>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include <spdlog/spdlog.h>

#include "services/process.h"
#include "services/twin_view/http_guard.h"
#include "sim/id.h"
#include "util/file.h"
#include "util/text.h"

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

// JSON as sent: any string that is not valid UTF-8 (every id is checked
// where it enters, but a text field of a foreign sample may be anything)
// gets U+FFFD in its place rather than an exception mid-stream.
std::string Dump(const json& value) { return value.dump(-1, ' ', false, json::error_handler_t::replace); }

std::string Event(const char* name, const json& data) {
  return std::string("event: ") + name + "\ndata: " + Dump(data) + "\n\n";
}

void Reply(httplib::Response& res, int status, const json& body) {
  res.status = status;
  res.set_content(Dump(body), "application/json");
}

// Where the page's token goes in index.html (a <meta> its script reads).
constexpr char kTokenMark[] = "%ARMTWIN_PAGE_TOKEN%";

std::string WithToken(std::string page, const std::string& token) {
  const std::size_t at = page.find(kTokenMark);
  if (at == std::string::npos) throw std::runtime_error("index.html has no " + std::string(kTokenMark));
  return page.replace(at, std::strlen(kTokenMark), token);
}

}  // namespace

void ServeTwinView(const TwinViewOptions& options, const HttpOptions& http) {
  const std::string web = WebDir();
  HttpGuardOptions guard = http.guard;
  guard.hosts = AllowedHosts(http.bind, http.allowed_hosts);
  guard.port = http.port;
  guard.page_token = RandomToken();
  const std::string index = WithToken(ReadFile(web + "/index.html"), guard.page_token);
  const std::string script = ReadFile(web + "/app.js");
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

  // Each open page holds one thread for its event stream: their number is
  // capped, and so are the connections (http_guard.h).
  const std::unique_ptr<httplib::Server> guarded = GuardedServer(guard);
  httplib::Server& server = *guarded;
  server.set_payload_max_length(guard.max_body_bytes);
  server.set_pre_routing_handler([&guard](const httplib::Request& req, httplib::Response& res) {
    if (const std::optional<Refusal> refusal = Admit(guard, req)) {
      spdlog::warn("refused {} {}: {}", util::Printable(req.method, 16), util::Printable(req.path, 100),
                   refusal->error);
      Reply(res, refusal->status, {{"error", refusal->error}});
      return httplib::Server::HandlerResponse::Handled;
    }
    return httplib::Server::HandlerResponse::Unhandled;
  });
  server.set_post_routing_handler([](const httplib::Request&, httplib::Response& res) { AddSecurityHeaders(res); });
  // httplib's own refusals (413 for a body too large, 404, 400 for a
  // malformed request) in the same JSON as twin_view's.
  const httplib::Server::HandlerWithResponse on_error = [max_body = guard.max_body_bytes](const httplib::Request&,
                                                                                          httplib::Response& res) {
    if (!res.body.empty()) return httplib::Server::HandlerResponse::Unhandled;
    const std::string reason = res.status == 413   ? "request body beyond " + std::to_string(max_body) + " bytes"
                               : res.status == 404 ? "no such page"
                               : res.status == 414 ? "request line too long"
                                                   : "malformed request";
    Reply(res, res.status, {{"error", reason}});
    return httplib::Server::HandlerResponse::Handled;
  };
  server.set_error_handler(on_error);
  // An exception a handler let through: logged here, never on the wire.
  server.set_exception_handler([](const httplib::Request& req, httplib::Response& res, std::exception_ptr error) {
    std::string what = "unknown exception";
    try {
      std::rethrow_exception(error);
    } catch (const std::exception& e) {
      what = e.what();
    } catch (...) {
    }
    spdlog::error("{} {}: {}", util::Printable(req.method, 16), util::Printable(req.path, 100), what);
    Reply(res, 500, {{"error", "internal error (twin_view's log says which)"}});
  });
  const auto serve = [&](const char* path, const std::string& body, const char* type) {
    server.Get(path, [&body, type, &guard](const httplib::Request& req, httplib::Response& res) {
      // The page loaded with its access token: the token goes in a cookie
      // and out of the address bar (and the history).
      if (!guard.access_token.empty() && req.has_param("token")) {
        res.set_header("Set-Cookie", AccessCookie(guard.access_token));
        res.set_redirect(req.path, 303);
        return;
      }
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
  std::atomic<int> streams{0};
  server.Get("/api/events", [&](const httplib::Request& req, httplib::Response& res) {
    const std::string twin = req.get_param_value("twin");
    try {
      sim::CheckId(twin, "twin");
    } catch (const std::invalid_argument& e) {
      Reply(res, 400, {{"error", e.what()}});
      return;
    }
    if (streams.fetch_add(1) >= guard.max_streams) {
      streams.fetch_sub(1);
      Reply(res, 503, {{"error", "twin_view sends " + std::to_string(guard.max_streams) +
                                     " event streams at most: close a page and try again"}});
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
          // httplib calls this outside its handlers' try: nothing may escape.
          try {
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
          } catch (const std::exception& e) {
            spdlog::error("event stream of '{}' ended: {}", twin, e.what());
            return false;
          }
        },
        [&streams](bool) { streams.fetch_sub(1); });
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
      } catch (const json::parse_error& e) {
        Reply(res, 400, {{"error", std::string("not JSON: ") + e.what()}});
      } catch (const std::invalid_argument& e) {
        Reply(res, 400, {{"error", e.what()}});
      } catch (const std::exception& e) {
        spdlog::error("{}: {}", req.path, e.what());
        Reply(res, 500, {{"error", "internal error (twin_view's log says which)"}});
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
  spdlog::info("serving http://{}:{}/ for DDS domain {} ({}; {})", http.bind, http.port, options.domain,
               security ? "DDS Security on, files in '" + security->dir + "'" : std::string("DDS Security off"),
               guard.access_token.empty() ? "no access token" : "every request needs the access token");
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
