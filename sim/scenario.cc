#include "sim/scenario.h"

#include <cmath>
#include <set>
#include <sstream>
#include <stdexcept>

#include "sim/id.h"
#include "util/file.h"
#include "util/schema_yaml.h"

namespace armtwin::sim {
namespace {

// Reads one entry of the list; `where` is "disturbances[i]".
NamedDisturbance ParseEntry(const YAML::Node& node, const std::string& where, std::size_t index,
                            double max_disturbance) {
  if (!node.IsMap()) throw std::invalid_argument(where + ": expected a mapping");
  auto key_error = [&](const std::string& key, const std::string& what) {
    return std::invalid_argument(where + "." + key + ": " + what);
  };
  NamedDisturbance d;
  d.id = "d" + std::to_string(index);
  std::string kind, shape;
  double start_step = 0.0, end_step = -1.0, hold_steps = 0.0;
  bool has_end = static_cast<bool>(node["end_step"]);
  util::YamlSection entry(node, where);
  entry.Read("id", &d.id);
  entry.Read("kind", &kind);
  entry.Read("shape", &shape);
  entry.Read("start_step", &start_step);
  entry.Read("end_step", &end_step);
  entry.Read("frequency", &d.profile.frequency);
  entry.Read("phase", &d.profile.phase);
  entry.Read("seed", &d.profile.seed);
  entry.Read("hold_steps", &hold_steps);
  // values: read by hand below, its length depends on the kind.
  entry.Allow("values");
  entry.RejectUnknownKeys();

  if (!IsValidId(d.id)) throw key_error("id", "'" + d.id + "' must be 1 to 64 of [A-Za-z0-9_.:-]");
  if (kind.empty()) throw key_error("kind", "required: joint_torque or ee_wrench");
  try {
    d.profile.target = ParseDisturbanceTarget(kind);
    d.profile.shape = shape.empty() ? (has_end ? DisturbanceShape::kImpulse : DisturbanceShape::kConstant)
                                    : ParseDisturbanceShape(shape);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(where + ": " + e.what());
  }

  const YAML::Node values = node["values"];
  const std::size_t needed = d.profile.target == DisturbanceTarget::kJointTorque ? 3 : 6;
  if (!values || !values.IsSequence() || values.size() != needed) {
    throw key_error("values", kind + " needs " + std::to_string(needed) + " numbers, got " +
                                  (values && values.IsSequence() ? std::to_string(values.size()) : "none"));
  }
  for (std::size_t i = 0; i < needed; ++i) {
    double v = 0.0;
    try {
      v = values[i].as<double>();
    } catch (const YAML::Exception&) {
      throw key_error("values[" + std::to_string(i) + "]", "expected a number");
    }
    if (!std::isfinite(v) || std::abs(v) > max_disturbance) {
      std::ostringstream msg;
      msg << "must be finite and within +-" << max_disturbance << ", got " << v;
      throw key_error("values[" + std::to_string(i) + "]", msg.str());
    }
    d.profile.values(static_cast<int>(i)) = v;
  }
  auto as_step = [&](double x, const std::string& key) {
    if (x != std::floor(x) || std::abs(x) > 1e12) throw key_error(key, "expected a whole number of steps");
    return static_cast<std::int64_t>(x);
  };
  d.profile.start_step = as_step(start_step, "start_step");
  d.profile.end_step = has_end ? as_step(end_step, "end_step") : kOpenEnded;
  d.profile.hold_steps = as_step(hold_steps, "hold_steps");
  try {
    Validate(d.profile);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(where + ": " + e.what());
  }
  return d;
}

}  // namespace

std::vector<NamedDisturbance> ParseScenario(const std::string& yaml_text, double max_disturbance) {
  const YAML::Node doc = util::ParseYamlDocument(yaml_text, "scenario");
  if (!doc || !doc.IsMap() || !doc["disturbances"]) {
    throw std::invalid_argument("scenario: expected a top-level 'disturbances:' list");
  }
  util::YamlSection top(doc, "scenario");
  top.Allow("disturbances");
  const YAML::Node list = doc["disturbances"];
  if (!list.IsSequence()) throw std::invalid_argument("disturbances: expected a list");
  top.RejectUnknownKeys();
  std::vector<NamedDisturbance> out;
  std::set<std::string> ids;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string where = "disturbances[" + std::to_string(i) + "]";
    NamedDisturbance d = ParseEntry(list[i], where, i, max_disturbance);
    if (!ids.insert(d.id).second) {
      throw std::invalid_argument(where + ".id: '" + d.id + "' is used twice");
    }
    out.push_back(std::move(d));
  }
  return out;
}

std::vector<NamedDisturbance> LoadScenario(const std::string& path, double max_disturbance) {
  try {
    return ParseScenario(util::ReadTextFile(path), max_disturbance);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(path + ": " + e.what());
  }
}

}  // namespace armtwin::sim
