#pragma once

/// @file
/// The analytic rigid-body model of the arm (equation (1) of the paper):
/// M(q) q̈ + C(q, q̇) q̇ + G(q) = τ + τ_d + τ_f, with τ_f = −b∘q̇ the optional
/// viscous friction. Links are solid cylinders of the effective masses
/// (ArmModel::EffectiveMass), centre of mass at the centroid.

#include "sim/arm_model.h"
#include "sim/types.h"

namespace armtwin::sim {

/// Joint-space mass matrix M(q) in kg·m². Symmetric positive definite, and
/// block diagonal: the yaw joint does not couple inertially to the pitch
/// joints of this arm. (dim 3×3)
Matrix3 MassMatrix(const ArmModel& model, const Vector3& q);

/// Coriolis/centrifugal matrix C(q, q̇) from the Christoffel symbols of M, in
/// kg·m²/s, so that Ṁ − 2C is skew-symmetric. (dim 3×3)
Matrix3 CoriolisMatrix(const ArmModel& model, const Vector3& q, const Vector3& qd);

/// Coriolis/centrifugal torque C(q, q̇) q̇ in N·m. (dim 3)
Vector3 CoriolisTorque(const ArmModel& model, const Vector3& q, const Vector3& qd);

/// Gravity torque G(q) in N·m: the torque gravity exerts is −G. For Table I,
/// G(0) = (0, 0.37289, 0.06468) N·m. (dim 3)
Vector3 GravityTorque(const ArmModel& model, const Vector3& q);

/// Viscous friction torque τ_f = −b∘q̇ in N·m (zero by default). (dim 3)
Vector3 FrictionTorque(const ArmModel& model, const Vector3& qd);

/// Forward dynamics q̈ = M⁻¹(τ − C q̇ − G + τ_f), in rad/s².
/// @param tau total applied joint torque in N·m: actuator plus disturbance
///   (τ + τ_d), already saturated where that applies. (dim 3)
Vector3 ForwardDynamics(const ArmModel& model, const Vector3& q, const Vector3& qd,
                        const Vector3& tau);

/// Inverse dynamics τ = M q̈ + C q̇ + G − τ_f in N·m: the joint torque that
/// produces acceleration `qdd` (rad/s²) at (q, q̇).
Vector3 InverseDynamics(const ArmModel& model, const Vector3& q, const Vector3& qd,
                        const Vector3& qdd);

/// Kinetic energy ½ q̇ᵀ M(q) q̇ in J.
double KineticEnergy(const ArmModel& model, const Vector3& q, const Vector3& qd);

/// Potential energy g Σ m_i z_i in J, with z_i the height of link i's centre
/// of mass (zero at the world origin).
double PotentialEnergy(const ArmModel& model, const Vector3& q);

}  // namespace armtwin::sim
