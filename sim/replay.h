#pragma once

/// @file
/// Open-loop replay: a torque sequence in, the state trajectory out, in the
/// CSV formats shared by `arm_sim` and `twinctl replay`.

#include <string>
#include <vector>

#include "sim/twin.h"
#include "sim/types.h"

namespace armtwin::sim {

/// Header of a torque file: one row per control period, N·m.
inline constexpr const char* kTorqueCsvColumns[] = {"tau1", "tau2", "tau3"};
/// Header of a state file: row 0 is the initial state, row k the state
/// after k periods; rad, rad/s, m.
inline constexpr const char* kStateCsvHeader = "step,t,q1,q2,q3,qd1,qd2,qd3,x,y,z";

/// Reads a torque CSV (header `tau1,tau2,tau3`, extra columns ignored).
/// @throws CsvError naming the file and line for malformed input.
std::vector<Vector3> ReadTorqueCsv(const std::string& path);

/// Resets `twin` to (q0, q̇0) and steps it once per torque (zero-order
/// hold), with no disturbance. @return the states, initial one first.
std::vector<TwinState> ReplayOpenLoop(ArmTwin& twin, const std::vector<Vector3>& torques,
                                      const Vector3& q0, const Vector3& qd0);

/// Writes states in the `kStateCsvHeader` format, every number in shortest
/// round-trip form, through util::AtomicFile: `path` appears only when complete.
void WriteStateCsv(const std::string& path, const std::vector<TwinState>& states);

}  // namespace armtwin::sim
