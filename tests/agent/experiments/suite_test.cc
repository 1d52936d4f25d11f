#include "agent/experiments/suite.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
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

}  // namespace
}  // namespace armtwin::agent
