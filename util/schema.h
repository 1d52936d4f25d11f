#pragma once

/// @file
/// Config fields declared once. A config struct lists its fields, each with
/// its key, its unit and its check, in one member template:
///
///   template <typename Archive>
///   void Serialize(Archive* a) {
///     a->Visit("gamma", &gamma, Range::ClosedOpen(0.0, 1.0));
///     a->Visit("threshold", &threshold, Range::Above(0.0, "m"));
///     a->Visit("noise", &noise);          // an enum: its Names() say the words
///     a->Section("reward", &reward);      // a nested struct with its own Serialize
///   }
///
/// (the defaults are the members' initialisers), and every use follows from
/// that list: reading YAML (util::YamlReader in util/schema_yaml.h: absent keys
/// keep the defaults, unknown keys are rejected) and validation
/// (ValidateFields below, with the one helper Require). Checks that tie two
/// fields together beyond a range stay in the struct's Validate, through
/// Require too.
///
/// An enum that a config names in words gives its words by a function
/// `Names(E)` found by argument-dependent lookup, returning an array of
/// EnumName<E>; NameOf and ValueOf convert at the file boundary.

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <typeindex>
#include <vector>

#include <Eigen/Core>

namespace armtwin::util {

/// One word of an enum's names.
template <typename E>
struct EnumName {
  E value;
  const char* name;
};

/// The word for `value`, "?" for a value outside the enum's names.
template <typename E>
const char* NameOf(E value) {
  for (const EnumName<E>& n : Names(E{})) {
    if (n.value == value) return n.name;
  }
  return "?";
}

/// The value named `name`, if there is one.
template <typename E>
std::optional<E> ValueOf(const std::string& name) {
  for (const EnumName<E>& n : Names(E{})) {
    if (name == n.name) return n.value;
  }
  return std::nullopt;
}

/// The words of E for messages: "ou or gaussian", "a, b or c".
template <typename E>
std::string Alternatives() {
  const auto names = Names(E{});
  std::string text;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (i > 0) text += i + 1 == names.size() ? " or " : ", ";
    text += names[i].name;
  }
  return text;
}

