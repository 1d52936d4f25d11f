#include "sim/arm_dynamics.h"

#include <cmath>
#include <random>

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include "sim/analytic_twin.h"
#include "sim/arm_kinematics.h"
#include "test_util.h"

namespace armtwin::sim {
namespace {

using armtwin::testing::CompareMatrices;

std::vector<Vector3> Sample(int n, unsigned seed, double scale) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> u(-scale, scale);
  std::vector<Vector3> out;
  for (int i = 0; i < n; ++i) out.emplace_back(u(gen), u(gen), u(gen));
  return out;
}

// Kinetic energy summed link by link from the rigid-body definition,
// ½ m v_c² + ½ ωᵀ I_W ω, with the cylinder inertias written out here: an
// independent check of M(q).
double KineticEnergyFromLinks(const ArmModel& model, const Vector3& q, const Vector3& qd) {
  const auto X = LinkCenterPoses(model, q);
  const auto V = LinkCenterVelocities(model, q, qd);
  const Vector3 m = model.EffectiveMass();
  double energy = 0.0;
  for (int i = 0; i < 3; ++i) {
    const double r = model.link_radius(i), l = model.link_length(i);
    const double axial = 0.5 * m(i) * r * r, transverse = m(i) * (3 * r * r + l * l) / 12.0;
    const Vector3 diag = i == 0 ? Vector3(transverse, transverse, axial) : Vector3(axial, transverse, transverse);
    const Matrix3 I_W = X[i].linear() * diag.asDiagonal() * X[i].linear().transpose();
    energy += 0.5 * m(i) * V[i].v_WL.squaredNorm() + 0.5 * V[i].w_WL.dot(I_W * V[i].w_WL);
  }
  return energy;
}

TEST(ArmDynamicsTest, GravityKnownValues) {
  const ArmModel model;
  EXPECT_TRUE(CompareMatrices(GravityTorque(model, Vector3::Zero()), Vector3(0.0, 0.37289, 0.06468), 1e-12));
  // Hanging straight down, gravity exerts no torque.
  EXPECT_TRUE(CompareMatrices(GravityTorque(model, Vector3(0.7, -M_PI / 2, 0.0)), Vector3::Zero(), 1e-15));
}

TEST(ArmDynamicsTest, GravityIsTheGradientOfPotentialEnergy) {
  const ArmModel model;
  const double eps = 1e-6;
  for (const Vector3& q : Sample(30, 1, M_PI)) {
    Vector3 grad;
    for (int j = 0; j < 3; ++j) {
      const Vector3 dq = eps * Vector3::Unit(j);
      grad(j) = (PotentialEnergy(model, q + dq) - PotentialEnergy(model, q - dq)) / (2 * eps);
    }
    EXPECT_TRUE(CompareMatrices(GravityTorque(model, q), grad, 1e-9));
  }
}

TEST(ArmDynamicsTest, MassMatrixIsSymmetricPositiveDefiniteAndMatchesLinkEnergies) {
  ArmModel model;
  model.mass_scale = Vector3(1.0, 1.2, 0.8);
  const auto qs = Sample(40, 2, M_PI);
  const auto qds = Sample(40, 3, 2.0);
  for (std::size_t i = 0; i < qs.size(); ++i) {
    const Matrix3 M = MassMatrix(model, qs[i]);
    EXPECT_TRUE(CompareMatrices(M, M.transpose(), 0.0));
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<Matrix3>(M).eigenvalues().minCoeff(), 0.0);
    const double expected = KineticEnergyFromLinks(model, qs[i], qds[i]);
    EXPECT_NEAR(KineticEnergy(model, qs[i], qds[i]), expected, 1e-15 + 1e-12 * expected);
  }
}

TEST(ArmDynamicsTest, CoriolisMatrixTimesRateIsTheCoriolisTorque) {
  const ArmModel model;
  const auto qs = Sample(30, 4, M_PI);
  const auto qds = Sample(30, 5, 3.0);
  for (std::size_t i = 0; i < qs.size(); ++i) {
    EXPECT_TRUE(CompareMatrices(CoriolisMatrix(model, qs[i], qds[i]) * qds[i],
                                CoriolisTorque(model, qs[i], qds[i]), 1e-15));
  }
}

