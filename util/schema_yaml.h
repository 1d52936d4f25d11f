#pragma once

/// @file
/// Reading one YAML mapping into a config struct with errors that name the
/// key: absent keys keep the struct's defaults, unknown keys are rejected
/// (a typo must not silently fall back to a default), wrong types and sizes
/// are reported with the full key path. Used by every config loader.
/// YamlReader is the reading archive of the fields a config struct declares
/// once (util/schema.h).

#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <yaml-cpp/yaml.h>

#include "util/file.h"
#include "util/schema.h"

namespace armtwin::util {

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
  void Read(const std::string& key, Eigen::Vector3d* value);
  void Read(const std::string& key, int* value);
  void Read(const std::string& key, std::int64_t* value);
  /// A seed: a non-negative integer (a negative or fractional one is an error).
  void Read(const std::string& key, std::uint64_t* value);
  void Read(const std::string& key, bool* value);
  void Read(const std::string& key, std::string* value);
  void Read(const std::string& key, std::vector<int>* value);
  void Read(const std::string& key, std::vector<double>* value);
  void Read(const std::string& key, std::vector<std::string>* value);

  /// Marks `key` as known without reading it (the caller reads it itself).
  void Allow(const std::string& key) { known_.insert(key); }

  /// Marks `key` as known and returns its node (an undefined one, which
  /// reads as empty, when absent or when this section is empty).
  YAML::Node Child(const std::string& key);

  /// Throws std::invalid_argument naming every key that no Read() asked for.
  void RejectUnknownKeys() const;

  /// "path.key", for messages.
  std::string KeyPath(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

 private:
  YAML::Node node_;
  std::string path_;
  std::set<std::string> known_;
};

/// The reading archive of a config's Serialize (util/schema.h): each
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
  /// A list of an enum's words.
  template <typename E, typename... Check>
  void Visit(const char* key, std::vector<E>* value, const Check&...) {
    if constexpr (std::is_enum_v<E>) {
      if (!section_.Child(key)) return;
      std::vector<std::string> names;
      section_.Read(key, &names);
      std::vector<E> parsed;
      for (std::size_t i = 0; i < names.size(); ++i) {
        const std::optional<E> one = ValueOf<E>(names[i]);
        if (!one) {
          throw std::invalid_argument(section_.KeyPath(key) + "[" + std::to_string(i) + "]: must be " +
                                      Alternatives<E>() + ", got '" + names[i] + "'");
        }
        parsed.push_back(*one);
      }
      *value = std::move(parsed);
    } else {
      section_.Read(key, value);
    }
  }
  /// An optional field: set when its key is present.
  template <typename T, typename... Check>
  void Visit(const char* key, std::optional<T>* value, const Check&... checks) {
    if (!section_.Child(key)) return;
    T read{};
    Visit(key, &read, checks...);
    *value = read;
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

/// The writing archive of a config's Serialize: each field as a key of the
/// current mapping of `out`, in declaration order (numbers as yaml-cpp's
/// emitter writes them, a Eigen::Vector3d and lists in flow style, an enum
/// by its word, an unset optional not at all), sections and groups as
/// nested mappings. With `defaults`, only the fields that differ from it
/// are written (a file that says what is not the default).
template <typename Config>
class YamlWriter {
 public:
  YamlWriter(YAML::Emitter* out, const Config* defaults) : out_(out) {
    if (defaults == nullptr) return;
    ForEachField(const_cast<Config*>(defaults), [&](const std::string& path, auto* value, const auto&...) {
      defaults_[path] = value;
    });
  }

  template <typename T, typename... Check>
  void Visit(const char* key, T* value, const Check&...) {
    if (IsDefault(key, *value)) return;
    if constexpr (IsOptional<T>::value) {
      if (!value->has_value()) return;
      *out_ << YAML::Key << key << YAML::Value;
      Emit(**value);
    } else {
      *out_ << YAML::Key << key << YAML::Value;
      Emit(*value);
    }
  }
  template <typename T>
  void Section(const char* key, T* section) {
    Group(key, [section](auto* child) { section->Serialize(child); });
  }
  template <typename Fields>
  void Group(const char* key, Fields&& fields) {
    const std::string outer = prefix_;
    prefix_ = Path(key);
    *out_ << YAML::Key << key << YAML::Value << YAML::BeginMap;
    fields(this);
    *out_ << YAML::EndMap;
    prefix_ = outer;
  }
  void Allow(const char*) {}

 private:
  template <typename T>
  struct IsOptional : std::false_type {};
  template <typename T>
  struct IsOptional<std::optional<T>> : std::true_type {};

  std::string Path(const char* key) const { return prefix_.empty() ? key : prefix_ + "." + key; }
  template <typename T>
  bool IsDefault(const char* key, const T& value) const {
    const auto found = defaults_.find(Path(key));
    return found != defaults_.end() && *static_cast<const T*>(found->second) == value;
  }
  template <typename T>
  struct IsEnumVector : std::false_type {};
  template <typename E>
  struct IsEnumVector<std::vector<E>> : std::is_enum<E> {};
  template <typename T>
  void Emit(const T& value) {
    if constexpr (std::is_enum_v<T>) {
      *out_ << NameOf(value);
    } else if constexpr (std::is_same_v<T, Eigen::Vector3d>) {
      *out_ << YAML::Flow << YAML::BeginSeq << value(0) << value(1) << value(2) << YAML::EndSeq;
    } else if constexpr (std::is_same_v<T, std::vector<int>> || std::is_same_v<T, std::vector<std::string>> ||
                         std::is_same_v<T, std::vector<double>>) {
      *out_ << YAML::Flow << YAML::BeginSeq;
      for (const auto& item : value) *out_ << item;
      *out_ << YAML::EndSeq;
    } else if constexpr (IsEnumVector<T>::value) {
      *out_ << YAML::Flow << YAML::BeginSeq;
      for (const auto& item : value) *out_ << NameOf(item);
      *out_ << YAML::EndSeq;
    } else {
      *out_ << value;
    }
  }

  YAML::Emitter* out_;
  std::string prefix_;
  // Key path -> the default's field (of the type the path's Visit has).
  std::map<std::string, const void*> defaults_;
};

/// Writes `config`'s fields into the current mapping of `out` (YamlWriter);
/// with `defaults`, only those that differ from it.
template <typename Config>
void WriteFields(YAML::Emitter* out, const Config& config, const Config* defaults = nullptr) {
  YamlWriter<Config> writer(out, defaults);
  const_cast<Config&>(config).Serialize(&writer);
}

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
    return parse(ReadTextFile(path));
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(path + ": " + e.what());
  }
}

}  // namespace armtwin::util
