#include "sim/controllers.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>

#include "sim/arm_dynamics.h"
#include "util/schema_yaml.h"

namespace armtwin::sim {

ControllerGains ParseControllerGains(const std::string& yaml_text) {
  const ControllerGains gains = util::ReadSection<ControllerGains>(yaml_text, "controller", "controller config");
  util::ValidateFields(gains, "controller");
  return gains;
}

PdGravityController::PdGravityController(const ArmModel& model, const PdGains& gains)
    : model_(model), gains_(gains) {
  Validate(model_);
  util::ValidateFields(gains_, "controller.pd");
}

Vector3 PdGravityController::Torque(const TrajectoryPoint& ref, const TwinState& state) {
  const Vector3 e = ref.q - state.q;
  const Vector3 ed = ref.qd - state.qd;
  return gains_.kp.cwiseProduct(e) + gains_.kd.cwiseProduct(ed) + GravityTorque(model_, state.q);
}

ComputedTorqueController::ComputedTorqueController(const ArmModel& model, const CtcGains& gains)
    : model_(model), gains_(gains) {
  Validate(model_);
  util::ValidateFields(gains_, "controller.ctc");
}

Vector3 ComputedTorqueController::Torque(const TrajectoryPoint& ref, const TwinState& state) {
  const Vector3 e = ref.q - state.q;
  const Vector3 ed = ref.qd - state.qd;
  const Vector3 qdd = ref.qdd + gains_.kd.cwiseProduct(ed) + gains_.kp.cwiseProduct(e);
  return InverseDynamics(model_, state.q, state.qd, qdd);
}

namespace {

// The gains, checked under their own keys, of the PD part of a PID law.
PdGains PdPartOf(const PidGains& gains) {
  util::ValidateFields(gains, "controller.pid");
  return PdGains{gains.kp, gains.kd};
}

// The same for the computed-torque part of CTC + DOB.
CtcGains CtcPartOf(const CtcDobGains& gains) {
  util::ValidateFields(gains, "controller.ctc_dob");
  return CtcGains{gains.kp, gains.kd};
}

}  // namespace

PidGravityController::PidGravityController(const ArmModel& model, const PidGains& gains, double control_period)
    : gains_(gains), pd_(model, PdPartOf(gains)), period_(control_period) {
  util::Require(std::isfinite(period_) && period_ > 0.0, "control_period", "> 0 s", period_);
}

Vector3 PidGravityController::Torque(const TrajectoryPoint& ref, const TwinState& state) {
  integral_ += (ref.q - state.q) * period_;
  for (int i = 0; i < kNumJoints; ++i) {
    if (gains_.ki(i) > 0.0) {
      const double bound = gains_.integral_limit(i) / gains_.ki(i);
      integral_(i) = std::clamp(integral_(i), -bound, bound);
    }
  }
  return pd_.Torque(ref, state) + gains_.ki.cwiseProduct(integral_);
}

ComputedTorqueDobController::ComputedTorqueDobController(const ArmModel& model, const CtcDobGains& gains,
                                                         double control_period)
    : model_(model), ctc_(model, CtcPartOf(gains)) {
  util::Require(std::isfinite(control_period) && control_period > 0.0, "control_period", "> 0 s", control_period);
  weight_ = control_period / (gains.filter_time_constant + control_period);
}

Vector3 ComputedTorqueDobController::Torque(const TrajectoryPoint& ref, const TwinState& state) {
  // The last period's motion against what was applied: what else acted.
  if (state.HasLastPeriod()) {
    const Vector3 measured = InverseDynamics(model_, state.q, state.qd, state.qdd) - state.applied_torque;
    estimate_ += weight_ * (measured - estimate_);
  }
  return ctc_.Torque(ref, state) - estimate_;
}

std::unique_ptr<Controller> MakeController(const std::string& name, const ArmModel& model,
                                           const ControllerGains& gains, double control_period) {
  const std::optional<Baseline> baseline = util::ValueOf<Baseline>(name);
  if (!baseline) {
    throw std::invalid_argument("unknown controller '" + name + "' (known: " + util::Alternatives<Baseline>() + ")");
  }
  switch (*baseline) {
    case Baseline::kPd: return std::make_unique<PdGravityController>(model, gains.pd);
    case Baseline::kPid: return std::make_unique<PidGravityController>(model, gains.pid, control_period);
    case Baseline::kCtc: return std::make_unique<ComputedTorqueController>(model, gains.ctc);
    case Baseline::kCtcDob: return std::make_unique<ComputedTorqueDobController>(model, gains.ctc_dob, control_period);
  }
  throw std::invalid_argument("unknown controller '" + name + "'");
}

std::vector<std::string> ControllerNames() {
  std::vector<std::string> names;
  for (const auto& n : Names(Baseline{})) names.push_back(n.name);
  return names;
}

const char* Label(Baseline baseline) {
  switch (baseline) {
    case Baseline::kPd: return "PD+g";
    case Baseline::kPid: return "PID+g";
    case Baseline::kCtc: return "CTC";
    case Baseline::kCtcDob: return "CTC+DOB";
  }
  return "?";
}

}  // namespace armtwin::sim
