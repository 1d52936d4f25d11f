#include "util/schema.h"

#include <gtest/gtest.h>

#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "agent/task/fleet.h"
#include "agent/train/training_config.h"
#include "sim/arm_model.h"
#include "sim/controllers.h"
#include "sim/twin.h"
#include "test_util.h"
#include "util/schema_cli.h"
#include "util/schema_yaml.h"

namespace armtwin::util {
namespace {

enum class Colour { kRed, kBlue };
constexpr std::array<EnumName<Colour>, 2> Names(Colour) { return {{{Colour::kRed, "red"}, {Colour::kBlue, "blue"}}}; }

struct Inner {
  double gain = 0.5;
  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("gain", &gain, Range::Above(0.0, "1/s"));
  }
};

// One field of every kind the schema knows.
struct Everything {
  double period = 0.01;
  int count = 3;
  std::uint64_t seed = 7;
  bool on = false;
  std::string name = "arm";
  Eigen::Vector3d limits{1.0, 2.0, 3.0};
  std::vector<int> widths{64, 64};
  std::vector<std::string> paths;
  Colour colour = Colour::kRed;
  std::optional<Eigen::Vector3d> scale;
  Inner inner;
  double grouped = 1.0;
  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("period", &period, Range::Above(0.0, "s"));
    a->Visit("count", &count, Range::AtLeast(1.0));
    a->Visit("seed", &seed);
    a->Visit("on", &on);
    a->Visit("name", &name, Rule<std::string>{"not empty", [](const std::string& s) { return !s.empty(); }});
    a->Visit("limits", &limits, Range::Above(0.0, "rad"));
    a->Visit("widths", &widths);
    a->Visit("paths", &paths);
    a->Visit("colour", &colour);
    a->Visit("scale", &scale, Range::Above(0.0));
    a->Section("inner", &inner);
    a->Group("group", [this](auto* g) { g->Visit("grouped", &grouped, Range::Finite()); });
  }
};

// Changes one field, whatever its type, so that it differs from before.
struct Perturb {
  template <typename T>
  void operator()(T* value) const {
    if constexpr (std::is_same_v<T, bool>) {
      *value = !*value;
    } else if constexpr (std::is_enum_v<T>) {
      *value = static_cast<T>(static_cast<int>(*value) == 0 ? 1 : 0);
    } else if constexpr (std::is_arithmetic_v<T>) {
      *value = static_cast<T>(*value + 1);
    } else if constexpr (std::is_same_v<T, Eigen::Vector3d>) {
      (*value)(1) += 0.25;
    } else if constexpr (std::is_same_v<T, std::string>) {
      *value += "x";
    } else if constexpr (std::is_same_v<T, std::optional<Eigen::Vector3d>>) {
      *value = value->has_value() ? std::nullopt : std::optional(Eigen::Vector3d(1.5, 1.5, 1.5));
    } else {
      value->emplace_back();
    }
  }
};

// Every field `Serialize` declares, perturbed one at a time, is the one
// field DifferingFields names: a field added to a struct is compared (and
// so rebuilds a twin, or fails a round trip) without another edit.
template <typename Config>
void ExpectEveryFieldCompared(const Config& base) {
  std::vector<std::string> paths;
  ForEachField(&const_cast<Config&>(base), [&](const std::string& path, auto*, const auto&...) {
    paths.push_back(path);
  });
  ASSERT_FALSE(paths.empty());
  EXPECT_TRUE(FieldsEqual(base, base));
  for (std::size_t k = 0; k < paths.size(); ++k) {
    Config changed = base;
    std::size_t i = 0;
    ForEachField(&changed, [&](const std::string&, auto* value, const auto&...) {
      if (i++ == k) Perturb{}(value);
    });
    EXPECT_EQ(DifferingFields(base, changed), std::vector<std::string>{paths[k]});
  }
}

// Written as YAML and read back, equal in every field.
template <typename Config>
void ExpectYamlRoundTrip(const Config& config) {
  YAML::Emitter out;
  out << YAML::BeginMap;
  WriteFields(&out, config);
  out << YAML::EndMap;
  ASSERT_TRUE(out.good()) << out.GetLastError();
  Config read;
  ReadFields(YAML::Load(out.c_str()), "config", &read);
  EXPECT_EQ(DifferingFields(config, read), std::vector<std::string>{}) << out.c_str();
}

