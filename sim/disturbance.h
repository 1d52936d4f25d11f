#pragma once

/// @file
/// External disturbance profiles (assumption A3: bounded), either as joint
/// torques τ_d or as an end-effector wrench in the world frame. A profile is
/// a shape (constant, impulse, sine, bounded random) inside a window of
/// control steps [start_step, end_step). The disturbance of step k acts
/// during the control period that takes the state from step k to k + 1.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "sim/types.h"
#include "util/schema.h"

namespace armtwin::sim {

/// Where a disturbance acts.
enum class DisturbanceTarget {
  /// Torques on the three joints, in N·m (values 0–2; 3–5 must be zero).
  kJointTorque,
  /// A wrench at the end effector in the world frame: force (N) in values
  /// 0–2, torque (N·m) in values 3–5.
  kEndEffectorWrench,
};

/// Their words in files, flags, JSON and logs: "joint_torque", "ee_wrench".
constexpr std::array<util::EnumName<DisturbanceTarget>, 2> Names(DisturbanceTarget) {
  return {{{DisturbanceTarget::kJointTorque, "joint_torque"}, {DisturbanceTarget::kEndEffectorWrench, "ee_wrench"}}};
}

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

/// Their words: "constant", "impulse", "sine", "random", "random_hold".
constexpr std::array<util::EnumName<DisturbanceShape>, 5> Names(DisturbanceShape) {
  return {{{DisturbanceShape::kConstant, "constant"},
           {DisturbanceShape::kImpulse, "impulse"},
           {DisturbanceShape::kSine, "sine"},
           {DisturbanceShape::kRandom, "random"},
           {DisturbanceShape::kRandomHold, "random_hold"}}};
}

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

/// The largest window step and block length any disturbance may name, and
/// the longest `now` duration, s: far beyond any episode, small enough
/// that no step count overflows.
inline constexpr std::int64_t kMaxDisturbanceStep = 1000000000;
inline constexpr double kMaxNowDuration = 1e6;

/// Throws std::invalid_argument "FIELD: must be RULE, got VALUE" for the
/// first rule `profile` breaks: a non-finite value or parameter, a negative
/// random bound, start_step outside [0, 1e9], end_step neither -1 nor in
/// (start_step, 1e9], an impulse without end_step, a sine with frequency
/// ≤ 0, a random_hold without hold_steps in [1, 1e9], or a field its target
/// or shape does not use that is not 0 (values 3–5 of a joint torque;
/// frequency and phase but for a sine; seed but for random and random_hold;
/// hold_steps but for random_hold).
void Validate(const DisturbanceProfile& profile);

/// Throws std::invalid_argument ("values[i]: must be within ...") when a
/// value's magnitude exceeds `max_disturbance` (N·m or N; the arm's
/// arm.max_disturbance).
void CheckMagnitude(const DisturbanceProfile& profile, double max_disturbance);

/// A disturbance as a client asks for it, before a twin places it: the
/// fields every door carries (a scenario entry, the DDS Disturbance
/// message, twin_view's form, twinctl's options), declared once here with
/// their units and checked by ToProfile alone, with one message per rule
/// whatever the door.
struct DisturbanceRequest {
  /// Its id: the key it is held, replaced and cancelled by (sim/id.h).
  std::string id;
  /// Where it acts.
  DisturbanceTarget kind = DisturbanceTarget::kJointTorque;
  /// Its shape; unset: impulse when the window has an end, else constant.
  std::optional<DisturbanceShape> shape;
  /// N·m for joint torques (3 numbers, or 6 with the last 3 zero), N then
  /// N·m for a wrench in the world frame (6).
  std::vector<double> values;
  /// Act now, for `duration` s of the current episode only, instead of in
  /// a window of steps of every episode (a constant becomes an impulse).
  bool now = false;
  /// s, `now` only.
  double duration = 0.0;
  /// The window in steps of every episode, [start_step, end_step); unset or
  /// -1 (kOpenEnded): to the end. Not for `now`.
  std::int64_t start_step = 0;
  std::optional<std::int64_t> end_step;
  /// Hz and rad, sine only.
  double frequency = 0.0;
  double phase = 0.0;
  /// random and random_hold only.
  Seed seed = 0;
  /// Steps a random_hold value holds, random_hold only.
  std::int64_t hold_steps = 0;

  /// Its keys (a scenario entry's, twin_view's body's); util/schema.h.
  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("id", &id);
    a->Visit("kind", &kind);
    a->Visit("shape", &shape);
    a->Visit("values", &values);
    a->Visit("now", &now);
    a->Visit("duration", &duration);
    a->Visit("start_step", &start_step);
    a->Visit("end_step", &end_step);
    a->Visit("frequency", &frequency);
    a->Visit("phase", &phase);
    a->Visit("seed", &seed);
    a->Visit("hold_steps", &hold_steps);
  }
};

/// The profile `request` asks for, a `now` window placed at `current_step`
/// over ceil(duration / control_period) steps. Checks, each with its own
/// message "FIELD: must be RULE, got VALUE": the id (sim/id.h), the number
/// of values for the kind, a `now` with a duration in (0, 1e6] s and no
/// window, a window with no duration, and then Validate and CheckMagnitude.
/// @throws std::invalid_argument for the first rule broken.
DisturbanceProfile ToProfile(const DisturbanceRequest& request, std::int64_t current_step, double control_period,
                             double max_disturbance);

/// The request that asks for `profile` under `id` (never `now`).
DisturbanceRequest ToRequest(const std::string& id, const DisturbanceProfile& profile);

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
