#pragma once

/// @file
/// Names on the wire: twin ids and disturbance ids, the keys of every
/// topic. One rule for all of them, checked wherever a name enters.

#include <cstddef>
#include <string>

namespace armtwin::sim {

/// Longest twin id or disturbance id (the IDL's string<64>).
inline constexpr std::size_t kMaxIdLength = 64;

/// True when `id` has 1 to kMaxIdLength characters, each of
/// [A-Za-z0-9_.:-].
bool IsValidId(const std::string& id);

/// Throws std::invalid_argument naming `what` when `id` is not valid
/// (IsValidId), or, with `allow_wildcard`, also not "*".
void CheckId(const std::string& id, const std::string& what, bool allow_wildcard = false);

}  // namespace armtwin::sim
