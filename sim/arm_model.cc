#include "sim/arm_model.h"

#include <stdexcept>

#include "sim/yaml_fields.h"

namespace armtwin::sim {

void Validate(const ArmModel& model) {
  ValidateFields(model, "arm");
  for (int i = 0; i < 3; ++i) {
    const std::string index = "[" + std::to_string(i) + "]";
    Require(model.position_min(i) < model.position_max(i), "arm.position_min" + index,
            "< arm.position_max" + index + " (" + ShowValue(model.position_max(i)) + ")", model.position_min(i));
  }
}

ArmModel ParseArmModel(const std::string& yaml_text) {
  const ArmModel model = ReadSection<ArmModel>(yaml_text, "arm", "arm config");
  Validate(model);
  return model;
}

ArmModel LoadArmModel(const std::string& path) { return ParseFile(path, ParseArmModel); }

}  // namespace armtwin::sim
