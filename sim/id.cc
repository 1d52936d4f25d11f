#include "sim/id.h"

#include <stdexcept>

#include "util/text.h"

namespace armtwin::sim {
namespace {

bool IsIdCharacter(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-' ||
         c == '.' || c == ':';
}

}  // namespace

bool IsValidId(const std::string& id) {
  if (id.empty() || id.size() > kMaxIdLength) return false;
  for (char c : id) {
    if (!IsIdCharacter(c)) return false;
  }
  return true;
}

void CheckId(const std::string& id, const std::string& what, bool allow_wildcard) {
  if (id.empty() || id.size() > kMaxIdLength) {
    throw std::invalid_argument(what + ": must have 1 to " + std::to_string(kMaxIdLength) + " characters, got '" +
                                util::Printable(id, 80) + "' (" + std::to_string(id.size()) + " bytes)");
  }
  if (allow_wildcard && id == "*") return;
  if (!IsValidId(id)) {
    throw std::invalid_argument(what + ": may only hold letters, digits and _ - . :, got '" + util::Printable(id, 80) + "'");
  }
}

}  // namespace armtwin::sim
