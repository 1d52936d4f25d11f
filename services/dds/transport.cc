#include "services/dds/transport.h"

#include <cstdlib>
#include <stdexcept>

namespace armtwin::services {

Transport TransportFromEnvironment() {
  const char* env = std::getenv(kTransportVariable);
  const std::string value = env == nullptr ? "" : env;
  if (value.empty() || value == "default" || value == "udp") return Transport::kUdp;
  if (value == "shm") return Transport::kShm;
  if (value == "builtin") return Transport::kBuiltin;
  throw std::invalid_argument(std::string(kTransportVariable) + "='" + value +
                              "': expected default, udp, shm or builtin");
}

std::string ToString(Transport transport) {
  switch (transport) {
    case Transport::kUdp: return "udp (UDPv4 only)";
    case Transport::kBuiltin: return "builtin (Fast DDS's UDPv4 and shared memory)";
    case Transport::kShm: return "shm (shared memory only)";
  }
  return "?";
}

}  // namespace armtwin::services
