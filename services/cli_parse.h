#pragma once

/// @file
/// Parsing of the comma-separated number lists the command-line tools take
/// (`--q0 a,b,c`, `--ee-wrench fx,fy,fz,tx,ty,tz`).

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace armtwin::services {

/// Parses exactly `count` comma-separated finite numbers; throws
/// std::invalid_argument naming `option` otherwise.
inline std::vector<double> ParseNumbers(const std::string& text, std::size_t count,
                                        const std::string& option) {
  std::vector<double> values;
  std::stringstream in(text);
  std::string field;
  while (std::getline(in, field, ',')) {
    std::size_t used = 0;
    double value = 0.0;
    try {
      value = std::stod(field, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != field.size() || !std::isfinite(value)) {
      throw std::invalid_argument(option + ": '" + field + "' is not a finite number");
    }
    values.push_back(value);
  }
  if (values.size() != count || (!text.empty() && text.back() == ',')) {
    throw std::invalid_argument(option + ": expected " + std::to_string(count) +
                                " comma-separated numbers, got '" + text + "'");
  }
  return values;
}

}  // namespace armtwin::services
