#include "sim/arm_model.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "sim/yaml_fields.h"

namespace armtwin::sim {
namespace {

// Throws unless every entry of `v` satisfies `ok`, naming the entry.
template <typename Pred>
void Require(const Vector3& v, const char* key, const char* rule, Pred ok) {
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(v(i)) || !ok(v(i))) {
      std::ostringstream msg;
      msg << "arm." << key << "[" << i << "]: must be " << rule << ", got " << v(i);
      throw std::invalid_argument(msg.str());
    }
  }
}

}  // namespace

void Validate(const ArmModel& model) {
  auto positive = [](double x) { return x > 0.0; };
  auto non_negative = [](double x) { return x >= 0.0; };
  Require(model.link_length, "link_length", "> 0 m", positive);
  Require(model.link_mass, "link_mass", "> 0 kg", positive);
  Require(model.link_radius, "link_radius", "> 0 m", positive);
  if (!std::isfinite(model.gravity) || model.gravity < 0.0) {
    std::ostringstream msg;
    msg << "arm.gravity: must be >= 0 m/s^2, got " << model.gravity;
    throw std::invalid_argument(msg.str());
  }
  Require(model.torque_limit, "torque_limit", "> 0 N*m", positive);
  Require(model.position_min, "position_min", "finite", [](double) { return true; });
  Require(model.position_max, "position_max", "finite", [](double) { return true; });
  for (int i = 0; i < 3; ++i) {
    if (!(model.position_min(i) < model.position_max(i))) {
      std::ostringstream msg;
      msg << "arm.position_min[" << i << "] (" << model.position_min(i)
          << ") must be < arm.position_max[" << i << "] (" << model.position_max(i) << ")";
      throw std::invalid_argument(msg.str());
    }
  }
  Require(model.velocity_limit, "velocity_limit", "> 0 rad/s", positive);
  if (!std::isfinite(model.max_disturbance) || model.max_disturbance <= 0.0) {
    std::ostringstream msg;
    msg << "arm.max_disturbance: must be > 0 and finite, got " << model.max_disturbance;
    throw std::invalid_argument(msg.str());
  }
  Require(model.viscous_friction, "viscous_friction", ">= 0 N*m*s/rad", non_negative);
  Require(model.mass_scale, "mass_scale", "> 0", positive);
}

ArmModel ParseArmModel(const std::string& yaml_text) {
  const YAML::Node doc = ParseYamlDocument(yaml_text, "arm config");
  ArmModel model;
  if (doc && doc.IsMap()) {
    YamlSection arm(doc["arm"], "arm");
    arm.Read("link_length", &model.link_length);
    arm.Read("link_mass", &model.link_mass);
    arm.Read("link_radius", &model.link_radius);
    arm.Read("gravity", &model.gravity);
    arm.Read("torque_limit", &model.torque_limit);
    arm.Read("position_min", &model.position_min);
    arm.Read("position_max", &model.position_max);
    arm.Read("velocity_limit", &model.velocity_limit);
    arm.Read("max_disturbance", &model.max_disturbance);
    arm.Read("viscous_friction", &model.viscous_friction);
    arm.Read("mass_scale", &model.mass_scale);
    arm.RejectUnknownKeys();
  } else if (doc && !doc.IsNull()) {
    throw std::invalid_argument("arm config: expected a mapping at the top level");
  }
  Validate(model);
  return model;
}

ArmModel LoadArmModel(const std::string& path) {
  try {
    return ParseArmModel(ReadTextFile(path));
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(path + ": " + e.what());
  }
}

}  // namespace armtwin::sim
