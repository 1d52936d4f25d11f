#include "services/dds/convert.h"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace armtwin::services {
namespace {

constexpr double kMaxWindowStep = 1e9;
constexpr double kMaxNowDuration = 1e6;  // s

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

sim::DisturbanceProfile ToProfile(const msg::Disturbance& m, std::int64_t current_step,
                                  double control_period, double max_disturbance) {
  auto fail = [&](const std::string& what) {
    throw std::invalid_argument("disturbance '" + m.disturbance_id().to_string() + "': " + what);
  };
  sim::DisturbanceProfile p;
  switch (m.kind()) {
    case msg::DISTURBANCE_JOINT_TORQUE: p.target = sim::DisturbanceTarget::kJointTorque; break;
    case msg::DISTURBANCE_EE_WRENCH: p.target = sim::DisturbanceTarget::kEndEffectorWrench; break;
    default: fail("unknown kind " + std::to_string(static_cast<int>(m.kind())));
  }
  const std::optional<sim::DisturbanceShape> shape = FromShapeMessage(m.shape());
  if (!shape) fail("unknown shape " + std::to_string(static_cast<int>(m.shape())));
  p.shape = *shape;
  for (int i = 0; i < 6; ++i) {
    const double v = m.values()[static_cast<std::size_t>(i)];
    if (!std::isfinite(v) || std::abs(v) > max_disturbance) {
      std::ostringstream msg;
      msg << "values[" << i << "] = " << v << " is not finite or beyond +-" << max_disturbance;
      fail(msg.str());
    }
    p.values(i) = v;
  }
  if (m.now()) {
    if (!std::isfinite(m.duration()) || m.duration() <= 0.0 || m.duration() > kMaxNowDuration) {
      std::ostringstream msg;
      msg << "duration " << m.duration() << " s must be in (0, " << kMaxNowDuration << "]";
      fail(msg.str());
    }
    if (m.start_step() != 0 || m.end_step() != 0) {
      fail("start_step (" + std::to_string(m.start_step()) + ") and end_step (" + std::to_string(m.end_step()) +
           ") must be 0 for a `now` disturbance (its window is its duration)");
    }
    p.start_step = current_step;
    p.end_step = current_step + static_cast<std::int64_t>(std::ceil(m.duration() / control_period - 1e-9));
    if (p.shape == sim::DisturbanceShape::kConstant) p.shape = sim::DisturbanceShape::kImpulse;
  } else {
    if (m.duration() != 0.0) {
      std::ostringstream msg;
      msg << "duration (" << m.duration() << ") must be 0 unless `now` (a window in steps has no duration)";
      fail(msg.str());
    }
    if (m.start_step() < 0 || static_cast<double>(m.start_step()) > kMaxWindowStep) {
      fail("start_step " + std::to_string(m.start_step()) + " must be in [0, 1e9]");
    }
    if (m.end_step() != sim::kOpenEnded &&
        (m.end_step() <= m.start_step() || static_cast<double>(m.end_step()) > kMaxWindowStep)) {
      fail("end_step " + std::to_string(m.end_step()) + " must be -1 or in (start_step, 1e9]");
    }
    p.start_step = m.start_step();
    p.end_step = m.end_step();
  }
  p.frequency = m.frequency();
  p.phase = m.phase();
  p.seed = m.seed();
  if (static_cast<double>(m.hold_steps()) > kMaxWindowStep) {
    fail("hold_steps " + std::to_string(m.hold_steps()) + " must be in [1, 1e9]");
  }
  p.hold_steps = static_cast<std::int64_t>(m.hold_steps());
  try {
    sim::Validate(p);
  } catch (const std::invalid_argument& e) {
    fail(e.what());
  }
  return p;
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

msg::Disturbance ToDisturbanceMessage(const std::string& twin_id, const std::string& id,
                                      const sim::DisturbanceProfile& p) {
  msg::Disturbance m;
  m.twin_id(twin_id);
  m.disturbance_id(id);
  m.kind(p.target == sim::DisturbanceTarget::kJointTorque ? msg::DISTURBANCE_JOINT_TORQUE
                                                          : msg::DISTURBANCE_EE_WRENCH);
  m.shape(ToShapeMessage(p.shape));
  std::array<double, 6> values{};
  for (int i = 0; i < 6; ++i) values[static_cast<std::size_t>(i)] = p.values(i);
  m.values(values);
  m.start_step(p.start_step);
  m.end_step(p.end_step);
  m.now(false);
  m.duration(0.0);
  m.frequency(p.frequency);
  m.phase(p.phase);
  m.seed(p.seed);
  m.hold_steps(static_cast<std::uint64_t>(p.hold_steps));
  m.cancel(false);
  return m;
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
