#include "services/twin_view/http_guard.h"

#include <arpa/inet.h>
#include <httplib.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/random.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "util/text.h"

namespace armtwin::services {
namespace {

using Clock = std::chrono::steady_clock;

std::string Lower(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(), [](unsigned char c) { return std::tolower(c); });
  return text;
}

std::string Trim(const std::string& text) {
  const auto first = text.find_first_not_of(" \t");
  if (first == std::string::npos) return "";
  return text.substr(first, text.find_last_not_of(" \t") - first + 1);
}

// A header's value as it can be quoted back in an error.
std::string Shown(const std::string& value) { return "'" + util::Printable(value, 100) + "'"; }

// The Host header's name (lower case, an IPv6 address without brackets
// kept with them) and port (-1: none given); nothing when it is malformed.
std::optional<std::pair<std::string, int>> SplitHost(const std::string& host) {
  std::string name = host, port;
  if (!host.empty() && host[0] == '[') {
    const auto close = host.find(']');
    if (close == std::string::npos) return std::nullopt;
    name = host.substr(0, close + 1);
    const std::string rest = host.substr(close + 1);
    if (!rest.empty()) {
      if (rest[0] != ':') return std::nullopt;
      port = rest.substr(1);
    }
  } else if (const auto colon = host.find(':'); colon != std::string::npos) {
    name = host.substr(0, colon);
    port = host.substr(colon + 1);
  }
  if (name.empty()) return std::nullopt;
  int number = -1;
  if (!port.empty()) {
    if (port.size() > 5 || !std::all_of(port.begin(), port.end(), [](unsigned char c) { return std::isdigit(c); })) {
      return std::nullopt;
    }
    number = std::stoi(port);
  }
  return std::make_pair(Lower(name), number);
}

// The access token the request carries, if any: a bearer token, the cookie,
// or ?token= (the page's first load).
std::vector<std::string> OfferedTokens(const httplib::Request& req) {
  std::vector<std::string> offered;
  const std::string authorization = req.get_header_value("Authorization");
  if (authorization.rfind("Bearer ", 0) == 0) offered.push_back(Trim(authorization.substr(7)));
  const std::string cookies = req.get_header_value("Cookie");
  for (std::size_t start = 0; start < cookies.size();) {
    const std::size_t end = std::min(cookies.find(';', start), cookies.size());
    const std::string pair = Trim(cookies.substr(start, end - start));
    if (pair.rfind("armtwin_token=", 0) == 0) offered.push_back(pair.substr(14));
    start = end + 1;
  }
  if (req.has_param("token")) offered.push_back(req.get_param_value("token"));
  return offered;
}

// poll() for `events` on `sock` for at most `timeout`: > 0 ready, 0 not in
// time, < 0 an error.
int Wait(socket_t sock, short events, std::chrono::milliseconds timeout) {
  pollfd fd{sock, events, 0};
  for (;;) {
    const int rc = ::poll(&fd, 1, static_cast<int>(std::max<long long>(0, timeout.count())));
    if (rc < 0 && errno == EINTR) continue;
    if (rc > 0 && (fd.revents & (POLLERR | POLLNVAL))) return -1;
    return rc;
  }
}

// A connection's stream for one request: reads must finish by `deadline`
// (the request's headers and body), writes each within `write_timeout`.
// Buffered like httplib's own stream: its line reader reads a byte at a time.
class DeadlineStream : public httplib::Stream {
 public:
  DeadlineStream(socket_t sock, Clock::time_point deadline, std::chrono::milliseconds write_timeout)
      : sock_(sock), deadline_(deadline), write_timeout_(write_timeout) {}

  bool is_readable() const override {
    if (offset_ < size_) return true;
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline_ - Clock::now());
    return left.count() > 0 && Wait(sock_, POLLIN, left) > 0;
  }
  bool is_writable() const override { return Wait(sock_, POLLOUT, write_timeout_) > 0 && Alive(); }

  ssize_t read(char* ptr, size_t size) override {
    if (offset_ < size_) return TakeBuffered(ptr, size);
    if (!is_readable()) return -1;
    ssize_t n = 0;
    do {
      n = ::recv(sock_, buffer_.data(), buffer_.size(), 0);
    } while (n < 0 && errno == EINTR);
    if (n <= 0) return n;
    offset_ = 0;
    size_ = static_cast<std::size_t>(n);
    return TakeBuffered(ptr, size);
  }
  ssize_t write(const char* ptr, size_t size) override {
    if (!is_writable()) return -1;
    ssize_t n = 0;
    do {
      n = ::send(sock_, ptr, size, MSG_NOSIGNAL);
    } while (n < 0 && errno == EINTR);
    return n;
  }
  void get_remote_ip_and_port(std::string& ip, int& port) const override { Address(true, ip, port); }
  void get_local_ip_and_port(std::string& ip, int& port) const override { Address(false, ip, port); }
  socket_t socket() const override { return sock_; }

