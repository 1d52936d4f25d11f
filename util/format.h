#pragma once

/// @file
/// Numbers as text, so that reading them back gives the same bits.

#include <string>

namespace armtwin::util {

/// Formats a double in its shortest round-trip form (std::to_chars):
/// parsing the text gives the same bits.
std::string FormatDouble(double value);

}  // namespace armtwin::util
