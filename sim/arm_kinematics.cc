#include "sim/arm_kinematics.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace armtwin::sim {
namespace {

constexpr double kTwoPi = 2.0 * M_PI;

// The pitch axis of joints 2 and 3 in the world: the yawed −y axis.
Vector3 PitchAxis(double q1) { return Vector3(std::sin(q1), -std::cos(q1), 0.0); }

// Joint origins: joint 1 at the world origin, joint 2 (shoulder) at
// (0, 0, l1), joint 3 (elbow) at the end of link 2.
struct JointOrigins {
  Vector3 o1, o2, o3;
};

JointOrigins Origins(const ArmModel& model, const Vector3& q) {
  const double l1 = model.link_length(0), l2 = model.link_length(1);
  const double r_elbow = l2 * std::cos(q(1));
  return {Vector3::Zero(), Vector3(0.0, 0.0, l1),
          Vector3(r_elbow * std::cos(q(0)), r_elbow * std::sin(q(0)), l1 + l2 * std::sin(q(1)))};
}

}  // namespace

Vector3 ForwardKinematics(const ArmModel& model, const Vector3& q) {
  const double l1 = model.link_length(0), l2 = model.link_length(1), l3 = model.link_length(2);
  const double q23 = q(1) + q(2);
  const double r = l2 * std::cos(q(1)) + l3 * std::cos(q23);
  return Vector3(r * std::cos(q(0)), r * std::sin(q(0)),
                 l1 + l2 * std::sin(q(1)) + l3 * std::sin(q23));
}

Matrix3 PositionJacobian(const ArmModel& model, const Vector3& q) {
  const double l2 = model.link_length(1), l3 = model.link_length(2);
  const double c1 = std::cos(q(0)), s1 = std::sin(q(0));
  const double q23 = q(1) + q(2);
  const double r = l2 * std::cos(q(1)) + l3 * std::cos(q23);
  // ∂r/∂θ2 = −h2, ∂r/∂θ3 = −h3; ∂z/∂θ2 = g2, ∂z/∂θ3 = g3.
  const double h2 = l2 * std::sin(q(1)) + l3 * std::sin(q23), h3 = l3 * std::sin(q23);
  const double g2 = l2 * std::cos(q(1)) + l3 * std::cos(q23), g3 = l3 * std::cos(q23);
  Matrix3 J;
  J << -r * s1, -h2 * c1, -h3 * c1,
        r * c1, -h2 * s1, -h3 * s1,
        0.0,     g2,       g3;
  return J;
}

Matrix63 EndEffectorJacobian(const ArmModel& model, const Vector3& q) {
  Matrix63 J;
  J.topRows<3>() = PositionJacobian(model, q);
  const Vector3 a = PitchAxis(q(0));
  J.bottomRows<3>().col(0) = Vector3::UnitZ();
  J.bottomRows<3>().col(1) = a;
  J.bottomRows<3>().col(2) = a;
  return J;
}

Vector3 EndEffectorBiasAcceleration(const ArmModel& model, const Vector3& q,
                                    const Vector3& qd) {
  const double l2 = model.link_length(1), l3 = model.link_length(2);
  const double c1 = std::cos(q(0)), s1 = std::sin(q(0));
  const double c2 = std::cos(q(1)), s2 = std::sin(q(1));
  const double c23 = std::cos(q(1) + q(2)), s23 = std::sin(q(1) + q(2));
  const double w2 = qd(1), w23 = qd(1) + qd(2), w1 = qd(0);
  // In the yawed plane: radius r and height z, their rates, and their
  // accelerations with q̈ = 0.
  const double r = l2 * c2 + l3 * c23;
  const double r_dot = -l2 * s2 * w2 - l3 * s23 * w23;
  const double r_ddot = -l2 * c2 * w2 * w2 - l3 * c23 * w23 * w23;
  const double z_ddot = -l2 * s2 * w2 * w2 - l3 * s23 * w23 * w23;
  return Vector3(r_ddot * c1 - 2.0 * r_dot * s1 * w1 - r * c1 * w1 * w1,
                 r_ddot * s1 + 2.0 * r_dot * c1 * w1 - r * s1 * w1 * w1, z_ddot);
}

