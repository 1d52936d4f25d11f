#pragma once

/// @file
/// Parsing of the comma-separated number lists the command-line tools take
/// (`--q0 a,b,c`, `--ee-wrench fx,fy,fz,tx,ty,tz`).

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "sim/types.h"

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

/// Parses "a,b,c" (3 finite numbers) into a 3-vector, or returns
/// `fallback` when `text` is empty; throws std::invalid_argument naming
/// `option` otherwise.
inline sim::Vector3 ParseVector3(const std::string& text, const std::string& option,
                                 const sim::Vector3& fallback) {
  if (text.empty()) return fallback;
  const std::vector<double> v = ParseNumbers(text, 3, option);
  return sim::Vector3(v[0], v[1], v[2]);
}

}  // namespace armtwin::services
