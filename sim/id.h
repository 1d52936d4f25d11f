#pragma once

/// @file
/// Names on the wire: twin ids and disturbance ids, the keys of every
/// topic. One rule for all of them, checked wherever a name enters.

#include <cstddef>
#include <string>

namespace armtwin::sim {

/// Longest twin id or disturbance id (the IDL's string<64>).
inline constexpr std::size_t kMaxIdLength = 64;

/// What a status names a sample's id by when the id is not valid: never
/// the id itself (it may be any bytes), and never a valid id, so a client
/// waiting for its own id cannot take another's rejection for its verdict.
inline constexpr char kInvalidIdMark[] = "!invalid";

/// True when `id` has 1 to kMaxIdLength characters, each of
/// [A-Za-z0-9_.:-].
bool IsValidId(const std::string& id);

/// Throws std::invalid_argument naming `what` when `id` is not valid
/// (IsValidId), or, with `allow_wildcard`, also not "*". The message shows
/// the id through util::Printable: whatever its bytes, the text is safe to
/// log, publish and put in JSON.
void CheckId(const std::string& id, const std::string& what, bool allow_wildcard = false);

}  // namespace armtwin::sim
