#include "sim/scenario.h"

#include <set>
#include <stdexcept>

#include "sim/id.h"
#include "util/file.h"
#include "util/schema_yaml.h"

namespace armtwin::sim {
namespace {

// Reads one entry of the list; `where` is "disturbances[i]". The fields and
// their rules are DisturbanceRequest's and ToProfile's, as for every other
// door; a scenario's windows are in steps of every episode.
NamedDisturbance ParseEntry(const YAML::Node& node, const std::string& where, std::size_t index,
                            double max_disturbance) {
  if (!node.IsMap()) throw std::invalid_argument(where + ": expected a mapping");
  DisturbanceRequest request;
  request.id = "d" + std::to_string(index);
  util::ReadFields(node, where, &request);
  if (!node["kind"]) throw std::invalid_argument(where + ".kind: required: joint_torque or ee_wrench");
  if (request.now) {
    throw std::invalid_argument(where + ".now: must be false in a scenario (its windows are in steps of every "
                                        "episode; `now` is for a live push: twinctl disturb --now)");
  }
  try {
    return NamedDisturbance{request.id, ToProfile(request, 0, 1.0, max_disturbance)};
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(where + "." + e.what());
  }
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
