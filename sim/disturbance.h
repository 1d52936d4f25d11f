#pragma once

/// @file
/// External disturbance profiles (assumption A3: bounded), either as joint
/// torques τ_d or as an end-effector wrench in the world frame. A profile is
/// a shape (constant, impulse, sine, bounded random) inside a window of
/// control steps [start_step, end_step). The disturbance of step k acts
/// during the control period that takes the state from step k to k + 1.

#include <cstdint>
#include <string>
#include <vector>

#include "sim/types.h"

namespace armtwin::sim {

/// Where a disturbance acts.
enum class DisturbanceTarget {
  /// Torques on the three joints, in N·m (values 0–2; 3–5 must be zero).
  kJointTorque,
  /// A wrench at the end effector in the world frame: force (N) in values
  /// 0–2, torque (N·m) in values 3–5.
  kEndEffectorWrench,
};

/// The time shape of a disturbance inside its window.
enum class DisturbanceShape {
  /// `values` at every step of the window (by default the whole episode).
  kConstant,
  /// `values` at every step of a finite window (end_step required).
  kImpulse,
  /// values ∘ sin(2π·frequency·t + phase), t = step · control period.
  kSine,
  /// Each component uniform in [−values_i, values_i], drawn afresh each
  /// step from (seed, step): the same seed gives the same sequence, in any
  /// order of evaluation.
  kRandom,
  /// Piecewise constant and random: the window is cut into blocks of
  /// `hold_steps` steps from start_step, and each block holds each
  /// component at a value uniform in [−values_i, values_i], drawn from
  /// (seed, episode, block). Every episode sees a fresh sequence of steps
  /// and pulses, the same for the same seed: training disturbances for a
  /// policy that must hold a sustained or sudden load, not white noise.
  kRandomHold,
};

/// Sentinel end_step: the window is open to the end of the episode.
inline constexpr std::int64_t kOpenEnded = -1;

/// One disturbance. A plain value type; Validate() checks it.
struct DisturbanceProfile {
  /// Where it acts.
  DisturbanceTarget target = DisturbanceTarget::kJointTorque;
  /// Its shape in time.
  DisturbanceShape shape = DisturbanceShape::kConstant;
  /// Magnitudes (constant, impulse), amplitudes (sine) or bounds (random);
  /// N·m for joint torques, N then N·m for a wrench. (dim 6)
  Vector6 values = Vector6::Zero();
  /// First control step at which it acts.
  std::int64_t start_step = 0;
  /// First control step at which it no longer acts, or kOpenEnded.
  std::int64_t end_step = kOpenEnded;
  /// Sine frequency in Hz (kSine only, > 0).
  double frequency = 0.0;
  /// Sine phase in rad (kSine only).
  double phase = 0.0;
  /// Generator seed (kRandom only); two random profiles with the same seed
  /// draw the same sequence, so give each its own.
  Seed seed = 0;
  /// Block length in control steps (kRandomHold only, >= 1).
  std::int64_t hold_steps = 0;

  /// True when `step` lies in [start_step, end_step).
  bool ActiveAt(std::int64_t step) const;
  /// The disturbance at `step` (zero outside the window). (dim 6)
  /// @param control_period seconds per step, for the sine's time.
  /// @param episode the episode the step belongs to (kRandomHold only).
  Vector6 ValueAt(std::int64_t step, double control_period, std::uint64_t episode = 0) const;
};

/// Throws std::invalid_argument naming the field when `profile` is invalid:
/// a non-finite value or parameter, a negative start_step, end_step not
/// after start_step, an impulse without end_step, a sine with frequency
/// ≤ 0, a random bound < 0, a random_hold without hold_steps >= 1, or a
/// field its target or shape does not use that is not 0 (values 3–5 of a
/// joint torque; frequency and phase but for a sine; seed but for random
/// and random_hold; hold_steps but for random_hold).
void Validate(const DisturbanceProfile& profile);

/// Parses "constant", "impulse", "sine", "random", "random_hold"; throws
/// std::invalid_argument listing them otherwise.
DisturbanceShape ParseDisturbanceShape(const std::string& name);
/// Parses "joint_torque", "ee_wrench"; throws std::invalid_argument otherwise.
DisturbanceTarget ParseDisturbanceTarget(const std::string& name);
/// The names ParseDisturbanceShape/ParseDisturbanceTarget accept.
std::string ToString(DisturbanceShape shape);
std::string ToString(DisturbanceTarget target);

/// The sum of several disturbances at one step, split by target.
struct DisturbanceSum {
  /// Total joint-space disturbance torque in N·m. (dim 3)
  Vector3 joint_torque = Vector3::Zero();
  /// Total end-effector wrench (force N, torque N·m) in the world frame. (dim 6)
  Vector6 wrench_WE = Vector6::Zero();
};

/// Sums the disturbances active at `step` of `episode`.
DisturbanceSum SumDisturbances(const std::vector<DisturbanceProfile>& profiles,
                               std::int64_t step, double control_period, std::uint64_t episode = 0);

}  // namespace armtwin::sim
