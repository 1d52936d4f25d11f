#include "services/protocol/convert.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "util/schema.h"

namespace armtwin::services {
namespace {

template <std::size_t N>
bool Finite(const std::array<double, N>& a) {
  for (double x : a) {
    if (!std::isfinite(x)) return false;
  }
  return true;
}

}  // namespace

msg::JointState ToStateMessage(const std::string& twin_id, std::uint32_t episode,
                               const sim::TwinState& state, bool limit_violated, msg::TwinMode mode) {
  msg::JointState m;
  m.twin_id(twin_id);
  m.episode(episode);
  m.step(state.step);
  m.t(state.t);
  m.q(ToArray(state.q));
  m.qd(ToArray(state.qd));
  m.qdd(ToArray(state.qdd));
  m.p_WE(ToArray(state.p_WE));
  m.applied_torque(ToArray(state.applied_torque));
  m.disturbance_torque(ToArray(state.disturbance_torque));
  m.limit_violated(limit_violated);
  m.mode(mode);
  m.command_step(state.command.step);
  m.command_latency(state.command.latency);
  m.command_stale(state.command.stale);
  return m;
}

sim::TwinState FromStateMessage(const msg::JointState& m) {
  sim::TwinState s;
  s.step = m.step();
  s.t = m.t();
  s.q = ToVector(m.q());
  s.qd = ToVector(m.qd());
  s.qdd = ToVector(m.qdd());
  s.p_WE = ToVector(m.p_WE());
  s.applied_torque = ToVector(m.applied_torque());
  s.disturbance_torque = ToVector(m.disturbance_torque());
  s.command = {m.command_step(), m.command_latency(), m.command_stale()};
  return s;
}

bool AllFinite(const msg::JointState& m) {
  return std::isfinite(m.t()) && Finite(m.q()) && Finite(m.qd()) && Finite(m.qdd()) &&
         Finite(m.p_WE()) && Finite(m.applied_torque()) && Finite(m.disturbance_torque()) &&
         std::isfinite(m.command_latency());
}

sim::DisturbanceRequest FromDisturbanceMessage(const msg::Disturbance& m) {
  sim::DisturbanceRequest r;
  r.id = m.disturbance_id().to_string();
  switch (m.kind()) {
    case msg::DISTURBANCE_JOINT_TORQUE: r.kind = sim::DisturbanceTarget::kJointTorque; break;
    case msg::DISTURBANCE_EE_WRENCH: r.kind = sim::DisturbanceTarget::kEndEffectorWrench; break;
    default:
      util::Require(false, "kind", util::Alternatives<sim::DisturbanceTarget>(),
                    std::to_string(static_cast<int>(m.kind())));
  }
  r.shape = FromShapeMessage(m.shape());
  util::Require(r.shape.has_value(), "shape", util::Alternatives<sim::DisturbanceShape>(),
                std::to_string(static_cast<int>(m.shape())));
  r.values.assign(m.values().begin(), m.values().end());
  r.now = m.now();
  r.duration = m.duration();
  r.start_step = m.start_step();
  // A `now` message leaves its window at 0; a window in steps always says
  // where it ends (-1: open).
  if (!m.now() || m.end_step() != 0) r.end_step = m.end_step();
  r.frequency = m.frequency();
  r.phase = m.phase();
  r.seed = m.seed();
  // Beyond int64's range it is beyond every bound too (and so refused).
  r.hold_steps = m.hold_steps() > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())
                     ? std::numeric_limits<std::int64_t>::max()
                     : static_cast<std::int64_t>(m.hold_steps());
  return r;
}

sim::DisturbanceProfile ToProfile(const msg::Disturbance& m, std::int64_t current_step, double control_period,
                                  double max_disturbance) {
  try {
    return sim::ToProfile(FromDisturbanceMessage(m), current_step, control_period, max_disturbance);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("disturbance '" + m.disturbance_id().to_string() + "': " + e.what());
  }
}

