#pragma once

/// @file
/// DDS Security from a set of files: the Fast DDS properties that turn on
/// authentication (PKI-DH), access control (permissions) and cryptography
/// (AES-GCM-GMAC). Which files, and what each identity may do, are the
/// protocol's (armtwin's roles: services/protocol/security.h).

#include <string>
#include <vector>

#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>

namespace armtwin::services {

/// One identity's security files, and what its permissions grant (for the
/// errors when DDS Security refuses an entity).
struct SecurityFiles {
  /// The directory they come from and the identity's name, for messages.
  std::string dir;
  std::string identity;
  std::string ca, governance, certificate, private_key, permissions;
  /// The topics its permissions let it publish, and subscribe to.
  std::vector<std::string> publishes, subscribes;

  bool MayPublish(const std::string& topic) const;
  bool MaySubscribe(const std::string& topic) const;
  /// "publishes A, B; subscribes to C" ("nothing" for an empty list).
  std::string Grants() const;
};

/// Adds to `qos` the properties that make the participant authenticate with
/// `files`' identity, enforce its governance and permissions, and encrypt
/// as the governance says.
void ApplySecurity(const SecurityFiles& files, eprosima::fastdds::dds::DomainParticipantQos& qos);

}  // namespace armtwin::services
