#include "sim/analytic_twin.h"

#include <cmath>

#include <gtest/gtest.h>

#include "sim/arm_dynamics.h"
#include "sim/arm_kinematics.h"
#include "test_util.h"

namespace armtwin::sim {
namespace {

using armtwin::testing::CompareMatrices;

// End state after 1 s from a moving start under a fixed torque, at step h.
TwinState RunOneSecond(double h) {
  TwinConfig config;
  config.ode_step = h;
  AnalyticTwin twin(ArmModel{}, config);
  twin.Reset(Vector3(0.0, 0.3, -0.6), Vector3(2.0, -1.0, 1.5));
  TwinInput input;
  input.torque = Vector3(1e-3, 0.3, 0.05);
  for (int k = 0; k < 100; ++k) twin.Step(input);
  return twin.state();
}

TEST(AnalyticTwinTest, RungeKuttaConvergesAtFourthOrder) {
  const TwinState exact = RunOneSecond(1e-5);
  const double e1 = (RunOneSecond(1e-3).q - exact.q).norm();
  const double e2 = (RunOneSecond(5e-4).q - exact.q).norm();
  // Halving the step divides the error by 2⁴ = 16.
  EXPECT_GT(e1 / e2, 12.0);
  EXPECT_LT(e1 / e2, 20.0);
}

TEST(AnalyticTwinTest, TipIsForwardKinematicsAndTimeAdvances) {
  AnalyticTwin twin;
  TwinInput input;
  input.torque = Vector3(0.0, 0.1, 0.02);
  for (int k = 1; k <= 10; ++k) {
    const TwinState& s = twin.Step(input);
    EXPECT_EQ(s.step, k);
    EXPECT_DOUBLE_EQ(s.t, 0.01 * k);
    EXPECT_TRUE(CompareMatrices(s.p_WE, ForwardKinematics(twin.model(), s.q), 0.0));
  }
}

TEST(AnalyticTwinTest, WrenchActsAsJacobianTranspose) {
  AnalyticTwin twin;
  const Vector3 q0(0.3, 0.5, -1.0);
  Vector6 w;
  w << 0.3, -0.2, 0.5, 0.02, -0.04, 0.03;
  twin.Reset(q0, Vector3::Zero());
  TwinInput input;
  input.wrench_WE = w;
  input.torque = GravityTorque(twin.model(), q0) - EndEffectorJacobian(twin.model(), q0).transpose() * w;
  for (int k = 0; k < 100; ++k) twin.Step(input);
  EXPECT_TRUE(CompareMatrices(twin.state().q, q0, 1e-12));
}

}  // namespace
}  // namespace armtwin::sim
