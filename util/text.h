#pragma once

/// @file
/// Text that came from outside, made safe to show: in a log line, a status
/// message, an error, a JSON document.

#include <cstddef>
#include <string>
#include <string_view>

namespace armtwin::util {

/// `text` as it can be shown anywhere: valid UTF-8 kept, each byte of an
/// invalid sequence and each control character (tab included) written as
/// \xNN; longer than `max_bytes`, cut at a character boundary and ended
/// with "...". The result is valid UTF-8 with no control character,
/// whatever the input, and showing it again changes nothing.
std::string Printable(std::string_view text, std::size_t max_bytes = 200);

/// Whether `text` is valid UTF-8 (no overlong form, no surrogate, nothing
/// beyond U+10FFFF).
bool IsValidUtf8(std::string_view text);

}  // namespace armtwin::util
