#pragma once

/// @file
/// The transports an armtwin participant uses (docs/protocol.md,
/// "Transports").

#include <string>

namespace armtwin::services {

/// The transports a participant uses, from the environment variable
/// ARMTWIN_TRANSPORT (kTransportVariable):
///   unset, "", "default" or "udp": UDPv4 only, on one host as between
///     hosts and containers;
///   "shm": shared memory only (one host; containers need --ipc host);
///   "builtin": Fast DDS's built-ins, UDPv4 and shared memory.
/// Throws std::invalid_argument naming the variable and its value otherwise.
///
/// UDPv4 is the default, not Fast DDS's built-ins, because the shared-memory
/// transport of Fast DDS 2.9 can stop a participant from hearing anyone:
/// a message whose sender exited before it was read points into the
/// sender's removed segment, and the port's listener retries it for ever
/// (fixed in later Fast DDS releases). Many participants starting and
/// stopping at once on one host (a fleet, the tests) hit it within minutes;
/// on the loopback UDPv4 costs about the same per round trip
/// (docs/protocol.md, "Transports").
enum class Transport { kUdp, kShm, kBuiltin };
inline constexpr const char* kTransportVariable = "ARMTWIN_TRANSPORT";
Transport TransportFromEnvironment();
std::string ToString(Transport transport);

}  // namespace armtwin::services
