#include "sim/arm_kinematics.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "test_util.h"

namespace armtwin::sim {
namespace {

using armtwin::testing::CompareMatrices;

// Random joint configurations within ±π (θ3 kept off the stretched
// singularity where that matters), from a fixed seed.
std::vector<Vector3> SampleConfigurations(int n, unsigned seed) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> angle(-M_PI, M_PI);
  std::vector<Vector3> qs;
  for (int i = 0; i < n; ++i) qs.emplace_back(angle(gen), angle(gen), angle(gen));
  return qs;
}

TEST(ArmKinematicsTest, ForwardKinematicsKnownValues) {
  const ArmModel model;
  EXPECT_TRUE(CompareMatrices(ForwardKinematics(model, Vector3::Zero()), Vector3(0.302, 0.0, 0.04), 1e-15));
  // Straight up, and yawed a quarter turn with the forearm folded down.
  EXPECT_TRUE(CompareMatrices(ForwardKinematics(model, Vector3(0.3, M_PI / 2, 0.0)),
                              Vector3(0.0, 0.0, 0.342), 1e-15));
  EXPECT_TRUE(CompareMatrices(ForwardKinematics(model, Vector3(M_PI / 2, 0.0, -M_PI / 2)),
                              Vector3(0.0, 0.17, 0.04 - 0.132), 1e-15));
}

TEST(ArmKinematicsTest, PositionJacobianMatchesFiniteDifferences) {
  const ArmModel model;
  const double eps = 1e-6;
  for (const Vector3& q : SampleConfigurations(50, 1)) {
    Matrix3 J_fd;
    for (int j = 0; j < 3; ++j) {
      const Vector3 dq = eps * Vector3::Unit(j);
      J_fd.col(j) = (ForwardKinematics(model, q + dq) - ForwardKinematics(model, q - dq)) / (2 * eps);
    }
    // Central differences: O(eps²·|p'''|) ≈ 1e-13; rounding ≈ 1e-10.
    EXPECT_TRUE(CompareMatrices(PositionJacobian(model, q), J_fd, 1e-9)) << q.transpose();
  }
}

TEST(ArmKinematicsTest, GeometricJacobianMatchesLinkVelocities) {
  const ArmModel model;
  const auto qs = SampleConfigurations(20, 2);
  const auto qds = SampleConfigurations(20, 3);
  for (std::size_t i = 0; i < qs.size(); ++i) {
    const Vector6 twist = EndEffectorJacobian(model, qs[i]) * qds[i];
    const auto V = LinkCenterVelocities(model, qs[i], qds[i]);
    EXPECT_TRUE(CompareMatrices(twist.tail<3>(), V[2].w_WL, 1e-14));
    // Tip velocity = centre velocity + ω × (tip − centre).
    const auto X = LinkCenterPoses(model, qs[i]);
    const Vector3 tip = ForwardKinematics(model, qs[i]);
    EXPECT_TRUE(CompareMatrices(twist.head<3>(), V[2].v_WL + V[2].w_WL.cross(tip - X[2].translation()),
                                1e-14));
  }
}

TEST(ArmKinematicsTest, LinkPosesAgreeWithForwardKinematics) {
  const ArmModel model;
  for (const Vector3& q : SampleConfigurations(20, 4)) {
    const auto X = LinkCenterPoses(model, q);
    EXPECT_TRUE(CompareMatrices(X[2] * Vector3(0.5 * model.link_length(2), 0, 0),
                                ForwardKinematics(model, q), 1e-15));
    for (const auto& x : X) {
      EXPECT_TRUE(CompareMatrices(x.linear() * x.linear().transpose(), Matrix3::Identity(), 1e-14));
    }
  }
}

TEST(ArmKinematicsTest, LinkVelocitiesMatchFiniteDifferencesOfPoses) {
  const ArmModel model;
  const double eps = 1e-6;
  const auto qs = SampleConfigurations(20, 5);
  const auto qds = SampleConfigurations(20, 6);
  for (std::size_t i = 0; i < qs.size(); ++i) {
    const auto Xp = LinkCenterPoses(model, qs[i] + eps * qds[i]);
    const auto Xm = LinkCenterPoses(model, qs[i] - eps * qds[i]);
    const auto X0 = LinkCenterPoses(model, qs[i]);
    const auto V = LinkCenterVelocities(model, qs[i], qds[i]);
    for (int l = 0; l < 3; ++l) {
      const Vector3 v_fd = (Xp[l].translation() - Xm[l].translation()) / (2 * eps);
      EXPECT_TRUE(CompareMatrices(V[l].v_WL, v_fd, 1e-8));
      // Ṙ Rᵀ = [ω]×.
      const Matrix3 Rdot = (Xp[l].linear() - Xm[l].linear()) / (2 * eps);
      const Matrix3 W = Rdot * X0[l].linear().transpose();
      EXPECT_TRUE(CompareMatrices(Vector3(W(2, 1), W(0, 2), W(1, 0)), V[l].w_WL, 1e-7));
    }
  }
}

TEST(ArmKinematicsTest, BiasAccelerationMatchesFiniteDifferences) {
  const ArmModel model;
  const double eps = 1e-6;
  const auto qs = SampleConfigurations(30, 7);
  const auto qds = SampleConfigurations(30, 8);
  for (std::size_t i = 0; i < qs.size(); ++i) {
    // d/dt (J(q) q̇) along q̇ with q̈ = 0.
    const Vector3 fd = (PositionJacobian(model, qs[i] + eps * qds[i]) * qds[i] -
                        PositionJacobian(model, qs[i] - eps * qds[i]) * qds[i]) / (2 * eps);
    EXPECT_TRUE(CompareMatrices(EndEffectorBiasAcceleration(model, qs[i], qds[i]), fd, 1e-7));
  }
}

TEST(ArmKinematicsTest, InverseOfForwardIsIdentityOverTheWorkspace) {
  const ArmModel model;
  const double l1 = model.link_length(0);
  int checked = 0;
  // A grid over yaw, distance from the shoulder and elevation.
  for (double yaw = -3.0; yaw <= 3.0; yaw += 0.5) {
    for (double d = 0.045; d <= 0.30; d += 0.015) {
      for (double elev = -1.5; elev <= 1.5; elev += 0.25) {
        const double r = d * std::cos(elev);
        const Vector3 p(r * std::cos(yaw), r * std::sin(yaw), l1 + d * std::sin(elev));
        for (ElbowBranch branch : {ElbowBranch::kUp, ElbowBranch::kDown}) {
          const Vector3 q = InverseKinematics(model, p, branch);
          EXPECT_TRUE(CompareMatrices(ForwardKinematics(model, q), p, 1e-12)) << p.transpose();
          EXPECT_NEAR(q(0), yaw, 1e-12);
          if (branch == ElbowBranch::kUp) {
            EXPECT_LE(q(2), 0.0);
          } else {
            EXPECT_GE(q(2), 0.0);
          }
          ++checked;
        }
      }
    }
  }
  EXPECT_GT(checked, 1000);
}

TEST(ArmKinematicsTest, ForwardThenInverseRecoversTheAngles) {
  const ArmModel model;
  std::mt19937 gen(9);
  std::uniform_real_distribution<double> q1(-3.0, 3.0), q2(-1.4, 1.4), q3(0.05, 3.0);
  int checked = 0;
  for (int i = 0; i < 300; ++i) {
    const Vector3 up(q1(gen), q2(gen), -q3(gen));
    // IK returns the front branch (tip in front of the yaw axis, r > 0).
    const double r = model.link_length(1) * std::cos(up(1)) + model.link_length(2) * std::cos(up(1) + up(2));
    const double r_down = model.link_length(1) * std::cos(up(1)) + model.link_length(2) * std::cos(up(1) - up(2));
    if (r < 1e-3 || r_down < 1e-3) continue;
    ++checked;
    EXPECT_TRUE(CompareMatrices(InverseKinematics(model, ForwardKinematics(model, up), ElbowBranch::kUp), up,
                                1e-9));
    const Vector3 down(up(0), up(1), -up(2));
    EXPECT_TRUE(CompareMatrices(
        InverseKinematics(model, ForwardKinematics(model, down), ElbowBranch::kDown), down, 1e-9));
  }
  EXPECT_GT(checked, 100);
}

TEST(ArmKinematicsTest, YawIsUnwrappedNearTheReference) {
  const ArmModel model;
  const Vector3 q(2 * M_PI + 0.1, 0.2, -0.8);
  const Vector3 p = ForwardKinematics(model, q);
  EXPECT_NEAR(InverseKinematics(model, p, ElbowBranch::kUp, 0.0)(0), 0.1, 1e-12);
  EXPECT_NEAR(InverseKinematics(model, p, ElbowBranch::kUp, 6.0)(0), 2 * M_PI + 0.1, 1e-12);
  EXPECT_NEAR(InverseKinematics(model, p, ElbowBranch::kUp, -6.0)(0), -2 * M_PI + 0.1, 1e-12);
}

TEST(ArmKinematicsTest, UnreachablePointsAreErrors) {
  const ArmModel model;
  auto expect_unreachable = [&](const Vector3& p, const std::string& needle) {
    try {
      InverseKinematics(model, p);
      FAIL() << "reached " << p.transpose();
    } catch (const UnreachableError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expect_unreachable(Vector3(0.4, 0.0, 0.04), "reach");
  expect_unreachable(Vector3(0.02, 0.0, 0.04), "reach");
  expect_unreachable(Vector3(0.0, 0.0, 0.2), "axis");
  expect_unreachable(Vector3(NAN, 0.0, 0.2), "finite");
  // The edge of the reach is reachable (stretched arm).
  EXPECT_TRUE(CompareMatrices(InverseKinematics(model, Vector3(0.302, 0, 0.04)), Vector3::Zero(), 1e-7));
}

}  // namespace
}  // namespace armtwin::sim
