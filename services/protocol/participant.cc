#include "services/protocol/participant.h"

#include <filesystem>

#include "services/protocol/topics.h"
#include "services/protocol/twin_filter.h"
#include "sim/id.h"
#include "util/file.h"

namespace armtwin::services {
namespace {

std::string ShippedQosFile() {
  if (const std::optional<std::string> bin = util::ExecutableDir()) {
    const auto next_to_binaries = std::filesystem::path(*bin).parent_path() / "share/armtwin/armtwin_qos.xml";
    if (std::filesystem::exists(next_to_binaries)) return next_to_binaries.string();
  }
  return ARMTWIN_QOS_SOURCE_FILE;
}

void CheckTwinId(const std::string& id) { sim::CheckId(id, "twin id"); }

ParticipantOptions ArmtwinOptions(const std::optional<Security>& security) {
  ParticipantOptions options;
  options.qos_file = ShippedQosFile();
  options.participant_profile = kParticipantProfile;
  options.key_filter =
      KeyFilter{kTwinFilterClass, kTwinFilterExpression, &TwinFilterFactory(), kFilteredReadersPerWriter, CheckTwinId};
  if (security) options.security = security->Files();
  return options;
}

}  // namespace

std::string LoadQosProfiles() { return LoadQosProfilesFile(ShippedQosFile()); }

Participant::Participant(int domain, const std::string& name, const std::optional<Security>& security)
    : DdsParticipant(domain, name, ArmtwinOptions(security)), secured_(security.has_value()) {}

std::string Participant::Silence() const {
  const Peers p = peers();
  const std::string domain = std::to_string(this->domain());
  const auto count = [](int n) { return std::to_string(n) + (n == 1 ? " participant" : " participants"); };
  if (p.unauthenticated > 0) {
    return "; " + count(p.unauthenticated) + " of domain " + domain +
           " failed DDS Security's authentication with this one: open, or secured by another CA (docs/security.md)";
  }
  // Participants that talk to this one are another matter: the twin asked
  // for is simply not among them.
  if (p.silent == 0) return "";
  const std::string head = "; " + count(p.silent) + " of domain " + domain + (p.silent == 1 ? " was" : " were") +
                           " seen that showed this one no endpoint";
  return secured_ ? head + ": a twin that is open, or secured by another CA, looks like this to a secured "
                           "participant (docs/security.md)"
                  : head + ": a twin secured with DDS Security looks like this to an open participant (give "
                           "--security DIR, or set ARMTWIN_SECURITY; docs/security.md)";
}

}  // namespace armtwin::services
