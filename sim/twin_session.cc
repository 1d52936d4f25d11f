#include "sim/twin_session.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "sim/arm_dynamics.h"
#include "sim/arm_kinematics.h"
#include "sim/id.h"
#include "util/schema.h"

namespace armtwin::sim {
namespace {

std::string Triple(const Vector3& v) {
  std::ostringstream out;
  out << "(" << v(0) << ", " << v(1) << ", " << v(2) << ")";
  return out.str();
}

}  // namespace

TwinSession::TwinSession(const ArmModel& model, const TwinConfig& config)
    : base_model_(model), base_config_(config), twin_(std::make_unique<OdeTwin>(model, config)) {}

TwinState TwinSession::Reset(const EpisodeStart& start) {
  if (!AllFinite(start.q0) || !AllFinite(start.qd0)) {
    throw std::invalid_argument("q0 " + Triple(start.q0) + " or qd0 " + Triple(start.qd0) + " not finite");
  }
  TwinConfig config = base_config_;
  if (!(start.control_period == 0.0 ||
        (start.control_period >= kMinControlPeriod && start.control_period <= kMaxControlPeriod))) {
    throw std::invalid_argument("control_period " + util::ShowValue(start.control_period) + " s must be 0 (keep) or in [" +
                                util::ShowValue(kMinControlPeriod) + ", " + util::ShowValue(kMaxControlPeriod) + "]");
  }
  if (start.control_period > 0.0) {
    config.control_period = start.control_period;
    config.ode_step = std::min(config.ode_step, config.control_period);
  }
  if (start.command_delay) config.command_delay = *start.command_delay;
  ArmModel model = base_model_;
  if (start.model_options) {
    model.mass_scale = start.model_options->mass_scale;
    model.viscous_friction = start.model_options->viscous_friction;
  }
  Validate(config);
  Validate(model);
  if (!start.undisturbed && !start.undisturbed_except.empty()) {
    throw std::invalid_argument("undisturbed_except: must be empty unless undisturbed (it would not apply)");
  }
  if (start.undisturbed_except.size() > kMaxUndisturbedExcept) {
    throw std::invalid_argument("undisturbed_except: at most " + std::to_string(kMaxUndisturbedExcept) +
                                " ids, got " + std::to_string(start.undisturbed_except.size()));
  }
  for (const std::string& id : start.undisturbed_except) {
    CheckId(id, "undisturbed_except id");
  }
  TwinState initial;
  initial.q = start.q0;
  initial.qd = start.qd0;
  if (const auto violation = JointLimitViolation(model, initial)) {
    throw std::invalid_argument("initial state outside the joint limits: " + *violation);
  }
  if (!util::FieldsEqual(model, twin_->model()) || !util::FieldsEqual(config, twin_->config())) {
    twin_ = std::make_unique<OdeTwin>(model, config);
  }
  twin_->Reset(start.q0, start.qd0);
  episode_ = start.episode;
  undisturbed_ = start.undisturbed;
  undisturbed_except_ = start.undisturbed_except;
  has_episode_ = true;
  for (auto it = held_.begin(); it != held_.end();) {
    it = it->second.this_episode_only ? held_.erase(it) : std::next(it);
  }
  HeldChanged();
  return twin_->state();
}

void TwinSession::CheckTorque(const Vector3& torque) const {
  if (!has_episode_) throw std::invalid_argument("no episode yet: send a reset first");
  if (!AllFinite(torque)) throw std::invalid_argument("torque " + Triple(torque) + " not finite");
  const Vector3 bound = kAbsurdTorqueFactor * model().torque_limit;
  if ((torque.cwiseAbs().array() > bound.array()).any()) {
    std::ostringstream msg;
    msg << "torque " << Triple(torque) << " beyond " << kAbsurdTorqueFactor << " x tau_max";
    throw std::invalid_argument(msg.str());
  }
}

void TwinSession::CheckLockstepOrder(std::uint32_t episode, std::int64_t step) const {
  if (episode != episode_) {
    throw std::invalid_argument("command for episode " + std::to_string(episode) + ", the current one is " +
                                std::to_string(episode_));
  }
  const std::int64_t expected = state().step;
  if (step < expected) {
    throw std::invalid_argument("duplicate or stale command for step " + std::to_string(step) + " (expected " +
                                std::to_string(expected) + ")");
  }
  if (step > expected) {
    throw std::invalid_argument("command for step " + std::to_string(step) + " skips ahead (expected " +
                                std::to_string(expected) + ")");
  }
}

DisturbanceSum TwinSession::DisturbanceAt(std::int64_t step) const {
  static const std::vector<DisturbanceProfile> kNone;
  if (!undisturbed_) return SumDisturbances(in_id_order_, step, config().control_period, episode_);
  return SumDisturbances(undisturbed_except_.empty() ? kNone : acting_when_undisturbed_, step,
                         config().control_period, episode_);
}

std::vector<TwinSession::HeldDisturbance> TwinSession::HeldNow() const {
  std::vector<HeldDisturbance> list;
  list.reserve(held_.size());
  for (const auto& [id, held] : held_) list.push_back({id, held.profile, held.this_episode_only});
  return list;
}

void TwinSession::HeldChanged() {
  in_id_order_.clear();
  acting_when_undisturbed_.clear();
  for (const auto& [id, held] : held_) {
    in_id_order_.push_back(held.profile);
    if (std::find(undisturbed_except_.begin(), undisturbed_except_.end(), id) != undisturbed_except_.end()) {
      acting_when_undisturbed_.push_back(held.profile);
    }
  }
  // Until the first step, the start is held against what acts at step 0,
  // whatever came first, the reset or the load (TwinConfig::start_held).
  if (has_episode_ && state().step == 0 && config().start_held) {
    const DisturbanceSum d = DisturbanceAt(0);
    const Vector3& q0 = state().q;
    twin_->HoldStart(GravityTorque(model(), q0) - d.joint_torque -
                     EndEffectorJacobian(model(), q0).transpose() * d.wrench_WE);
  }
}

TwinState TwinSession::Step(const Vector3& torque) {
  CheckTorque(torque);
  const DisturbanceSum d = DisturbanceAt(state().step);
  TwinInput input;
  input.torque = torque;
  input.joint_disturbance = d.joint_torque;
  input.wrench_WE = d.wrench_WE;
  return twin_->Step(input);
}

void TwinSession::CheckDisturbance(const std::string& id, const DisturbanceProfile& profile) const {
  CheckId(id, "disturbance id");
  try {
    Validate(profile);
    CheckMagnitude(profile, model().max_disturbance);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("disturbance '" + id + "': " + e.what());
  }
}

bool TwinSession::Hold(const std::string& id, const DisturbanceProfile& profile, bool this_episode_only,
                       std::int64_t source_time_ns) {
  CheckDisturbance(id, profile);
  if (CancelledBefore(source_time_ns)) return false;
  held_[id] = Held{profile, this_episode_only, source_time_ns};
  HeldChanged();
  return true;
}

void TwinSession::HoldScenario(const std::vector<NamedDisturbance>& scenario) {
  for (const NamedDisturbance& d : scenario) CheckDisturbance(d.id, d.profile);
  for (const NamedDisturbance& d : scenario) Hold(d.id, d.profile);
}

bool TwinSession::Cancel(const std::string& id) {
  const bool held = held_.erase(id) > 0;
  HeldChanged();
  return held;
}

void TwinSession::CancelAllBefore(std::int64_t source_time_ns) {
  cancel_all_before_ns_ = std::max(cancel_all_before_ns_.value_or(source_time_ns), source_time_ns);
  for (auto it = held_.begin(); it != held_.end();) {
    it = it->second.source_time_ns <= source_time_ns ? held_.erase(it) : std::next(it);
  }
  HeldChanged();
}

bool TwinSession::CancelledBefore(std::int64_t source_time_ns) const {
  return cancel_all_before_ns_.has_value() && source_time_ns <= *cancel_all_before_ns_;
}

}  // namespace armtwin::sim
