#include "sim/controllers.h"

#include <stdexcept>

#include "sim/arm_dynamics.h"
#include "sim/yaml_fields.h"

namespace armtwin::sim {

ControllerGains ParseControllerGains(const std::string& yaml_text) {
  const ControllerGains gains = ReadSection<ControllerGains>(yaml_text, "controller", "controller config");
  ValidateFields(gains, "controller");
  return gains;
}

PdGravityController::PdGravityController(const ArmModel& model, const PdGains& gains)
    : model_(model), gains_(gains) {
  Validate(model_);
  ValidateFields(gains_, "controller.pd");
}

Vector3 PdGravityController::Torque(const TrajectoryPoint& ref, const TwinState& state) {
  const Vector3 e = ref.q - state.q;
  const Vector3 ed = ref.qd - state.qd;
  return gains_.kp.cwiseProduct(e) + gains_.kd.cwiseProduct(ed) + GravityTorque(model_, state.q);
}

ComputedTorqueController::ComputedTorqueController(const ArmModel& model, const CtcGains& gains)
    : model_(model), gains_(gains) {
  Validate(model_);
  ValidateFields(gains_, "controller.ctc");
}

Vector3 ComputedTorqueController::Torque(const TrajectoryPoint& ref, const TwinState& state) {
  const Vector3 e = ref.q - state.q;
  const Vector3 ed = ref.qd - state.qd;
  const Vector3 qdd = ref.qdd + gains_.kd.cwiseProduct(ed) + gains_.kp.cwiseProduct(e);
  return InverseDynamics(model_, state.q, state.qd, qdd);
}

std::unique_ptr<Controller> MakeController(const std::string& name, const ArmModel& model,
                                           const ControllerGains& gains) {
  if (name == "pd") return std::make_unique<PdGravityController>(model, gains.pd);
  if (name == "ctc") return std::make_unique<ComputedTorqueController>(model, gains.ctc);
  throw std::invalid_argument("unknown controller '" + name + "' (known: pd, ctc)");
}

std::vector<std::string> ControllerNames() { return {"pd", "ctc"}; }

}  // namespace armtwin::sim
