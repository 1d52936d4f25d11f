#pragma once

/// @file
/// DDS Security for armtwin's participants (docs/security.md): the roles,
/// which files of a security directory each uses, and what its permissions
/// grant on armtwin's topics. The generic layer turns the files on
/// (services/dds/dds_security.h). Without a security directory nothing
/// changes.

#include <optional>
#include <string>

#include "services/dds/dds_security.h"

namespace armtwin::services {

/// The roles of a secured domain, each with its own identity and
/// permissions (scripts/make-pki.sh):
///   twin      publishes state and status; subscribes to command, reset and
///             disturbance;
///   agent     publishes command, reset, metrics, disturbance (its
///             scenario's) and reference; subscribes to state and status;
///   injector  publishes disturbance; subscribes to state and status;
///   observer  publishes nothing; subscribes to every armtwin topic;
///   viewer    twin_view: publishes disturbance (its form's); subscribes to
///             state, status, metrics, disturbance and reference.
enum class Role { kTwin, kAgent, kInjector, kObserver, kViewer };
std::string ToString(Role role);
/// "twin", "agent", "injector", "observer" or "viewer"; throws std::invalid_argument
/// naming `option` otherwise.
Role ParseRole(const std::string& text, const std::string& option);

/// A security directory (scripts/make-pki.sh's layout) and the role whose
/// files a participant uses from it.
struct Security {
  std::string dir;
  Role role = Role::kObserver;

  std::string ca() const { return dir + "/ca.pem"; }
  std::string governance() const { return dir + "/governance.p7s"; }
  std::string role_dir() const { return dir + "/" + ToString(role); }
  std::string certificate() const { return role_dir() + "/cert.pem"; }
  std::string private_key() const { return role_dir() + "/key.pem"; }
  std::string permissions() const { return role_dir() + "/permissions.p7s"; }
  /// What the role may do, in words (for errors): "publishes ...; subscribes to ...".
  std::string Grants() const;
  /// Whether the role's permissions let it publish `topic`, or subscribe
  /// to it (the lists make-pki.sh writes).
  bool MayPublish(const std::string& topic) const;
  bool MaySubscribe(const std::string& topic) const;
  /// The files and grants, for the generic layer.
  SecurityFiles Files() const;
};

/// The environment variable that gives the security directory when no
/// --security flag does.
inline constexpr const char* kSecurityVariable = "ARMTWIN_SECURITY";

/// The security an executable of `role` runs with: `flag` (its --security
/// value) if given, else ARMTWIN_SECURITY, else none. Checks that each file
/// the role needs is there and readable; throws std::invalid_argument naming
/// the option and the missing file (and how to make them) otherwise.
std::optional<Security> SecurityFor(Role role, const std::string& flag);

/// The security every Participant of this process uses unless given its
/// own (none until an executable sets it).
void SetProcessSecurity(const std::optional<Security>& security);
const std::optional<Security>& ProcessSecurity();

}  // namespace armtwin::services
