// A hostile client floods a twin with invalid commands, resets and
// disturbances (flood_client, 20 000 samples a second for 20 s) while a
// legitimate evaluation runs against it over DDS: the evaluation's trace is
// the in-process one bit for bit, the twin keeps publishing its status, and
// its memory stays bounded. Domains 83 (the in-process reference) and 84.

#include <chrono>
#include <atomic>
#include <fstream>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "process.h"
#include "services/protocol/participant.h"
#include "services/protocol/twin_client.h"
#include "test_util.h"

namespace armtwin::testing {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

// Resident set of a process, kB (VmRSS in /proc/PID/status); 0 if gone.
long ResidentKb(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string key;
  long value = 0;
  while (in >> key) {
    if (key == "VmRSS:") {
      in >> value;
      return value;
    }
    in.ignore(4096, '\n');
  }
  return 0;
}

TEST(FloodTest, AHostileFloodLeavesAnEvaluationUnchangedAndTheTwinServing) {
  const std::string dir = TestDir();
  std::string out;
  const std::vector<std::string> base = {"evaluate", "--controller", "pd", "--trajectory", "helix3d"};
  std::vector<std::string> local = base, dds = base;
  local.insert(local.end(), {"--in-process", "--domain", "83", "--out", dir + "/local"});
  dds.insert(dds.end(), {"--domain", "84", "--out", dir + "/dds"});
  ASSERT_EQ(RunTool("agent_service", local, dir + "/local.log", &out), 0) << out;

  Process twin("twin_service", {"--domain", "84"}, dir + "/twin.log");
  ASSERT_EQ(WaitForTwin(dir, 84), 0) << twin.log();
  services::Participant participant(84, "flood_test");
  services::TwinStatuses statuses(participant, "arm0");
  ASSERT_TRUE(statuses.Await(Clock::now() + 10s, [](const msg::ServiceStatus&) { return true; }));
  std::this_thread::sleep_for(1s);  // settled after discovery
  const long before_kb = ResidentKb(twin.pid());
  ASSERT_GT(before_kb, 0);

  Process flood("flood_client", {"--domain", "84", "--rate", "20000", "--seconds", "20"}, dir + "/flood.log");
  // The flood is under way once the twin has rejected a thousand samples.
  ASSERT_TRUE(statuses.Await(Clock::now() + 20s, [](const msg::ServiceStatus& s) {
    return s.rejections() >= 1000;
  })) << flood.log() << twin.log();
  const std::uint64_t rejections_at_start = statuses.last()->rejections();

  // Memory, sampled while the flood lasts.
  long peak_kb = before_kb;
  std::atomic<bool> sampling{true};
  std::thread sampler([&] {
    while (sampling.load()) {
      peak_kb = std::max(peak_kb, ResidentKb(twin.pid()));
      std::this_thread::sleep_for(50ms);
    }
  });
  ASSERT_EQ(RunTool("agent_service", dds, dir + "/dds.log", &out), 0) << out;
  const bool flood_outlasted_evaluation = flood.running();
  statuses.Drain();
  const std::uint64_t rejections_during_evaluation = statuses.last()->rejections() - rejections_at_start;
  ASSERT_TRUE(flood.WaitExit(40000ms)) << flood.log();
  sampling = false;
  sampler.join();
  EXPECT_EQ(flood.exit_code(), 0) << flood.log();

  // Under the flood: the twin rejected many of its samples while the
  // evaluation ran (on a slow machine the evaluation may outlast it).
  EXPECT_GT(rejections_during_evaluation, 1000u) << "the evaluation did not run under the flood";
  if (!flood_outlasted_evaluation) std::cout << "note: the evaluation outlasted the flood\n";
  EXPECT_EQ(ReadText(dir + "/local/trace.csv"), ReadText(dir + "/dds/trace.csv"))
      << "the flood changed the evaluation";

  // The twin serves on: it answers a status after the flood, and its
  // counters show every rejection it published.
  const std::uint64_t after_flood = statuses.last()->rejections();
  ASSERT_TRUE(statuses.Await(Clock::now() + 5s, [&](const msg::ServiceStatus& s) {
    return s.rejections() >= after_flood && s.step() > 0;
  }));
  std::this_thread::sleep_for(2s);
  const long after_kb = ResidentKb(twin.pid());
  std::cout << "twin resident set: before " << before_kb << " kB, peak during the flood " << peak_kb
            << " kB, after " << after_kb << " kB; rejections " << statuses.last()->rejections() << "\n";
  // Bounded: the readers' histories are capped by their QoS (docs/reliability.md).
  EXPECT_LT(peak_kb - before_kb, 64 * 1024) << "the flood grew the twin by more than 64 MB";
  EXPECT_LE(after_kb, peak_kb + 1024);
  EXPECT_EQ(twin.Stop(SIGINT), 0) << twin.log();
}

}  // namespace
}  // namespace armtwin::testing
