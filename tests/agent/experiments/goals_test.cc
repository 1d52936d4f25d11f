#include "agent/experiments/goals.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "agent/experiments/synthetic_suite.h"
#include "util/file.h"

namespace armtwin::agent {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::GoodSuite;
using testing::Results;

const Goal& GoalById(const GoalsReport& r, const std::string& id) {
  for (const Goal& g : r.goals) {
    if (g.id == id) return g;
  }
  throw std::logic_error("no goal " + id);
}

// The message of the std::runtime_error JudgeGoals throws for `suite`.
std::string Error(const json& suite) {
  try {
    JudgeGoals(suite);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  ADD_FAILURE() << "no error";
  return "";
}

std::string Dir() {
  const std::string dir =
      ::testing::TempDir() + "/goals_test_" + ::testing::UnitTest::GetInstance()->current_test_info()->name();
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

TEST(GoalsTest, EveryGoalMetWhenEveryFigureIsInsideIt) {
  const GoalsReport r = JudgeGoals(GoodSuite());
  ASSERT_EQ(r.goals.size(), 8u);
  const char* ids[] = {"helix3d",      "shapes",    "constant", "impulse_recovery",
                       "impulse_peak", "frequency", "mismatch", "beats_pd"};
  for (std::size_t i = 0; i < r.goals.size(); ++i) {
    EXPECT_EQ(r.goals[i].id, ids[i]);
    EXPECT_TRUE(r.goals[i].met) << r.goals[i].id << ": " << r.goals[i].detail;
    ASSERT_TRUE(r.goals[i].margin.has_value()) << r.goals[i].id;
    EXPECT_GE(*r.goals[i].margin, 0.0) << r.goals[i].id;
    EXPECT_FALSE(r.goals[i].description.empty());
  }
  EXPECT_TRUE(r.all_met);
  const Goal& helix = GoalById(r, "helix3d");
  EXPECT_EQ(helix.unit, "mm");
  EXPECT_DOUBLE_EQ(*helix.value, 0.4e-3 * 1e3);
  EXPECT_DOUBLE_EQ(helix.threshold, 0.5);
  EXPECT_NEAR(*helix.margin, 0.1, 1e-12);
  EXPECT_EQ(helix.detail, "0.400 mm <= 0.5 mm");
  EXPECT_EQ(GoalById(r, "frequency").detail, "17 cycles >= 16 cycles");
  EXPECT_EQ(GoalById(r, "impulse_recovery").detail, "50 points <= 100 points");
  // Shapes: the worst of the four, named.
  const Goal& shapes = GoalById(r, "shapes");
  EXPECT_DOUBLE_EQ(*shapes.value, 0.9e-3 * 1e3);
  EXPECT_EQ(shapes.detail.rfind("curve3d 0.900 mm <= 1 mm", 0), 0u) << shapes.detail;
  ASSERT_EQ(shapes.cases.size(), 4u);
  EXPECT_EQ(shapes.cases[0].name, "circle2d");
  // Every baseline is worse than the policy on the disturbed and drifted cases.
  EXPECT_TRUE(r.better_baselines.empty());
  const std::vector<std::string> lines = GoalLines(r);
  EXPECT_EQ(lines.front(), "goal helix3d: met    (0.400 mm <= 0.5 mm)");
  EXPECT_EQ(lines.back(), "goals: 8 of 8 met");
}

// The late suite's goals: its own three, judged on its cases one period
// late; the delay is in every description. The paper's goals need cases it
// does not have, and a late suite without its delay is no late suite.
TEST(GoalsTest, TheLateSuiteHasItsOwnGoals) {
  nlohmann::json late = GoodSuite();
  late["suite"] = "late";
  late["command_delay_s"] = 0.01;
  nlohmann::json kept = nlohmann::json::array();
  for (const nlohmann::json& c : late["cases"]) {
    const std::string name = c["name"];
    if (name != "impulse" && name != "mismatch") kept.push_back(c);
  }
  late["cases"] = kept;
  Results(late, "constant", "policy")["position_rmse_m"] = 0.95e-3;  // over the paper's 0.8 mm, inside 1 mm
  GoalsReport r = JudgeGoals(late);
  ASSERT_EQ(r.goals.size(), 3u);
  EXPECT_EQ(r.goals[0].id, "late_helix3d");
  EXPECT_EQ(r.goals[1].id, "late_shapes");
  EXPECT_EQ(r.goals[2].id, "late_constant");
  for (const Goal& g : r.goals) {
    EXPECT_TRUE(g.met) << g.id << ": " << g.detail;
    EXPECT_NE(g.description.find("0.01 s late"), std::string::npos) << g.description;
  }
  EXPECT_TRUE(r.all_met);
  Results(late, "helix3d", "policy")["position_rmse_m"] = 0.6e-3;
  r = JudgeGoals(late);
  EXPECT_FALSE(GoalById(r, "late_helix3d").met);
  EXPECT_FALSE(r.all_met);
  late.erase("command_delay_s");
  EXPECT_THROW(JudgeGoals(late), std::runtime_error);
}

TEST(GoalsTest, AMissedGoalSaysByHowMuch) {
  json suite = GoodSuite();
  Results(suite, "constant", "policy")["position_rmse_m"] = 37.6e-3;
  Results(suite, "circle3d", "policy")["position_rmse_m"] = 1.5e-3;
  suite["largest_cycles_under_1mm"]["policy"] = 12;
  const GoalsReport r = JudgeGoals(suite);
  EXPECT_FALSE(r.all_met);
  const Goal& constant = GoalById(r, "constant");
  EXPECT_FALSE(constant.met);
  EXPECT_EQ(constant.detail, "37.600 mm > 0.8 mm");
  EXPECT_NEAR(*constant.margin, 0.8 - 37.6, 1e-9);
  const Goal& shapes = GoalById(r, "shapes");
  EXPECT_FALSE(shapes.met);
  EXPECT_EQ(shapes.detail.rfind("circle3d 1.500 mm > 1 mm", 0), 0u) << shapes.detail;
  EXPECT_FALSE(shapes.cases[1].met);
  EXPECT_TRUE(shapes.cases[2].met);
  const Goal& frequency = GoalById(r, "frequency");
  EXPECT_FALSE(frequency.met);
  EXPECT_EQ(frequency.detail, "12 cycles < 16 cycles");
  EXPECT_DOUBLE_EQ(*frequency.margin, -4.0);
  const std::vector<std::string> lines = GoalLines(r);
  EXPECT_NE(std::find(lines.begin(), lines.end(), "goal constant: MISSED (37.600 mm > 0.8 mm)"), lines.end());
  // 37.6 mm is also worse than PD+g's 1.5 mm: beats_pd is missed with it.
  EXPECT_FALSE(GoalById(r, "beats_pd").met);
  EXPECT_NE(std::find(lines.begin(), lines.end(), "goals: 4 of 8 met"), lines.end());
}

TEST(GoalsTest, ARecoveryThatNeverComesIsNotMet) {
  json suite = GoodSuite();
  Results(suite, "impulse", "policy")["recovery_points"] = nullptr;
  const GoalsReport r = JudgeGoals(suite);
  const Goal& g = GoalById(r, "impulse_recovery");
  EXPECT_FALSE(g.met);
  EXPECT_FALSE(g.value.has_value());
  EXPECT_FALSE(g.margin.has_value());
  EXPECT_EQ(g.detail, "never back under 1 mm for 50 points > 100 points");
  EXPECT_FALSE(r.all_met);
  const json doc = GoalsJson(r);
  EXPECT_TRUE(doc["goals"][3]["value"].is_null());
  EXPECT_TRUE(doc["goals"][3]["margin"].is_null());
  EXPECT_EQ(doc["goals"][3]["met"], false);
  // 101 points is one too many; 100 is just in.
  Results(suite, "impulse", "policy")["recovery_points"] = 101;
  EXPECT_FALSE(GoalById(JudgeGoals(suite), "impulse_recovery").met);
  Results(suite, "impulse", "policy")["recovery_points"] = 100;
  EXPECT_TRUE(GoalById(JudgeGoals(suite), "impulse_recovery").met);
}

TEST(GoalsTest, TheImpulsePeakIsJudgedAgainstPidInTheSameSuite) {
  json suite = GoodSuite();
  Results(suite, "impulse", "pid")["peak_in_window_m"] = 25e-3;
  Goal g = GoalById(JudgeGoals(suite), "impulse_peak");
  EXPECT_DOUBLE_EQ(g.threshold, 25e-3 * 1e3);
  EXPECT_FALSE(g.met);
  EXPECT_EQ(g.detail, "30.000 mm > 25 mm (PID+g's)");
  // Only PID+g's counts: the other baselines' peaks (40 mm) do not.
  Results(suite, "impulse", "pid")["peak_in_window_m"] = 30e-3;
  g = GoalById(JudgeGoals(suite), "impulse_peak");
  EXPECT_TRUE(g.met);
  EXPECT_DOUBLE_EQ(*g.margin, 0.0);
}

TEST(GoalsTest, BeatingPdMeansEveryDisturbedAndDriftedCase) {
  json suite = GoodSuite();
  // Worse than PD+g on the drifted twin only: 1.2 mm against 0.9 mm.
  Results(suite, "mismatch", "policy")["position_rmse_m"] = 1.2e-3;
  const Goal g = GoalById(JudgeGoals(suite), "beats_pd");
  EXPECT_FALSE(g.met);
  EXPECT_EQ(g.unit, "ratio");
  EXPECT_NEAR(*g.value, 1.2 / 0.9, 1e-12);
  ASSERT_EQ(g.cases.size(), 3u);
  EXPECT_EQ(g.cases[0].name, "impulse");
  EXPECT_TRUE(g.cases[0].met);
  EXPECT_TRUE(g.cases[1].met);
  EXPECT_FALSE(g.cases[2].met);
  EXPECT_EQ(g.detail.rfind("mismatch 1.333 >= 1 of PD+g's RMSE", 0), 0u) << g.detail;
  // Equal is not better.
  Results(suite, "mismatch", "policy")["position_rmse_m"] = 0.9e-3;
  EXPECT_FALSE(GoalById(JudgeGoals(suite), "beats_pd").met);
}

TEST(GoalsTest, BetterBaselinesAreNamedWithByHowMuch) {
  json suite = GoodSuite();
  // The robust policy's constant case against CTC+DOB and PID+g.
  Results(suite, "constant", "policy")["position_rmse_m"] = 37.573e-3;
  Results(suite, "constant", "ctc-dob")["position_rmse_m"] = 0.480e-3;
  Results(suite, "constant", "pid")["position_rmse_m"] = 1.424e-3;
  Results(suite, "constant", "ctc")["position_rmse_m"] = 131.3e-3;
  // PD+g is not among the compared (beats_pd judges it); tracking cases are not disturbed.
  Results(suite, "constant", "pd")["position_rmse_m"] = 1e-3;
  const GoalsReport r = JudgeGoals(suite);
  ASSERT_EQ(r.better_baselines.size(), 2u);
  const BetterBaseline& pid = r.better_baselines[0];
  const BetterBaseline& dob = r.better_baselines[1];
  EXPECT_EQ(pid.case_name, "constant");
  EXPECT_EQ(pid.controller, "pid");
  EXPECT_EQ(dob.controller, "ctc-dob");
  EXPECT_DOUBLE_EQ(dob.policy_rmse, 37.573e-3);
  EXPECT_DOUBLE_EQ(dob.baseline_rmse, 0.480e-3);
  EXPECT_DOUBLE_EQ(dob.ratio, 37.573e-3 / 0.480e-3);
  EXPECT_EQ(dob.sentence,
            "constant: CTC+DOB is better than the policy: 0.480 mm RMSE against 37.573 mm, 78.3 times smaller, "
            "37.093 mm less");
  const json doc = GoalsJson(r);
  ASSERT_EQ(doc["better_baselines"].size(), 2u);
  EXPECT_EQ(doc["better_baselines"][1]["case"], "constant");
  EXPECT_EQ(doc["better_baselines"][1]["controller"], "ctc-dob");
  EXPECT_DOUBLE_EQ(doc["better_baselines"][1]["baseline_rmse_m"].get<double>(), 0.480e-3);
  EXPECT_NEAR(doc["better_baselines"][1]["difference_mm"].get<double>(), 37.093, 1e-9);
  EXPECT_EQ(GoalLines(r).back(), "better: " + dob.sentence);
}

TEST(GoalsTest, MissingFiguresAreNamed) {
  json suite = GoodSuite();
  suite["controllers"] = {"pd", "pid", "ctc", "ctc-dob"};
  EXPECT_NE(Error(suite).find("no policy among its controllers"), std::string::npos) << Error(suite);
  suite = GoodSuite();
  suite["cases"].erase(7);
  EXPECT_EQ(Error(suite), "suite.json: no case 'mismatch'");
  suite = GoodSuite();
  suite["cases"][5]["results"].erase("pid");
  EXPECT_EQ(Error(suite), "suite.json: case 'impulse' has no results for controller 'pid'");
  suite = GoodSuite();
  Results(suite, "impulse", "policy").erase("recovery_points");
  EXPECT_EQ(Error(suite), "suite.json: cases[5].results.policy.recovery_points: missing");
  suite = GoodSuite();
  for (const char* key : {"peak_in_window_m", "rmse_outside_window_m", "recovery_points"}) {
    Results(suite, "impulse", "policy").erase(key);
  }
  EXPECT_EQ(Error(suite),
            "suite.json: case 'impulse', controller 'policy': no window figures (peak_in_window_m, "
            "rmse_outside_window_m, recovery_points)");
  suite = GoodSuite();
  Results(suite, "helix3d", "policy")["position_rmse_m"] = "small";
  EXPECT_EQ(Error(suite), "suite.json: cases[1].results.policy.position_rmse_m: expected a number, got \"small\"");
  suite = GoodSuite();
  suite.erase("largest_cycles_under_1mm");
  EXPECT_EQ(Error(suite), "suite.json: largest_cycles_under_1mm: missing");
  suite = GoodSuite();
  suite["largest_cycles_under_1mm"].erase("policy");
  EXPECT_EQ(Error(suite), "suite.json: no number largest_cycles_under_1mm.policy");
}

TEST(GoalsTest, GoalsJsonIsWrittenBesideTheSuiteAndRewrittenWhenStale) {
  const std::string dir = Dir();
  json suite = GoodSuite();
  std::ofstream(dir + "/suite.json") << suite.dump(2);
  const GoalsReport r = UpdateGoals(dir);
  const json doc = json::parse(util::ReadTextFile(dir + "/goals.json"));
  EXPECT_EQ(doc, GoalsJson(r));
  EXPECT_EQ(doc["all_met"], true);
  for (const char* key : {"id", "description", "figure", "comparison", "value", "threshold", "unit", "met", "margin",
                          "detail", "cases"}) {
    EXPECT_TRUE(doc["goals"][0].contains(key)) << key;
  }
  // A newer suite: goals.json follows it.
  Results(suite, "helix3d", "policy")["position_rmse_m"] = 2e-3;
  std::ofstream(dir + "/suite.json") << suite.dump(2);
  EXPECT_FALSE(UpdateGoals(dir).all_met);
  EXPECT_EQ(json::parse(util::ReadTextFile(dir + "/goals.json"))["all_met"], false);
  // Errors from a file name the file.
  std::ofstream(dir + "/suite.json") << "{ not json";
  try {
    UpdateGoals(dir);
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()).rfind(dir + "/suite.json: not JSON", 0), 0u) << e.what();
  }
  suite.erase("cases");
  std::ofstream(dir + "/suite.json") << suite.dump(2);
  EXPECT_THROW(JudgeGoalsFile(dir + "/suite.json"), std::runtime_error);
}

}  // namespace
}  // namespace armtwin::agent
