// DdsEnvironment against a real twin_service (domain 157): holds nest. A
// training holds its scenario for the whole run and a draw per episode
// inside it; each release must wait for the count its own hold found, so
// that when the run's release returns the twin holds nothing, and the
// process may exit without leaving a load behind.

#include <chrono>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "process.h"
#include "services/protocol/dds_environment.h"
#include "services/protocol/participant.h"
#include "sim/scenario.h"

namespace armtwin::services {
namespace {

using namespace std::chrono_literals;
using armtwin::testing::Process;
using armtwin::testing::TestDir;
using armtwin::testing::WaitForTwin;

constexpr int kDomain = 157;

sim::NamedDisturbance Constant(const std::string& id, int joint, double torque) {
  sim::NamedDisturbance d;
  d.id = id;
  d.profile.values(joint) = torque;
  return d;
}

TEST(DdsEnvironmentTest, NestedHoldsEachReleaseToWhatTheirOwnHoldFound) {
  const std::string dir = TestDir();
  Process twin("twin_service", {"--domain", std::to_string(kDomain)}, dir + "/twin.log");
  ASSERT_EQ(WaitForTwin(dir, kDomain), 0) << twin.log();
  Participant participant(kDomain, "dds environment test");
  DdsEnvironment env(participant, "arm0", 30000ms);
  const std::vector<sim::NamedDisturbance> run{Constant("run_a", 0, 0.1), Constant("run_b", 1, 0.1)};
  const std::vector<sim::NamedDisturbance> episode{Constant("episode_a", 2, 0.05)};
  env.HoldDisturbances(run);
  EXPECT_EQ(env.held_disturbances(), 2u);
  for (int k = 0; k < 2; ++k) {
    env.HoldDisturbances(episode);
    EXPECT_EQ(env.held_disturbances(), 3u);
    env.ReleaseDisturbances(episode);
    EXPECT_EQ(env.held_disturbances(), 2u) << "the episode's draw is still held after its release returned";
  }
  env.ReleaseDisturbances(run);
  // Read at once, no waiting: the release returned only once the twin said so.
  EXPECT_EQ(env.held_disturbances(), 0u) << "the run's scenario is still held after its release returned";
  EXPECT_TRUE(twin.running()) << twin.log();
}

}  // namespace
}  // namespace armtwin::services
