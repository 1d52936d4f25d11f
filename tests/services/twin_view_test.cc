// twin_view against what a hostile page, network or DDS writer sends
// (docs/security.md, "The HTTP side"): a real twin_service and twin_view
// over DDS, spoken to over real sockets.

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "process.h"
#include "services/protocol/participant.h"
#include "services/protocol/topics.h"
#include "services/protocol/twin_client.h"
#include "test_util.h"

// Last: it includes <resolv.h>, whose macro _res would rewrite Eigen's
// parameters of that name in any header after it.
#include <httplib.h>

#include "twin_view_page.h"

namespace armtwin::testing {
namespace {

using namespace std::chrono_literals;
using services::DisturbanceWriter;
using services::Participant;

constexpr char kDisturb[] =
    R"({"twin":"arm0","id":"poke","kind":"joint_torque","values":[0.1,0,0],"now":false,"start_step":0,)"
    R"("end_step":-1})";

// A raw connection to the loopback port: for what no well-behaved client
// sends (slow headers, held streams).
class RawConnection {
 public:
  explicit RawConnection(int port) : fd_(::socket(AF_INET, SOCK_STREAM, 0)) {
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    address.sin_port = htons(static_cast<std::uint16_t>(port));
    connected_ = ::connect(fd_, reinterpret_cast<sockaddr*>(&address), sizeof address) == 0;
    timeval timeout{3, 0};
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
  }
  ~RawConnection() { ::close(fd_); }
  RawConnection(const RawConnection&) = delete;
  RawConnection& operator=(const RawConnection&) = delete;

  bool connected() const { return connected_; }
  void Send(const std::string& text) { ::send(fd_, text.data(), text.size(), MSG_NOSIGNAL); }
  // The first line of the answer ("" if none within 3 s).
  std::string StatusLine() {
    std::string got;
    char c;
    while (::recv(fd_, &c, 1, 0) == 1 && c != '\r') got += c;
    return got;
  }

 private:
  int fd_;
  bool connected_ = false;
};

std::string Header(const httplib::Result& res, const char* name) {
  return res && res->has_header(name) ? res->get_header_value(name) : "";
}

// Waits up to 30 s for twin_view to list arm0 (its status heard).
bool ListsArm0(int port) {
  for (int i = 0; i < 300; ++i, std::this_thread::sleep_for(100ms)) {
    if (ListedTwins(port) == std::optional(std::vector<std::string>{"arm0"})) return true;
  }
  return false;
}

// The demonstrations of a page on another site (CSRF), a rebound DNS name,
// oversized and wrongly typed bodies: each refused, with a reason, and the
// page's own request still taken.
TEST(TwinViewTest, OnlyItsOwnPageMayPoke) {
  const std::string dir = TestDir();
  Process twin("twin_service", {"--domain", "146"}, dir + "/twin.log");
  const int port = FreePort();
  Process view("twin_view", {"--domain", "146", "--port", std::to_string(port)}, dir + "/view.log");
  const std::optional<std::string> token = PageToken(port);
  ASSERT_TRUE(token.has_value()) << view.log();
  EXPECT_EQ(token->size(), 32u);
  ASSERT_TRUE(ListsArm0(port)) << view.log();
  httplib::Client client("127.0.0.1", port);
  const std::string origin = "http://127.0.0.1:" + std::to_string(port);

  // An HTML form on another site: text/plain, a foreign Origin, no token.
  auto res = client.Post("/api/disturb", {{"Origin", "http://evil.example"}}, kDisturb, "text/plain");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 415) << res->body;
  EXPECT_TRUE(Contains(res->body, "application/json")) << res->body;
  // A script on another site that sets the type (it would need a preflight).
  res = client.Post("/api/disturb", {{"Origin", "http://evil.example"}, {"X-Armtwin-Token", *token}}, kDisturb,
                    "application/json");
  EXPECT_EQ(res->status, 403) << res->body;
  EXPECT_TRUE(Contains(res->body, "Origin 'http://evil.example'")) << res->body;
  // No Origin, or no token, or a wrong one.
  res = client.Post("/api/disturb", {{"X-Armtwin-Token", *token}}, kDisturb, "application/json");
  EXPECT_EQ(res->status, 403) << res->body;
  res = client.Post("/api/disturb", {{"Origin", origin}}, kDisturb, "application/json");
  EXPECT_EQ(res->status, 403) << res->body;
  EXPECT_TRUE(Contains(res->body, "X-Armtwin-Token")) << res->body;
  res = client.Post("/api/disturb", {{"Origin", origin}, {"X-Armtwin-Token", std::string(32, '0')}}, kDisturb,
                    "application/json");
  EXPECT_EQ(res->status, 403) << res->body;
  // A DNS-rebound name reaching the loopback address: nothing is served,
  // not even a read.
  res = client.Get("/api/twins", {{"Host", "evil.example:" + std::to_string(port)}});
  EXPECT_EQ(res->status, 403) << res->body;
  EXPECT_TRUE(Contains(res->body, "Host 'evil.example")) << res->body;
  res = client.Get("/api/twins", {{"Host", "127.0.0.1:1"}});
  EXPECT_EQ(res->status, 403) << res->body;
  // A body beyond 16 kB: 413, and nothing of it kept.
  res = PostAsPage(port, *token, "/api/disturb", std::string(300000, 'a'));
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 413) << res->body;
  EXPECT_TRUE(Contains(res->body, "16384")) << res->body;
  // A method not served.
  res = client.Delete("/api/disturb");
  EXPECT_EQ(res->status, 405) << res->body;
  // None of the refusals reached the twin: it holds nothing yet. Then the
  // page's own request is taken.
  const std::string twin_log = twin.log();
  EXPECT_FALSE(Contains(twin_log, "disturbance 'poke'")) << twin_log;
  res = PostAsPage(port, *token, "/api/disturb", kDisturb);
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200) << res->body;

  // Every answer carries the page's policy and no exception's text.
  res = client.Get("/");
  ASSERT_TRUE(res);
  EXPECT_TRUE(Contains(Header(res, "Content-Security-Policy"), "frame-ancestors 'none'"));
  EXPECT_TRUE(Contains(Header(res, "Content-Security-Policy"), "script-src 'self'"));
  EXPECT_EQ(Header(res, "X-Content-Type-Options"), "nosniff");
  EXPECT_EQ(Header(res, "X-Frame-Options"), "DENY");
  res = PostAsPage(port, *token, "/api/disturb", "{not json");
  EXPECT_EQ(res->status, 400) << res->body;
  EXPECT_EQ(Header(res, "EXCEPTION_WHAT"), "");
  EXPECT_EQ(Header(res, "X-Content-Type-Options"), "nosniff");
}

