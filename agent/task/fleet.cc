#include "agent/task/fleet.h"

#include <filesystem>
#include <set>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

#include "sim/id.h"
#include "util/file.h"
#include "util/schema_yaml.h"

namespace armtwin::agent {
namespace {

namespace fs = std::filesystem;

}  // namespace

std::optional<sim::ModelOptions> FleetMember::ModelOptionsFor(const sim::ArmModel& model) const {
  if (!mass_scale && !viscous_friction) return std::nullopt;
  sim::ModelOptions options;
  options.mass_scale = mass_scale.value_or(model.mass_scale);
  options.viscous_friction = viscous_friction.value_or(model.viscous_friction);
  return options;
}

std::vector<FleetMember> LoadFleet(const std::string& path) {
  if (!fs::exists(path)) throw std::invalid_argument("fleet file '" + path + "' does not exist");
  YAML::Node root;
  try {
    root = YAML::Load(util::ReadTextFile(path));
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument("fleet file '" + path + "': " + e.what());
  }
  const std::string where = "fleet file '" + path + "'";
  util::YamlSection top(root, "fleet");
  const YAML::Node twins = top.Child("twins");
  top.RejectUnknownKeys();
  if (!twins || !twins.IsSequence() || twins.size() == 0) {
    throw std::invalid_argument(where + ": needs 'twins:', a non-empty list of twins");
  }
  const fs::path base = fs::absolute(fs::path(path)).parent_path();
  std::vector<FleetMember> members;
  std::set<std::string> ids;
  for (std::size_t k = 0; k < twins.size(); ++k) {
    const std::string entry = where + ", twins[" + std::to_string(k) + "]";
    try {
      FleetMember m;
      util::ReadFields(twins[k], "", &m);
      util::ValidateFields(m, "");
      if (!m.id.empty()) {
        sim::CheckId(m.id, "id");
        if (!ids.insert(m.id).second) throw std::invalid_argument("id '" + m.id + "' is used twice");
      }
      if (!m.scenario.empty()) {
        fs::path scenario(m.scenario);
        if (scenario.is_relative()) scenario = base / scenario;
        if (!fs::exists(scenario)) throw std::invalid_argument("scenario '" + scenario.string() + "' does not exist");
        m.scenario = fs::weakly_canonical(scenario).string();
      }
      members.push_back(std::move(m));
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(entry + ": " + e.what());
    } catch (const YAML::Exception& e) {
      throw std::invalid_argument(entry + ": " + e.what());
    }
  }
  return members;
}

std::vector<FleetMember> PlainFleet(const std::vector<std::string>& ids) {
  std::vector<FleetMember> members(ids.size());
  for (std::size_t k = 0; k < ids.size(); ++k) members[k].id = ids[k];
  return members;
}

bool HasOwnSettings(const std::vector<FleetMember>& members) {
  for (const FleetMember& m : members) {
    if (!m.scenario.empty() || m.mass_scale || m.viscous_friction) return true;
  }
  return false;
}

std::vector<FleetMember> KeepFleet(const std::string& dir, const std::vector<FleetMember>& members) {
  std::vector<FleetMember> kept = members;
  const fs::path scenarios = fs::path(dir) / "fleet";
  YAML::Emitter out;
  out << YAML::BeginMap << YAML::Key << "twins" << YAML::Value << YAML::BeginSeq;
  for (std::size_t k = 0; k < kept.size(); ++k) {
    FleetMember& m = kept[k];
    FleetMember written = m;
    if (!m.scenario.empty()) {
      fs::create_directories(scenarios);
      const fs::path copy = scenarios / ("twin-" + std::to_string(k) + ".yaml");
      if (!fs::exists(copy) || !fs::equivalent(m.scenario, copy)) {
        util::AtomicFile file(copy.string());
        file.stream() << util::ReadTextFile(m.scenario);
        file.Commit();
      }
      m.scenario = fs::weakly_canonical(copy).string();
      written.scenario = "fleet/twin-" + std::to_string(k) + ".yaml";
    }
    // What a plain member has (no id in-process, no scenario, no options)
    // is left out.
    const FleetMember plain;
    out << YAML::BeginMap;
    util::WriteFields(&out, written, &plain);
    out << YAML::EndMap;
  }
  out << YAML::EndSeq << YAML::EndMap;
  util::AtomicFile file((fs::path(dir) / "fleet.yaml").string());
  file.stream() << "# The twins this run trains on, in order (agent/task/fleet.h).\n" << out.c_str() << "\n";
  file.Commit();
  return kept;
}

}  // namespace armtwin::agent
