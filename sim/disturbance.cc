#include "sim/disturbance.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "sim/id.h"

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
  using util::Require;
  const auto show = [](auto v) { return util::ShowValue(v); };
  Require(util::ValueOf<DisturbanceTarget>(util::NameOf(profile.target)).has_value(), "kind",
          util::Alternatives<DisturbanceTarget>(), show(static_cast<int>(profile.target)));
  Require(util::ValueOf<DisturbanceShape>(util::NameOf(profile.shape)).has_value(), "shape",
          util::Alternatives<DisturbanceShape>(), show(static_cast<int>(profile.shape)));
  const std::string shape = util::NameOf(profile.shape);
  const bool random = profile.shape == DisturbanceShape::kRandom || profile.shape == DisturbanceShape::kRandomHold;
  for (int i = 0; i < 6; ++i) {
    const double v = profile.values(i);
    const std::string key = "values[" + std::to_string(i) + "]";
    Require(std::isfinite(v), key, "finite", v);
    if (random) Require(v >= 0.0, key, ">= 0 (the bound of a " + shape + " disturbance)", v);
    if (profile.target == DisturbanceTarget::kJointTorque && i >= kNumJoints) {
      Require(v == 0.0, key, "0 for a joint_torque disturbance (only values 0-2 act)", v);
    }
  }
  Require(std::isfinite(profile.frequency), "frequency", "finite", profile.frequency);
  Require(std::isfinite(profile.phase), "phase", "finite", profile.phase);
  const double max_step = static_cast<double>(kMaxDisturbanceStep);
  Require(profile.start_step >= 0 && profile.start_step <= kMaxDisturbanceStep, "start_step",
          "in [0, " + show(max_step) + "]", show(profile.start_step));
  Require(profile.end_step == kOpenEnded ||
              (profile.end_step > profile.start_step && profile.end_step <= kMaxDisturbanceStep),
          "end_step", "-1 (open-ended) or in (start_step = " + show(profile.start_step) + ", " + show(max_step) + "]",
          show(profile.end_step));
  if (profile.shape == DisturbanceShape::kImpulse) {
    Require(profile.end_step != kOpenEnded, "end_step", "set (not -1) for an impulse", show(profile.end_step));
  }
  if (profile.shape == DisturbanceShape::kRandomHold) {
    Require(profile.hold_steps >= 1 && profile.hold_steps <= kMaxDisturbanceStep, "hold_steps",
            "in [1, " + show(max_step) + "] for random_hold", show(profile.hold_steps));
  }
  if (profile.shape == DisturbanceShape::kSine) {
    Require(profile.frequency > 0.0, "frequency", "> 0 Hz for a sine", profile.frequency);
  }
  // One rule for the fields a shape does not use: they are 0, or the
  // profile is rejected (a value there is a mistake, not a no-op).
  const auto unused = [&](bool ok, const char* key, const char* used_by, const std::string& value) {
    Require(ok, key, "0 for shape " + shape + " (only " + used_by + " uses it)", value);
  };
  const bool sine = profile.shape == DisturbanceShape::kSine;
  unused(sine || profile.frequency == 0.0, "frequency", "sine", show(profile.frequency));
  unused(sine || profile.phase == 0.0, "phase", "sine", show(profile.phase));
  unused(random || profile.seed == 0, "seed", "random or random_hold", show(profile.seed));
  unused(profile.shape == DisturbanceShape::kRandomHold || profile.hold_steps == 0, "hold_steps", "random_hold",
         show(profile.hold_steps));
}

void CheckMagnitude(const DisturbanceProfile& profile, double max_disturbance) {
  for (int i = 0; i < 6; ++i) {
    util::Require(std::abs(profile.values(i)) <= max_disturbance, "values[" + std::to_string(i) + "]",
                  "within +-" + util::ShowValue(max_disturbance) + " N*m or N (arm.max_disturbance)",
                  profile.values(i));
  }
}

DisturbanceProfile ToProfile(const DisturbanceRequest& request, std::int64_t current_step, double control_period,
                             double max_disturbance) {
  using util::Require;
  CheckId(request.id, "id");
  const std::string kind = util::NameOf(request.kind);
  const std::size_t n = request.values.size();
  if (request.kind == DisturbanceTarget::kJointTorque) {
    Require(n == 3 || n == 6, "values", "3 numbers for a joint_torque (or 6, the last 3 zero)",
            std::to_string(n) + " numbers");
  } else {
    Require(n == 6, "values", "6 numbers for an ee_wrench (force N, torque N*m)", std::to_string(n) + " numbers");
  }
  DisturbanceProfile p;
  p.target = request.kind;
  for (std::size_t i = 0; i < n; ++i) p.values(static_cast<int>(i)) = request.values[i];
  const bool bounded = request.end_step.has_value() && *request.end_step != kOpenEnded;
  p.shape = request.shape.value_or(bounded ? DisturbanceShape::kImpulse : DisturbanceShape::kConstant);
  if (request.now) {
    Require(std::isfinite(request.duration) && request.duration > 0.0 && request.duration <= kMaxNowDuration,
            "duration", "in (0, " + util::ShowValue(kMaxNowDuration) + "] s for a now disturbance", request.duration);
    Require(request.start_step == 0, "start_step", "0 for a now disturbance (its window is its duration)",
            util::ShowValue(request.start_step));
    Require(!request.end_step || *request.end_step == 0, "end_step",
            "0 or absent for a now disturbance (its window is its duration)", util::ShowValue(request.end_step.value_or(0)));
    Require(std::isfinite(control_period) && control_period > 0.0, "control_period", "> 0 s", control_period);
    p.start_step = current_step;
    p.end_step = current_step + static_cast<std::int64_t>(std::ceil(request.duration / control_period - 1e-9));
    if (p.shape == DisturbanceShape::kConstant) p.shape = DisturbanceShape::kImpulse;
  } else {
    Require(request.duration == 0.0, "duration", "0 unless now (a window in steps has no duration)",
            request.duration);
    p.start_step = request.start_step;
    p.end_step = request.end_step.value_or(kOpenEnded);
  }
  p.frequency = request.frequency;
  p.phase = request.phase;
  p.seed = request.seed;
  p.hold_steps = request.hold_steps;
  Validate(p);
  CheckMagnitude(p, max_disturbance);
  return p;
}

DisturbanceRequest ToRequest(const std::string& id, const DisturbanceProfile& profile) {
  DisturbanceRequest r;
  r.id = id;
  r.kind = profile.target;
  r.shape = profile.shape;
  r.values.assign(profile.values.data(), profile.values.data() + 6);
  r.start_step = profile.start_step;
  r.end_step = profile.end_step;
  r.frequency = profile.frequency;
  r.phase = profile.phase;
  r.seed = profile.seed;
  r.hold_steps = profile.hold_steps;
  return r;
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
