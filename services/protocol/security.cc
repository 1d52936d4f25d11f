#include "services/protocol/security.h"

#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <vector>

#include "services/protocol/topics.h"

namespace armtwin::services {
namespace {

struct Grant {
  std::vector<std::string> publish, subscribe;
};

// The lists scripts/make-pki.sh writes into each role's permissions.
Grant GrantOf(Role role) {
  switch (role) {
    case Role::kTwin: return {{StateTopic::kName, StatusTopic::kName}, {CommandTopic::kName, ResetTopic::kName, DisturbanceTopic::kName}};
    case Role::kAgent:
      return {{CommandTopic::kName, ResetTopic::kName, MetricsTopic::kName, DisturbanceTopic::kName, ReferenceTopic::kName},
              {StateTopic::kName, StatusTopic::kName}};
    case Role::kInjector: return {{DisturbanceTopic::kName}, {StateTopic::kName, StatusTopic::kName}};
    case Role::kObserver:
      return {{},
              {StateTopic::kName, StatusTopic::kName, MetricsTopic::kName, DisturbanceTopic::kName, CommandTopic::kName, ResetTopic::kName, ReferenceTopic::kName}};
    case Role::kViewer:
      return {{DisturbanceTopic::kName},
              {StateTopic::kName, StatusTopic::kName, MetricsTopic::kName, DisturbanceTopic::kName, ReferenceTopic::kName}};
  }
  return {};
}

std::optional<Security>& TheProcessSecurity() {
  static std::optional<Security> security;
  return security;
}

}  // namespace

std::string ToString(Role role) {
  switch (role) {
    case Role::kTwin: return "twin";
    case Role::kAgent: return "agent";
    case Role::kInjector: return "injector";
    case Role::kObserver: return "observer";
    case Role::kViewer: return "viewer";
  }
  return "?";
}

Role ParseRole(const std::string& text, const std::string& option) {
  for (Role role : {Role::kTwin, Role::kAgent, Role::kInjector, Role::kObserver, Role::kViewer}) {
    if (text == ToString(role)) return role;
  }
  throw std::invalid_argument(option + " '" + text + "': expected twin, agent, injector, observer or viewer");
}

SecurityFiles Security::Files() const {
  const Grant grant = GrantOf(role);
  return {dir, ToString(role), ca(), governance(), certificate(), private_key(), permissions(), grant.publish,
          grant.subscribe};
}

std::string Security::Grants() const { return Files().Grants(); }

bool Security::MayPublish(const std::string& topic) const { return Files().MayPublish(topic); }

bool Security::MaySubscribe(const std::string& topic) const { return Files().MaySubscribe(topic); }

std::optional<Security> SecurityFor(Role role, const std::string& flag) {
  std::string dir = flag, option = "--security";
  if (dir.empty()) {
    const char* env = std::getenv(kSecurityVariable);
    if (env == nullptr || *env == '\0') return std::nullopt;
    dir = env;
    option = kSecurityVariable;
  }
  Security security{dir, role};
  if (!std::filesystem::is_directory(dir)) {
    throw std::invalid_argument(option + " '" + dir +
                                "': not a directory (make one with scripts/make-pki.sh DIR, docs/security.md)");
  }
  for (const std::string& file :
       {security.ca(), security.governance(), security.certificate(), security.private_key(), security.permissions()}) {
    if (!std::filesystem::is_regular_file(file) || ::access(file.c_str(), R_OK) != 0) {
      throw std::invalid_argument(option + " '" + dir + "': the " + ToString(role) + " role needs '" + file +
                                  "', which is missing or unreadable (scripts/make-pki.sh makes it)");
    }
  }
  return security;
}

void SetProcessSecurity(const std::optional<Security>& security) { TheProcessSecurity() = security; }

const std::optional<Security>& ProcessSecurity() { return TheProcessSecurity(); }

}  // namespace armtwin::services
