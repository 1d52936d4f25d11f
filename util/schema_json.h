#pragma once

/// @file
/// The JSON archives of a struct's Serialize (util/schema.h): JsonReader
/// reads an object as YamlReader reads a mapping (absent keys keep their
/// defaults, unknown keys are refused, a wrong type names the key), and
/// JsonWriter writes every field under its key. Header-only over
/// nlohmann::json; the writer takes the JSON type, so a file whose key
/// order matters can use nlohmann::ordered_json.

#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "util/schema.h"

namespace armtwin::util {

/// How strictly a JsonReader reads. Configs (request bodies, fleet files)
/// take the defaults: absent keys keep their defaults, unknown keys are
/// refused. Results (suite.json, summary.json) are read the other way round:
/// every figure must be there, and keys a newer writer added are passed over.
struct JsonReadRules {
  /// Every key a Serialize visits must be present, but those marked
  /// MayBeAbsent and those read through Present or Inline.
  bool require_every_key = false;
  /// Keys nobody visits are passed over instead of refused.
  bool allow_unknown_keys = false;
};

/// The reading archive over one JSON object.
class JsonReader {
 public:
  /// @param object the object (null reads as empty).
  /// @param path its key path for messages ("" for a top-level body).
  /// @throws std::invalid_argument when `object` is neither an object nor null.
  JsonReader(const nlohmann::json& object, std::string path, JsonReadRules rules = {})
      : object_(object), path_(std::move(path)), rules_(rules) {
    if (!object_.is_object() && !object_.is_null()) throw std::invalid_argument(Where("expected an object"));
  }

  template <typename T, typename... Check>
  void Visit(const char* key, T* value, const Check&...) {
    known_.insert(key);
    const nlohmann::json* node = Find(key);
    if (node != nullptr) {
      Read(*node, KeyPath(key), value);
    } else if (rules_.require_every_key && !(std::is_same_v<Check, MayBeAbsent> || ...)) {
      throw std::invalid_argument(KeyPath(key) + ": missing");
    }
  }
  /// A key written only when it applies: absent leaves `value` unset.
  template <typename T>
  void Present(const char* key, std::optional<T>* value) {
    known_.insert(key);
    const nlohmann::json* node = Find(key);
    value->reset();
    if (node == nullptr) return;
    T read{};
    Read(*node, KeyPath(key), &read);
    *value = std::move(read);
  }
  /// A part whose fields sit beside the others, written only when it
  /// applies; `marker`, one of its keys, says whether it is there (then
  /// its keys follow the rules; otherwise `part` is unset).
  template <typename T>
  void Inline(const char* marker, std::optional<T>* part) {
    const bool present = Find(marker) != nullptr;
    const bool required = rules_.require_every_key;
    rules_.require_every_key = required && present;
    T read{};
    read.Serialize(this);
    rules_.require_every_key = required;
    if (present) {
      *part = std::move(read);
    } else {
      part->reset();
    }
  }
  template <typename T>
  void Section(const char* key, T* section) {
    Group(key, [section](JsonReader* child) { section->Serialize(child); });
  }
  template <typename Fields>
  void Group(const char* key, Fields&& fields) {
    known_.insert(key);
    const nlohmann::json* node = Find(key);
    if (node == nullptr && rules_.require_every_key) throw std::invalid_argument(KeyPath(key) + ": missing");
    static const nlohmann::json kAbsent;  // null: read as empty
    JsonReader child(node != nullptr ? *node : kAbsent, KeyPath(key), rules_);
    fields(&child);
    child.Finish();
  }
  void Allow(const char* key) { known_.insert(key); }

  /// @throws std::invalid_argument naming the keys nobody visited (unless
  /// the rules allow them).
  void Finish() const {
    if (!object_.is_object() || rules_.allow_unknown_keys) return;
    std::string unknown;
    for (const auto& item : object_.items()) {
      if (known_.count(item.key()) == 0) unknown += (unknown.empty() ? "" : ", ") + KeyPath(item.key());
    }
    if (unknown.empty()) return;
    std::string allowed;
    for (const std::string& key : known_) allowed += (allowed.empty() ? "" : ", ") + key;
    throw std::invalid_argument("unknown key " + unknown + " (allowed" + (path_.empty() ? "" : " in " + path_) +
                                ": " + allowed + ")");
  }

