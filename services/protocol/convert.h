#pragma once

/// @file
/// Conversions between the IDL messages and sim/'s types, and the checks a
/// message must pass before it touches a twin.

#include <array>
#include <cstdint>
#include <optional>
#include <string>

#include "idl/armtwin.h"
#include "sim/disturbance.h"
#include "sim/twin.h"
#include "sim/types.h"

namespace armtwin::services {

inline sim::Vector3 ToVector(const std::array<double, 3>& a) { return sim::Vector3(a[0], a[1], a[2]); }
inline std::array<double, 3> ToArray(const sim::Vector3& v) { return {v(0), v(1), v(2)}; }

/// A twin state as a message (state.command gives the command_* fields).
msg::JointState ToStateMessage(const std::string& twin_id, std::uint32_t episode,
                               const sim::TwinState& state, bool limit_violated, msg::TwinMode mode);
/// A state message as a twin state (the fields TwinState has, the command's
/// timing too).
sim::TwinState FromStateMessage(const msg::JointState& state);

/// True when every number in the state message is finite.
bool AllFinite(const msg::JointState& state);

/// A disturbance message as the request it carries (sim/disturbance.h),
/// field for field; the rules are sim::ToProfile's, as for every door.
/// @throws std::invalid_argument for a kind or shape the IDL does not define.
sim::DisturbanceRequest FromDisturbanceMessage(const msg::Disturbance& message);

/// sim::ToProfile of the message's request: a `now` window placed at
/// `current_step`. @throws std::invalid_argument "disturbance 'ID': FIELD:
/// must be RULE, got VALUE" for the first rule the message breaks.
sim::DisturbanceProfile ToProfile(const msg::Disturbance& message, std::int64_t current_step,
                                  double control_period, double max_disturbance);

/// Throws std::invalid_argument naming the fields when a cancel sets any
/// field but its ids and `cancel` (all must be 0).
void CheckCancel(const msg::Disturbance& message);

/// A request as a disturbance message (never `cancel`): its shape made
/// explicit, its values padded to 6, an unset end -1 (or 0 for `now`).
msg::Disturbance ToDisturbanceMessage(const std::string& twin_id, const sim::DisturbanceRequest& request);
/// A profile as a disturbance message (never `now`, never `cancel`).
msg::Disturbance ToDisturbanceMessage(const std::string& twin_id, const std::string& id,
                                      const sim::DisturbanceProfile& profile);

/// A disturbance shape in the message's terms and back; nothing for a
/// value the IDL does not define.
std::optional<sim::DisturbanceShape> FromShapeMessage(msg::DisturbanceShape shape);
msg::DisturbanceShape ToShapeMessage(sim::DisturbanceShape shape);

/// "lockstep" or "realtime".
std::string ToString(msg::TwinMode mode);
/// "ok", "degraded" or "error".
std::string ToString(msg::Health health);

}  // namespace armtwin::services
