#pragma once

/// @file
/// An armtwin participant: the generic DdsParticipant (services/dds/dds.h)
/// with armtwin's QoS profiles file and participant profile, the content
/// filter on the twin id (twin_filter.h), and a role's security files
/// (security.h). Every service and client joins a domain through it.

#include <optional>
#include <string>

#include "services/dds/dds.h"
#include "services/protocol/security.h"

namespace armtwin::services {

/// Makes sure the QoS profiles are loaded and returns the file in use:
/// FASTRTPS_DEFAULT_PROFILES_FILE if set (Fast DDS loads it itself), else
/// the file shipped with armtwin (build/share/armtwin/armtwin_qos.xml next
/// to the executables, or the source tree's services/qos/armtwin_qos.xml).
/// Throws std::runtime_error if none can be loaded.
std::string LoadQosProfiles();

/// A participant of an armtwin domain. Its readers of one twin
/// (Reader<Topic>(participant, twin_id)) filter on the twin id.
class Participant : public DdsParticipant {
 public:
  /// Joins `domain` (0–232) as `name`, secured with `security`'s files when
  /// given (docs/security.md; by default the process's). Throws as
  /// DdsParticipant does.
  Participant(int domain, const std::string& name, const std::optional<Security>& security = ProcessSecurity());

  /// When nobody answered: what the participants this one did hear of
  /// suggest, as a clause to append ("; 1 participant of domain 7 was seen
  /// but none answered: ..."), or "" when it heard of none. A domain
  /// secured with DDS Security looks empty to an open participant, and an
  /// open one (or one of another CA) to a secured one; only discovery
  /// sees across.
  std::string Silence() const;

 private:
  bool secured_;
};

}  // namespace armtwin::services