std::array<Eigen::Isometry3d, kNumJoints> LinkCenterPoses(const ArmModel& model,
                                                          const Vector3& q) {
  const double l1 = model.link_length(0), l2 = model.link_length(1), l3 = model.link_length(2);
  const Eigen::AngleAxisd yaw(q(0), Vector3::UnitZ());
  const Eigen::Matrix3d R_WL1 = yaw.toRotationMatrix();
  const Eigen::Matrix3d R_WL2 = R_WL1 * Eigen::AngleAxisd(q(1), -Vector3::UnitY()).toRotationMatrix();
  const Eigen::Matrix3d R_WL3 =
      R_WL1 * Eigen::AngleAxisd(q(1) + q(2), -Vector3::UnitY()).toRotationMatrix();
  const Vector3 p_WShoulder(0.0, 0.0, l1);
  std::array<Eigen::Isometry3d, kNumJoints> X;
  for (auto& x : X) x.setIdentity();
  X[0].linear() = R_WL1;
  X[0].translation() = Vector3(0.0, 0.0, 0.5 * l1);
  X[1].linear() = R_WL2;
  X[1].translation() = p_WShoulder + R_WL2.col(0) * (0.5 * l2);
  X[2].linear() = R_WL3;
  X[2].translation() = p_WShoulder + R_WL2.col(0) * l2 + R_WL3.col(0) * (0.5 * l3);
  return X;
}

std::array<LinkVelocity, kNumJoints> LinkCenterVelocities(const ArmModel& model,
                                                          const Vector3& q,
                                                          const Vector3& qd) {
  const auto X = LinkCenterPoses(model, q);
  const JointOrigins o = Origins(model, q);
  const Vector3 z = Vector3::UnitZ();
  const Vector3 a = PitchAxis(q(0));
  std::array<LinkVelocity, kNumJoints> v;
  v[0].w_WL = qd(0) * z;
  v[0].v_WL = Vector3::Zero();  // link 1's centre lies on the yaw axis
  v[1].w_WL = v[0].w_WL + qd(1) * a;
  v[1].v_WL = qd(0) * z.cross(X[1].translation() - o.o1) + qd(1) * a.cross(X[1].translation() - o.o2);
  v[2].w_WL = v[1].w_WL + qd(2) * a;
  v[2].v_WL = qd(0) * z.cross(X[2].translation() - o.o1) +
              qd(1) * a.cross(X[2].translation() - o.o2) +
              qd(2) * a.cross(X[2].translation() - o.o3);
  return v;
}

Vector3 InverseKinematics(const ArmModel& model, const Vector3& p_WE, ElbowBranch branch,
                          double q1_reference) {
  const double l1 = model.link_length(0), l2 = model.link_length(1), l3 = model.link_length(2);
  auto fail = [&](const std::string& why) {
    std::ostringstream msg;
    msg.precision(6);
    msg << "point (" << p_WE.x() << ", " << p_WE.y() << ", " << p_WE.z() << ") m is unreachable: "
        << why;
    throw UnreachableError(msg.str());
  };
  if (!AllFinite(p_WE)) fail("not finite");
  const double r = std::hypot(p_WE.x(), p_WE.y());
  if (r < 1e-9) fail("it lies on the joint-1 axis, where the yaw angle is undefined");
  const double z = p_WE.z() - l1;
  const double d2 = r * r + z * z;
  const double reach_min = std::abs(l2 - l3), reach_max = l2 + l3;
  double cos_q3 = (d2 - l2 * l2 - l3 * l3) / (2.0 * l2 * l3);
  // Points exactly on the boundary of the reach may round just past it.
  constexpr double kBoundarySlack = 1e-12;
  if (cos_q3 > 1.0 + kBoundarySlack || cos_q3 < -1.0 - kBoundarySlack) {
    std::ostringstream why;
    why << "its distance from the shoulder, " << std::sqrt(d2) << " m, is outside the reach ["
        << reach_min << ", " << reach_max << "] m";
    fail(why.str());
  }
  cos_q3 = std::clamp(cos_q3, -1.0, 1.0);
  const double q3 = (branch == ElbowBranch::kUp ? -1.0 : 1.0) * std::acos(cos_q3);
  double q2 = std::atan2(z, r) - std::atan2(l3 * std::sin(q3), l2 + l3 * std::cos(q3));
  q2 = std::remainder(q2, kTwoPi);
  if (q2 <= -M_PI) q2 += kTwoPi;
  const double yaw = std::atan2(p_WE.y(), p_WE.x());
  const double q1 = yaw + kTwoPi * std::round((q1_reference - yaw) / kTwoPi);
  return Vector3(q1, q2, q3);
}

}  // namespace armtwin::sim
