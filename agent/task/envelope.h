#pragma once

/// @file
/// The load envelope: the loads an arm must hold, declared in a file
/// (scenarios/envelope.yaml, docs/envelope.md), and scenarios drawn from it.
/// Every channel (a tip force in any direction, a tip torque in any
/// direction, torques at the joints), every shape (constant from any step,
/// a step on and off, piecewise random, an impulse, a sine) and pairs of
/// them at once. A draw is a function of (seed, index) alone: scenario i of
/// seed S is the same whatever the count.

#include <cstdint>
#include <string>
#include <vector>

#include "sim/disturbance.h"
#include "sim/types.h"
#include "util/schema.h"

namespace armtwin::agent {

/// A channel a load acts through.
enum class LoadChannel { kTipForce, kTipTorque, kJointTorque };
/// Their words: "tip_force", "tip_torque", "joint_torque".
constexpr std::array<util::EnumName<LoadChannel>, 3> Names(LoadChannel) {
  return {{{LoadChannel::kTipForce, "tip_force"},
           {LoadChannel::kTipTorque, "tip_torque"},
           {LoadChannel::kJointTorque, "joint_torque"}}};
}

/// A load's time shape.
enum class LoadShape { kConstant, kStep, kRandomHold, kImpulse, kSine };
/// Their words: "constant", "step", "random_hold", "impulse", "sine".
constexpr std::array<util::EnumName<LoadShape>, 5> Names(LoadShape) {
  return {{{LoadShape::kConstant, "constant"},
           {LoadShape::kStep, "step"},
           {LoadShape::kRandomHold, "random_hold"},
           {LoadShape::kImpulse, "impulse"},
           {LoadShape::kSine, "sine"}}};
}

/// The envelope's bounds (the `envelope:` mapping of its file).
struct EnvelopeConfig {
  /// Largest tip force, N, and tip torque, N·m, in any direction; largest
  /// torque at each joint, N·m: a constant, step, random or sine load.
  double tip_force = 1.5;
  double tip_torque = 0.5;
  double joint_torque = 0.4;
  /// An impulse's larger bounds: a push, N, and a knock, N·m (tip torque
  /// and each joint's), for at most impulse_duration s.
  double impulse_force = 2.0;
  double impulse_torque = 1.0;
  double impulse_duration = 0.5;
  /// A load's magnitude is uniform in [min_fraction, 1] × its bound.
  double min_fraction = 0.2;
  /// Piecewise random loads hold each value this long, s (uniform between).
  double min_hold = 0.2;
  double max_hold = 2.0;
  /// A sine's frequency, Hz (uniform between).
  double min_frequency = 0.1;
  double max_frequency = 2.0;
  /// The share of scenarios with two loads at once.
  double pair_fraction = 0.5;
  /// A constant or a step comes on at a step uniform in the first
  /// start_fraction of the episode (0: at step 0).
  double start_fraction = 0.5;
  /// The channels and shapes drawn from, each equally likely.
  std::vector<LoadChannel> channels = {LoadChannel::kTipForce, LoadChannel::kTipTorque, LoadChannel::kJointTorque};
  std::vector<LoadShape> shapes = {LoadShape::kConstant, LoadShape::kStep, LoadShape::kRandomHold,
                                   LoadShape::kImpulse, LoadShape::kSine};

  /// Its keys and checks (util/schema.h).
  template <typename Archive>
  void Serialize(Archive* a) {
    using util::Range;
    a->Visit("tip_force", &tip_force, Range::AtLeast(0.0, "N"));
    a->Visit("tip_torque", &tip_torque, Range::AtLeast(0.0, "N*m"));
    a->Visit("joint_torque", &joint_torque, Range::AtLeast(0.0, "N*m"));
    a->Visit("impulse_force", &impulse_force, Range::AtLeast(0.0, "N"));
    a->Visit("impulse_torque", &impulse_torque, Range::AtLeast(0.0, "N*m"));
    a->Visit("impulse_duration", &impulse_duration, Range::Above(0.0, "s"));
    a->Visit("min_fraction", &min_fraction, Range::Closed(0.0, 1.0));
    a->Visit("min_hold", &min_hold, Range::Above(0.0, "s"));
    a->Visit("max_hold", &max_hold, Range::Above(0.0, "s"));
    a->Visit("min_frequency", &min_frequency, Range::Above(0.0, "Hz"));
    a->Visit("max_frequency", &max_frequency, Range::Above(0.0, "Hz"));
    a->Visit("pair_fraction", &pair_fraction, Range::Closed(0.0, 1.0));
    a->Visit("start_fraction", &start_fraction, Range::Closed(0.0, 1.0));
    a->Visit("channels", &channels);
    a->Visit("shapes", &shapes);
  }
};

/// Reads the `envelope:` mapping of a YAML document and checks it (ranges,
/// min <= max, at least one channel and shape). @throws
/// std::invalid_argument naming the key.
EnvelopeConfig ParseEnvelope(const std::string& yaml_text);
/// The same from a file; errors start with its path.
EnvelopeConfig LoadEnvelope(const std::string& path);

/// One load of a drawn scenario: what it is, in words and as the request a
/// scenario file holds.
struct EnvelopeLoad {
  LoadChannel channel = LoadChannel::kTipForce;
  LoadShape shape = LoadShape::kConstant;
  /// Its peak magnitude: |F| N, |τ| N·m, or the largest joint's N·m.
  double magnitude = 0.0;
  sim::DisturbanceRequest request;
  /// "tip_force 1.2 N step, steps 300-900".
  std::string Describe() const;
};

/// One drawn scenario.
struct EnvelopeScenario {
  /// Its index, from 0.
  int index = 0;
  std::vector<EnvelopeLoad> loads;
  /// "tip_force 1.2 N step, steps 300-900; joint_torque 0.3 N*m sine, 1.5 Hz".
  std::string Describe() const;
};

/// Scenarios 0 … count − 1 of `seed` for an episode of `steps` control
/// periods of `control_period` s.
std::vector<EnvelopeScenario> DrawEnvelope(const EnvelopeConfig& config, std::uint64_t seed, int count,
                                           std::int64_t steps, double control_period);

/// A scenario file's text (sim/scenario.h's format), with a comment that
/// says what it is.
std::string ScenarioText(const EnvelopeScenario& scenario, std::uint64_t seed);

}  // namespace armtwin::agent
