#pragma once

/// @file
/// The twins of a vectorised training (a fleet file, `agent_service train
/// --fleet FILE`): one entry per twin, in order, each with its DDS twin id
/// and, where it differs from the run's, its own disturbance scenario and
/// model options (a fleet of arms that have drifted differently):
///
///   twins:
///     - id: arm0                       # DDS twin id (ignored in-process)
///     - id: arm1
///       scenario: ../scenarios/fig8_constant.yaml   # relative to this file
///       mass_scale: [1.2, 1.2, 1.2]
///     - id: arm2
///       viscous_friction: [0.02, 0.02, 0.02]
///
/// A twin without a scenario trains under the run's (--scenario); one
/// without model options is the arm as configured. A run keeps its fleet as
/// OUT/fleet.yaml, the scenarios copied beside it (OUT/fleet/), which a
/// resumed run reads again.

#include <optional>
#include <string>
#include <vector>

#include "sim/arm_model.h"
#include "sim/twin_session.h"
#include "sim/types.h"
#include "util/schema.h"

namespace armtwin::agent {

/// One twin of a fleet.
struct FleetMember {
  /// DDS twin id; empty in-process.
  std::string id;
  /// Its own scenario file (an absolute path once loaded); empty: the run's.
  std::string scenario;
  /// Its own per-link mass scale and viscous friction (N·m·s/rad); unset:
  /// the arm's. (dim 3)
  std::optional<sim::Vector3> mass_scale;
  std::optional<sim::Vector3> viscous_friction;

  /// The keys of one entry of `twins:` (util/schema.h).
  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("id", &id);
    a->Visit("scenario", &scenario);
    a->Visit("mass_scale", &mass_scale, sim::ArmModel::MassScaleRange());
    a->Visit("viscous_friction", &viscous_friction, sim::ArmModel::FrictionRange());
  }

  /// The model options its episodes ask for, the unset ones `model`'s;
  /// none when neither is set.
  std::optional<sim::ModelOptions> ModelOptionsFor(const sim::ArmModel& model) const;
};

/// Reads a fleet file: `twins:`, a non-empty list of mappings with the keys
/// above (relative scenario paths resolved against the file's directory).
/// @throws std::invalid_argument naming the file, the entry and the key for
///   a missing file, an unknown key, a bad value (a mass scale ≤ 0, a
///   negative friction), an id that is not a valid twin id, or an id used
///   twice.
std::vector<FleetMember> LoadFleet(const std::string& path);

/// `count` members for twins given by id alone (`--twins a,b,c`: ids;
/// `--envs N`: N empty ids).
std::vector<FleetMember> PlainFleet(const std::vector<std::string>& ids);

/// Writes `members` to DIR/fleet.yaml with each scenario copied to
/// DIR/fleet/twin-K.yaml (the copy named in the file); returns the members
/// as written.
std::vector<FleetMember> KeepFleet(const std::string& dir, const std::vector<FleetMember>& members);

/// True when a member has a scenario or model options of its own.
bool HasOwnSettings(const std::vector<FleetMember>& members);

}  // namespace armtwin::agent
