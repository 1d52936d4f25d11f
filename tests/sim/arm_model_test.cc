#include "sim/arm_model.h"

#include <fstream>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "sim/twin.h"
#include "test_util.h"

namespace armtwin::sim {
namespace {

using armtwin::testing::CompareMatrices;

using armtwin::testing::ExpectInvalid;

TEST(ArmModelTest, DefaultsAreTableI) {
  const ArmModel model;
  EXPECT_TRUE(CompareMatrices(model.link_length, Vector3(0.04, 0.17, 0.132), 0.0));
  EXPECT_TRUE(CompareMatrices(model.link_mass, Vector3(0.1, 0.17, 0.1), 0.0));
  EXPECT_TRUE(CompareMatrices(model.link_radius, Vector3(0.039, 0.02, 0.02), 0.0));
  EXPECT_EQ(model.gravity, 9.8);
  EXPECT_TRUE(CompareMatrices(model.viscous_friction, Vector3::Zero(), 0.0));
  EXPECT_TRUE(CompareMatrices(model.EffectiveMass(), model.link_mass, 0.0));
  EXPECT_NO_THROW(Validate(model));
}

TEST(ArmModelTest, YamlOverridesOnlyTheKeysGiven) {
  const ArmModel model = ParseArmModel(R"(
arm:
  link_mass: [0.2, 0.3, 0.4]
  viscous_friction: [0.001, 0.002, 0.003]
  mass_scale: [1.0, 1.2, 1.2]
other_component:
  anything: 1
)");
  EXPECT_TRUE(CompareMatrices(model.link_mass, Vector3(0.2, 0.3, 0.4), 0.0));
  EXPECT_TRUE(CompareMatrices(model.viscous_friction, Vector3(0.001, 0.002, 0.003), 0.0));
  EXPECT_TRUE(CompareMatrices(model.EffectiveMass(), Vector3(0.2, 0.36, 0.48), 1e-15));
  EXPECT_TRUE(CompareMatrices(model.link_length, ArmModel{}.link_length, 0.0));
}

TEST(ArmModelTest, EmptyDocumentGivesDefaults) {
  EXPECT_TRUE(CompareMatrices(ParseArmModel("").link_mass, ArmModel{}.link_mass, 0.0));
  EXPECT_TRUE(CompareMatrices(ParseArmModel("twin: {ode_step: 0.001}").link_mass,
                              ArmModel{}.link_mass, 0.0));
}

TEST(ArmModelTest, InvalidValuesNameTheKey) {
  ExpectInvalid([] { ParseArmModel("arm: {link_mass: [0.1, -0.17, 0.1]}"); }, "arm.link_mass[1]");
  ExpectInvalid([] { ParseArmModel("arm: {link_length: [0.04, 0.17]}"); }, "arm.link_length");
  ExpectInvalid([] { ParseArmModel("arm: {gravity: heavy}"); }, "arm.gravity");
  ExpectInvalid([] { ParseArmModel("arm: {gravity: .nan}"); }, "arm.gravity");
  ExpectInvalid([] { ParseArmModel("arm: {torque_limit: [1, 0, 1]}"); }, "arm.torque_limit[1]");
  ExpectInvalid([] { ParseArmModel("arm: {mass_scale: [1, 1, 0]}"); }, "arm.mass_scale[2]");
  ExpectInvalid([] { ParseArmModel("arm: {viscous_friction: [0, -1, 0]}"); },
                "arm.viscous_friction[1]");
  ExpectInvalid([] { ParseArmModel("arm: {position_min: [0, 0, 3], position_max: [1, 1, 2]}"); },
                "arm.position_min[2]");
  ExpectInvalid([] { ParseArmModel("arm: {link_mas: [1, 1, 1]}"); }, "arm.link_mas");
  ExpectInvalid([] { ParseArmModel("arm: [1, 2]"); }, "arm");
  ExpectInvalid([] { ParseArmModel("arm: {link_mass: [1, 2, 3"); }, "line");
}

TEST(ArmModelTest, MissingFileNamesThePath) {
  try {
    LoadArmModel("/nonexistent/arm.yaml");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/arm.yaml"), std::string::npos);
  }
}

TEST(ArmModelTest, LoadFromFilePrefixesThePath) {
  const std::string path = ::testing::TempDir() + "/bad_arm.yaml";
  std::ofstream(path) << "arm:\n  link_radius: [0.039, 0.0, 0.02]\n";
  ExpectInvalid([&] { LoadArmModel(path); }, path + ": arm.link_radius[1]");
}

}  // namespace
}  // namespace armtwin::sim

namespace armtwin::sim {
namespace {

// The shipped config documents every key at its default value.
TEST(ArmModelTest, ShippedConfigIsTheDefaults) {
  const std::string path = std::string(ARMTWIN_SOURCE_DIR) + "/config/twin.yaml";
  const ArmModel model = LoadArmModel(path);
  const ArmModel defaults;
  EXPECT_EQ(model.link_length, defaults.link_length);
  EXPECT_EQ(model.link_mass, defaults.link_mass);
  EXPECT_EQ(model.link_radius, defaults.link_radius);
  EXPECT_EQ(model.gravity, defaults.gravity);
  EXPECT_EQ(model.torque_limit, defaults.torque_limit);
  EXPECT_EQ(model.position_min, defaults.position_min);
  EXPECT_EQ(model.position_max, defaults.position_max);
  EXPECT_EQ(model.velocity_limit, defaults.velocity_limit);
  EXPECT_EQ(model.max_disturbance, defaults.max_disturbance);
  EXPECT_EQ(model.viscous_friction, defaults.viscous_friction);
  EXPECT_EQ(model.mass_scale, defaults.mass_scale);
  const TwinConfig twin = LoadTwinConfig(path);
  EXPECT_EQ(twin.control_period, TwinConfig{}.control_period);
  EXPECT_EQ(twin.ode_step, TwinConfig{}.ode_step);
  const RealtimeSettings realtime;
  EXPECT_EQ(twin.realtime.priority, realtime.priority);
  EXPECT_EQ(twin.realtime.lock_memory, realtime.lock_memory);
  EXPECT_EQ(twin.realtime.cpu, realtime.cpu);
  EXPECT_EQ(twin.realtime.wake_ahead, realtime.wake_ahead);
  EXPECT_EQ(twin.realtime.command_deadline, realtime.command_deadline);
}

}  // namespace
}  // namespace armtwin::sim
