// disturbance_service as a separate process: a scenario reaches a twin that
// starts after it, and acts exactly in its window.

#include <fstream>
#include <optional>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "process.h"
#include "services/protocol/convert.h"
#include "services/protocol/participant.h"
#include "services/protocol/twin_client.h"
#include "sim/arm_kinematics.h"
#include "test_util.h"

namespace armtwin::services {
namespace {

using armtwin::testing::Process;
using armtwin::testing::TestDir;
using namespace std::chrono_literals;

TEST(DisturbanceServiceTest, ScenarioReachesALateTwinAndActsExactlyInItsWindow) {
  const std::string dir = TestDir();
  std::ofstream(dir + "/scenario.yaml") << R"(disturbances:
  - id: joint_kick
    kind: joint_torque
    values: [0, 0.05, -0.02]
    start_step: 5
    end_step: 10
  - id: tip_push
    kind: ee_wrench
    values: [0, 0, 0, 0, 0.3, 0]
    start_step: 12
    end_step: 14
)";
  Process service("disturbance_service", {"--scenario", dir + "/scenario.yaml", "--domain", "81"},
                  dir + "/disturbance.log");
  Participant participant(81, "test");
  {
    // It has published both before any twin exists: its own status says so.
    StatusReader statuses(participant);
    msg::ServiceStatus s;
    bool published = false;
    for (const auto deadline = std::chrono::steady_clock::now() + 30s;
         !published && service.running() && std::chrono::steady_clock::now() < deadline;) {
      std::this_thread::sleep_for(10ms);
      while (statuses.Take(&s)) {
        published = published || (s.service().to_string() == "disturbance_service" &&
                                   s.twin_id().to_string() == "arm0" && s.disturbances_accepted() == 2);
      }
    }
    ASSERT_TRUE(published) << service.log();
  }
  Process twin("twin_service", {"--domain", "81"}, dir + "/twin.log");
  // The twin holds both once transient-local delivery is done, and has
  // accepted nothing else.
  std::optional<armtwin::testing::TwinStatus> held;
  std::string out;
  ASSERT_EQ(armtwin::testing::WaitForTwin(dir, 81, "arm0", 2, 60.0, &held, &out), 0) << out << twin.log();
  ASSERT_TRUE(held.has_value()) << out;
  EXPECT_EQ(held->active_disturbances, 2);
  EXPECT_EQ(held->disturbances_accepted, 2);
  EXPECT_EQ(held->disturbances_rejected, 0);
  TwinClient client(participant, "arm0", 30s);
  client.WaitForTwin();

  msg::EpisodeReset reset;
  reset.episode(1);
  const sim::Vector3 q0(0.0, 0.3, -0.8);
  reset.q0(ToArray(q0));
  client.Reset(reset);
  const sim::ArmModel model;
  for (int k = 0; k < 20; ++k) {
    const msg::JointState& s = client.Step(sim::Vector3::Zero());
    // State k + 1 reports the disturbance of period k.
    const std::int64_t period = s.step() - 1;
    const sim::Vector3 d = ToVector(s.disturbance_torque());
    if (period >= 5 && period < 10) {
      EXPECT_TRUE(armtwin::testing::CompareMatrices(d, sim::Vector3(0, 0.05, -0.02), 0.0)) << period;
    } else if (period >= 12 && period < 14) {
      // The wrench through Jᵀ at the period's starting pose: a torque about
      // +y acts on joints 2 and 3 as −cos θ1 each, nothing on joint 1.
      EXPECT_NEAR(d(0), 0.0, 1e-12) << period;
      EXPECT_NEAR(d(1), -0.3, 1e-9) << period;
      EXPECT_NEAR(d(2), -0.3, 1e-9) << period;
    } else {
      EXPECT_EQ(d.norm(), 0.0) << period;
    }
  }
  EXPECT_EQ(service.Stop(SIGINT), 0) << service.log();
}

// The rule for a disturbance whose publisher is gone, the same for every
// publisher: the twin keeps it until it is cancelled or replaced (or, for a
// `now` one, until its episode ends); its writer's leaving changes nothing.
// disturbance_service killed with SIGKILL: past the twin's lease on it
// (10 s), the twin still holds and applies its load, and a cancel from
// anyone else removes it. Domain 100.
TEST(DisturbanceServiceTest, AKilledPublishersDisturbancesStayUntilCancelled) {
  const std::string dir = TestDir();
  std::ofstream(dir + "/scenario.yaml") << R"(disturbances:
  - id: steady
    kind: joint_torque
    values: [0, 0.05, 0]
)";
  Process twin("twin_service", {"--domain", "100"}, dir + "/twin.log");
  Process service("disturbance_service", {"--scenario", dir + "/scenario.yaml", "--domain", "100"},
                  dir + "/disturbance.log");
  std::string out;
  ASSERT_EQ(armtwin::testing::WaitForTwin(dir, 100, "arm0", 1, 60.0, nullptr, &out), 0) << out << twin.log();
  service.Stop(SIGKILL);
  // Fast DDS gives up a silent participant after its lease (10 s): by then
  // the twin's disturbance reader has no writer left.
  std::this_thread::sleep_for(12s);
  Participant participant(100, "test");
  TwinClient client(participant, "arm0", 10s);
  client.WaitForTwin();
  EXPECT_EQ(client.last_status().active_disturbances(), 1u);
  msg::EpisodeReset reset;
  reset.episode(1);
  reset.q0(ToArray(sim::Vector3(0.0, 0.3, -0.8)));
  client.Reset(reset);
  EXPECT_TRUE(armtwin::testing::CompareMatrices(ToVector(client.Step(sim::Vector3::Zero()).disturbance_torque()),
                                                sim::Vector3(0, 0.05, 0), 0.0));
  ASSERT_EQ(armtwin::testing::RunTool("twinctl", {"cancel", "--domain", "100", "--twin", "arm0", "--id", "steady"},
                                      dir + "/cancel.log", &out),
            0)
      << out;
  reset.episode(2);
  client.Reset(reset);
  EXPECT_EQ(ToVector(client.Step(sim::Vector3::Zero()).disturbance_torque()).norm(), 0.0);
  EXPECT_EQ(client.last_status().active_disturbances(), 0u);
  EXPECT_EQ(twin.Stop(SIGINT), 0) << twin.log();
}

