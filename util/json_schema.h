#pragma once

/// @file
/// A JSON Schema (draft 2020-12) of the document a struct's Serialize
/// writes through JsonWriter (util/schema_json.h): every key with its type,
/// the keys always written as "required", nested structs, lists and maps as
/// their own schemas. The result files' schemas in docs/schema/ come from
/// here, so a key is named once: in the struct's Serialize.

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "util/schema.h"

namespace armtwin::util {

/// The archive that describes instead of writing: one object schema.
class JsonSchemaWriter {
 public:
  using Json = nlohmann::ordered_json;

  /// @param schema an object schema ({"type": "object", ...}) to fill.
  explicit JsonSchemaWriter(Json* schema) : schema_(schema) {
    (*schema_)["type"] = "object";
    (*schema_)["properties"] = Json::object();
    (*schema_)["required"] = Json::array();
  }

  template <typename T, typename... Check>
  void Visit(const char* key, T*, const Check&...) {
    constexpr bool may_be_absent = (std::is_same_v<Check, MayBeAbsent> || ...);
    Add(key, SchemaOf<T>(), !may_be_absent && !optional_part_);
  }
  template <typename T>
  void Present(const char* key, std::optional<T>*) {
    Add(key, SchemaOf<T>(), false);
  }
  template <typename T>
  void Inline(const char*, std::optional<T>*) {
    const bool outer = optional_part_;
    optional_part_ = true;
    T part{};
    part.Serialize(this);
    optional_part_ = outer;
  }
  template <typename T>
  void Section(const char* key, T* section) {
    Group(key, [section](JsonSchemaWriter* child) { section->Serialize(child); });
  }
  template <typename Fields>
  void Group(const char* key, Fields&& fields) {
    Json child = Json::object();
    JsonSchemaWriter writer(&child);
    fields(&writer);
    Add(key, std::move(child), !optional_part_);
  }
  void Allow(const char* key) { Add(key, Json::object(), false); }

  /// The schema of a value of type T.
  template <typename T>
  static Json SchemaOf() {
    if constexpr (IsOptional<T>::value) {
      return Json{{"anyOf", Json::array({SchemaOf<typename T::value_type>(), Json{{"type", "null"}}})}};
    } else if constexpr (IsVector<T>::value) {
      return Json{{"type", "array"}, {"items", SchemaOf<typename T::value_type>()}};
    } else if constexpr (IsMap<T>::value) {
      return Json{{"type", "object"}, {"additionalProperties", SchemaOf<typename T::mapped_type>()}};
    } else if constexpr (HasSerialize<T>::value) {
      Json object = Json::object();
      JsonSchemaWriter writer(&object);
      T value{};
      value.Serialize(&writer);
      return object;
    } else if constexpr (std::is_same_v<T, Eigen::Vector3d>) {
      return Json{{"type", "array"}, {"items", {{"type", "number"}}}, {"minItems", 3}, {"maxItems", 3}};
    } else if constexpr (std::is_enum_v<T>) {
      Json names = Json::array();
      for (const auto& n : Names(T{})) names.push_back(n.name);
      return Json{{"enum", names}};
    } else if constexpr (std::is_same_v<T, bool>) {
      return Json{{"type", "boolean"}};
    } else if constexpr (std::is_integral_v<T>) {
      return std::is_unsigned_v<T> ? Json{{"type", "integer"}, {"minimum", 0}} : Json{{"type", "integer"}};
    } else if constexpr (std::is_floating_point_v<T>) {
      return Json{{"type", "number"}};
    } else {
      static_assert(std::is_same_v<T, std::string>, "JsonSchemaWriter: a field type it cannot describe");
      return Json{{"type", "string"}};
    }
  }

 private:
  template <typename T>
  struct IsOptional : std::false_type {};
  template <typename T>
  struct IsOptional<std::optional<T>> : std::true_type {};
  template <typename T>
  struct IsVector : std::false_type {};
  template <typename T>
  struct IsVector<std::vector<T>> : std::true_type {};
  template <typename T>
  struct IsMap : std::false_type {};
  template <typename T>
  struct IsMap<std::map<std::string, T>> : std::true_type {};
  template <typename T, typename = void>
  struct HasSerialize : std::false_type {};
  template <typename T>
  struct HasSerialize<T, std::void_t<decltype(std::declval<T&>().Serialize(std::declval<JsonSchemaWriter*>()))>>
      : std::true_type {};

  void Add(const char* key, Json schema, bool required) {
    (*schema_)["properties"][key] = std::move(schema);
    if (required) (*schema_)["required"].push_back(key);
  }

  Json* schema_;
  bool optional_part_ = false;
};

/// The schema of `Document`'s JSON, titled `title`, with `description`.
template <typename Document>
nlohmann::ordered_json JsonSchemaOf(const std::string& title, const std::string& description) {
  nlohmann::ordered_json schema = {{"$schema", "https://json-schema.org/draft/2020-12/schema"},
                                   {"title", title},
                                   {"description", description}};
  JsonSchemaWriter writer(&schema);
  Document document{};
  document.Serialize(&writer);
  return schema;
}

}  // namespace armtwin::util
