#include "agent/experiments/suite.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <stdexcept>

namespace armtwin::agent {
namespace {

// Errors of states 1..n: `f(step)` in m.
template <typename F>
std::vector<std::pair<std::int64_t, double>> Errors(std::int64_t n, F f) {
  std::vector<std::pair<std::int64_t, double>> out;
  for (std::int64_t k = 1; k <= n; ++k) out.emplace_back(k, f(k));
  return out;
}

TEST(SuiteTest, RecoveryCountsTheRunThatStaysUnderTheGoalNotTheFirstDip) {
  // A window [100, 110): 20 mm inside it, 2 mm after it but for one dip to
  // 0.5 mm at 115, and under 1 mm for good from 130.
  const auto errors = Errors(400, [](std::int64_t k) {
    if (k > 100 && k <= 110) return 20e-3;
    if (k > 110 && k < 130) return k == 115 ? 0.5e-3 : 2e-3;
    return 0.2e-3;
  });
  const WindowFigures f = MeasureWindow(errors, 100, 110);
  ASSERT_TRUE(f.recovery_points.has_value());
  EXPECT_EQ(*f.recovery_points, 130 - 110);
  EXPECT_DOUBLE_EQ(f.peak_in_window, 20e-3);
  // Outside: 100 + 271 states at 0.2 mm, 18 at 2 mm and one at 0.5 mm.
  const double expected = std::sqrt((371 * 0.04e-6 + 18 * 4e-6 + 0.25e-6) / 390.0);
  EXPECT_NEAR(f.rmse_outside_window, expected, 1e-12);
}

TEST(SuiteTest, NoRecoveryWhenTheErrorNeverStaysUnderTheGoalForFiftyPoints) {
  // Under the goal for 49 points at a time only.
  const auto errors = Errors(600, [](std::int64_t k) { return k > 110 && (k % 50) == 0 ? 2e-3 : 0.5e-3; });
  EXPECT_FALSE(MeasureWindow(errors, 100, 110).recovery_points.has_value());
  // A good controller is back at once: 0 points.
  const auto good = Errors(600, [](std::int64_t) { return 0.1e-3; });
  EXPECT_EQ(MeasureWindow(good, 100, 110).recovery_points, 0);
}

TEST(SuiteTest, ThePaperSuiteReadsItsScenariosFromTheScenarioFiles) {
  const std::vector<SuiteCase> cases = PaperSuite();
  EXPECT_EQ(cases.size(), 8u + 20u);
  std::set<std::string> names;
  for (const SuiteCase& c : cases) {
    EXPECT_TRUE(names.insert(c.name).second) << c.name;
    if (!c.scenario_file.empty()) {
      EXPECT_TRUE(std::filesystem::exists(std::filesystem::path(DefaultScenariosDir()) / c.scenario_file))
          << c.scenario_file;
    }
  }
  EXPECT_EQ(cases.back().cycles, 20);
  EXPECT_THROW(SuiteByName("nope"), std::invalid_argument);
}

// The late suite: the tracking cases and the constant load of the paper
// suite, as they are there, each one control period late unless a delay is
// given; suite.json records the delay.
TEST(SuiteTest, TheLateSuiteRunsThePaperCasesOnePeriodLate) {
  const std::vector<SuiteCase> late = LateSuite();
  std::vector<std::string> names;
  for (const SuiteCase& c : late) names.push_back(c.name);
  EXPECT_EQ(names, (std::vector<std::string>{"helix3d", "circle2d", "circle3d", "curve3d", "curve2d", "constant"}));
  EXPECT_EQ(late.back().scenario_file, "fig8_constant.yaml");
  EXPECT_EQ(SuiteByName("late").size(), late.size());

  const std::string out = ::testing::TempDir() + "/late_suite";
  std::filesystem::remove_all(out);
  SuiteSpec spec;
  spec.suite = "late";
  spec.cases = {"circle2d"};
  spec.out = out + "/default";
  InProcessProvider twins;
  RunSuite(spec, twins);
  const SuiteReport one_period = ReadSuiteReportFile(spec.out + "/suite.json");
  ASSERT_TRUE(one_period.command_delay.has_value());
  EXPECT_DOUBLE_EQ(*one_period.command_delay, sim::TwinConfig{}.control_period);
  // PD+g one period late is worse than on time, and matches an evaluation
  // of its own at that delay.
  spec.suite = "paper";
  spec.out = out + "/on_time";
  RunSuite(spec, twins);
  const SuiteReport on_time = ReadSuiteReportFile(spec.out + "/suite.json");
  EXPECT_FALSE(on_time.command_delay.has_value());
  const double late_pd = one_period.cases[0].results.at("pd").episode.position_rmse;
  EXPECT_GT(late_pd, 1.5 * on_time.cases[0].results.at("pd").episode.position_rmse);
  spec.suite = "late";
  spec.command_delay = 0.01;
  spec.out = out + "/given";
  RunSuite(spec, twins);
  EXPECT_EQ(ReadSuiteReportFile(spec.out + "/suite.json").cases[0].results.at("pd").episode.position_rmse, late_pd);
}

// --twin-config reaches every case: a late suite of an arm not held at its
// start is the single evaluations of that arm, and worse than the held one
// (PD + gravity on helix3d: the arm falls for the first period).
TEST(SuiteTest, TheTwinConfigReachesEveryCase) {
  const std::string out = ::testing::TempDir() + "/suite_twin_config";
  std::filesystem::remove_all(out);
  std::filesystem::create_directories(out);
  const std::string free_start = out + "/free.yaml";
  std::ofstream(free_start) << "twin:\n  start_held: false\n";
  SuiteSpec spec;
  spec.suite = "late";
  spec.cases = {"helix3d"};
  spec.out = out + "/held";
  InProcessProvider twins;
  RunSuite(spec, twins);
  spec.twin_config_path = free_start;
  spec.out = out + "/free";
  RunSuite(spec, twins);
  const auto pd = [](const std::string& dir) {
    return ReadSuiteReportFile(dir + "/suite.json").cases[0].results.at("pd").episode.position_rmse;
  };
  EvaluationSpec one;
  one.controller = "pd";
  one.trajectory = "helix3d";
  one.command_delay = sim::TwinConfig{}.control_period;
  one.twin_config_path = free_start;
  one.out = out + "/one";
  EXPECT_EQ(Evaluate(one, twins).report.position_rmse, pd(out + "/free"));
  EXPECT_GT(pd(out + "/free"), pd(out + "/held"));
}

}  // namespace
}  // namespace armtwin::agent
