#pragma once

/// @file
/// Speaking to a running twin_view as its own page does: the loopback port
/// it serves on, the page's token, and a POST with the headers twin_view
/// asks of one (docs/security.md, "The HTTP side").

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include <httplib.h>

namespace armtwin::testing {

/// A TCP port free on the loopback now.
inline int FreePort() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t size = sizeof(address);
  ::bind(fd, reinterpret_cast<sockaddr*>(&address), size);
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&address), &size);
  ::close(fd);
  return ntohs(address.sin_port);
}

/// The token in the page twin_view serves on `port` (its
/// <meta name="armtwin-token">), waiting up to `timeout` for it to serve;
/// nothing if it never did.
inline std::optional<std::string> PageToken(int port, std::chrono::milliseconds timeout = std::chrono::seconds(30)) {
  httplib::Client client("127.0.0.1", port);
  const std::string mark = "name=\"armtwin-token\" content=\"";
  for (const auto deadline = std::chrono::steady_clock::now() + timeout; std::chrono::steady_clock::now() < deadline;
       std::this_thread::sleep_for(std::chrono::milliseconds(100))) {
    const auto res = client.Get("/");
    if (!res || res->status != 200) continue;
    const auto at = res->body.find(mark);
    if (at == std::string::npos) return std::nullopt;
    const auto start = at + mark.size();
    return res->body.substr(start, res->body.find('"', start) - start);
  }
  return std::nullopt;
}

/// The ids of the twins twin_view on `port` lists (its /api/twins), read
/// once; nothing when it did not answer 200.
inline std::optional<std::vector<std::string>> ListedTwins(int port) {
  httplib::Client client("127.0.0.1", port);
  client.set_read_timeout(std::chrono::seconds(5));
  const auto res = client.Get("/api/twins");
  if (!res || res->status != 200) return std::nullopt;
  const nlohmann::json listed = nlohmann::json::parse(res->body);
  std::vector<std::string> ids;
  for (const auto& twin : listed.at("twins")) ids.push_back(twin.at("id"));
  return ids;
}

/// POSTs `body` to `path` as twin_view's page on `port` does: JSON, its
/// origin, its token.
inline httplib::Result PostAsPage(int port, const std::string& token, const std::string& path,
                                  const std::string& body) {
  httplib::Client client("127.0.0.1", port);
  const std::string origin = "http://127.0.0.1:" + std::to_string(port);
  return client.Post(path.c_str(), {{"Origin", origin}, {"X-Armtwin-Token", token}}, body, "application/json");
}

}  // namespace armtwin::testing
