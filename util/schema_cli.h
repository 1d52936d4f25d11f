#pragma once

/// @file
/// The command-line archive of a config struct's Serialize (util/schema.h):
/// an executable chooses which keys it offers as flags, under what name and
/// with what help; the type, the range checked at parse time and the
/// default shown come from the schema. A flag given overrides its key, one
/// not given leaves the config (its defaults, or a file's values) alone:
///
///   util::ConfigFlags<sim::TwinConfig> flags(&app, {
///       {"realtime.priority", "--realtime-priority", "SCHED_FIFO priority 1-99"},
///       {"realtime.lock_memory", "--lock-memory", "lock the process's memory"}});
///   CLI11_PARSE(app, argc, argv);
///   sim::TwinConfig config = LoadTwinConfig(path);
///   flags.ApplyTo(&config);
///
/// Header-only: CLI11 is needed only by the executables that include it.

#include <any>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

#include "util/schema.h"

namespace armtwin::util {

/// One key of a config offered as a flag.
struct FlagSpec {
  /// The key's dotted path in the struct's Serialize ("realtime.cpu").
  std::string key;
  /// The flag ("--cpu").
  std::string flag;
  /// Its help line (the key's path is appended).
  std::string help;
};

/// The flags of some of Config's keys, registered on a CLI11 app.
template <typename Config>
class ConfigFlags {
 public:
  /// Adds one option per spec to `app`, typed and checked as Config's
  /// Serialize declares the key, showing the default-constructed value.
  /// @throws std::logic_error for a spec whose key Config does not declare.
  ConfigFlags(CLI::App* app, std::vector<FlagSpec> specs) : specs_(std::move(specs)) {
    Config defaults;
    ForEachField(&defaults, [&](const std::string& path, auto* value, const auto&... checks) {
      const FlagSpec* spec = Find(path);
      if (spec == nullptr) return;
      using T = std::remove_pointer_t<decltype(value)>;
      if constexpr (std::is_arithmetic_v<T> || std::is_same_v<T, std::string>) {
        Register(app, *spec, *value, checks...);
      } else {
        throw std::logic_error(spec->flag + ": key '" + path + "' is not a number, a flag or a string");
      }
    });
    for (const FlagSpec& spec : specs_) {
      if (values_.count(spec.key) == 0) throw std::logic_error("no key '" + spec.key + "' for " + spec.flag);
    }
  }

  /// Sets every key whose flag was given to the flag's value.
  void ApplyTo(Config* config) const {
    ForEachField(config, [&](const std::string& path, auto* value, const auto&...) {
      using T = std::remove_pointer_t<decltype(value)>;
      const auto found = values_.find(path);
      if (found == values_.end()) return;
      if constexpr (std::is_arithmetic_v<T> || std::is_same_v<T, std::string>) {
        const auto& given = *std::any_cast<std::shared_ptr<std::optional<T>>>(found->second);
        if (given) *value = *given;
      }
    });
  }

  /// A copy of `config` with the given flags applied.
  Config Applied(Config config) const {
    ApplyTo(&config);
    return config;
  }

 private:
  const FlagSpec* Find(const std::string& path) const {
    for (const FlagSpec& spec : specs_) {
      if (spec.key == path) return &spec;
    }
    return nullptr;
  }

  template <typename T, typename... Check>
  void Register(CLI::App* app, const FlagSpec& spec, const T& default_value, const Check&... checks) {
    auto given = std::make_shared<std::optional<T>>();
    values_[spec.key] = given;
    const std::string help = spec.help + " (" + spec.key + ")";
    if constexpr (std::is_same_v<T, bool>) {
      app->add_flag_function(
          spec.flag, [given](std::int64_t count) { *given = count > 0; }, help);
    } else {
      CLI::Option* option = app->add_option(spec.flag, *given, help);
      option->default_str(ShowValue(default_value));
      (AddCheck<T>(option, checks), ...);
    }
  }

  // A number's Range, checked as the flag is parsed: "--cpu: must be >= -1,
  // got -2" rather than a later message naming the key.
  template <typename T, typename Check>
  static void AddCheck(CLI::Option* option, const Check& check) {
    if constexpr (std::is_same_v<Check, Range> && std::is_arithmetic_v<T>) {
      option->check(CLI::Validator(
          [check](std::string& text) -> std::string {
            T parsed{};
            if (!CLI::detail::lexical_cast(text, parsed)) return "";  // CLI11 names the type error
            if (check.Contains(static_cast<double>(parsed))) return "";
            return "must be " + check.Text() + ", got " + text;
          },
          check.Text()));
    }
  }

  std::vector<FlagSpec> specs_;
  // key -> shared_ptr<optional<T>> of the key's type.
  std::map<std::string, std::any> values_;
};

}  // namespace armtwin::util