TEST(SchemaTest, EveryFieldOfEveryKindIsCompared) { ExpectEveryFieldCompared(Everything{}); }

TEST(SchemaTest, EveryFieldOfTheProjectsConfigsIsCompared) {
  ExpectEveryFieldCompared(sim::ArmModel{});
  ExpectEveryFieldCompared(sim::TwinConfig{});
  ExpectEveryFieldCompared(sim::ControllerGains{});
  ExpectEveryFieldCompared(agent::TrainingConfig{});
  ExpectEveryFieldCompared(agent::FleetMember{});
}

TEST(SchemaTest, YamlWritesWhatItReads) {
  Everything e;
  ExpectYamlRoundTrip(e);
  e.period = 0.1 + 0.2;  // not a short decimal: written to read back exactly
  e.seed = 18446744073709551615u;
  e.on = true;
  e.name = "a: b";
  e.limits = Eigen::Vector3d(1e-9, 2.5, 3.0);
  e.widths = {};
  e.paths = {"x", "y z"};
  e.colour = Colour::kBlue;
  e.scale = Eigen::Vector3d(1.2, 1.1, 1.0);
  e.inner.gain = 7.0;
  e.grouped = -3.0;
  ExpectYamlRoundTrip(e);

  sim::ArmModel arm;
  arm.link_mass = sim::Vector3(0.7, 0.31, 0.2);
  arm.mass_scale = sim::Vector3(1.1, 1.0, 0.9);
  ExpectYamlRoundTrip(arm);
  sim::TwinConfig twin;
  twin.control_period = 0.001;
  twin.ode_step = 0.0005;
  twin.realtime.priority = 80;
  twin.realtime.lock_memory = true;
  ExpectYamlRoundTrip(twin);
  agent::TrainingConfig training;
  training.mode = agent::TrainerMode::kJoint;
  training.action.increment = sim::Vector3(0.0, 0.3, 0.2);
  training.stage1.trajectory_mix = {"circle2d", "random:1..4"};
  training.pair1.hidden = {32, 16};
  ExpectYamlRoundTrip(training);
  agent::FleetMember member;
  member.id = "arm3";
  member.viscous_friction = sim::Vector3(0.02, 0.02, 0.02);
  ExpectYamlRoundTrip(member);
}

TEST(SchemaTest, YamlWithDefaultsWritesOnlyWhatDiffers) {
  Everything e;
  e.count = 9;
  e.scale = Eigen::Vector3d(2, 2, 2);
  e.inner.gain = 0.75;
  const Everything defaults;
  YAML::Emitter out;
  out << YAML::BeginMap;
  WriteFields(&out, e, &defaults);
  out << YAML::EndMap;
  const YAML::Node written = YAML::Load(out.c_str());
  EXPECT_EQ(written["count"].as<int>(), 9);
  EXPECT_TRUE(written["scale"]);
  EXPECT_EQ(written["inner"]["gain"].as<double>(), 0.75);
  EXPECT_FALSE(written["period"]);
  EXPECT_FALSE(written["name"]);
  EXPECT_FALSE(written["group"]["grouped"]);
  Everything read;
  ReadFields(written, "e", &read);
  EXPECT_TRUE(FieldsEqual(e, read));
}

TEST(SchemaTest, ValidationNamesTheKeyAndChecksOptionalsWhenSet) {
  Everything e;
  ValidateFields(e, "e");
  e.scale = Eigen::Vector3d(1, 0, 1);
  EXPECT_EQ(testing::InvalidArgumentMessage([&] { ValidateFields(e, "e"); }), "e.scale[1]: must be > 0, got 0");
  e.scale.reset();
  e.inner.gain = -1;
  EXPECT_EQ(testing::InvalidArgumentMessage([&] { ValidateFields(e, "e"); }), "e.inner.gain: must be > 0 1/s, got -1");
}