 private:
  template <typename T, typename = void>
  struct HasSerialize : std::false_type {};
  template <typename T>
  struct HasSerialize<T, std::void_t<decltype(std::declval<T&>().Serialize(std::declval<JsonReader*>()))>>
      : std::true_type {};

  const nlohmann::json* Find(const char* key) const {
    if (!object_.is_object()) return nullptr;
    const auto found = object_.find(key);
    return found == object_.end() ? nullptr : &*found;
  }
  std::string KeyPath(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }
  std::string Where(const std::string& what) const { return path_.empty() ? what : path_ + ": " + what; }

  [[noreturn]] static void Fail(const std::string& path, const std::string& expected, const nlohmann::json& node) {
    throw std::invalid_argument(path + ": expected " + expected + ", got " + node.dump(-1, ' ', true));
  }
  static double Number(const nlohmann::json& node, const std::string& path) {
    if (!node.is_number()) Fail(path, "a number", node);
    const double value = node.get<double>();
    if (!std::isfinite(value)) Fail(path, "a finite number", node);
    return value;
  }
  template <typename I>
  static I Integer(const nlohmann::json& node, const std::string& path) {
    const char* expected = std::is_unsigned_v<I> ? "a non-negative integer" : "an integer";
    if (node.is_number_unsigned()) {
      const auto v = node.get<std::uint64_t>();
      if (v > static_cast<std::uint64_t>(std::numeric_limits<I>::max())) Fail(path, expected, node);
      return static_cast<I>(v);
    }
    if (node.is_number_integer()) {
      const auto v = node.get<std::int64_t>();
      if (std::is_unsigned_v<I> && v < 0) Fail(path, expected, node);
      if (v < static_cast<std::int64_t>(std::numeric_limits<I>::min()) ||
          (!std::is_unsigned_v<I> && v > static_cast<std::int64_t>(std::numeric_limits<I>::max()))) {
        Fail(path, expected, node);
      }
      return static_cast<I>(v);
    }
    Fail(path, expected, node);
  }
  void Read(const nlohmann::json& node, const std::string& path, double* value) const { *value = Number(node, path); }
  void Read(const nlohmann::json& node, const std::string& path, bool* value) const {
    if (!node.is_boolean()) Fail(path, "true or false", node);
    *value = node.get<bool>();
  }
  void Read(const nlohmann::json& node, const std::string& path, std::string* value) const {
    if (!node.is_string()) Fail(path, "a string", node);
    *value = node.get<std::string>();
  }
  void Read(const nlohmann::json& node, const std::string& path, Eigen::Vector3d* value) const {
    if (!node.is_array() || node.size() != 3) Fail(path, "a list of 3 numbers", node);
    for (int i = 0; i < 3; ++i) (*value)(i) = Number(node[static_cast<std::size_t>(i)], Item(path, i));
  }
  template <typename T>
  void Read(const nlohmann::json& node, const std::string& path, std::vector<T>* value) const {
    if (!node.is_array()) Fail(path, "a list", node);
    std::vector<T> read(node.size());
    for (std::size_t i = 0; i < node.size(); ++i) {
      T item{};
      Read(node[i], Item(path, i), &item);
      read[i] = std::move(item);
    }
    *value = std::move(read);
  }
  // An object whose keys are names (results by controller).
  template <typename T>
  void Read(const nlohmann::json& node, const std::string& path, std::map<std::string, T>* value) const {
    if (!node.is_object()) Fail(path, "an object", node);
    std::map<std::string, T> read;
    for (const auto& item : node.items()) Read(item.value(), path + "." + item.key(), &read[item.key()]);
    *value = std::move(read);
  }
  // An optional field: null (as JsonWriter writes an unset one) leaves it unset.
  template <typename T>
  void Read(const nlohmann::json& node, const std::string& path, std::optional<T>* value) const {
    if (node.is_null()) {
      value->reset();
      return;
    }
    T read{};
    Read(node, path, &read);
    *value = std::move(read);
  }
  template <typename T>
  void Read(const nlohmann::json& node, const std::string& path, T* value) const {
    if constexpr (HasSerialize<T>::value) {
      if (!node.is_object()) Fail(path, "an object", node);
      JsonReader child(node, path, rules_);
      value->Serialize(&child);
      child.Finish();
    } else if constexpr (std::is_enum_v<T>) {
      if (!node.is_string()) Fail(path, Alternatives<T>(), node);
      const std::optional<T> parsed = ValueOf<T>(node.get<std::string>());
      if (!parsed) Fail(path, Alternatives<T>(), node);
      *value = *parsed;
    } else {
      static_assert(std::is_integral_v<T>, "JsonReader: a field type it cannot read");
      *value = Integer<T>(node, path);
    }
  }
  static std::string Item(const std::string& path, std::size_t i) { return path + "[" + std::to_string(i) + "]"; }

