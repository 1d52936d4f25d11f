// What twin_view takes from a browser (docs/security.md, "The HTTP side"):
// the first byte picks the door, the rest is its input.
//   0  a POST /api/disturb body: JSON, then the twin's rules
//      (TwinView::ParseDisturb); refused only with std::invalid_argument
//      or nlohmann::json::exception, and what passes is a message the twin
//      would take;
//   1  a POST /api/cancel body (TwinView::ParseCancel);
//   2  a request's head, "METHOD PATH" then "Name: value" lines, through
//      the guard (Admit): never an exception, and a refusal's reason is
//      always valid UTF-8 (it goes into JSON);
//   3  an event stream's ?twin= value (sim::CheckId), and util::Printable's
//      promise on any bytes: valid UTF-8 with no control character, the
//      same when shown twice.

#include <cstdint>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "fuzz/fuzz_util.h"
#include "services/twin_view/http_guard.h"
#include "services/twin_view/twin_view.h"
#include "sim/id.h"
#include "util/text.h"

// Last: it includes <resolv.h>, whose macro _res would rewrite Eigen's
// parameters of that name in any header after it.
#include <httplib.h>

namespace {

using namespace armtwin;

void Body(const std::string& text, bool cancel) {
  static const sim::ArmModel model;
  try {
    const nlohmann::json body = nlohmann::json::parse(text);
    const msg::Disturbance d = cancel ? services::TwinView::ParseCancel(body)
                                      : services::TwinView::ParseDisturb(body, model);
    fuzz::Check(sim::IsValidId(d.twin_id().to_string()), "a parsed body names a valid twin");
    const std::string id = d.disturbance_id().to_string();
    fuzz::Check(sim::IsValidId(id) || (cancel && id == "*"), "a parsed body has a valid id");
  } catch (const nlohmann::json::exception&) {
  } catch (const std::invalid_argument& e) {
    // The refusal goes back as JSON: it must dump without throwing.
    fuzz::Check(!nlohmann::json{{"error", e.what()}}.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace)
                     .empty(),
                "a refusal dumps");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz: a body let an undocumented exception escape: %s\n", e.what());
    std::abort();
  }
}

void Head(const std::string& text) {
  static const services::HttpGuardOptions options = [] {
    services::HttpGuardOptions o;
    o.hosts = services::AllowedHosts("127.0.0.1", {"cell1.lan"});
    o.port = 8080;
    o.page_token = std::string(32, 'a');
    o.access_token = "0123456789abcdef";
    return o;
  }();
  httplib::Request req;
  std::size_t start = 0;
  bool first = true;
  while (start <= text.size()) {
    const std::size_t end = std::min(text.find('\n', start), text.size());
    const std::string line = text.substr(start, end - start);
    if (first) {
      const std::size_t space = line.find(' ');
      req.method = line.substr(0, space);
      req.path = space == std::string::npos ? "" : line.substr(space + 1);
      if (const std::size_t q = req.path.find("?token="); q != std::string::npos) {
        req.params.emplace("token", req.path.substr(q + 7));
      }
      first = false;
    } else if (const std::size_t colon = line.find(':'); colon != std::string::npos) {
      req.headers.emplace(line.substr(0, colon), line.substr(colon + 1 + (colon + 1 < line.size() && line[colon + 1] == ' ')));
    }
    start = end + 1;
  }
  const auto refusal = fuzz::Accepts<std::invalid_argument>("Admit", [&] {
    const std::optional<services::Refusal> r = services::Admit(options, req);
    if (r) {
      fuzz::Check(util::IsValidUtf8(r->error), "a refusal's reason is valid UTF-8");
      fuzz::Check(r->status >= 400 && r->status < 500, "a refusal is a 4xx");
    }
  });
  fuzz::Check(refusal, "Admit never throws");
}

void Text(const std::string& text) {
  fuzz::Accepts<std::invalid_argument>("CheckId", [&] { sim::CheckId(text, "twin"); });
  const std::string shown = util::Printable(text, 300);
  fuzz::Check(util::IsValidUtf8(shown), "Printable gives valid UTF-8");
  for (const char c : shown) fuzz::Check(static_cast<unsigned char>(c) >= 0x20 && c != 0x7f, "no control character");
  fuzz::Check(util::Printable(shown, 400) == shown, "shown twice, alike");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::string text(reinterpret_cast<const char*>(data) + 1, size - 1);
  switch (data[0] % 4) {
    case 0: Body(text, false); break;
    case 1: Body(text, true); break;
    case 2: Head(text); break;
    default: Text(text); break;
  }
  return 0;
}
