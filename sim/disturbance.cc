#include "sim/disturbance.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace armtwin::sim {
namespace {

constexpr double kTwoPi = 2.0 * M_PI;

// SplitMix64's output function (Steele, Lea, Flood 2014): a bijective 64-bit
// mix with full avalanche.
std::uint64_t SplitMix64(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// A uniform number in [−1, 1) that depends only on (seed, step, component):
// a counter-based generator, so values come out the same in any evaluation
// order and no state is kept between calls.
double UniformSymmetric(Seed seed, std::int64_t step, int component) {
  std::uint64_t h = SplitMix64(seed);
  h = SplitMix64(h ^ static_cast<std::uint64_t>(step));
  h = SplitMix64(h ^ static_cast<std::uint64_t>(component));
  // The top 53 bits give a double in [0, 1) with every value equally likely.
  const double unit = static_cast<double>(h >> 11) * 0x1.0p-53;
  return 2.0 * unit - 1.0;
}

[[noreturn]] void Invalid(const std::string& message) {
  throw std::invalid_argument("disturbance." + message);
}

}  // namespace

bool DisturbanceProfile::ActiveAt(std::int64_t step) const {
  return step >= start_step && (end_step == kOpenEnded || step < end_step);
}

Vector6 DisturbanceProfile::ValueAt(std::int64_t step, double control_period, std::uint64_t episode) const {
  if (!ActiveAt(step)) return Vector6::Zero();
  switch (shape) {
    case DisturbanceShape::kConstant:
    case DisturbanceShape::kImpulse:
      return values;
    case DisturbanceShape::kSine: {
      const double t = static_cast<double>(step) * control_period;
      return values * std::sin(kTwoPi * frequency * t + phase);
    }
    case DisturbanceShape::kRandom: {
      Vector6 out;
      for (int i = 0; i < 6; ++i) out(i) = values(i) * UniformSymmetric(seed, step, i);
      return out;
    }
    case DisturbanceShape::kRandomHold: {
      // A stream of its own per episode, then one draw per block.
      const std::uint64_t stream = SplitMix64(SplitMix64(seed) ^ episode);
      const std::int64_t block = (step - start_step) / std::max<std::int64_t>(hold_steps, 1);
      Vector6 out;
      for (int i = 0; i < 6; ++i) out(i) = values(i) * UniformSymmetric(stream, block, i);
      return out;
    }
  }
  return Vector6::Zero();  // unreachable for a valid shape
}

void Validate(const DisturbanceProfile& profile) {
  if (profile.target != DisturbanceTarget::kJointTorque &&
      profile.target != DisturbanceTarget::kEndEffectorWrench) {
    Invalid("target (" + std::to_string(static_cast<int>(profile.target)) +
            ") is not joint_torque or ee_wrench");
  }
  if (profile.shape != DisturbanceShape::kConstant && profile.shape != DisturbanceShape::kImpulse &&
      profile.shape != DisturbanceShape::kSine && profile.shape != DisturbanceShape::kRandom &&
      profile.shape != DisturbanceShape::kRandomHold) {
    Invalid("shape (" + std::to_string(static_cast<int>(profile.shape)) +
            ") is not constant, impulse, sine, random or random_hold");
  }
  const bool random = profile.shape == DisturbanceShape::kRandom || profile.shape == DisturbanceShape::kRandomHold;
  for (int i = 0; i < 6; ++i) {
    const double v = profile.values(i);
    std::ostringstream field;
    field << "values[" << i << "] (" << v << ")";
    if (!std::isfinite(v)) Invalid(field.str() + " must be finite");
    if (random && v < 0.0) {
      Invalid(field.str() + " must be >= 0: it is the bound of a random disturbance");
    }
    if (profile.target == DisturbanceTarget::kJointTorque && i >= kNumJoints && v != 0.0) {
      Invalid(field.str() + " must be 0 for a joint_torque disturbance (only values 0-2 act)");
    }
  }
  if (!std::isfinite(profile.frequency)) {
    std::ostringstream msg;
    msg << "frequency (" << profile.frequency << ") must be finite";
    Invalid(msg.str());
  }
  if (!std::isfinite(profile.phase)) {
    std::ostringstream msg;
    msg << "phase (" << profile.phase << ") must be finite";
    Invalid(msg.str());
  }
  if (profile.start_step < 0) {
    Invalid("start_step (" + std::to_string(profile.start_step) + ") must be >= 0");
  }
  if (profile.end_step != kOpenEnded && profile.end_step <= profile.start_step) {
    Invalid("end_step (" + std::to_string(profile.end_step) + ") must be > start_step (" +
            std::to_string(profile.start_step) + ") or kOpenEnded (-1)");
  }
  if (profile.shape == DisturbanceShape::kImpulse && profile.end_step == kOpenEnded) {
    Invalid("end_step must be set (not open-ended) for an impulse");
  }
  if (profile.shape == DisturbanceShape::kRandomHold && profile.hold_steps < 1) {
    Invalid("hold_steps (" + std::to_string(profile.hold_steps) + ") must be >= 1 for random_hold");
  }
  if (profile.shape == DisturbanceShape::kSine && !(profile.frequency > 0.0)) {
    std::ostringstream msg;
    msg << "frequency (" << profile.frequency << " Hz) must be > 0 for a sine";
    Invalid(msg.str());
  }
  // One rule for the fields a shape does not use: they are 0, or the
  // profile is rejected (a value there is a mistake, not a no-op).
  const std::string shape = ToString(profile.shape);
  const auto unused = [&shape](const std::string& field, const std::string& used_by) {
    Invalid(field + " must be 0 for a " + shape + " disturbance (only " + used_by + " uses it)");
  };
  const bool sine = profile.shape == DisturbanceShape::kSine;
  if (!sine && profile.frequency != 0.0) {
    std::ostringstream field;
    field << "frequency (" << profile.frequency << ")";
    unused(field.str(), "sine");
  }
  if (!sine && profile.phase != 0.0) {
    std::ostringstream field;
    field << "phase (" << profile.phase << ")";
    unused(field.str(), "sine");
  }
  if (!random && profile.seed != 0) unused("seed (" + std::to_string(profile.seed) + ")", "random or random_hold");
  if (profile.shape != DisturbanceShape::kRandomHold && profile.hold_steps != 0) {
    unused("hold_steps (" + std::to_string(profile.hold_steps) + ")", "random_hold");
  }
}

DisturbanceShape ParseDisturbanceShape(const std::string& name) {
  for (DisturbanceShape shape : {DisturbanceShape::kConstant, DisturbanceShape::kImpulse,
                                 DisturbanceShape::kSine, DisturbanceShape::kRandom,
                                 DisturbanceShape::kRandomHold}) {
    if (name == ToString(shape)) return shape;
  }
  throw std::invalid_argument("unknown disturbance shape '" + name +
                              "' (expected constant, impulse, sine, random or random_hold)");
}

DisturbanceTarget ParseDisturbanceTarget(const std::string& name) {
  for (DisturbanceTarget target :
       {DisturbanceTarget::kJointTorque, DisturbanceTarget::kEndEffectorWrench}) {
    if (name == ToString(target)) return target;
  }
  throw std::invalid_argument("unknown disturbance target '" + name +
                              "' (expected joint_torque or ee_wrench)");
}

std::string ToString(DisturbanceShape shape) {
  switch (shape) {
    case DisturbanceShape::kConstant:
      return "constant";
    case DisturbanceShape::kImpulse:
      return "impulse";
    case DisturbanceShape::kSine:
      return "sine";
    case DisturbanceShape::kRandom:
      return "random";
    case DisturbanceShape::kRandomHold:
      return "random_hold";
  }
  throw std::invalid_argument("unknown DisturbanceShape " +
                              std::to_string(static_cast<int>(shape)));
}

std::string ToString(DisturbanceTarget target) {
  switch (target) {
    case DisturbanceTarget::kJointTorque:
      return "joint_torque";
    case DisturbanceTarget::kEndEffectorWrench:
      return "ee_wrench";
  }
  throw std::invalid_argument("unknown DisturbanceTarget " +
                              std::to_string(static_cast<int>(target)));
}

DisturbanceSum SumDisturbances(const std::vector<DisturbanceProfile>& profiles,
                               std::int64_t step, double control_period, std::uint64_t episode) {
  DisturbanceSum sum;
  for (const DisturbanceProfile& profile : profiles) {
    if (!profile.ActiveAt(step)) continue;
    const Vector6 value = profile.ValueAt(step, control_period, episode);
    if (profile.target == DisturbanceTarget::kJointTorque) {
      sum.joint_torque += value.head<kNumJoints>();
    } else {
      sum.wrench_WE += value;
    }
  }
  return sum;
}

}  // namespace armtwin::sim
