// TwinClient::WaitForTwin in a domain of several twins (domain 78): it
// returns only once the readers and the writer of the twin it drives are
// matched, not when some other twin's are. A command or reset written
// before the twin's own reader matches is lost to that twin (they are
// volatile), so a client that went ahead on another twin's match would
// wait for an answer that never comes.
//
// The twins here are bare participants on the armtwin topics, in this
// process: "armA" with its command and reset readers and its state writer,
// "armB" first without its readers (a twin_service still starting), then
// with them. The behaviour of a whole twin_service is in twin_service_test.

#include <chrono>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "services/protocol/participant.h"
#include "services/protocol/twin_client.h"

namespace armtwin::services {
namespace {

using namespace std::chrono_literals;

constexpr int kDomain = 78;

msg::ServiceStatus TwinStatus(const std::string& twin) {
  msg::ServiceStatus status;
  status.twin_id(twin);
  status.service(kTwinServiceName);
  status.health(msg::HEALTH_OK);
  return status;
}

// The endpoints a twin_service of `twin` opens, on its own participant.
struct BareTwin {
  explicit BareTwin(const std::string& twin)
      : participant(kDomain, "bare twin " + twin),
        id(twin),
        states(participant),
        statuses(participant) {
    statuses.Write(TwinStatus(id));
  }
  void OpenReaders() {
    commands.emplace(participant, id);
    resets.emplace(participant, id);
  }
  Participant participant;
  std::string id;
  StateWriter states;
  StatusWriter statuses;
  std::optional<CommandReader> commands;
  std::optional<ResetReader> resets;
};

bool Eventually(const std::function<bool()>& done, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!done()) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(10ms);
  }
  return true;
}

// What WaitForTwin's TwinUnavailable says; a test failure if it returns.
std::string Unavailable(TwinClient& client) {
  try {
    client.WaitForTwin();
  } catch (const TwinUnavailable& e) {
    return e.what();
  }
  ADD_FAILURE() << "WaitForTwin returned for twin '" << client.twin_id() << "'";
  return "";
}

TEST(TwinClientTest, WaitsForTheReadersOfItsOwnTwinNotAnothers) {
  BareTwin a("armA");
  a.OpenReaders();
  BareTwin b("armB");
  Participant client_participant(kDomain, "client");
  TwinClient client(client_participant, "armB", 2000ms);
  // The client's command writer is matched with armA's reader: a count of
  // matched readers says "ready", for the wrong twin.
  ASSERT_TRUE(Eventually([&] { return client.CommandReaders() > 0; }, 30s));
  const std::string what = Unavailable(client);
  EXPECT_NE(what.find("its status was heard but these did not match: its command reader, its reset reader"),
            std::string::npos)
      << what;
  EXPECT_EQ(what.find("state writer"), std::string::npos) << what;
  // armB opens its readers: now the client is ready for it, and its status
  // is armB's.
  b.OpenReaders();
  TwinClient ready(client_participant, "armB", 30000ms);
  const msg::ServiceStatus status = ready.WaitForTwin();
  EXPECT_EQ(status.twin_id().to_string(), "armB");
}

TEST(TwinClientTest, SaysWhenNoStatusOfTheTwinWasHeard) {
  BareTwin a("armA");
  a.OpenReaders();
  Participant client_participant(kDomain, "client");
  TwinClient client(client_participant, "armZ", 1000ms);
  const std::string what = Unavailable(client);
  EXPECT_NE(what.find("no twin 'armZ' answered on DDS domain 78 within 1 s: no status of it was heard"),
            std::string::npos)
      << what;
}

// A state the agent must not learn from: a non-finite one from the twin
// itself, or one under the twin's id from another participant (a spoofed
// twin). Each is refused by name, and the twin treated as lost, instead of
// reaching the replay buffer (domain 139).
TEST(TwinClientTest, NonFiniteAndForeignStatesAreRefusedByName) {
  constexpr int kOwnDomain = 139;
  Participant twin_participant(kOwnDomain, "bare twin armN");
  StateWriter states(twin_participant);
  StatusWriter statuses(twin_participant);
  CommandReader commands(twin_participant, "armN");
  ResetReader resets(twin_participant, "armN");
  statuses.Write(TwinStatus("armN"));
  Participant client_participant(kOwnDomain, "client");
  TwinClient client(client_participant, "armN", 3000ms);
  client.WaitForTwin();
  const auto refusal = [&](std::uint32_t episode) {
    msg::EpisodeReset reset;
    reset.episode(episode);
    try {
      client.Reset(reset);
    } catch (const TwinUnavailable& e) {
      return std::string(e.what());
    }
    return std::string("taken");
  };
  // The twin's own answer to a reset, with a NaN in it (written ahead: the
  // client takes the states that came).
  msg::JointState nan;
  nan.twin_id("armN");
  nan.episode(1);
  nan.step(0);
  nan.q({0.0, std::numeric_limits<double>::quiet_NaN(), 0.0});
  states.Write(nan);
  std::this_thread::sleep_for(200ms);
  std::string what = refusal(1);
  EXPECT_NE(what.find("holds a non-finite value"), std::string::npos) << what;
  EXPECT_NE(what.find("treated as lost"), std::string::npos) << what;
  // A finite answer under the twin's id from a participant that is not the
  // twin's.
  Participant spoof(kOwnDomain, "spoof");
  StateWriter spoofed(spoof);
  ASSERT_TRUE(spoofed.WaitForReaders(1, 30000ms));
  msg::JointState fine = nan;
  fine.episode(2);
  fine.q({0.0, 0.0, 0.0});
  spoofed.Write(fine);
  std::this_thread::sleep_for(200ms);
  what = refusal(2);
  EXPECT_NE(what.find("not the twin_service this client found"), std::string::npos) << what;
  // The twin's own finite answer is taken.
  fine.episode(3);
  states.Write(fine);
  std::this_thread::sleep_for(200ms);
  EXPECT_EQ(refusal(3), "taken");
}

}  // namespace
}  // namespace armtwin::services
