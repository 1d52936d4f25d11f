#pragma once

/// @file
/// What twin_view lets in over HTTP (docs/security.md, "The HTTP side"):
/// which requests it answers, with which headers, and how many connections
/// and streams it holds at once. The page can inject disturbances, so every
/// request must come from twin_view's own page and address:
///   - the Host header names an address twin_view serves as (its bind
///     address, localhost, 127.0.0.1, [::1], or a name given with
///     --allow-host) and its port: a DNS-rebound name is refused;
///   - with an access token (--token-file, required beyond the loopback
///     address), every request carries it: a cookie the page's first load
///     sets from ?token=, or `Authorization: Bearer`;
///   - a POST has Content-Type application/json, an Origin equal to
///     http://<its Host>, and the page's token in X-Armtwin-Token: a form or
///     a script on another site can send none of these without a CORS
///     preflight, which twin_view never answers;
///   - bodies beyond 16 kB get 413, event streams beyond 16 get 503, and a
///     request must arrive whole within a few seconds (a slow sender is cut
///     off, never holds a thread for good);
///   - every response says nosniff, no framing, and the page's CSP; an error
///     says what was refused and never carries an exception's text.

#include <chrono>
#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <vector>

// Declared only: httplib.h includes <resolv.h>, whose macro _res rewrites
// Eigen's parameters of that name in any header after it.
namespace httplib {
struct Request;
struct Response;
class Server;
}  // namespace httplib

namespace armtwin::services {

struct HttpGuardOptions {
  /// Names the Host header may carry besides the built-in loopback names
  /// and the bind address (--allow-host), lower case, without a port.
  std::vector<std::string> hosts;
  /// The port twin_view serves on: the Host header's port must be it.
  int port = 8080;
  /// The page's token (RandomToken() per process): every POST carries it.
  std::string page_token;
  /// The access token (--token-file); empty: none asked for.
  std::string access_token;
  std::size_t max_body_bytes = 16 * 1024;
  int max_streams = 16;
  /// Connections served at once; beyond, an immediate 503.
  int max_connections = 48;
  /// A request's headers and body must all arrive within this.
  std::chrono::milliseconds request_timeout{5000};
  /// An idle kept-alive connection is closed after this.
  std::chrono::seconds idle_timeout{2};
};

/// A refusal: the HTTP status and what the body's "error" says.
struct Refusal {
  int status = 400;
  std::string error;
};

/// The hosts twin_view answers to when bound to `bind`: the loopback
/// names, `bind` itself unless it is a wildcard (0.0.0.0, ::), and `extra`.
std::vector<std::string> AllowedHosts(const std::string& bind, const std::vector<std::string>& extra);

/// Whether `bind` serves the loopback interface only (127.0.0.0/8, ::1,
/// localhost).
bool IsLoopback(const std::string& bind);

/// Whether the request may be answered, and if not why (a 403, 401, 405 or
/// 415 with the reason). Reads the headers only: the body is not read yet.
std::optional<Refusal> Admit(const HttpGuardOptions& options, const httplib::Request& req);

/// The access token's cookie for a page loaded with ?token= (Set-Cookie).
std::string AccessCookie(const std::string& token);

/// Adds the headers every response carries: the page's CSP (its own
/// scripts only, no framing), nosniff, no referrer.
void AddSecurityHeaders(httplib::Response& res);

/// 32 hex digits from the kernel's random source.
std::string RandomToken();

/// Compares without stopping at the first difference (a token's time to
/// refuse says nothing of how much of it was right).
bool SameToken(const std::string& a, const std::string& b);

/// An httplib server whose connections are counted and timed: at most
/// options.max_connections served at once (beyond: 503 at once, the
/// connection closed), each request whole within options.request_timeout,
/// an idle connection closed after options.idle_timeout, and its port its
/// own (no SO_REUSEPORT: a second server on it fails to bind). Its task
/// queue has more threads than max_connections, so that a refusal never
/// waits behind the connections it refuses.
std::unique_ptr<httplib::Server> GuardedServer(const HttpGuardOptions& options);

}  // namespace armtwin::services
