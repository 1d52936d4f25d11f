#pragma once

/// @file
/// Kinematics of the arm in the conventions of docs/architecture.md: world frame W with
/// z up; joint 1 yaws about +z at the origin; joints 2 and 3 pitch about the
/// yawed −y axis, so a positive angle lifts the link; θ2 = θ3 = 0 is the arm
/// stretched along the yawed x axis, joint 2 at (0, 0, l1).

#include <array>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

#include "sim/arm_model.h"
#include "sim/types.h"

namespace armtwin::sim {

/// Forward kinematics p_WE(q): the end-effector (tip of link 3) position in
/// the world frame, in m. With r = l2 cos θ2 + l3 cos(θ2+θ3):
/// p = (r cos θ1, r sin θ1, l1 + l2 sin θ2 + l3 sin(θ2+θ3)).
/// @param q joint angles in rad. (dim 3)
Vector3 ForwardKinematics(const ArmModel& model, const Vector3& q);

/// Position Jacobian J_v = ∂p_WE/∂q in m/rad. (dim 3×3)
Matrix3 PositionJacobian(const ArmModel& model, const Vector3& q);

/// Geometric Jacobian of the end effector in the world frame: rows 0–2 map q̇
/// to the tip's linear velocity (m/s), rows 3–5 to link 3's angular velocity
/// (rad/s). A world-frame wrench w = (f, t) applied at the tip is equivalent
/// to the joint torques Jᵀ w. (dim 6×3)
Matrix63 EndEffectorJacobian(const ArmModel& model, const Vector3& q);

/// The velocity-product term J̇_v(q, q̇) q̇ of the tip acceleration, in m/s²,
/// so that p̈_WE = J_v q̈ + J̇_v q̇. (dim 3)
Vector3 EndEffectorBiasAcceleration(const ArmModel& model, const Vector3& q,
                                    const Vector3& qd);

/// Pose of each link's centre of mass in the world frame. Link 1's local z
/// is its axis; links 2 and 3 have their axis along local x (pointing from
/// the proximal joint to the distal one). The array is indexed by link
/// (0 = link 1).
std::array<Eigen::Isometry3d, kNumJoints> LinkCenterPoses(const ArmModel& model,
                                                          const Vector3& q);

/// Linear (m/s) and angular (rad/s) velocity of a link's centre of mass in
/// the world frame.
struct LinkVelocity {
  /// Velocity of the centre of mass in m/s. (dim 3)
  Vector3 v_WL = Vector3::Zero();
  /// Angular velocity of the link in rad/s. (dim 3)
  Vector3 w_WL = Vector3::Zero();
};

/// Velocity of each link's centre of mass for joint rates q̇ (rad/s).
std::array<LinkVelocity, kNumJoints> LinkCenterVelocities(const ArmModel& model,
                                                          const Vector3& q,
                                                          const Vector3& qd);

/// Which of the two planar solutions inverse kinematics returns. kUp is the
/// elbow above the line from shoulder to tip (θ3 ≤ 0), the branch every
/// reference trajectory uses.
enum class ElbowBranch { kUp, kDown };

/// Thrown by InverseKinematics for a point the arm cannot reach (or one on
/// the joint-1 axis, where the yaw is undefined).
class UnreachableError : public std::domain_error {
 public:
  using std::domain_error::domain_error;
};

/// Analytic inverse kinematics: the joint angles (rad) whose tip is at
/// `p_WE` (m), on the given elbow branch, with θ1 taken in the front branch
/// (the tip in front of the shoulder, r ≥ 0) and unwrapped to the multiple
/// of 2π nearest `q1_reference`, so a path that turns the base stays
/// continuous. θ2 is in (−π, π].
/// @throws UnreachableError naming the point when its distance from the
///   shoulder is outside [|l2 − l3|, l2 + l3] or it lies within 1e-9 m of
///   the joint-1 axis.
Vector3 InverseKinematics(const ArmModel& model, const Vector3& p_WE,
                          ElbowBranch branch = ElbowBranch::kUp,
                          double q1_reference = 0.0);

}  // namespace armtwin::sim