  const nlohmann::json& object_;
  std::string path_;
  JsonReadRules rules_;
  std::set<std::string> known_;
};

/// Reads `config` from the JSON object `object` through its Serialize, by
/// `rules` (by default: unknown keys refused, absent ones at their
/// defaults); `path` names its keys in messages. No validation.
template <typename Config>
void ReadFields(const nlohmann::json& object, const std::string& path, Config* config, JsonReadRules rules = {}) {
  JsonReader reader(object, path, rules);
  config->Serialize(&reader);
  reader.Finish();
}

/// The writing archive: every field into a JSON object, in declaration
/// order where the JSON type keeps order (an unset optional as null, an
/// enum by its word, a Eigen::Vector3d as a list of 3).
template <typename Json = nlohmann::json>
class JsonWriter {
 public:
  explicit JsonWriter(Json* object) : object_(object) {}

  template <typename T, typename... Check>
  void Visit(const char* key, T* value, const Check&...) {
    (*object_)[key] = ToJson(*value);
  }
  template <typename T>
  void Section(const char* key, T* section) {
    Group(key, [section](JsonWriter* child) { section->Serialize(child); });
  }
  template <typename Fields>
  void Group(const char* key, Fields&& fields) {
    Json child = Json::object();
    JsonWriter writer(&child);
    fields(&writer);
    (*object_)[key] = std::move(child);
  }
  /// Written only when set.
  template <typename T>
  void Present(const char* key, std::optional<T>* value) {
    if (*value) (*object_)[key] = ToJson(**value);
  }
  /// The part's fields beside the others, when set.
  template <typename T>
  void Inline(const char*, std::optional<T>* part) {
    if (*part) (*part)->Serialize(this);
  }
  void Allow(const char*) {}

 private:
  // A struct with its own Serialize: a nested object.
  template <typename T, typename = void>
  struct HasSerialize : std::false_type {};
  template <typename T>
  struct HasSerialize<T, std::void_t<decltype(std::declval<T&>().Serialize(std::declval<JsonWriter*>()))>>
      : std::true_type {};

  template <typename T>
  static Json ToJson(const T& value) {
    if constexpr (HasSerialize<T>::value) {
      Json object = Json::object();
      JsonWriter writer(&object);
      const_cast<T&>(value).Serialize(&writer);
      return object;
    } else if constexpr (std::is_enum_v<T>) {
      return NameOf(value);
    } else if constexpr (std::is_same_v<T, Eigen::Vector3d>) {
      return Json::array({value(0), value(1), value(2)});
    } else {
      return value;
    }
  }
  template <typename T>
  static Json ToJson(const std::optional<T>& value) {
    return value ? ToJson(*value) : Json(nullptr);
  }
  template <typename T>
  static Json ToJson(const std::vector<T>& values) {
    Json list = Json::array();
    for (const T& v : values) list.push_back(ToJson(v));
    return list;
  }
  template <typename T>
  static Json ToJson(const std::map<std::string, T>& values) {
    Json object = Json::object();
    for (const auto& [key, v] : values) object[key] = ToJson(v);
    return object;
  }

  Json* object_;
};

/// `config`'s fields as a JSON object.
template <typename Json = nlohmann::json, typename Config>
Json ToJsonObject(const Config& config) {
  Json object = Json::object();
  JsonWriter<Json> writer(&object);
  const_cast<Config&>(config).Serialize(&writer);
  return object;
}

}  // namespace armtwin::util
