#include "util/format.h"

#include <charconv>
#include <system_error>

namespace armtwin::util {

std::string FormatDouble(double value) {
  char buffer[32];
  const auto [ptr, ec] = std::to_chars(buffer, buffer + sizeof(buffer), value);
  return ec == std::errc() ? std::string(buffer, ptr) : std::string("nan");
}

}  // namespace armtwin::util