TEST(DisturbanceServiceTest, MalformedScenarioNamesTheEntryAndKey) {
  const std::string dir = TestDir();
  struct Case {
    std::string yaml, needle;
  };
  const Case cases[] = {
      {"disturbances:\n  - {kind: joint_torque, values: [0, 0.1, 0]}\n  - {kind: ee_wrench, values: [1, 2, 3]}\n",
       "disturbances[1].values"},
      {"disturbances:\n  - {kind: joint_torque, values: [0, 0.1, 0], start_step: 9, end_step: 3}\n",
       "disturbances[0]"},
      {"disturbances:\n  - {kind: gravity, values: [0, 0.1, 0]}\n", "disturbances[0]"},
      {"disturbances:\n  - {kind: joint_torque, values: [0, 0.1, 0], colour: red}\n", "disturbances[0].colour"},
      {"disturbances:\n  - {kind: joint_torque, values: [0, 1e9, 0]}\n", "disturbances[0].values[1]"},
      {"disturbance: []\n", "disturbances"},
  };
  int i = 0;
  for (const Case& c : cases) {
    const std::string path = dir + "/bad" + std::to_string(i++) + ".yaml";
    std::ofstream(path) << c.yaml;
    std::string out;
    EXPECT_EQ(armtwin::testing::RunTool("disturbance_service", {"--scenario", path, "--domain", "82"},
                                        dir + "/run.log", &out),
              1);
    EXPECT_NE(out.find(c.needle), std::string::npos) << out;
    // --check refuses it the same way.
    EXPECT_EQ(armtwin::testing::RunTool("disturbance_service", {"--scenario", path, "--check"}, dir + "/check.log", &out),
              1);
    EXPECT_NE(out.find(c.needle), std::string::npos) << out;
  }
}

// --check prints how many disturbances each twin gets (what run.sh waits
// for before the first reset), and nothing else.
TEST(DisturbanceServiceTest, CheckCountsTheScenario) {
  const std::string dir = TestDir();
  std::string out;
  ASSERT_EQ(armtwin::testing::RunTool("disturbance_service",
                                      {"--scenario", std::string(ARMTWIN_SOURCE_DIR) + "/scenarios/all_channels.yaml", "--check"},
                                      dir + "/check.log", &out),
            0)
      << out;
  EXPECT_EQ(out, "2\n");
  const std::string three = dir + "/three.yaml";
  std::ofstream(three) << "disturbances:\n"
                          "  - {id: a, kind: joint_torque, values: [0, 0.1, 0]}\n"
                          "  - {id: b, kind: joint_torque, values: [0, 0.1, 0]}\n"
                          "  - {id: c, kind: ee_wrench, values: [0, 0, 0.5, 0, 0, 0]}\n";
  ASSERT_EQ(armtwin::testing::RunTool("disturbance_service", {"--scenario", three, "--check"},
                                      dir + "/three.log", &out),
            0)
      << out;
  EXPECT_EQ(out, "3\n");
}

}  // namespace
}  // namespace armtwin::services
