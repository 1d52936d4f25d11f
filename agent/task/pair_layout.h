#pragma once

/// @file
/// Which joints each actor–critic pair owns, and how its state vector is
/// laid out: said once, for the task's states (agent/task/tracking_task.cc), the
/// rewards (ComputeRewards) and the trainer (action sizes and scales, the
/// torque vector, whose terminal state a joint limit is).
///
/// Pair 1 drives joints 2 and 3 (0-based 1, 2), pair 2 joint 1 (0-based 0).
/// A pair's state is [e, ė, ∫e] of its joints, one block each in the order
/// of its joints, then optionally the reference features, then optionally
/// the load features (its joints' applied torques, then their
/// accelerations), then optionally the reference's accelerations at its
/// joints: s1 = [e2, e3, ė2, ė3, ∫e2, ∫e3, ...], s2 = [e1, ė1, ∫e1, ...].

#include <array>

#include "agent/rl/types.h"
#include "sim/types.h"

namespace armtwin::agent {

/// One pair's joints (0-based), in the order of its actions and of each
/// block of its state.
template <int N>
struct PairJoints {
  std::array<int, N> joints;

  /// Its number of joints: of actions, and of entries in a state block.
  static constexpr int size() { return N; }

  /// Whether `joint` is this pair's: a limit of it ends the pair's episode
  /// as a terminal state (for the other pair the episode is only cut short).
  constexpr bool Owns(int joint) const {
    for (int j : joints) {
      if (j == joint) return true;
    }
    return false;
  }

  /// Its joints' entries of a joint-space vector, in its order. (dim N)
  Eigen::Matrix<double, N, 1> Of(const sim::Vector3& v) const {
    Eigen::Matrix<double, N, 1> out;
    for (int i = 0; i < N; ++i) out(i) = v(joints[i]);
    return out;
  }

  /// Its actor's output bound, from the per-joint action scale (N·m). (dim N)
  Vector Scale(const sim::Vector3& action_scale) const {
    Vector scale(N);
    for (int i = 0; i < N; ++i) scale(i) = static_cast<float>(action_scale(joints[i]));
    return scale;
  }

  /// Writes `action` (dim N) into its joints' entries of `torque`.
  void Place(const Vector& action, sim::Vector3* torque) const {
    for (int i = 0; i < N; ++i) (*torque)(joints[i]) = action(i);
  }
};

/// Pair 1: joints 2 and 3.
inline constexpr PairJoints<2> kPair1{{1, 2}};
/// Pair 2: joint 1.
inline constexpr PairJoints<1> kPair2{{0}};

/// The joint torque vector (joint order) of both actors' outputs: pair 1's
/// a1 (dim 2) and pair 2's a2 (dim 1; zeros while pair 2 does not act).
inline sim::Vector3 JointTorque(const Vector& a1, const Vector& a2) {
  sim::Vector3 torque;
  kPair1.Place(a1, &torque);
  kPair2.Place(a2, &torque);
  return torque;
}

/// Number of reference features (ObservationConfig::desired): sin and cos
/// of θd2 and θd2 + θd3, and the three desired rates.
inline constexpr int kDesiredFeatures = 7;

/// Where the parts of one pair's state start, and its size.
struct StateLayout {
  int error = 0, rate = 0, integral = 0;
  /// The reference features; −1 when the state has none.
  int desired = -1;
  /// The load features (size 2 × joints); −1 when the state has none.
  int load = -1;
  /// The reference's accelerations (size joints); −1 when the state has none.
  int desired_acceleration = -1;
  /// The commanded torque that has not acted yet (size joints); −1 when the
  /// state has none.
  int pending = -1;
  /// How late the last command acted, in periods (size 1); −1 when the
  /// state has none.
  int lateness = -1;
  /// The last change of the torque that acted and the acceleration of the
  /// period before the last (size 2 × joints); −1 when the state has none.
  int trend = -1;
  int size = 0;
};

/// The layout of a pair of `joints` joints, with or without the reference,
/// the load and the reference-acceleration features, and the rest in order.
constexpr StateLayout LayoutOf(int joints, bool desired, bool load, bool desired_acceleration = false,
                               bool pending = false, bool lateness = false, bool trend = false) {
  const int blocks = 3 * joints;
  const int after_desired = blocks + (desired ? kDesiredFeatures : 0);
  const int after_load = after_desired + (load ? 2 * joints : 0);
  StateLayout l;
  l.error = 0;
  l.rate = joints;
  l.integral = 2 * joints;
  l.desired = desired ? blocks : -1;
  l.load = load ? after_desired : -1;
  l.desired_acceleration = desired_acceleration ? after_load : -1;
  const int after_acceleration = after_load + (desired_acceleration ? joints : 0);
  l.pending = pending ? after_acceleration : -1;
  const int after_pending = after_acceleration + (pending ? joints : 0);
  l.lateness = lateness ? after_pending : -1;
  const int after_lateness = after_pending + (lateness ? 1 : 0);
  l.trend = trend ? after_lateness : -1;
  l.size = after_lateness + (trend ? 2 * joints : 0);
  return l;
}

}  // namespace armtwin::agent
