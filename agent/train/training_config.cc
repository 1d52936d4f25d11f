#include "agent/train/training_config.h"

#include <stdexcept>

#include "util/schema_yaml.h"

namespace armtwin::agent {

TrainingConfig ParseTrainingConfig(const std::string& yaml_text) {
  const YAML::Node doc = util::ParseYamlDocument(yaml_text, "training config");
  if (!doc || !doc.IsMap()) throw std::invalid_argument("training config: expected a mapping at the top level");
  TrainingConfig c;
  util::ReadFields(doc, "config", &c, "");  // "config.seed", but "pair1.gamma"
  Validate(c);
  return c;
}

TrainingConfig LoadTrainingConfig(const std::string& path) { return util::ParseFile(path, ParseTrainingConfig); }

std::string WithSeed(const std::string& yaml_text, sim::Seed seed) {
  YAML::Node doc = YAML::Load(yaml_text);
  if (!doc.IsMap() && !doc.IsNull()) throw std::invalid_argument("a training config must be a YAML mapping");
  doc["seed"] = seed;
  YAML::Emitter out;
  out << doc;
  return std::string(out.c_str()) + "\n";
}

std::string WithValue(const std::string& yaml_text, const std::string& assignment) {
  const std::size_t eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw std::invalid_argument("'" + assignment + "': expected KEY=VALUE (e.g. stage1.max_episodes=50)");
  }
  const std::string key = assignment.substr(0, eq);
  YAML::Node value;
  try {
    value = YAML::Load(assignment.substr(eq + 1));
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument("'" + assignment + "': the value is not YAML: " + e.msg);
  }
  YAML::Node doc = YAML::Load(yaml_text);
  if (!doc.IsMap() && !doc.IsNull()) throw std::invalid_argument("a training config must be a YAML mapping");
  // Walk (and make) the mappings down to the last key. yaml-cpp's operator[]
  // on a node returns a handle into the same document.
  std::vector<YAML::Node> path = {doc};
  std::size_t begin = 0;
  while (true) {
    const std::size_t dot = key.find('.', begin);
    const std::string part = key.substr(begin, dot == std::string::npos ? std::string::npos : dot - begin);
    if (part.empty()) throw std::invalid_argument("'" + assignment + "': empty key part in '" + key + "'");
    YAML::Node& parent = path.back();
    if (dot == std::string::npos) {
      parent[part] = value;
      break;
    }
    if (!parent[part].IsDefined() || parent[part].IsNull()) parent[part] = YAML::Node(YAML::NodeType::Map);
    if (!parent[part].IsMap()) {
      throw std::invalid_argument("'" + assignment + "': '" + key.substr(0, dot) + "' is not a mapping");
    }
    path.push_back(parent[part]);
    begin = dot + 1;
  }
  YAML::Emitter out;
  out << doc;
  return std::string(out.c_str()) + "\n";
}

}  // namespace armtwin::agent
