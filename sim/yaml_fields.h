#pragma once

/// @file
/// Reading one YAML mapping into a config struct with errors that name the
/// key: absent keys keep the struct's defaults, unknown keys are rejected
/// (a typo must not silently fall back to a default), wrong types and sizes
/// are reported with the full key path. Used by every config loader.
/// YamlReader is the reading archive of the fields a config struct declares
/// once (sim/config_fields.h).

#include <set>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "sim/config_fields.h"
#include "sim/types.h"
#include "util/file.h"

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
  /// A seed: a non-negative integer (a negative or fractional one is an error).
  void Read(const std::string& key, std::uint64_t* value);
  void Read(const std::string& key, bool* value);
  void Read(const std::string& key, std::string* value);
  void Read(const std::string& key, std::vector<int>* value);
  void Read(const std::string& key, std::vector<std::string>* value);

  /// Marks `key` as known without reading it (the caller reads it itself).
  void Allow(const std::string& key) { known_.insert(key); }

  /// Marks `key` as known and returns its node (an undefined one, which
  /// reads as empty, when absent or when this section is empty).
  YAML::Node Child(const std::string& key);

  /// Throws std::invalid_argument naming every key that no Read() asked for.
  void RejectUnknownKeys() const;

  /// "path.key", for messages.
  std::string KeyPath(const std::string& key) const { return path_ + "." + key; }

 private:
  YAML::Node node_;
  std::string path_;
  std::set<std::string> known_;
};

/// The reading archive of a config's Serialize (sim/config_fields.h): each
/// Visit reads its key into the field if present (the checks are the
/// validator's), an enum from its words, a Section or Group from the nested
/// mapping; Finish() rejects the keys nobody visited.
class YamlReader {
 public:
  /// `path` names this mapping's keys in messages ("pair1" gives
  /// "pair1.gamma"), `sections` its nested sections' (the same but at the
  /// top level of a document, whose own keys are "config.seed" and whose
  /// sections are "pair1").
  YamlReader(const YAML::Node& node, const std::string& path, std::string sections)
      : section_(node, path), sections_(std::move(sections)) {}
  YamlReader(const YAML::Node& node, const std::string& path) : YamlReader(node, path, path) {}

  template <typename T, typename... Check>
  void Visit(const char* key, T* value, const Check&...) {
    if constexpr (std::is_enum_v<T>) {
      if (!section_.Child(key)) return;
      std::string name;
      section_.Read(key, &name);
      const std::optional<T> parsed = ValueOf<T>(name);
      if (!parsed) {
        throw std::invalid_argument(section_.KeyPath(key) + ": must be " + Alternatives<T>() + ", got '" + name +
                                    "'");
      }
      *value = *parsed;
    } else {
      section_.Read(key, value);
    }
  }
  template <typename T>
  void Section(const char* key, T* section) {
    Group(key, [section](YamlReader* child) { section->Serialize(child); });
  }
  template <typename Fields>
  void Group(const char* key, Fields&& fields) {
    YamlReader child(section_.Child(key), sections_.empty() ? key : sections_ + "." + key);
    fields(&child);
    child.Finish();
  }
  void Allow(const char* key) { section_.Allow(key); }
  void Finish() const { section_.RejectUnknownKeys(); }

 private:
  YamlSection section_;
  std::string sections_;
};

/// Reads `config` from the mapping `node` through its Serialize, rejecting
/// unknown keys; `path` and `sections` as YamlReader's. No validation.
template <typename Config>
void ReadFields(const YAML::Node& node, const std::string& path, Config* config, const std::string& sections) {
  YamlReader reader(node, path, sections);
  config->Serialize(&reader);
  reader.Finish();
}
template <typename Config>
void ReadFields(const YAML::Node& node, const std::string& path, Config* config) {
  ReadFields(node, path, config, path);
}

/// Parses a whole YAML document, turning a syntax error into
/// std::invalid_argument with the line and column.
YAML::Node ParseYamlDocument(const std::string& text, const std::string& origin);

/// A Config read from the `section:` mapping of a whole document, through
/// its Serialize (a document without the section gives the defaults); not
/// validated. `origin` names the document in messages ("arm config").
template <typename Config>
Config ReadSection(const std::string& yaml_text, const std::string& section, const std::string& origin) {
  const YAML::Node doc = ParseYamlDocument(yaml_text, origin);
  Config config;
  if (doc && doc.IsMap()) {
    ReadFields(doc[section], section, &config);
  } else if (doc && !doc.IsNull()) {
    throw std::invalid_argument(origin + ": expected a mapping at the top level");
  }
  return config;
}

/// parse(the text of `path`), its std::invalid_argument prefixed with the
/// path.
template <typename Parse>
auto ParseFile(const std::string& path, Parse parse) -> decltype(parse(std::string())) {
  try {
    return parse(util::ReadTextFile(path));
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(path + ": " + e.what());
  }
}

}  // namespace armtwin::sim