 private:
  ssize_t TakeBuffered(char* ptr, size_t size) {
    const std::size_t n = std::min(size, size_ - offset_);
    std::memcpy(ptr, buffer_.data() + offset_, n);
    offset_ += n;
    return static_cast<ssize_t>(n);
  }
  // A peer that closed its end reads as readable with nothing to read.
  bool Alive() const {
    if (Wait(sock_, POLLIN, std::chrono::milliseconds(0)) <= 0) return true;
    char byte;
    return ::recv(sock_, &byte, 1, MSG_PEEK | MSG_DONTWAIT) > 0;
  }
  void Address(bool remote, std::string& ip, int& port) const {
    sockaddr_storage address{};
    socklen_t length = sizeof address;
    auto* any = reinterpret_cast<sockaddr*>(&address);
    if ((remote ? ::getpeername(sock_, any, &length) : ::getsockname(sock_, any, &length)) != 0) return;
    char text[INET6_ADDRSTRLEN] = {};
    if (address.ss_family == AF_INET) {
      const auto* v4 = reinterpret_cast<const sockaddr_in*>(&address);
      ::inet_ntop(AF_INET, &v4->sin_addr, text, sizeof text);
      port = ntohs(v4->sin_port);
    } else if (address.ss_family == AF_INET6) {
      const auto* v6 = reinterpret_cast<const sockaddr_in6*>(&address);
      ::inet_ntop(AF_INET6, &v6->sin6_addr, text, sizeof text);
      port = ntohs(v6->sin6_port);
    }
    ip = text;
  }

  socket_t sock_;
  Clock::time_point deadline_;
  std::chrono::milliseconds write_timeout_;
  std::array<char, 4096> buffer_{};
  std::size_t offset_ = 0, size_ = 0;
};

void CloseSocket(socket_t sock) {
  ::shutdown(sock, SHUT_RDWR);
  ::close(sock);
}

}  // namespace

bool IsLoopback(const std::string& bind) {
  const std::string name = Lower(bind);
  if (name == "localhost" || name == "::1" || name == "[::1]") return true;
  in_addr v4{};
  return ::inet_pton(AF_INET, name.c_str(), &v4) == 1 && (ntohl(v4.s_addr) >> 24) == 127;
}

std::vector<std::string> AllowedHosts(const std::string& bind, const std::vector<std::string>& extra) {
  std::vector<std::string> hosts = {"localhost", "127.0.0.1", "[::1]"};
  const std::string name = Lower(bind);
  if (name != "0.0.0.0" && name != "::" && name != "[::]" && !name.empty()) {
    hosts.push_back(name.find(':') != std::string::npos && name[0] != '[' ? "[" + name + "]" : name);
  }
  for (const std::string& host : extra) hosts.push_back(Lower(host));
  return hosts;
}

std::optional<Refusal> Admit(const HttpGuardOptions& options, const httplib::Request& req) {
  if (req.method != "GET" && req.method != "HEAD" && req.method != "POST") {
    return Refusal{405, "method " + Shown(req.method) + " not served (GET and POST only)"};
  }
  const std::string host = req.get_header_value("Host");
  const auto split = SplitHost(host);
  const bool port_ok = split && (split->second == options.port || (split->second < 0 && options.port == 80));
  if (!split || !port_ok ||
      std::find(options.hosts.begin(), options.hosts.end(), split->first) == options.hosts.end()) {
    return Refusal{403, "Host " + Shown(host) + " is not an address this twin_view serves as (port " +
                            std::to_string(options.port) + "; another name needs --allow-host NAME)"};
  }
  if (!options.access_token.empty()) {
    const std::vector<std::string> offered = OfferedTokens(req);
    if (std::none_of(offered.begin(), offered.end(),
                     [&](const std::string& t) { return SameToken(t, options.access_token); })) {
      return Refusal{401,
                     "this twin_view asks for its access token: open /?token=TOKEN once, or send "
                     "'Authorization: Bearer TOKEN' (the token is in the file given to --token-file)"};
    }
  }
  if (req.method == "POST") {
    const std::string type = req.get_header_value("Content-Type");
    if (Lower(Trim(type.substr(0, type.find(';')))) != "application/json") {
      return Refusal{415, "Content-Type " + Shown(type) + ": a POST must be application/json"};
    }
    const std::string origin = req.get_header_value("Origin");
    if (Lower(origin) != "http://" + Lower(host)) {
      return Refusal{403, "Origin " + Shown(origin) + " is not this page's (http://" + util::Printable(host, 100) +
                              "): only twin_view's own page may send"};
    }
    if (!SameToken(req.get_header_value("X-Armtwin-Token"), options.page_token)) {
      return Refusal{403, "X-Armtwin-Token: missing or not this page's token (reload the page)"};
    }
  }
  return std::nullopt;
}

