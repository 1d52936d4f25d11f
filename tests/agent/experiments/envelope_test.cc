// The load envelope: its file, its draws, the figures over them.

#include "agent/task/envelope.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>

#include <gtest/gtest.h>

#include "agent/experiments/envelope_suite.h"
#include "agent/experiments/suite.h"
#include "sim/scenario.h"
#include "test_util.h"

namespace armtwin::agent {
namespace {

EnvelopeConfig Shipped() { return LoadEnvelope(DefaultScenariosDir() + "/envelope.yaml"); }

TEST(EnvelopeTest, TheShippedFileIsTheDeclaredEnvelope) {
  const EnvelopeConfig c = Shipped();
  EXPECT_DOUBLE_EQ(c.tip_force, 1.5);
  EXPECT_DOUBLE_EQ(c.tip_torque, 0.5);
  EXPECT_DOUBLE_EQ(c.joint_torque, 0.4);
  EXPECT_DOUBLE_EQ(c.max_frequency, 2.0);
  EXPECT_EQ(c.channels.size(), 3u);
  EXPECT_EQ(c.shapes.size(), 5u);
}

TEST(EnvelopeTest, BadEnvelopesAreNamed) {
  const auto error = [](const std::string& yaml) {
    return testing::InvalidArgumentMessage([&] { ParseEnvelope(yaml); });
  };
  EXPECT_TRUE(testing::Contains(error("envelope: {tip_force: -1}"), "envelope.tip_force"));
  EXPECT_TRUE(testing::Contains(error("envelope: {min_hold: 3, max_hold: 1}"), "envelope.max_hold"));
  EXPECT_TRUE(testing::Contains(error("envelope: {shapes: [constant, wobble]}"), "envelope.shapes[1]"));
  EXPECT_TRUE(testing::Contains(error("envelope: {channels: []}"), "envelope.channels"));
  EXPECT_TRUE(testing::Contains(error("envelope: {tip_forse: 1}"), "tip_forse"));
}

// A draw is (seed, index) alone; every load is inside its bound, and its
// scenario file reads back as the request drawn.
TEST(EnvelopeTest, DrawsAreRepeatableBoundedAndReadBack) {
  const EnvelopeConfig c = Shipped();
  const std::vector<EnvelopeScenario> many = DrawEnvelope(c, 5, 200, 3999, 0.01);
  const std::vector<EnvelopeScenario> few = DrawEnvelope(c, 5, 10, 3999, 0.01);
  const std::vector<EnvelopeScenario> other = DrawEnvelope(c, 6, 10, 3999, 0.01);
  for (int i = 0; i < 10; ++i) {
    EXPECT_EQ(ScenarioText(many[i], 5), ScenarioText(few[i], 5)) << i;
  }
  EXPECT_NE(ScenarioText(few[0], 5), ScenarioText(other[0], 5));
  std::set<std::string> channels, shapes;
  int pairs = 0;
  const std::string dir = ::testing::TempDir() + "/envelope_test";
  std::filesystem::create_directories(dir);
  for (const EnvelopeScenario& s : many) {
    pairs += s.loads.size() == 2 ? 1 : 0;
    for (const EnvelopeLoad& l : s.loads) {
      channels.insert(util::NameOf(l.channel));
      shapes.insert(util::NameOf(l.shape));
      const bool impulse = l.shape == LoadShape::kImpulse;
      double bound = l.channel == LoadChannel::kTipForce ? (impulse ? c.impulse_force : c.tip_force)
                     : l.channel == LoadChannel::kTipTorque ? (impulse ? c.impulse_torque : c.tip_torque)
                                                            : (impulse ? c.impulse_torque : c.joint_torque);
      const std::vector<double>& v = l.request.values;
      const int at = l.channel == LoadChannel::kTipTorque ? 3 : 0;
      const sim::Vector3 x(v[at], v[at + 1], v[at + 2]);
      const double size = l.channel == LoadChannel::kJointTorque ? x.cwiseAbs().maxCoeff() : x.norm();
      EXPECT_LE(size, bound + 1e-3) << s.Describe();
      EXPECT_GE(l.magnitude, c.min_fraction * bound - 1e-4) << s.Describe();
      if (l.shape == LoadShape::kSine) {
        EXPECT_LE(l.request.frequency, c.max_frequency);
      }
      if (impulse) {
        EXPECT_LE(static_cast<double>(*l.request.end_step - l.request.start_step) * 0.01, c.impulse_duration + 1e-9);
      }
      EXPECT_LT(l.request.start_step, 3999);
    }
    const std::string file = dir + "/s.yaml";
    std::ofstream(file) << ScenarioText(s, 5);
    const std::vector<sim::NamedDisturbance> read = sim::LoadScenario(file);
    ASSERT_EQ(read.size(), s.loads.size());
    for (std::size_t j = 0; j < read.size(); ++j) {
      EXPECT_EQ(read[j].id, s.loads[j].request.id);
      const sim::DisturbanceProfile want = sim::ToProfile(s.loads[j].request, 0, 1.0, 50.0);
      EXPECT_EQ(read[j].profile.values, want.values) << s.Describe();
      EXPECT_EQ(read[j].profile.start_step, want.start_step);
      EXPECT_EQ(read[j].profile.end_step, want.end_step);
    }
  }
  EXPECT_EQ(channels.size(), 3u);
  EXPECT_EQ(shapes.size(), 5u);
  EXPECT_GT(pairs, 60);
  EXPECT_LT(pairs, 140);
}

// start_fraction: constants and steps come on within that share of the
// episode; 0.5 (the default) is the first half, 0 step 0. The default's
// draws are the suite's as they were.
TEST(EnvelopeTest, StartFractionPlacesConstantsAndSteps) {
  EnvelopeConfig c = Shipped();
  c.shapes = {LoadShape::kConstant, LoadShape::kStep};
  std::int64_t latest = 0;
  for (const EnvelopeScenario& s : DrawEnvelope(c, 3, 200, 3999, 0.01)) {
    for (const EnvelopeLoad& l : s.loads) latest = std::max(latest, l.request.start_step);
  }
  EXPECT_LE(latest, 1999);
  EXPECT_GT(latest, 1800);
  c.start_fraction = 0.0;
  for (const EnvelopeScenario& s : DrawEnvelope(c, 3, 50, 3999, 0.01)) {
    for (const EnvelopeLoad& l : s.loads) EXPECT_EQ(l.request.start_step, 0) << s.Describe();
  }
  EXPECT_TRUE(testing::Contains(
      testing::InvalidArgumentMessage([] { ParseEnvelope("envelope: {start_fraction: 2}\n"); }),
      "envelope.start_fraction"));
}

TEST(EnvelopeTest, FiguresAreTheMedianThePercentileAndTheWorst) {
  EXPECT_DOUBLE_EQ(EnvelopeMedian({3, 1, 2}), 2);
  EXPECT_DOUBLE_EQ(EnvelopeMedian({4, 1, 2, 3}), 2.5);
  std::vector<double> ten = {10, 9, 8, 7, 6, 5, 4, 3, 2, 1};
  EXPECT_DOUBLE_EQ(EnvelopeP90(ten), 9);
  ten.push_back(11);
  EXPECT_DOUBLE_EQ(EnvelopeP90(ten), 10);
  std::vector<EnvelopeRow> rows;
  for (int s = 0; s < 4; ++s) {
    rows.push_back({s, "", "", "policy", 0.2e-3 * (s + 1), 0, s == 3 ? 5 : 0, ""});
    rows.push_back({s, "", "", "pid", s == 0 ? 0.1e-3 : 1e-3, 0, 0, ""});
  }
  const EnvelopeReport r = AggregateEnvelope(rows, {"policy", "pid"}, true);
  EXPECT_EQ(r.scenarios, 4);
  EXPECT_DOUBLE_EQ(r.controllers.at("policy").median, 0.5e-3);
  EXPECT_DOUBLE_EQ(r.controllers.at("policy").worst, 0.8e-3);
  EXPECT_EQ(r.controllers.at("policy").limit_violation_scenarios, 1);
  EXPECT_DOUBLE_EQ(*r.policy_better_than_pid_fraction, 0.75);
  ASSERT_EQ(r.goals.size(), 5u);
  EXPECT_TRUE(r.goals[0].met);   // median 0.5 <= 0.5
  EXPECT_FALSE(r.goals[3].met);  // a scenario outside the limits
  EXPECT_FALSE(r.goals[4].met);  // 0.75 < 0.9
  EXPECT_FALSE(r.all_met);
  EXPECT_FALSE(AggregateEnvelope(rows, {"policy", "pid"}, false).policy_better_than_pid_fraction);
}

}  // namespace
}  // namespace armtwin::agent
