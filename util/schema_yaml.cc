#include "util/schema_yaml.h"

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace armtwin::util {
namespace {

// yaml-cpp's own messages say "bad conversion"; ours say which key.
template <typename T>
T Convert(const YAML::Node& node, const std::string& key_path, const char* type_name) {
  try {
    return node.as<T>();
  } catch (const YAML::Exception&) {
    std::ostringstream msg;
    msg << key_path << ": expected " << type_name;
    if (node.IsScalar()) msg << ", got '" << node.Scalar() << "'";
    throw std::invalid_argument(msg.str());
  }
}

double ConvertFinite(const YAML::Node& node, const std::string& key_path) {
  const double value = Convert<double>(node, key_path, "a number");
  if (!std::isfinite(value)) {
    throw std::invalid_argument(key_path + ": must be finite, got '" + node.Scalar() + "'");
  }
  return value;
}

}  // namespace

YamlSection::YamlSection(const YAML::Node& node, std::string path)
    : node_(node), path_(std::move(path)) {
  if (node_ && !node_.IsNull() && !node_.IsMap()) {
    throw std::invalid_argument((path_.empty() ? "" : path_ + ": ") + "expected a mapping of keys to values");
  }
}

void YamlSection::Read(const std::string& key, double* value) {
  known_.insert(key);
  if (!node_ || !node_[key]) return;
  *value = ConvertFinite(node_[key], KeyPath(key));
}

void YamlSection::Read(const std::string& key, Eigen::Vector3d* value) {
  known_.insert(key);
  if (!node_ || !node_[key]) return;
  const YAML::Node list = node_[key];
  if (!list.IsSequence() || list.size() != 3) {
    throw std::invalid_argument(KeyPath(key) + ": expected a list of 3 numbers");
  }
  for (int i = 0; i < 3; ++i) {
    (*value)(i) = ConvertFinite(list[i], KeyPath(key) + "[" + std::to_string(i) + "]");
  }
}

void YamlSection::Read(const std::string& key, int* value) {
  known_.insert(key);
  if (!node_ || !node_[key]) return;
  *value = Convert<int>(node_[key], KeyPath(key), "an integer");
}

void YamlSection::Read(const std::string& key, std::int64_t* value) {
  known_.insert(key);
  if (!node_ || !node_[key]) return;
  *value = Convert<std::int64_t>(node_[key], KeyPath(key), "an integer");
}

void YamlSection::Read(const std::string& key, std::uint64_t* value) {
  known_.insert(key);
  if (!node_ || !node_[key]) return;
  *value = Convert<std::uint64_t>(node_[key], KeyPath(key), "a non-negative integer");
}

YAML::Node YamlSection::Child(const std::string& key) {
  known_.insert(key);
  if (!node_ || !node_.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
  const YAML::Node& node = node_;
  return node[key];
}

void YamlSection::Read(const std::string& key, bool* value) {
  known_.insert(key);
  if (!node_ || !node_[key]) return;
  *value = Convert<bool>(node_[key], KeyPath(key), "true or false");
}

void YamlSection::Read(const std::string& key, std::string* value) {
  known_.insert(key);
  if (!node_ || !node_[key]) return;
  *value = Convert<std::string>(node_[key], KeyPath(key), "a string");
}

namespace {

// Reads node[key] as a list of T ("a list of WHAT"), each item named path[i].
template <typename T>
void ReadList(const YAML::Node& node, const std::string& key, const std::string& path, const char* what,
              const char* item, std::vector<T>* value) {
  if (!node || !node[key]) return;
  const YAML::Node list = node[key];
  if (!list.IsSequence()) throw std::invalid_argument(path + ": expected a list of " + what);
  value->clear();
  for (std::size_t i = 0; i < list.size(); ++i) {
    value->push_back(Convert<T>(list[i], path + "[" + std::to_string(i) + "]", item));
  }
}

}  // namespace

void YamlSection::Read(const std::string& key, std::vector<int>* value) {
  known_.insert(key);
  ReadList(node_, key, KeyPath(key), "integers", "an integer", value);
}

void YamlSection::Read(const std::string& key, std::vector<double>* value) {
  known_.insert(key);
  if (!node_ || !node_[key]) return;
  const YAML::Node list = node_[key];
  if (!list.IsSequence()) throw std::invalid_argument(KeyPath(key) + ": expected a list of numbers");
  value->clear();
  for (std::size_t i = 0; i < list.size(); ++i) {
    value->push_back(ConvertFinite(list[i], KeyPath(key) + "[" + std::to_string(i) + "]"));
  }
}

void YamlSection::Read(const std::string& key, std::vector<std::string>* value) {
  known_.insert(key);
  ReadList(node_, key, KeyPath(key), "strings", "a string", value);
}

void YamlSection::RejectUnknownKeys() const {
  if (!node_ || !node_.IsMap()) return;
  std::string unknown;
  for (const auto& entry : node_) {
    // A complex key ("? [a, b]: ...") or a null one has no name to check.
    if (!entry.first.IsScalar()) {
      throw std::invalid_argument((path_.empty() ? "" : path_ + ": ") +
                                  "a key must be a name, not a list, a mapping or null");
    }
    const std::string key = entry.first.as<std::string>();
    if (known_.count(key) == 0) unknown += (unknown.empty() ? "" : ", ") + KeyPath(key);
  }
  if (unknown.empty()) return;
  std::string allowed;
  for (const auto& key : known_) allowed += (allowed.empty() ? "" : ", ") + key;
  throw std::invalid_argument("unknown key " + unknown + " (allowed" + (path_.empty() ? "" : " in " + path_) + ": " +
                              allowed + ")");
}

YAML::Node ParseYamlDocument(const std::string& text, const std::string& origin) {
  try {
    return YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw std::invalid_argument(origin + ": YAML syntax error at line " +
                                std::to_string(e.mark.line + 1) + ", column " +
                                std::to_string(e.mark.column + 1) + ": " + e.msg);
  }
}

}  // namespace armtwin::util
