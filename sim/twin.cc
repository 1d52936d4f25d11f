#include "sim/twin.h"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "sim/arm_kinematics.h"
#include "util/schema_yaml.h"

namespace armtwin::sim {
namespace {

void RequireFinite(const Vector3& v, const char* what) {
  if (!AllFinite(v)) {
    std::ostringstream msg;
    msg << what << " is not finite: (" << v.transpose() << ")";
    throw std::invalid_argument(msg.str());
  }
}

constexpr int kMaxSubsteps = 100000;

}  // namespace

int TwinConfig::Substeps() const {
  return static_cast<int>(std::lround(control_period / ode_step));
}

int TwinConfig::DelaySubsteps() const { return static_cast<int>(std::lround(command_delay / ode_step)); }

void Validate(const TwinConfig& config) {
  util::ValidateFields(config, "twin");
  const double ratio = config.control_period / config.ode_step;
  util::Require(std::abs(ratio - std::round(ratio)) <= 1e-9 * ratio, "twin.ode_step",
          "a whole fraction of twin.control_period (" + util::ShowValue(config.control_period) + " s)", config.ode_step);
  util::Require(ratio <= kMaxSubsteps, "twin.ode_step",
          "at least control_period / " + std::to_string(kMaxSubsteps) + " (that many steps a period)", config.ode_step);
  const double delay = config.command_delay / config.ode_step;
  util::Require(std::abs(delay - std::round(delay)) <= 1e-9 * std::max(delay, 1.0), "twin.command_delay",
                "a multiple of twin.ode_step (" + util::ShowValue(config.ode_step) + " s)", config.command_delay);
}

TwinConfig ParseTwinConfig(const std::string& yaml_text) {
  const TwinConfig config = util::ReadSection<TwinConfig>(yaml_text, "twin", "twin config");
  Validate(config);
  return config;
}

TwinConfig LoadTwinConfig(const std::string& path) { return util::ParseFile(path, ParseTwinConfig); }

std::optional<LimitViolation> FindJointLimitViolation(const ArmModel& model, const TwinState& state) {
  for (int i = 0; i < kNumJoints; ++i) {
    std::ostringstream msg;
    if (state.q(i) < model.position_min(i) || state.q(i) > model.position_max(i)) {
      msg << "joint " << i + 1 << " angle " << state.q(i) << " rad outside ["
          << model.position_min(i) << ", " << model.position_max(i) << "]";
      return LimitViolation{i, msg.str()};
    }
    if (std::abs(state.qd(i)) > model.velocity_limit(i)) {
      msg << "joint " << i + 1 << " rate " << state.qd(i) << " rad/s beyond the limit "
          << model.velocity_limit(i);
      return LimitViolation{i, msg.str()};
    }
  }
  return std::nullopt;
}

std::optional<std::string> JointLimitViolation(const ArmModel& model, const TwinState& state) {
  std::optional<LimitViolation> v = FindJointLimitViolation(model, state);
  if (!v) return std::nullopt;
  return std::move(v->message);
}

ArmTwin::ArmTwin(const ArmModel& model, const TwinConfig& config)
    : model_(model), config_(config) {
  Validate(model_);
  Validate(config_);
  state_.q = HangingPose();
}

ArmTwin::~ArmTwin() = default;

void ArmTwin::Reset(const Vector3& q, const Vector3& qd) {
  RequireFinite(q, "reset joint angles q");
  RequireFinite(qd, "reset joint rates qd");
  TwinState fresh;
  fresh.q = q;
  fresh.qd = qd;
  DoReset(q, qd, &fresh);
  state_ = fresh;
  previous_[0] = previous_[1] = Vector3::Zero();
}

void ArmTwin::HoldStart(const Vector3& torque) {
  if (state_.step != 0) throw std::logic_error("HoldStart after a step: only a reset's state is held");
  RequireFinite(torque, "start holding torque");
  const Vector3 held = model_.Saturated(torque);
  previous_[0] = previous_[1] = held;
  state_.applied_torque = held;
}

TwinState ArmTwin::Step(const TwinInput& input) {
  RequireFinite(input.torque, "commanded torque");
  RequireFinite(input.joint_disturbance, "joint disturbance");
  if (!AllFinite(input.wrench_WE)) {
    std::ostringstream msg;
    msg << "end-effector wrench is not finite: (" << input.wrench_WE.transpose() << ")";
    throw std::invalid_argument(msg.str());
  }
  if (input.joint_disturbance.cwiseAbs().maxCoeff() > model_.max_disturbance ||
      input.wrench_WE.cwiseAbs().maxCoeff() > model_.max_disturbance) {
    std::ostringstream msg;
    msg << "disturbance beyond arm.max_disturbance = " << model_.max_disturbance
        << ": joint (" << input.joint_disturbance.transpose() << "), wrench ("
        << input.wrench_WE.transpose() << ")";
    throw std::invalid_argument(msg.str());
  }
  const Vector3 applied = model_.Saturated(input.torque);

  // With a delay of D integration steps (n a period): the command before
  // acts for the period's first D steps and this one after (D <= n), or the
  // two before it (D > n), this one acting only from the next period on.
  const int n = config_.Substeps();
  const int delay = config_.DelaySubsteps();
  const Vector3& first = delay <= n ? previous_[0] : previous_[1];
  const Vector3& then = delay <= n ? applied : previous_[0];
  const int first_steps = delay <= n ? delay : delay - n;

  TwinState next;
  next.step = state_.step + 1;
  next.t = static_cast<double>(next.step) * config_.control_period;
  next.applied_torque =
      first_steps == 0 ? then : Vector3((first * first_steps + then * (n - first_steps)) / static_cast<double>(n));
  next.disturbance_torque = input.joint_disturbance +
                            EndEffectorJacobian(model_, state_.q).transpose() * input.wrench_WE;
  DoAdvance(first + input.joint_disturbance, first_steps, then + input.joint_disturbance, input.wrench_WE, &next);
  if (!AllFinite(next.q) || !AllFinite(next.qd) || !AllFinite(next.qdd) || !AllFinite(next.p_WE)) {
    const TwinState before = state_;
    TwinState restored = before;
    DoReset(before.q, before.qd, &restored);
    std::ostringstream msg;
    msg << "integration diverged at step " << next.step << " (state restored to step "
        << before.step << ")";
    throw std::runtime_error(msg.str());
  }
  state_ = next;
  previous_[1] = previous_[0];
  previous_[0] = applied;
  return state_;
}

}  // namespace armtwin::sim
