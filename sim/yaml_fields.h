#pragma once

/// @file
/// Reading one YAML mapping into a config struct with errors that name the
/// key: absent keys keep the struct's defaults, unknown keys are rejected
/// (a typo must not silently fall back to a default), wrong types and sizes
/// are reported with the full key path. Used by every config loader.

#include <set>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "sim/types.h"

namespace armtwin::sim {

/// One mapping of a YAML document, read key by key.
class YamlSection {
 public:
  /// @param node the mapping (a null or absent node reads as empty).
  /// @param path its key path for messages, e.g. "arm".
  /// @throws std::invalid_argument if `node` is neither a map nor null.
  YamlSection(const YAML::Node& node, std::string path);

  /// Reads `key` into `*value` if present; throws std::invalid_argument
  /// naming "path.key" on a wrong type, a wrong length or a non-finite number.
  void Read(const std::string& key, double* value);
  void Read(const std::string& key, Vector3* value);
  void Read(const std::string& key, int* value);
  void Read(const std::string& key, bool* value);
  void Read(const std::string& key, std::string* value);
  void Read(const std::string& key, std::vector<int>* value);

  /// Marks `key` as known without reading it (the caller reads it itself).
  void Allow(const std::string& key) { known_.insert(key); }

  /// Throws std::invalid_argument naming every key that no Read() asked for.
  void RejectUnknownKeys() const;

  /// "path.key", for messages.
  std::string KeyPath(const std::string& key) const { return path_ + "." + key; }

 private:
  YAML::Node node_;
  std::string path_;
  std::set<std::string> known_;
};

/// Parses a whole YAML document, turning a syntax error into
/// std::invalid_argument with the line and column.
YAML::Node ParseYamlDocument(const std::string& text, const std::string& origin);

/// Reads a whole file into a string; throws std::runtime_error naming the
/// path when it cannot be read.
std::string ReadTextFile(const std::string& path);

}  // namespace armtwin::sim
