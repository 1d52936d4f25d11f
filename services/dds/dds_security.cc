#include "services/dds/dds_security.h"

#include <algorithm>
#include <filesystem>

namespace armtwin::services {
namespace {

std::string Join(const std::vector<std::string>& items) {
  if (items.empty()) return "nothing";
  std::string text;
  for (const std::string& item : items) text += (text.empty() ? "" : ", ") + item;
  return text;
}

std::string FileUri(const std::string& path) { return "file://" + std::filesystem::absolute(path).string(); }

}  // namespace

bool SecurityFiles::MayPublish(const std::string& topic) const {
  return std::find(publishes.begin(), publishes.end(), topic) != publishes.end();
}

bool SecurityFiles::MaySubscribe(const std::string& topic) const {
  return std::find(subscribes.begin(), subscribes.end(), topic) != subscribes.end();
}

std::string SecurityFiles::Grants() const {
  return "publishes " + Join(publishes) + "; subscribes to " + Join(subscribes);
}

void ApplySecurity(const SecurityFiles& files, eprosima::fastdds::dds::DomainParticipantQos& qos) {
  auto& properties = qos.properties().properties();
  const auto set = [&](const std::string& name, const std::string& value) {
    properties.emplace_back(name, value);
  };
  set("dds.sec.auth.plugin", "builtin.PKI-DH");
  set("dds.sec.auth.builtin.PKI-DH.identity_ca", FileUri(files.ca));
  set("dds.sec.auth.builtin.PKI-DH.identity_certificate", FileUri(files.certificate));
  set("dds.sec.auth.builtin.PKI-DH.private_key", FileUri(files.private_key));
  set("dds.sec.access.plugin", "builtin.Access-Permissions");
  set("dds.sec.access.builtin.Access-Permissions.permissions_ca", FileUri(files.ca));
  set("dds.sec.access.builtin.Access-Permissions.governance", FileUri(files.governance));
  set("dds.sec.access.builtin.Access-Permissions.permissions", FileUri(files.permissions));
  set("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
}

}  // namespace armtwin::services