// A key that is a list, a mapping or null (YAML's "? " keys) is refused by
// name like any unknown key, not with yaml-cpp's "bad conversion" (found by
// fuzz/yaml_fuzzer.cc).
TEST(SchemaTest, AKeyThatIsNotANameIsRefused) {
  for (const std::string text : {"? [a, b]\n: 1\n", "? {a: 1}\n: 1\n", "? \n: 1\n", "count: 1\n? [x]\n: 2\n"}) {
    Everything e;
    EXPECT_EQ(testing::InvalidArgumentMessage([&] { ReadFields(YAML::Load(text), "e", &e); }),
              "e: a key must be a name, not a list, a mapping or null")
        << text;
  }
  EXPECT_EQ(testing::InvalidArgumentMessage([] { agent::ParseTrainingConfig("? [seed]\n: 1\n"); }),
            "config: a key must be a name, not a list, a mapping or null");
}

// Parses `args` (argv[0] first) with flags for three of Everything's keys,
// over a config whose count a file set to 5.
std::optional<Everything> ParseFlags(std::vector<std::string> args, std::string* error = nullptr) {
  CLI::App app;
  const ConfigFlags<Everything> flags(&app, {{"count", "--count", "how many"},
                                             {"on", "--on", "switch it on"},
                                             {"inner.gain", "--gain", "the gain"}});
  std::vector<const char*> argv;
  for (const std::string& a : args) argv.push_back(a.c_str());
  try {
    app.parse(static_cast<int>(argv.size()), argv.data());
  } catch (const CLI::ParseError& e) {
    if (error != nullptr) *error = e.what();
    return std::nullopt;
  }
  Everything e;
  e.count = 5;  // as a file would have set it
  flags.ApplyTo(&e);
  return e;
}

TEST(SchemaTest, FlagsOverrideOnlyTheKeysGiven) {
  const std::optional<Everything> none = ParseFlags({"x"});
  ASSERT_TRUE(none);
  EXPECT_EQ(none->count, 5);
  EXPECT_FALSE(none->on);
  EXPECT_EQ(none->inner.gain, 0.5);
  const std::optional<Everything> all = ParseFlags({"x", "--count", "12", "--on", "--gain", "2.5"});
  ASSERT_TRUE(all);
  EXPECT_EQ(all->count, 12);
  EXPECT_TRUE(all->on);
  EXPECT_EQ(all->inner.gain, 2.5);
  EXPECT_EQ(all->period, 0.01);  // a key without a flag is left alone
}

TEST(SchemaTest, FlagsCheckTheRangeAsTheyParse) {
  std::string error;
  EXPECT_FALSE(ParseFlags({"x", "--count", "0"}, &error));
  EXPECT_TRUE(testing::Contains(error, "must be >= 1, got 0")) << error;
  EXPECT_FALSE(ParseFlags({"x", "--gain", "-2"}, &error));
  EXPECT_TRUE(testing::Contains(error, "must be > 0 1/s")) << error;
  EXPECT_FALSE(ParseFlags({"x", "--count", "many"}, &error));
  CLI::App app;
  EXPECT_THROW(ConfigFlags<Everything>(&app, {{"nosuch", "--nosuch", ""}}), std::logic_error);
  EXPECT_THROW(ConfigFlags<Everything>(&app, {{"widths", "--widths", ""}}), std::logic_error);
}

TEST(SchemaTest, TheRealtimeFlagsOfTwinService) {
  CLI::App app;
  const ConfigFlags<sim::TwinConfig> flags(&app, {{"realtime.priority", "--realtime-priority", ""},
                                                  {"realtime.lock_memory", "--lock-memory", ""},
                                                  {"realtime.cpu", "--cpu", ""}});
  const char* argv[] = {"twin_service", "--realtime-priority", "80", "--lock-memory"};
  app.parse(4, argv);
  sim::TwinConfig config;
  config.realtime.cpu = 1;
  flags.ApplyTo(&config);
  EXPECT_EQ(config.realtime.priority, 80);
  EXPECT_TRUE(config.realtime.lock_memory);
  EXPECT_EQ(config.realtime.cpu, 1);
  const char* bad[] = {"twin_service", "--realtime-priority", "100"};
  CLI::App again;
  const ConfigFlags<sim::TwinConfig> flags2(&again, {{"realtime.priority", "--realtime-priority", ""}});
  EXPECT_THROW(again.parse(3, bad), CLI::ValidationError);
}

}  // namespace
}  // namespace armtwin::util
