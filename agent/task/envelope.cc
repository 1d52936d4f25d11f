#include "agent/task/envelope.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

#include "agent/rl/rng.h"
#include "util/file.h"
#include "util/schema_yaml.h"

namespace armtwin::agent {
namespace {

constexpr double kTwoPi = 6.283185307179586;

// Scenario files keep 4 decimals: what a reader reads back is what was drawn.
double Round4(double x) { return std::round(x * 1e4) / 1e4; }

std::string Number(double x) {
  char text[32];
  std::snprintf(text, sizeof(text), "%g", x);
  return text;
}

const char* Unit(LoadChannel c) { return c == LoadChannel::kTipForce ? "N" : "N*m"; }

// The generator of scenario `index` of `seed`: its own stream, so that a
// scenario does not depend on how many were drawn before it.
Rng ScenarioRng(std::uint64_t seed, int index) {
  // SplitMix64 of the pair: neighbouring seeds and indices give unrelated streams.
  std::uint64_t z = seed * 0x9E3779B97F4A7C15ULL + static_cast<std::uint64_t>(index) + 0x632BE59BD9B4E019ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return Rng(z ^ (z >> 31));
}

// A direction: uniform on the sphere (tip loads), or a joint vector whose
// largest entry is ±1 (joint loads).
sim::Vector3 Direction(LoadChannel channel, Rng& rng) {
  if (channel == LoadChannel::kJointTorque) {
    sim::Vector3 u(rng.Uniform(-1.0, 1.0), rng.Uniform(-1.0, 1.0), rng.Uniform(-1.0, 1.0));
    const double largest = u.cwiseAbs().maxCoeff();
    return largest > 0.0 ? sim::Vector3(u / largest) : sim::Vector3(1.0, 0.0, 0.0);
  }
  sim::Vector3 u(rng.Normal(), rng.Normal(), rng.Normal());
  const double norm = u.norm();
  return norm > 0.0 ? sim::Vector3(u / norm) : sim::Vector3(0.0, 0.0, 1.0);
}

double Bound(const EnvelopeConfig& c, LoadChannel channel, LoadShape shape) {
  if (shape == LoadShape::kImpulse) return channel == LoadChannel::kTipForce ? c.impulse_force : c.impulse_torque;
  switch (channel) {
    case LoadChannel::kTipForce: return c.tip_force;
    case LoadChannel::kTipTorque: return c.tip_torque;
    case LoadChannel::kJointTorque: return c.joint_torque;
  }
  return 0.0;
}

EnvelopeLoad DrawLoad(const EnvelopeConfig& c, const std::string& id, std::int64_t steps, double period, Rng& rng) {
  EnvelopeLoad load;
  load.channel = c.channels[rng.UniformIndex(c.channels.size())];
  load.shape = c.shapes[rng.UniformIndex(c.shapes.size())];
  const double bound = Bound(c, load.channel, load.shape);
  load.magnitude = Round4(bound * rng.Uniform(c.min_fraction, 1.0));
  const sim::Vector3 v = load.magnitude * Direction(load.channel, rng);
  sim::DisturbanceRequest& r = load.request;
  r.id = id;
  r.kind = load.channel == LoadChannel::kJointTorque ? sim::DisturbanceTarget::kJointTorque
                                                      : sim::DisturbanceTarget::kEndEffectorWrench;
  r.values.assign(6, 0.0);
  const int at = load.channel == LoadChannel::kTipTorque ? 3 : 0;
  for (int i = 0; i < 3; ++i) r.values[static_cast<std::size_t>(at + i)] = Round4(v(i));
  if (r.kind == sim::DisturbanceTarget::kJointTorque) r.values.resize(3);
  const auto steps_of = [&](double seconds) { return std::max<std::int64_t>(1, std::llround(seconds / period)); };
  const auto uniform_step = [&](std::int64_t lo, std::int64_t hi) {  // [lo, hi]
    return lo + static_cast<std::int64_t>(rng.UniformIndex(static_cast<std::uint64_t>(std::max<std::int64_t>(hi - lo, 0) + 1)));
  };
  const auto last_start = static_cast<std::int64_t>(std::floor(static_cast<double>(steps) * c.start_fraction));
  switch (load.shape) {
    case LoadShape::kConstant:
      r.shape = sim::DisturbanceShape::kConstant;
      r.start_step = uniform_step(0, last_start);
      break;
    case LoadShape::kStep: {
      r.shape = sim::DisturbanceShape::kConstant;
      r.start_step = uniform_step(0, last_start);
      r.end_step = r.start_step + uniform_step(steps_of(c.min_hold), steps / 2);
      break;
    }
    case LoadShape::kRandomHold:
      r.shape = sim::DisturbanceShape::kRandomHold;
      for (double& x : r.values) x = std::abs(x);
      r.hold_steps = uniform_step(steps_of(c.min_hold), steps_of(c.max_hold));
      r.seed = rng.UniformIndex(1000000);
      r.start_step = 0;
      break;
    case LoadShape::kImpulse:
      r.shape = sim::DisturbanceShape::kImpulse;
      r.start_step = uniform_step(steps / 10, (steps * 4) / 5);
      r.end_step = r.start_step + uniform_step(1, steps_of(c.impulse_duration));
      break;
    case LoadShape::kSine:
      r.shape = sim::DisturbanceShape::kSine;
      r.frequency = Round4(rng.Uniform(c.min_frequency, c.max_frequency));
      r.phase = Round4(rng.Uniform(0.0, kTwoPi));
      r.start_step = 0;
      break;
  }
  return load;
}

}  // namespace

EnvelopeConfig ParseEnvelope(const std::string& yaml_text) {
  EnvelopeConfig c = util::ReadSection<EnvelopeConfig>(yaml_text, "envelope", "envelope");
  util::ValidateFields(c, "envelope");
  util::Require(c.min_hold <= c.max_hold, "envelope.max_hold", ">= envelope.min_hold", c.max_hold);
  util::Require(c.min_frequency <= c.max_frequency, "envelope.max_frequency", ">= envelope.min_frequency",
                c.max_frequency);
  util::Require(!c.channels.empty(), "envelope.channels", "at least one channel", "[]");
  util::Require(!c.shapes.empty(), "envelope.shapes", "at least one shape", "[]");
  return c;
}

EnvelopeConfig LoadEnvelope(const std::string& path) { return util::ParseFile(path, ParseEnvelope); }

std::string EnvelopeLoad::Describe() const {
  const sim::DisturbanceRequest& r = request;
  std::string text = std::string(util::NameOf(channel)) + " " + Number(magnitude) + " " + Unit(channel) + " " +
                     util::NameOf(shape);
  switch (shape) {
    case LoadShape::kConstant: return text + " from step " + std::to_string(r.start_step);
    case LoadShape::kStep:
    case LoadShape::kImpulse:
      return text + ", steps " + std::to_string(r.start_step) + "-" + std::to_string(r.end_step.value_or(-1));
    case LoadShape::kRandomHold: return text + ", holds of " + std::to_string(r.hold_steps) + " steps";
    case LoadShape::kSine: return text + ", " + Number(r.frequency) + " Hz";
  }
  return text;
}

std::string EnvelopeScenario::Describe() const {
  std::string text;
  for (const EnvelopeLoad& l : loads) text += (text.empty() ? "" : "; ") + l.Describe();
  return text;
}

std::vector<EnvelopeScenario> DrawEnvelope(const EnvelopeConfig& config, std::uint64_t seed, int count,
                                           std::int64_t steps, double control_period) {
  if (count < 0) throw std::invalid_argument("--count: must be >= 0, got " + std::to_string(count));
  std::vector<EnvelopeScenario> scenarios;
  for (int i = 0; i < count; ++i) {
    Rng rng = ScenarioRng(seed, i);
    EnvelopeScenario s;
    s.index = i;
    const int loads = rng.Uniform() < config.pair_fraction ? 2 : 1;
    for (int j = 0; j < loads; ++j) {
      s.loads.push_back(DrawLoad(config, "load" + std::to_string(j + 1), steps, control_period, rng));
    }
    scenarios.push_back(std::move(s));
  }
  return scenarios;
}

std::string ScenarioText(const EnvelopeScenario& scenario, std::uint64_t seed) {
  YAML::Emitter out;
  // 15 digits: the drawn values (4 decimals) as they were drawn.
  out.SetDoublePrecision(15);
  out << YAML::Comment("envelope scenario " + std::to_string(scenario.index) + " of seed " + std::to_string(seed) +
                       ": " + scenario.Describe());
  out << YAML::BeginMap << YAML::Key << "disturbances" << YAML::Value << YAML::BeginSeq;
  for (const EnvelopeLoad& l : scenario.loads) {
    out << YAML::BeginMap;
    util::WriteFields(&out, l.request);
    out << YAML::EndMap;
  }
  out << YAML::EndSeq << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

}  // namespace armtwin::agent
