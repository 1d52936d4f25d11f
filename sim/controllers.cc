#include "sim/controllers.h"

#include <cmath>
#include <stdexcept>

#include "sim/arm_dynamics.h"
#include "sim/yaml_fields.h"

namespace armtwin::sim {
namespace {

void RequireGains(const Vector3& g, const std::string& key) {
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(g(i)) || g(i) < 0.0) {
      throw std::invalid_argument(key + "[" + std::to_string(i) + "]: must be a finite gain >= 0, got " +
                                  std::to_string(g(i)));
    }
  }
}

void ReadGains(const YAML::Node& node, const std::string& path, Vector3* kp, Vector3* kd) {
  YamlSection s(node, path);
  s.Read("kp", kp);
  s.Read("kd", kd);
  s.RejectUnknownKeys();
  RequireGains(*kp, path + ".kp");
  RequireGains(*kd, path + ".kd");
}

}  // namespace

ControllerGains ParseControllerGains(const std::string& yaml_text) {
  const YAML::Node doc = ParseYamlDocument(yaml_text, "controller config");
  ControllerGains gains;
  if (doc && doc.IsMap()) {
    YamlSection controller(doc["controller"], "controller");
    controller.Allow("pd");
    controller.Allow("ctc");
    controller.RejectUnknownKeys();
    if (doc["controller"]) {
      ReadGains(doc["controller"]["pd"], "controller.pd", &gains.pd.kp, &gains.pd.kd);
      ReadGains(doc["controller"]["ctc"], "controller.ctc", &gains.ctc.kp, &gains.ctc.kd);
    }
  } else if (doc && !doc.IsNull()) {
    throw std::invalid_argument("controller config: expected a mapping at the top level");
  }
  return gains;
}

PdGravityController::PdGravityController(const ArmModel& model, const PdGains& gains)
    : model_(model), gains_(gains) {
  Validate(model_);
  RequireGains(gains_.kp, "controller.pd.kp");
  RequireGains(gains_.kd, "controller.pd.kd");
}

Vector3 PdGravityController::Torque(const TrajectoryPoint& ref, const TwinState& state) {
  const Vector3 e = ref.q - state.q;
  const Vector3 ed = ref.qd - state.qd;
  return gains_.kp.cwiseProduct(e) + gains_.kd.cwiseProduct(ed) + GravityTorque(model_, state.q);
}

ComputedTorqueController::ComputedTorqueController(const ArmModel& model, const CtcGains& gains)
    : model_(model), gains_(gains) {
  Validate(model_);
  RequireGains(gains_.kp, "controller.ctc.kp");
  RequireGains(gains_.kd, "controller.ctc.kd");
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
