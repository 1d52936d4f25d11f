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
    : DdsParticipant(domain, name, ArmtwinOptions(security)) {}

}  // namespace armtwin::services
