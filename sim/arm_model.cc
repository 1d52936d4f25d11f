#include "sim/arm_model.h"

#include <stdexcept>

#include "util/schema_yaml.h"

namespace armtwin::sim {

void Validate(const ArmModel& model) {
  util::ValidateFields(model, "arm");
  for (int i = 0; i < 3; ++i) {
    const std::string index = "[" + std::to_string(i) + "]";
    util::Require(model.position_min(i) < model.position_max(i), "arm.position_min" + index,
            "< arm.position_max" + index + " (" + util::ShowValue(model.position_max(i)) + ")", model.position_min(i));
  }
}

ArmModel ParseArmModel(const std::string& yaml_text) {
  const ArmModel model = util::ReadSection<ArmModel>(yaml_text, "arm", "arm config");
  Validate(model);
  return model;
}

ArmModel LoadArmModel(const std::string& path) { return util::ParseFile(path, ParseArmModel); }

}  // namespace armtwin::sim
