#pragma once

/// @file
/// twin_view's HTTP side (docs/twin_view.md): the page and its scripts
/// (three.js from Debian's libjs-three), the twins' list, a server-sent
/// events stream of one twin (its states at most `max_rate` a second, the
/// latest only: frames are dropped, never queued; its disturbances, path
/// and training curves), and the form's disturbances with the twin's
/// verdict, over one TwinView whose DDS loop it runs beside.

#include <string>
#include <vector>

#include "services/twin_view/http_guard.h"
#include "services/twin_view/twin_view.h"

namespace armtwin::services {

/// Where and how fast the page is served.
struct HttpOptions {
  std::string bind = "127.0.0.1";
  int port = 8080;
  /// States a second sent to each page, at most.
  double max_rate = 100.0;
  /// Host names the page may be reached by besides the loopback names and
  /// the bind address (--allow-host).
  std::vector<std::string> allowed_hosts;
  /// The limits and the access token (http_guard.h); its hosts, port and
  /// page token are filled from the above when serving.
  HttpGuardOptions guard;
};

/// Joins `options.domain` (TwinView), serves the page on `http` until a
/// stop signal (InstallStopSignals is called), then closes both.
/// @throws std::runtime_error when the port cannot be bound or a page's
///   file is missing.
void ServeTwinView(const TwinViewOptions& options, const HttpOptions& http);

}  // namespace armtwin::services
