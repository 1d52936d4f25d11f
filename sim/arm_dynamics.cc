#include "sim/arm_dynamics.h"

#include <array>
#include <cmath>

#include <Eigen/Cholesky>

namespace armtwin::sim {
namespace {

// Inertial constants of the three cylinders, effective masses included.
// Links 2 and 3: axial inertia A = m r²/2 about the link's axis, transverse
// inertia T = m (3r² + l²)/12 about any axis through the centre normal to
// it. Link 1 only spins about its own axis (z): A1.
struct Inertia {
  double m2, m3;
  double lc2, lc3;  // distance from the proximal joint to the centre of mass
  double l2;
  double A1, A2, A3, T2, T3;
};

Inertia InertiaOf(const ArmModel& model) {
  const Vector3 m = model.EffectiveMass();
  const Vector3& l = model.link_length;
  const Vector3& r = model.link_radius;
  Inertia in{};
  in.m2 = m(1);
  in.m3 = m(2);
  in.lc2 = 0.5 * l(1);
  in.lc3 = 0.5 * l(2);
  in.l2 = l(1);
  in.A1 = 0.5 * m(0) * r(0) * r(0);
  in.A2 = 0.5 * m(1) * r(1) * r(1);
  in.A3 = 0.5 * m(2) * r(2) * r(2);
  in.T2 = m(1) * (3.0 * r(1) * r(1) + l(1) * l(1)) / 12.0;
  in.T3 = m(2) * (3.0 * r(2) * r(2) + l(2) * l(2)) / 12.0;
  return in;
}

// ∂M/∂q_i for i = 0, 1, 2 (∂M/∂q_0 = 0: nothing depends on the yaw).
std::array<Matrix3, kNumJoints> MassMatrixDerivatives(const Inertia& in, const Vector3& q) {
  const double q2 = q(1), q23 = q(1) + q(2);
  const double rho3 = in.l2 * std::cos(q2) + in.lc3 * std::cos(q23);
  const double mixed = -in.m3 * in.l2 * in.lc3 * std::sin(q(2));
  std::array<Matrix3, kNumJoints> dM;
  for (auto& d : dM) d.setZero();
  dM[1](0, 0) = (in.A2 - in.T2) * std::sin(2.0 * q2) - in.m2 * in.lc2 * in.lc2 * std::sin(2.0 * q2) +
                (in.A3 - in.T3) * std::sin(2.0 * q23) +
                2.0 * in.m3 * rho3 * (-in.l2 * std::sin(q2) - in.lc3 * std::sin(q23));
  dM[2](0, 0) = (in.A3 - in.T3) * std::sin(2.0 * q23) +
                2.0 * in.m3 * rho3 * (-in.lc3 * std::sin(q23));
  dM[2](1, 1) = 2.0 * mixed;
  dM[2](1, 2) = dM[2](2, 1) = mixed;
  return dM;
}

}  // namespace

Matrix3 MassMatrix(const ArmModel& model, const Vector3& q) {
  const Inertia in = InertiaOf(model);
  const double q2 = q(1), q23 = q(1) + q(2);
  const double s2 = std::sin(q2), c2 = std::cos(q2), s23 = std::sin(q23), c23 = std::cos(q23);
  const double rho2 = in.lc2 * c2;
  const double rho3 = in.l2 * c2 + in.lc3 * c23;
  Matrix3 M = Matrix3::Zero();
  // Yaw: link 1 spins about its axis; links 2 and 3 see the yaw rate split
  // into components along (sin φ) and across (cos φ) their axes, plus the
  // orbit of their centres at radius ρ.
  M(0, 0) = in.A1 + in.A2 * s2 * s2 + in.T2 * c2 * c2 + in.m2 * rho2 * rho2 + in.A3 * s23 * s23 +
            in.T3 * c23 * c23 + in.m3 * rho3 * rho3;
  // Pitch: the planar two-link arm.
  const double c3 = std::cos(q(2));
  M(2, 2) = in.T3 + in.m3 * in.lc3 * in.lc3;
  M(1, 2) = M(2, 1) = M(2, 2) + in.m3 * in.l2 * in.lc3 * c3;
  M(1, 1) = in.T2 + in.m2 * in.lc2 * in.lc2 + in.T3 +
            in.m3 * (in.l2 * in.l2 + in.lc3 * in.lc3 + 2.0 * in.l2 * in.lc3 * c3);
  return M;
}

Matrix3 CoriolisMatrix(const ArmModel& model, const Vector3& q, const Vector3& qd) {
  const auto dM = MassMatrixDerivatives(InertiaOf(model), q);
  // C_kj = Σ_i Γ_ijk q̇_i with Γ_ijk = ½(∂M_kj/∂q_i + ∂M_ki/∂q_j − ∂M_ij/∂q_k).
  Matrix3 C = Matrix3::Zero();
  for (int k = 0; k < kNumJoints; ++k) {
    for (int j = 0; j < kNumJoints; ++j) {
      double c = 0.0;
      for (int i = 0; i < kNumJoints; ++i) {
        c += 0.5 * (dM[i](k, j) + dM[j](k, i) - dM[k](i, j)) * qd(i);
      }
      C(k, j) = c;
    }
  }
  return C;
}

Vector3 CoriolisTorque(const ArmModel& model, const Vector3& q, const Vector3& qd) {
  // Closed form of C(q, q̇) q̇ (the Christoffel sum contracted twice).
  const auto dM = MassMatrixDerivatives(InertiaOf(model), q);
  const double w1 = qd(0), w2 = qd(1), w3 = qd(2);
  return Vector3((dM[1](0, 0) * w2 + dM[2](0, 0) * w3) * w1,
                 -0.5 * dM[1](0, 0) * w1 * w1 + (dM[2](1, 1) * w2 + dM[2](1, 2) * w3) * w3,
                 -0.5 * dM[2](0, 0) * w1 * w1 - 0.5 * dM[2](1, 1) * w2 * w2);
}

Vector3 GravityTorque(const ArmModel& model, const Vector3& q) {
  const Vector3 m = model.EffectiveMass();
  const double l2 = model.link_length(1), lc2 = 0.5 * l2, lc3 = 0.5 * model.link_length(2);
  const double g = model.gravity;
  const double c2 = std::cos(q(1)), c23 = std::cos(q(1) + q(2));
  const double g3 = g * m(2) * lc3 * c23;
  return Vector3(0.0, g * (m(1) * lc2 + m(2) * l2) * c2 + g3, g3);
}

Vector3 FrictionTorque(const ArmModel& model, const Vector3& qd) {
  return -model.viscous_friction.cwiseProduct(qd);
}

Vector3 ForwardDynamics(const ArmModel& model, const Vector3& q, const Vector3& qd,
                        const Vector3& tau) {
  const Vector3 rhs =
      tau - CoriolisTorque(model, q, qd) - GravityTorque(model, q) + FrictionTorque(model, qd);
  // M is symmetric positive definite: Cholesky (LLT) is exact and cheapest.
  return MassMatrix(model, q).llt().solve(rhs);
}

Vector3 InverseDynamics(const ArmModel& model, const Vector3& q, const Vector3& qd,
                        const Vector3& qdd) {
  return MassMatrix(model, q) * qdd + CoriolisTorque(model, q, qd) + GravityTorque(model, q) -
         FrictionTorque(model, qd);
}

double KineticEnergy(const ArmModel& model, const Vector3& q, const Vector3& qd) {
  return 0.5 * qd.dot(MassMatrix(model, q) * qd);
}

double PotentialEnergy(const ArmModel& model, const Vector3& q) {
  const Vector3 m = model.EffectiveMass();
  const double l1 = model.link_length(0), l2 = model.link_length(1), l3 = model.link_length(2);
  const double z1 = 0.5 * l1;
  const double z2 = l1 + 0.5 * l2 * std::sin(q(1));
  const double z3 = l1 + l2 * std::sin(q(1)) + 0.5 * l3 * std::sin(q(1) + q(2));
  return model.gravity * (m(0) * z1 + m(1) * z2 + m(2) * z3);
}

}  // namespace armtwin::sim
