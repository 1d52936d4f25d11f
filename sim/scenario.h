#pragma once

/// @file
/// Disturbance scenarios: a YAML list of disturbances under `disturbances:`,
/// the file format of `disturbance_service --scenario`. Each entry is a
/// DisturbanceRequest (sim/disturbance.h), its keys and rules those of every
/// other door (the DDS message, twin_view, twinctl):
///
///   disturbances:
///     - id: fig7_impulse        # optional, default "d<index>"
///       kind: ee_wrench         # joint_torque (3 values, N·m) | ee_wrench (6: N, N·m, world frame)
///       shape: impulse          # constant | impulse | sine | random | random_hold; default
///                               # impulse when end_step is given, else constant
///       values: [0, 0, 0, 0, 1.0, 0]
///       start_step: 500         # window [start_step, end_step) of every episode
///       end_step: 550           # omitted or -1: to the end of the episode
///       frequency: 0.5          # Hz, sine only
///       phase: 0.0              # rad, sine only
///       seed: 7                 # random and random_hold only
///       hold_steps: 100         # random_hold only
///
/// `now` (a push for a duration of the current episode) is for a live
/// client, not a scenario.

#include <string>
#include <vector>

#include "sim/disturbance.h"

namespace armtwin::sim {

/// A disturbance with the id it is published under.
struct NamedDisturbance {
  /// Unique within the scenario: [A-Za-z0-9_.:-], 1 to 64 characters.
  std::string id;
  DisturbanceProfile profile;
};

/// Parses a scenario document. Every profile is validated; values beyond
/// `max_disturbance` (N·m or N) are rejected.
/// @throws std::invalid_argument naming the entry and the key, e.g.
///   "disturbances[1].values: ee_wrench needs 6 numbers, got 3".
std::vector<NamedDisturbance> ParseScenario(const std::string& yaml_text,
                                            double max_disturbance = 50.0);

/// ParseScenario on the contents of `path`, the path prefixed to errors.
std::vector<NamedDisturbance> LoadScenario(const std::string& path,
                                           double max_disturbance = 50.0);

}  // namespace armtwin::sim
