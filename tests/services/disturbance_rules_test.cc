// One disturbance rule, one message, whatever the door: a scenario entry
// (YAML), the DDS Disturbance message, twin_view's JSON body. Each bad
// request goes through all three, and each says the same "FIELD: must be
// RULE, got VALUE".

#include <gtest/gtest.h>

#include <functional>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "services/protocol/convert.h"
#include "services/protocol/disturbance_publisher.h"
#include "sim/disturbance.h"
#include "sim/scenario.h"
#include "test_util.h"
#include "util/schema_json.h"
#include "util/schema_yaml.h"

namespace armtwin::services {
namespace {

constexpr double kMax = 50.0;

std::string Error(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "accepted";
}

// The message of each door, its door's prefix removed.
struct Verdicts {
  std::string scenario, dds, json;
};

Verdicts Judge(const sim::DisturbanceRequest& request) {
  Verdicts v;
  YAML::Emitter out;
  out << YAML::BeginMap << YAML::Key << "disturbances" << YAML::Value << YAML::BeginSeq << YAML::BeginMap;
  util::WriteFields(&out, request);
  out << YAML::EndMap << YAML::EndSeq << YAML::EndMap;
  v.scenario = Error([&] { sim::ParseScenario(out.c_str(), kMax); });
  const std::string entry = "disturbances[0].";
  if (v.scenario.rfind(entry, 0) == 0) v.scenario = v.scenario.substr(entry.size());
  const msg::Disturbance message = ToDisturbanceMessage("arm0", request);
  v.dds = Error([&] { ToProfile(message, 0, 0.01, kMax); });
  const std::string named = "disturbance '" + request.id + "': ";
  if (v.dds.rfind(named, 0) == 0) v.dds = v.dds.substr(named.size());
  const nlohmann::json body = util::ToJsonObject(request);
  v.json = Error([&] {
    sim::DisturbanceRequest read;
    util::ReadFields(body, "", &read);
    sim::ToProfile(read, 0, 0.01, kMax);
  });
  return v;
}

sim::DisturbanceRequest Push() {
  sim::DisturbanceRequest r;
  r.id = "push";
  r.values = {0.0, 0.2, 0.0};
  r.start_step = 10;
  r.end_step = 20;
  return r;
}

TEST(DisturbanceRulesTest, EveryDoorSaysTheSameForTheSameRule) {
  std::vector<std::pair<std::function<void(sim::DisturbanceRequest&)>, std::string>> cases = {
      {[](auto&) {}, "accepted"},
      {[](auto& r) { r.values = {0, 51, 0}; }, "values[1]: must be within +-50 N*m or N (arm.max_disturbance), got 51"},
      {[](auto& r) { r.values = {0, 0, 0, 0.5, 0, 0}; },
       "values[3]: must be 0 for a joint_torque disturbance (only values 0-2 act), got 0.5"},
      {[](auto& r) { r.end_step = 10; }, "end_step: must be -1 (open-ended) or in (start_step = 10, 1e+09], got 10"},
      {[](auto& r) { r.start_step = 2000000000; }, "start_step: must be in [0, 1e+09], got 2000000000"},
      {[](auto& r) { r.phase = 0.5; }, "phase: must be 0 for shape impulse (only sine uses it), got 0.5"},
      {[](auto& r) { r.seed = 4; }, "seed: must be 0 for shape impulse (only random or random_hold uses it), got 4"},
      {[](auto& r) {
         r.shape = sim::DisturbanceShape::kSine;
         r.end_step.reset();
       },
       "frequency: must be > 0 Hz for a sine, got 0"},
      {[](auto& r) {
         r.shape = sim::DisturbanceShape::kRandomHold;
         r.values = {0, -0.1, 0};
         r.hold_steps = 5;
       },
       "values[1]: must be >= 0 (the bound of a random_hold disturbance), got -0.1"},
      {[](auto& r) { r.shape = sim::DisturbanceShape::kRandomHold; },
       "hold_steps: must be in [1, 1e+09] for random_hold, got 0"},
      {[](auto& r) { r.duration = 2.0; }, "duration: must be 0 unless now (a window in steps has no duration), got 2"},
  };
  for (const auto& [change, expected] : cases) {
    sim::DisturbanceRequest r = Push();
    change(r);
    const Verdicts v = Judge(r);
    EXPECT_EQ(v.scenario, expected);
    EXPECT_EQ(v.dds, expected);
    EXPECT_EQ(v.json, expected);
  }
  // The message's values are always 6 (the IDL's array), so a count can go
  // wrong only at the other doors; it has one message there too.
  sim::DisturbanceRequest few = Push();
  few.values = {1, 2};
  const Verdicts v = Judge(few);
  const std::string count = "values: must be 3 numbers for a joint_torque (or 6, the last 3 zero), got 2 numbers";
  EXPECT_EQ(v.scenario, count);
  EXPECT_EQ(v.json, count);
}

TEST(DisturbanceRulesTest, AMessageCarriesItsRequestFieldForField) {
  sim::DisturbanceRequest r = Push();
  r.kind = sim::DisturbanceTarget::kEndEffectorWrench;
  r.values = {0, 0, 1.5, 0, 0.2, 0};
  r.shape = sim::DisturbanceShape::kSine;
  r.frequency = 2.0;
  r.phase = 0.25;
  const sim::DisturbanceRequest back = FromDisturbanceMessage(ToDisturbanceMessage("arm0", r));
  EXPECT_EQ(util::DifferingFields(r, back), std::vector<std::string>{});
  // `now`: its window left at 0 on the wire, and unset again.
  sim::DisturbanceRequest now = Push();
  now.start_step = 0;
  now.end_step.reset();
  now.now = true;
  now.duration = 0.5;
  const msg::Disturbance m = ToDisturbanceMessage("arm0", now);
  EXPECT_EQ(m.end_step(), 0);
  EXPECT_EQ(m.shape(), msg::DISTURBANCE_CONSTANT);
  sim::DisturbanceRequest expected = now;
  expected.shape = sim::DisturbanceShape::kConstant;  // made explicit on the wire
  expected.values.resize(6, 0.0);                      // and padded to 6
  EXPECT_EQ(util::DifferingFields(expected, FromDisturbanceMessage(m)), std::vector<std::string>{});
  // A kind or shape the IDL does not define is named.
  msg::Disturbance odd = ToDisturbanceMessage("arm0", Push());
  odd.shape(static_cast<msg::DisturbanceShape>(11));
  EXPECT_EQ(Error([&] { FromDisturbanceMessage(odd); }),
            "shape: must be constant, impulse, sine, random or random_hold, got 11");
}

// The one rule for "did the twin take it": its counters grew by the
// samples' number, and its last disturbance is one of them (the twin takes
// samples of different ids in any order).
TEST(DisturbanceRulesTest, TheVerdictIsReadFromTheTwinsCounters) {
  msg::ServiceStatus before;
  before.disturbances_accepted(4);
  before.disturbances_rejected(1);
  before.last_disturbance_id("old");
  msg::ServiceStatus now = before;
  EXPECT_FALSE(VerdictOf(before, now, "push"));  // nothing answered yet
  now.last_disturbance_id("push");
  EXPECT_FALSE(VerdictOf(before, now, "push"));  // the id, but no counter grew
  now.disturbances_accepted(5);
  now.active_disturbances(2);
  auto verdict = VerdictOf(before, now, "push");
  ASSERT_TRUE(verdict);
  EXPECT_EQ(verdict->outcome, DisturbanceVerdict::Outcome::kAccepted);
  EXPECT_EQ(verdict->status->active_disturbances(), 2u);
  EXPECT_FALSE(VerdictOf(before, now, std::vector<std::string>{"pull", "push"}));  // one of two answered
  EXPECT_FALSE(VerdictOf(before, now, std::vector<std::string>{"pull", "poke"}));  // the last is neither
  now.disturbances_rejected(2);
  now.last_rejection("disturbance: disturbance 'push': values[1]: must be finite, got nan");
  verdict = VerdictOf(before, now, std::vector<std::string>{"push", "pull"});  // "push" answered last, though sent first
  ASSERT_TRUE(verdict);
  EXPECT_EQ(verdict->outcome, DisturbanceVerdict::Outcome::kRejected);
  EXPECT_EQ(verdict->reason, "disturbance: disturbance 'push': values[1]: must be finite, got nan");
  // A restarted twin's counters start again: not an answer.
  msg::ServiceStatus restarted;
  restarted.last_disturbance_id("push");
  restarted.disturbances_accepted(1);
  EXPECT_FALSE(VerdictOf(before, restarted, "push"));
}

}  // namespace
}  // namespace armtwin::services