// Held event streams and slow senders: capped and timed out, and the list
// still answers; a second twin_view cannot take the port.
TEST(TwinViewTest, HeldConnectionsLockNobodyOut) {
  const std::string dir = TestDir();
  Process twin("twin_service", {"--domain", "147"}, dir + "/twin.log");
  const int port = FreePort();
  Process view("twin_view", {"--domain", "147", "--port", std::to_string(port)}, dir + "/view.log");
  ASSERT_TRUE(PageToken(port).has_value()) << view.log();
  const std::string host = "Host: 127.0.0.1:" + std::to_string(port) + "\r\n";

  // 20 pages that never close their stream: 16 are served, 4 refused.
  std::vector<std::unique_ptr<RawConnection>> streams;
  int served = 0, refused = 0;
  for (int i = 0; i < 20; ++i) {
    streams.push_back(std::make_unique<RawConnection>(port));
    ASSERT_TRUE(streams.back()->connected());
    streams.back()->Send("GET /api/events?twin=arm0 HTTP/1.1\r\n" + host + "\r\n");
    const std::string status = streams.back()->StatusLine();
    served += Contains(status, " 200");
    refused += Contains(status, " 503");
  }
  EXPECT_EQ(served, 16);
  EXPECT_EQ(refused, 4);
  EXPECT_TRUE(ListedTwins(port).has_value()) << "the list did not answer beside 16 streams";
  streams.clear();

  // A slowloris: 40 connections sending their headers a line at a time
  // leave the list answering (they are under the cap) ...
  std::vector<std::unique_ptr<RawConnection>> slow;
  for (int i = 0; i < 40; ++i) {
    slow.push_back(std::make_unique<RawConnection>(port));
    slow.back()->Send("GET /api/twins HTTP/1.1\r\n");
  }
  std::this_thread::sleep_for(500ms);
  EXPECT_TRUE(ListedTwins(port).has_value()) << "40 slow senders locked the list out";
  // ... and beyond the cap every one of them is cut off within the request
  // deadline (5 s), so the list answers again.
  for (int i = 0; i < 40; ++i) {
    slow.push_back(std::make_unique<RawConnection>(port));
    slow.back()->Send("GET /api/twins HTTP/1.1\r\n");
  }
  const auto deadline = std::chrono::steady_clock::now() + 8s;
  bool answered = false;
  while (!answered && std::chrono::steady_clock::now() < deadline) {
    for (auto& connection : slow) connection->Send("X-Slow: 1\r\n");
    std::this_thread::sleep_for(250ms);
    answered = ListedTwins(port).has_value();
  }
  EXPECT_TRUE(answered) << "slow senders held twin_view beyond the request deadline";

  // The port is this twin_view's: a second one on it exits with a reason.
  std::string out;
  EXPECT_EQ(RunTool("twin_view", {"--domain", "148", "--port", std::to_string(port)}, dir + "/second.log", &out), 1)
      << out;
  EXPECT_TRUE(Contains(out, "cannot serve on 127.0.0.1:" + std::to_string(port))) << out;
  EXPECT_TRUE(view.running()) << view.log();
}