void CheckCancel(const msg::Disturbance& m) {
  const std::string id = m.disturbance_id().to_string();
  std::vector<std::string> set;
  if (m.kind() != msg::DisturbanceKind{}) set.push_back("kind");
  if (m.shape() != msg::DisturbanceShape{}) set.push_back("shape");
  for (std::size_t i = 0; i < m.values().size(); ++i) {
    if (m.values()[i] != 0.0) set.push_back("values[" + std::to_string(i) + "]");
  }
  if (m.start_step() != 0) set.push_back("start_step");
  if (m.end_step() != 0) set.push_back("end_step");
  if (m.now()) set.push_back("now");
  if (m.duration() != 0.0) set.push_back("duration");
  if (m.frequency() != 0.0) set.push_back("frequency");
  if (m.phase() != 0.0) set.push_back("phase");
  if (m.seed() != 0) set.push_back("seed");
  if (m.hold_steps() != 0) set.push_back("hold_steps");
  if (set.empty()) return;
  std::string fields;
  for (const std::string& f : set) fields += (fields.empty() ? "" : ", ") + f;
  throw std::invalid_argument("cancel of '" + id + "': a cancel names only its disturbance id; " + fields +
                              (set.size() == 1 ? " is" : " are") + " not 0");
}

msg::Disturbance ToDisturbanceMessage(const std::string& twin_id, const sim::DisturbanceRequest& r) {
  msg::Disturbance m;
  m.twin_id(twin_id);
  m.disturbance_id(r.id);
  m.kind(r.kind == sim::DisturbanceTarget::kJointTorque ? msg::DISTURBANCE_JOINT_TORQUE
                                                        : msg::DISTURBANCE_EE_WRENCH);
  const bool bounded = r.end_step.has_value() && *r.end_step != sim::kOpenEnded;
  m.shape(ToShapeMessage(
      r.shape.value_or(bounded ? sim::DisturbanceShape::kImpulse : sim::DisturbanceShape::kConstant)));
  // Extra values are kept (the twin refuses them, naming the count).
  std::array<double, 6> values{};
  for (std::size_t i = 0; i < values.size() && i < r.values.size(); ++i) values[i] = r.values[i];
  m.values(values);
  m.start_step(r.start_step);
  m.end_step(r.end_step.value_or(r.now ? 0 : sim::kOpenEnded));
  m.now(r.now);
  m.duration(r.duration);
  m.frequency(r.frequency);
  m.phase(r.phase);
  m.seed(r.seed);
  m.hold_steps(r.hold_steps < 0 ? 0 : static_cast<std::uint64_t>(r.hold_steps));
  m.cancel(false);
  return m;
}

msg::Disturbance ToDisturbanceMessage(const std::string& twin_id, const std::string& id,
                                      const sim::DisturbanceProfile& profile) {
  return ToDisturbanceMessage(twin_id, sim::ToRequest(id, profile));
}

std::optional<sim::DisturbanceShape> FromShapeMessage(msg::DisturbanceShape shape) {
  switch (shape) {
    case msg::DISTURBANCE_CONSTANT: return sim::DisturbanceShape::kConstant;
    case msg::DISTURBANCE_IMPULSE: return sim::DisturbanceShape::kImpulse;
    case msg::DISTURBANCE_SINE: return sim::DisturbanceShape::kSine;
    case msg::DISTURBANCE_RANDOM: return sim::DisturbanceShape::kRandom;
    case msg::DISTURBANCE_RANDOM_HOLD: return sim::DisturbanceShape::kRandomHold;
  }
  return std::nullopt;
}

msg::DisturbanceShape ToShapeMessage(sim::DisturbanceShape shape) {
  switch (shape) {
    case sim::DisturbanceShape::kConstant: return msg::DISTURBANCE_CONSTANT;
    case sim::DisturbanceShape::kImpulse: return msg::DISTURBANCE_IMPULSE;
    case sim::DisturbanceShape::kSine: return msg::DISTURBANCE_SINE;
    case sim::DisturbanceShape::kRandom: return msg::DISTURBANCE_RANDOM;
    case sim::DisturbanceShape::kRandomHold: return msg::DISTURBANCE_RANDOM_HOLD;
  }
  return msg::DISTURBANCE_CONSTANT;
}

std::string ToString(msg::TwinMode mode) {
  return mode == msg::TWIN_MODE_REALTIME ? "realtime" : "lockstep";
}

std::string ToString(msg::Health health) {
  switch (health) {
    case msg::HEALTH_OK: return "ok";
    case msg::HEALTH_DEGRADED: return "degraded";
    default: return "error";
  }
}

}  // namespace armtwin::services
