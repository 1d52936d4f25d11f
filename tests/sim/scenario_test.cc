#include "sim/scenario.h"

#include <string>

#include <gtest/gtest.h>

#include "test_util.h"

namespace armtwin::sim {
namespace {

void ExpectInvalid(const std::string& yaml, const std::string& needle) {
  try {
    ParseScenario(yaml);
    FAIL() << "parsed: " << yaml;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(ScenarioTest, ThePapersScenariosShipAsDocumented) {
  const std::string dir = std::string(ARMTWIN_SOURCE_DIR) + "/scenarios/";
  const auto fig7 = LoadScenario(dir + "fig7_impulse.yaml");
  ASSERT_EQ(fig7.size(), 1u);
  EXPECT_EQ(fig7[0].id, "fig7_impulse");
  EXPECT_EQ(fig7[0].profile.target, DisturbanceTarget::kEndEffectorWrench);
  EXPECT_EQ(fig7[0].profile.shape, DisturbanceShape::kImpulse);
  EXPECT_EQ(fig7[0].profile.start_step, 500);
  EXPECT_EQ(fig7[0].profile.end_step, 550);
  EXPECT_EQ(fig7[0].profile.values(4), 1.0);
  EXPECT_FALSE(fig7[0].profile.ActiveAt(499));
  EXPECT_TRUE(fig7[0].profile.ActiveAt(549));
  EXPECT_FALSE(fig7[0].profile.ActiveAt(550));
  const auto fig8 = LoadScenario(dir + "fig8_constant.yaml");
  ASSERT_EQ(fig8.size(), 1u);
  EXPECT_EQ(fig8[0].profile.shape, DisturbanceShape::kConstant);
  EXPECT_EQ(fig8[0].profile.end_step, kOpenEnded);
  EXPECT_EQ(fig8[0].profile.values(4), 0.5);
  EXPECT_TRUE(fig8[0].profile.ActiveAt(3999));
}

TEST(ScenarioTest, DefaultsAndShapes) {
  const auto s = ParseScenario(R"(disturbances:
  - {kind: joint_torque, values: [0, 0.1, 0], start_step: 3, end_step: 8}
  - {kind: joint_torque, values: [0, 0.1, 0]}
  - {id: wobble, kind: ee_wrench, shape: sine, values: [0.1, 0, 0, 0, 0, 0], frequency: 2.0, phase: 0.5}
  - {id: noise, kind: joint_torque, shape: random, values: [0.01, 0.01, 0.01], seed: 42}
  - {id: loads, kind: ee_wrench, shape: random_hold, values: [0, 0, 0, 0.8, 0.8, 0], hold_steps: 100, seed: 7}
)");
  ASSERT_EQ(s.size(), 5u);
  EXPECT_EQ(s[4].profile.shape, DisturbanceShape::kRandomHold);
  EXPECT_EQ(s[4].profile.hold_steps, 100);
  EXPECT_EQ(s[0].id, "d0");
  EXPECT_EQ(s[0].profile.shape, DisturbanceShape::kImpulse);
  EXPECT_EQ(s[1].profile.shape, DisturbanceShape::kConstant);
  EXPECT_EQ(s[2].profile.frequency, 2.0);
  EXPECT_EQ(s[3].profile.seed, 42u);
}

TEST(ScenarioTest, ErrorsNameTheEntryAndKey) {
  ExpectInvalid("disturbances:\n  - {kind: ee_wrench, values: [1, 2, 3]}\n", "disturbances[0].values");
  ExpectInvalid("disturbances:\n  - {values: [1, 2, 3]}\n", "disturbances[0].kind");
  ExpectInvalid("disturbances:\n  - {kind: joint_torque, values: [0, 0, 0], speed: 3}\n", "disturbances[0].speed");
  ExpectInvalid("disturbances:\n  - {kind: joint_torque, values: [0, x, 0]}\n", "disturbances[0].values[1]");
  ExpectInvalid("disturbances:\n  - {kind: joint_torque, values: [0, 0, 0], start_step: 1.5}\n",
                "disturbances[0].start_step");
  ExpectInvalid("disturbances:\n  - {kind: joint_torque, values: [0, 0, 0], start_step: 5, end_step: 5}\n",
                "disturbances[0]");
  ExpectInvalid("disturbances:\n  - {id: a, kind: joint_torque, values: [0, 0, 0]}\n  - {id: a, kind: "
                "joint_torque, values: [0, 0, 0]}\n",
                "disturbances[1].id");
  ExpectInvalid("disturbances:\n  - {id: 'a b', kind: joint_torque, values: [0, 0, 0]}\n", "disturbances[0].id");
  ExpectInvalid("disturbances:\n  - {kind: joint_torque, values: [0, 51, 0]}\n", "disturbances[0].values[1]");
  ExpectInvalid("disturbances:\n  - {kind: joint_torque, shape: random_hold, values: [0, 0, 0]}\n",
                "disturbances[0].hold_steps: must be in [1, 1e+09] for random_hold");
  ExpectInvalid("disturbances:\n  - {kind: joint_torque, shape: random_hold, values: [0, 0, 0], hold_steps: 2.5}\n",
                "disturbances[0].hold_steps");
  ExpectInvalid("disturbances: 3\n", "disturbances");
  ExpectInvalid("other: 1\n", "disturbances");
}

}  // namespace
}  // namespace armtwin::sim
