#pragma once

/// @file
/// Fixed-size Eigen types used throughout sim/. The arm has three joints, so
/// joint-space quantities are 3-vectors and a wrench is a 6-vector; fixed
/// sizes make every size check a compile-time one.

#include <cstdint>

#include <Eigen/Core>

namespace armtwin::sim {

/// Number of joints of the arm.
inline constexpr int kNumJoints = 3;

/// Every seed of the project (the run's generator, a disturbance's): the
/// IDL's `unsigned long long`.
using Seed = std::uint64_t;

using Vector3 = Eigen::Vector3d;
using Matrix3 = Eigen::Matrix3d;
/// A wrench: force (N) then torque (N·m), both in the world frame. (dim 6)
using Vector6 = Eigen::Matrix<double, 6, 1>;
/// The geometric Jacobian: linear rows then angular rows. (dim 6×3)
using Matrix63 = Eigen::Matrix<double, 6, 3>;

/// True when every entry of `m` is finite (no NaN, no ±Inf).
template <typename Derived>
bool AllFinite(const Eigen::MatrixBase<Derived>& m) {
  return m.array().isFinite().all();
}

}  // namespace armtwin::sim