std::string AccessCookie(const std::string& token) {
  return "armtwin_token=" + token + "; Path=/; HttpOnly; SameSite=Strict";
}

void AddSecurityHeaders(httplib::Response& res) {
  // The page's own scripts (app.js and three.js, served here) and nothing
  // else; inline style attributes only; no framing, no form target, no
  // connection but to twin_view itself.
  res.set_header("Content-Security-Policy",
                 "default-src 'none'; script-src 'self'; style-src 'self' 'unsafe-inline'; img-src 'self' data:; "
                 "connect-src 'self'; frame-ancestors 'none'; base-uri 'none'; form-action 'none'");
  res.set_header("X-Content-Type-Options", "nosniff");
  res.set_header("X-Frame-Options", "DENY");
  res.set_header("Referrer-Policy", "no-referrer");
  res.set_header("Cross-Origin-Resource-Policy", "same-origin");
  res.set_header("Cross-Origin-Opener-Policy", "same-origin");
}

std::string RandomToken() {
  unsigned char bytes[16] = {};
  if (::getrandom(bytes, sizeof bytes, 0) != static_cast<ssize_t>(sizeof bytes)) {
    throw std::runtime_error(std::string("cannot draw a token: ") + std::strerror(errno));
  }
  std::string token;
  constexpr char kHex[] = "0123456789abcdef";
  for (unsigned char b : bytes) {
    token += kHex[b >> 4];
    token += kHex[b & 15];
  }
  return token;
}

bool SameToken(const std::string& a, const std::string& b) {
  if (a.empty() || a.size() != b.size()) return false;
  unsigned char difference = 0;
  for (std::size_t i = 0; i < a.size(); ++i) difference |= static_cast<unsigned char>(a[i] ^ b[i]);
  return difference == 0;
}

namespace {

// http_guard.h's GuardedServer.
class Guarded : public httplib::Server {
 public:
  explicit Guarded(const HttpGuardOptions& options) : options_(options) {
    const auto threads = static_cast<std::size_t>(options.max_connections) + 8;
    new_task_queue = [threads] { return new httplib::ThreadPool(threads); };
    set_keep_alive_timeout(static_cast<time_t>(options.idle_timeout.count()));
    // SO_REUSEADDR only: httplib's default adds SO_REUSEPORT, with which a
    // second twin_view binds the same port and the kernel splits the requests.
    set_socket_options([](socket_t sock) {
      int yes = 1;
      ::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
    });
  }

 private:
  bool process_and_close_socket(socket_t sock) override;

  HttpGuardOptions options_;
  std::atomic<int> connections_{0};
};

bool Guarded::process_and_close_socket(socket_t sock) {
  if (connections_.fetch_add(1) >= options_.max_connections) {
    connections_.fetch_sub(1);
    static const std::string kBusy = [] {
      const std::string body = R"({"error":"twin_view is serving its most connections: try again"})";
      return "HTTP/1.1 503 Service Unavailable\r\nContent-Type: application/json\r\nConnection: close\r\n"
             "Content-Length: " +
             std::to_string(body.size()) + "\r\n\r\n" + body;
    }();
    ::send(sock, kBusy.data(), kBusy.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
    CloseSocket(sock);
    return false;
  }
  // httplib's keep-alive loop, with a deadline on each request's arrival.
  bool ok = false;
  for (std::size_t left = 5; left > 0 && svr_sock_ != INVALID_SOCKET; --left) {
    if (Wait(sock, POLLIN, options_.idle_timeout) <= 0) break;
    DeadlineStream stream(sock, Clock::now() + options_.request_timeout, std::chrono::seconds(5));
    bool closed = false;
    ok = process_request(stream, left == 1, closed, nullptr);
    if (!ok || closed) break;
  }
  CloseSocket(sock);
  connections_.fetch_sub(1);
  return ok;
}

}  // namespace

std::unique_ptr<httplib::Server> GuardedServer(const HttpGuardOptions& options) {
  return std::make_unique<Guarded>(options);
}

}  // namespace armtwin::services