/// A number as messages show it (ostream's default: 0.01, 1e-06, 300).
template <typename T>
std::string ShowValue(const T& value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

/// The one form of every config error: "KEY: must be RULE, got VALUE".
/// @throws std::invalid_argument unless `ok`.
inline void Require(bool ok, const std::string& key, const std::string& rule, const std::string& value) {
  if (!ok) throw std::invalid_argument(key + ": must be " + rule + ", got " + value);
}
inline void Require(bool ok, const std::string& key, const std::string& rule, double value) {
  if (!ok) Require(false, key, rule, ShowValue(value));
}

/// The interval a number must lie in (finite, always), with its unit; its
/// text ("> 0 m", "in [0, 1)") is the rule messages name.
class Range {
 public:
  /// Any finite number.
  static Range Finite(const char* unit = "") { return Range(-kInf, true, kInf, true, unit); }
  /// > lo.
  static Range Above(double lo, const char* unit = "") { return Range(lo, true, kInf, true, unit); }
  /// >= lo.
  static Range AtLeast(double lo, const char* unit = "") { return Range(lo, false, kInf, true, unit); }
  /// [lo, hi).
  static Range ClosedOpen(double lo, double hi, const char* unit = "") { return Range(lo, false, hi, true, unit); }
  /// (lo, hi].
  static Range OpenClosed(double lo, double hi, const char* unit = "") { return Range(lo, true, hi, false, unit); }
  /// (lo, hi).
  static Range Open(double lo, double hi, const char* unit = "") { return Range(lo, true, hi, true, unit); }
  /// [lo, hi].
  static Range Closed(double lo, double hi, const char* unit = "") { return Range(lo, false, hi, false, unit); }

  /// The same interval described by `rule` (a bound that is another field:
  /// ">= batch_size").
  Range Says(std::string rule) const {
    Range r = *this;
    r.rule_ = std::move(rule);
    return r;
  }

  bool Contains(double x) const {
    return std::isfinite(x) && (lo_open_ ? x > lo_ : x >= lo_) && (hi_open_ ? x < hi_ : x <= hi_);
  }

  /// "> 0 m", ">= 0", "in (0, 1]", "finite"; the unit after it.
  std::string Text() const {
    std::string text = rule_;
    if (text.empty()) {
      const bool low = lo_ > -kInf, high = hi_ < kInf;
      if (low && high) {
        text = std::string("in ") + (lo_open_ ? "(" : "[") + ShowValue(lo_) + ", " + ShowValue(hi_) +
               (hi_open_ ? ")" : "]");
      } else if (low) {
        text = (lo_open_ ? "> " : ">= ") + ShowValue(lo_);
      } else if (high) {
        text = (hi_open_ ? "< " : "<= ") + ShowValue(hi_);
      } else {
        text = "finite";
      }
    }
    return unit_[0] == '\0' ? text : text + " " + unit_;
  }

 private:
  static constexpr double kInf = std::numeric_limits<double>::infinity();
  Range(double lo, bool lo_open, double hi, bool hi_open, const char* unit)
      : lo_(lo), hi_(hi), lo_open_(lo_open), hi_open_(hi_open), unit_(unit) {}
  double lo_, hi_;
  bool lo_open_, hi_open_;
  const char* unit_;
  std::string rule_;
};

/// A check that is no interval: a predicate and the words for it.
template <typename T>
struct Rule {
  const char* text;
  bool (*ok)(const T&);
};

/// A field's mark that files written before it was added lack it: a reader
/// that requires every key (JsonReadRules) reads it as its default when
/// absent. No other archive looks at it.
struct MayBeAbsent {};

/// The validating archive: runs every field's check, naming "prefix.key".
class FieldValidator {
 public:
  explicit FieldValidator(std::string prefix) : prefix_(std::move(prefix)) {}

  void Visit(const char* key, const double* value, const Range& range) const {
    Require(range.Contains(*value), Key(key), range.Text(), *value);
  }
  void Visit(const char* key, const int* value, const Range& range) const {
    Require(range.Contains(*value), Key(key), range.Text(), *value);
  }
  void Visit(const char* key, const Eigen::Vector3d* value, const Range& range) const {
    for (int i = 0; i < 3; ++i) {
      Require(range.Contains((*value)(i)), Key(key) + "[" + std::to_string(i) + "]", range.Text(), (*value)(i));
    }
  }
  /// An optional field: checked when set.
  template <typename T, typename... Check>
  void Visit(const char* key, const std::optional<T>* value, const Check&... checks) const {
    if (value->has_value()) Visit(key, &**value, checks...);
  }
  template <typename T>
  void Visit(const char* key, const T* value, const Rule<T>& rule) const {
    Require(rule.ok(*value), Key(key), rule.text, Show(*value));
  }
  template <typename T>
  void Visit(const char*, const T*, const MayBeAbsent&) const {}
  /// Fields without a check (flags, seeds), and enums: a value outside the
  /// enum's names (a cast) is an error.
  template <typename T>
  void Visit(const char* key, const T* value) const {
    if constexpr (std::is_enum_v<T>) {
      Require(ValueOf<T>(NameOf(*value)) == *value, Key(key), Alternatives<T>(),
              ShowValue(static_cast<long long>(*value)));
    }
  }
  /// A nested struct, checked under "prefix.key".
  template <typename T>
  void Section(const char* key, T* section) const {
    FieldValidator child(Key(key));
    section->Serialize(&child);
  }
  /// Fields of this struct that the file keeps under "key:".
  template <typename Fields>
  void Group(const char* key, Fields&& fields) const {
    FieldValidator child(Key(key));
    fields(&child);
  }
  /// A key another reader owns.
  void Allow(const char*) const {}

 private:
  std::string Key(const char* key) const { return prefix_.empty() ? key : prefix_ + "." + key; }
  static std::string Show(const std::string& s) { return "'" + s + "'"; }
  static std::string Show(const std::vector<std::string>& v) {
    std::string text = "[";
    for (std::size_t i = 0; i < v.size(); ++i) text += (i > 0 ? ", " : "") + v[i];
    return text + "]";
  }
  static std::string Show(const std::vector<int>& v) {
    std::string text = "[";
    for (std::size_t i = 0; i < v.size(); ++i) text += (i > 0 ? ", " : "") + std::to_string(v[i]);
    return text + "]";
  }
  std::string prefix_;
};

/// Runs the checks `config.Serialize` declares, keys under `prefix` ("" for
/// a top-level document). @throws std::invalid_argument naming the key.
template <typename Config>
void ValidateFields(const Config& config, const std::string& prefix) {
  FieldValidator validator(prefix);
  // Serialize is written for readers too, hence not const; the validator
  // only reads through the pointers it is handed.
  const_cast<Config&>(config).Serialize(&validator);
}

/// The archive every generic use builds on: each field of a Serialize,
/// nested sections and groups flattened, handed to `visit(path, value,
/// checks...)` in declaration order with its dotted key path ("realtime.cpu").
template <typename Visitor>
class FieldWalker {
 public:
  FieldWalker(Visitor* visit, std::string prefix) : visit_(visit), prefix_(std::move(prefix)) {}

  template <typename T, typename... Check>
  void Visit(const char* key, T* value, const Check&... checks) {
    (*visit_)(Key(key), value, checks...);
  }
  template <typename T>
  void Section(const char* key, T* section) {
    FieldWalker child(visit_, Key(key));
    section->Serialize(&child);
  }
  template <typename Fields>
  void Group(const char* key, Fields&& fields) {
    FieldWalker child(visit_, Key(key));
    fields(&child);
  }
  void Allow(const char*) {}

 private:
  std::string Key(const char* key) const { return prefix_.empty() ? key : prefix_ + "." + key; }
  Visitor* visit_;
  std::string prefix_;
};

/// Calls `visit(path, value, checks...)` for every field `config.Serialize`
/// declares (FieldWalker).
template <typename Config, typename Visitor>
void ForEachField(Config* config, Visitor visit) {
  FieldWalker<Visitor> walker(&visit, "");
  config->Serialize(&walker);
}

/// The key paths of the fields in which `a` and `b` differ, in declaration
/// order (empty: equal in every field `Serialize` declares; numbers compare
/// with ==, so a NaN differs from itself).
template <typename Config>
std::vector<std::string> DifferingFields(const Config& a, const Config& b) {
  // Serialize is not const (readers use it); these walks only read.
  struct Field {
    const void* value;
    std::type_index type;
  };
  std::vector<Field> fields_of_b;
  ForEachField(&const_cast<Config&>(b), [&](const std::string&, auto* value, const auto&...) {
    fields_of_b.push_back({value, typeid(*value)});
  });
  std::vector<std::string> differing;
  std::size_t k = 0;
  ForEachField(&const_cast<Config&>(a), [&](const std::string& path, auto* value, const auto&...) {
    using T = std::remove_pointer_t<decltype(value)>;
    const Field& other = fields_of_b.at(k++);
    if (other.type != std::type_index(typeid(T))) throw std::logic_error(path + ": Serialize visits differ");
    if (!(*value == *static_cast<const T*>(other.value))) differing.push_back(path);
  });
  return differing;
}

/// True when `a` and `b` agree in every field their Serialize declares: a
/// field added to the struct is compared without another edit.
template <typename Config>
bool FieldsEqual(const Config& a, const Config& b) {
  return DifferingFields(a, b).empty();
}

}  // namespace armtwin::util