TEST(ArmDynamicsTest, MassMatrixRateMinusTwiceCoriolisIsSkewSymmetric) {
  const ArmModel model;
  const double eps = 1e-6;
  const auto qs = Sample(30, 6, M_PI);
  const auto qds = Sample(30, 7, 3.0);
  for (std::size_t i = 0; i < qs.size(); ++i) {
    const Matrix3 Mdot =
        (MassMatrix(model, qs[i] + eps * qds[i]) - MassMatrix(model, qs[i] - eps * qds[i])) / (2 * eps);
    const Matrix3 N = Mdot - 2.0 * CoriolisMatrix(model, qs[i], qds[i]);
    EXPECT_TRUE(CompareMatrices(N, -N.transpose(), 1e-10));
  }
}

TEST(ArmDynamicsTest, CoriolisTorqueFollowsFromTheLagrangian) {
  // C q̇ = Ṁ q̇ − ½ ∂(q̇ᵀ M q̇)/∂q, both by finite differences of M.
  const ArmModel model;
  const double eps = 1e-6;
  const auto qs = Sample(30, 8, M_PI);
  const auto qds = Sample(30, 9, 3.0);
  for (std::size_t i = 0; i < qs.size(); ++i) {
    const Vector3& q = qs[i];
    const Vector3& qd = qds[i];
    const Matrix3 Mdot = (MassMatrix(model, q + eps * qd) - MassMatrix(model, q - eps * qd)) / (2 * eps);
    Vector3 dT;
    for (int j = 0; j < 3; ++j) {
      const Vector3 dq = eps * Vector3::Unit(j);
      dT(j) = (KineticEnergy(model, q + dq, qd) - KineticEnergy(model, q - dq, qd)) / (2 * eps);
    }
    EXPECT_TRUE(CompareMatrices(CoriolisTorque(model, q, qd), Mdot * qd - dT, 1e-9));
  }
}

TEST(ArmDynamicsTest, ForwardAndInverseDynamicsAreInverses) {
  ArmModel model;
  model.viscous_friction = Vector3(0.001, 0.002, 0.003);
  const auto qs = Sample(30, 10, M_PI);
  const auto qds = Sample(30, 11, 3.0);
  const auto taus = Sample(30, 12, 1.0);
  for (std::size_t i = 0; i < qs.size(); ++i) {
    const Vector3 qdd = ForwardDynamics(model, qs[i], qds[i], taus[i]);
    EXPECT_TRUE(CompareMatrices(InverseDynamics(model, qs[i], qds[i], qdd), taus[i], 1e-12));
  }
}

TEST(ArmDynamicsTest, MassScaleScalesGravityLinkByLink) {
  ArmModel heavy;
  heavy.mass_scale = Vector3(1.0, 1.0, 2.0);
  const Vector3 g = GravityTorque(heavy, Vector3::Zero());
  EXPECT_NEAR(g(2), 2.0 * 0.06468, 1e-12);
  EXPECT_NEAR(g(1), 9.8 * (0.17 * 0.085 + 0.2 * 0.17 + 0.2 * 0.066), 1e-12);
}

// Energy with zero torque and no friction, RK4 at 0.1 ms over 2 s from a
// swinging, spinning start.
TEST(ArmDynamicsTest, EnergyIsConservedWithoutTorqueOrFriction) {
  const ArmModel model;
  TwinConfig fine;
  fine.ode_step = 1e-4;
  AnalyticTwin twin(model, fine);
  const Vector3 q0(0.0, 0.3, -0.6), qd0(2.0, -1.0, 1.5);
  twin.Reset(q0, qd0);
  const double e0 = KineticEnergy(model, q0, qd0) + PotentialEnergy(model, q0);
  double worst = 0.0;
  for (int k = 0; k < 200; ++k) {
    const TwinState& s = twin.Step({});
    worst = std::max(worst, std::abs(KineticEnergy(model, s.q, s.qd) + PotentialEnergy(model, s.q) - e0));
  }
  RecordProperty("analytic_energy_drift_J", std::to_string(worst));
  // Observed ≈ 1e-13 J of an energy scale ≈ 0.1 J.
  EXPECT_LT(worst, 1e-11);
}

TEST(ArmDynamicsTest, FrictionDissipatesEnergy) {
  ArmModel model;
  model.viscous_friction = Vector3(0.002, 0.002, 0.002);
  AnalyticTwin twin(model);
  twin.Reset(Vector3(0.0, 0.3, -0.6), Vector3(2.0, -1.0, 1.5));
  double previous = KineticEnergy(model, twin.state().q, twin.state().qd) + PotentialEnergy(model, twin.state().q);
  for (int k = 0; k < 100; ++k) {
    const TwinState& s = twin.Step({});
    const double e = KineticEnergy(model, s.q, s.qd) + PotentialEnergy(model, s.q);
    EXPECT_LT(e, previous);
    previous = e;
  }
}

}  // namespace
}  // namespace armtwin::sim
