#include "sim/twin.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "sim/analytic_twin.h"
#include "test_util.h"

namespace armtwin::sim {
namespace {

using armtwin::testing::CompareMatrices;

using armtwin::testing::ExpectInvalid;

TEST(TwinConfigTest, ParsesAndValidates) {
  const TwinConfig config = ParseTwinConfig("twin: {control_period: 0.02, ode_step: 0.001}");
  EXPECT_EQ(config.control_period, 0.02);
  EXPECT_EQ(config.Substeps(), 20);
  EXPECT_EQ(TwinConfig{}.Substeps(), 40);
  ExpectInvalid([] { ParseTwinConfig("twin: {ode_step: 0.0003}"); }, "twin.ode_step");
  ExpectInvalid([] { ParseTwinConfig("twin: {ode_step: 0.02}"); }, "twin.ode_step");
  ExpectInvalid([] { ParseTwinConfig("twin: {control_period: -1}"); }, "twin.control_period");
  ExpectInvalid([] { ParseTwinConfig("twin: {odestep: 0.001}"); }, "twin.odestep");
}

TEST(TwinConfigTest, ReadsAndChecksTheRealtimeSettings) {
  const TwinConfig config = ParseTwinConfig(
      "twin:\n  realtime: {priority: 80, lock_memory: true, cpu: 1, wake_ahead: 0.0002, command_deadline: 0.8}");
  EXPECT_EQ(config.realtime.priority, 80);
  EXPECT_TRUE(config.realtime.lock_memory);
  EXPECT_EQ(config.realtime.cpu, 1);
  EXPECT_EQ(config.realtime.wake_ahead, 0.0002);
  EXPECT_EQ(config.realtime.command_deadline, 0.8);
  ExpectInvalid([] { ParseTwinConfig("twin: {realtime: {priority: 100}}"); }, "twin.realtime.priority");
  ExpectInvalid([] { ParseTwinConfig("twin: {realtime: {priority: -1}}"); }, "twin.realtime.priority");
  ExpectInvalid([] { ParseTwinConfig("twin: {realtime: {cpu: -2}}"); }, "twin.realtime.cpu");
  ExpectInvalid([] { ParseTwinConfig("twin: {realtime: {wake_ahead: -0.001}}"); }, "twin.realtime.wake_ahead");
  ExpectInvalid([] { ParseTwinConfig("twin: {realtime: {command_deadline: 1}}"); }, "twin.realtime.command_deadline");
  ExpectInvalid([] { ParseTwinConfig("twin: {realtime: {command_deadline: 0}}"); }, "twin.realtime.command_deadline");
  ExpectInvalid([] { ParseTwinConfig("twin: {realtime: {lock_memory: maybe}}"); }, "twin.realtime.lock_memory");
  ExpectInvalid([] { ParseTwinConfig("twin: {realtime: {prio: 1}}"); }, "twin.realtime.prio");
}

TEST(JointLimitTest, ReportsTheFirstViolation) {
  const ArmModel model;
  TwinState s;
  s.q = Vector3(0.0, 0.0, 0.0);
  EXPECT_FALSE(JointLimitViolation(model, s).has_value());
  s.q(2) = 3.0;
  ASSERT_TRUE(JointLimitViolation(model, s).has_value());
  EXPECT_NE(JointLimitViolation(model, s)->find("joint 3"), std::string::npos);
  s.q(2) = 0.0;
  s.qd(0) = -25.0;
  EXPECT_NE(JointLimitViolation(model, s)->find("joint 1 rate"), std::string::npos);
}

TEST(ArmTwinTest, StartsHangingAtRestAndCountsSteps) {
  AnalyticTwin twin;
  EXPECT_EQ(twin.state().step, 0);
  EXPECT_TRUE(CompareMatrices(twin.state().q, Vector3(0.0, -M_PI / 2, 0.0), 0.0));
  EXPECT_TRUE(CompareMatrices(twin.state().p_WE, Vector3(0.0, 0.0, 0.04 - 0.302), 1e-15));
  twin.Step({});
  twin.Step({});
  EXPECT_EQ(twin.state().step, 2);
  EXPECT_DOUBLE_EQ(twin.state().t, 0.02);
  twin.Reset(Vector3::Zero(), Vector3::Zero());
  EXPECT_EQ(twin.state().step, 0);
  EXPECT_EQ(twin.state().t, 0.0);
}

TEST(ArmTwinTest, InvalidConstructionIsRefused) {
  ArmModel bad;
  bad.link_mass(0) = 0.0;
  ExpectInvalid([&] { AnalyticTwin twin(bad); }, "arm.link_mass[0]");
  TwinConfig uneven;
  uneven.ode_step = 0.003;
  ExpectInvalid([&] { AnalyticTwin twin(ArmModel{}, uneven); }, "twin.ode_step");
}

}  // namespace
}  // namespace armtwin::sim