// Beyond the loopback address an access token is required, and then every
// request carries it.
TEST(TwinViewTest, BeyondTheLoopbackEveryRequestNeedsTheToken) {
  const std::string dir = TestDir();
  std::string out;
  EXPECT_EQ(RunTool("twin_view", {"--domain", "148", "--bind", "0.0.0.0", "--port", "1"}, dir + "/open.log", &out), 1)
      << out;
  EXPECT_TRUE(Contains(out, "--token-file")) << out;
  std::ofstream(dir + "/short") << "abc\n";
  EXPECT_EQ(RunTool("twin_view", {"--domain", "148", "--token-file", dir + "/short"}, dir + "/short.log", &out), 1)
      << out;
  EXPECT_TRUE(Contains(out, "16 or more")) << out;

  const std::string secret = "0123456789abcdef0123";
  std::ofstream(dir + "/token") << secret << "\n";
  const int port = FreePort();
  Process view("twin_view", {"--domain", "148", "--bind", "0.0.0.0", "--port", std::to_string(port), "--token-file",
                             dir + "/token"},
               dir + "/view.log");
  httplib::Client client("127.0.0.1", port);
  auto res = client.Get("/api/twins");
  for (int i = 0; i < 300 && !res; ++i, std::this_thread::sleep_for(100ms)) res = client.Get("/api/twins");
  ASSERT_TRUE(res) << view.log();
  EXPECT_EQ(res->status, 401) << res->body;
  res = client.Get("/api/twins", {{"Authorization", "Bearer " + secret}});
  EXPECT_EQ(res->status, 200) << res->body;
  res = client.Get("/api/twins", {{"Authorization", "Bearer " + secret + "x"}});
  EXPECT_EQ(res->status, 401) << res->body;
  // The page opened with ?token= once: a cookie, and the token out of the
  // address bar.
  res = client.Get("/?token=" + secret);
  EXPECT_EQ(res->status, 303) << res->body;
  EXPECT_TRUE(Contains(Header(res, "Set-Cookie"), "armtwin_token=" + secret)) << Header(res, "Set-Cookie");
  EXPECT_TRUE(Contains(Header(res, "Set-Cookie"), "SameSite=Strict"));
  EXPECT_EQ(Header(res, "Location"), "/");
  res = client.Get("/", {{"Cookie", "other=1; armtwin_token=" + secret}});
  EXPECT_EQ(res->status, 200) << res->body;
}

// A DDS writer of any vendor may put any bytes in a name: twin_view drops
// samples whose twin id is not one, shows foreign text escaped, and serves
// on (it used to die on a disturbance id that was not UTF-8).
TEST(TwinViewTest, NamesThatAreNotUtf8NeitherCrashNorShow) {
  const std::string dir = TestDir();
  Process twin("twin_service", {"--domain", "149"}, dir + "/twin.log");
  ASSERT_EQ(WaitForTwin(dir, 149), 0) << twin.log();
  const int port = FreePort();
  Process view("twin_view", {"--domain", "149", "--port", std::to_string(port)}, dir + "/view.log");
  ASSERT_TRUE(PageToken(port).has_value()) << view.log();
  // The twin's status reaches twin_view before anything hostile is sent.
  ASSERT_TRUE(ListsArm0(port)) << view.log();
  {
    Participant participant(149, "hostile");
    DisturbanceWriter disturbances(participant);
    ASSERT_TRUE(disturbances.WaitForReaders(2, 30000ms));
    msg::Disturbance d;
    d.twin_id("arm0");
    d.disturbance_id("ok\xff");
    d.values({0.1, 0.0, 0.0, 0.0, 0.0, 0.0});
    d.end_step(-1);
    disturbances.Write(d);
    d.twin_id("bad\xff\xfe");
    d.disturbance_id("x");
    disturbances.Write(d);
    services::StatusWriter statuses(participant);
    msg::ServiceStatus fake;
    fake.service(services::kTwinServiceName);
    fake.twin_id("evil\xc0");
    fake.last_rejection("\xff\xfe");
    statuses.Write(fake);
    std::this_thread::sleep_for(1s);
  }
  // The twin rejected the id without echoing it.
  std::string out;
  ASSERT_EQ(WaitForTwin(dir, 149, "arm0", 0, 60.0, nullptr, &out), 0) << out;
  EXPECT_TRUE(Contains(out, "!invalid")) << out;
  EXPECT_TRUE(Contains(out, "ok\\xff")) << out;
  // twin_view lists arm0 alone, and its streams still serve JSON.
  const auto listed = ListedTwins(port);
  ASSERT_TRUE(listed.has_value()) << view.log();
  EXPECT_EQ(*listed, std::vector<std::string>{"arm0"});
  RawConnection stream(port);
  stream.Send("GET /api/events?twin=arm0 HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port) + "\r\n\r\n");
  EXPECT_TRUE(Contains(stream.StatusLine(), " 200"));
  std::this_thread::sleep_for(1500ms);
  EXPECT_TRUE(view.running()) << view.log();
  EXPECT_TRUE(ListedTwins(port).has_value()) << view.log();
}

}  // namespace
}  // namespace armtwin::testing
