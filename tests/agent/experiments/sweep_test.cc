#include "agent/experiments/sweep.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include "agent/experiments/synthetic_suite.h"
#include "util/file.h"

namespace armtwin::agent {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// A goal as judged: only what the sweep reads.
Goal Judged(const std::string& id, const std::string& comparison, std::optional<double> value, double threshold,
            const std::string& unit = "mm") {
  Goal g;
  g.id = id;
  g.comparison = comparison;
  g.value = value;
  g.threshold = threshold;
  g.unit = unit;
  g.met = value && (comparison == ">=" ? *value >= threshold : *value <= threshold);
  return g;
}

// A seed with three goals: helix3d (mm, <= 0.5), impulse_recovery (points,
// <= 100; nothing: never), frequency (cycles, >= 16).
SweepSeed Seed(const std::string& name, double helix, std::optional<double> recovery, double cycles) {
  SweepSeed s;
  s.name = name;
  s.suite = "runs/" + name + "/suite";
  s.goals.goals = {Judged("helix3d", "<=", helix, 0.5), Judged("impulse_recovery", "<=", recovery, 100, "points"),
                   Judged("frequency", ">=", cycles, 16, "cycles")};
  s.goals.all_met = s.goals.goals[0].met && s.goals.goals[1].met && s.goals.goals[2].met;
  return s;
}

std::string Dir() {
  const std::string dir =
      ::testing::TempDir() + "/sweep_test_" + ::testing::UnitTest::GetInstance()->current_test_info()->name();
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

TEST(SweepTest, MedianWorstAndCountOverThreeSeeds) {
  const SweepTable t =
      AggregateSweep({Seed("seed 1", 0.4, 50, 17), Seed("seed 2", 0.9, 300, 6), Seed("seed 3", 0.6, 80, 16)});
  ASSERT_EQ(t.rows.size(), 3u);
  const SweepRow& helix = t.rows[0];
  EXPECT_EQ(helix.values, (std::vector<std::optional<double>>{0.4, 0.9, 0.6}));
  EXPECT_EQ(helix.median, 0.6);
  EXPECT_EQ(helix.worst, 0.9);  // the largest for "<="
  EXPECT_EQ(helix.met, 1);
  const SweepRow& recovery = t.rows[1];
  EXPECT_EQ(recovery.median, 80);
  EXPECT_EQ(recovery.worst, 300);
  EXPECT_EQ(recovery.met, 2);
  const SweepRow& frequency = t.rows[2];
  EXPECT_EQ(frequency.median, 16);
  EXPECT_EQ(frequency.worst, 6);  // the smallest for ">="
  EXPECT_EQ(frequency.met, 2);
  EXPECT_EQ(frequency.seed_met, (std::vector<bool>{true, false, true}));
  EXPECT_EQ(t.all_met, 1);  // seed 1 only
  EXPECT_EQ(t.seeds[t.median_seed].name, "seed 3");  // 3, 0 and 2 goals met
}

TEST(SweepTest, MedianOfTwoSeedsIsTheMeanAndNeverIsTheWorst) {
  SweepTable t = AggregateSweep({Seed("seed 1", 0.4, 50, 17), Seed("seed 2", 0.8, 80, 12)});
  EXPECT_DOUBLE_EQ(*t.rows[0].median, 0.6);
  EXPECT_EQ(t.rows[0].worst, 0.8);
  EXPECT_DOUBLE_EQ(*t.rows[1].median, 65.0);
  EXPECT_DOUBLE_EQ(*t.rows[2].median, 14.5);
  EXPECT_EQ(t.rows[2].worst, 12);
  // A recovery that never comes: the worst, and the median of two with it is never too.
  t = AggregateSweep({Seed("seed 1", 0.4, 50, 17), Seed("seed 2", 0.8, std::nullopt, 12)});
  EXPECT_FALSE(t.rows[1].worst.has_value());
  EXPECT_FALSE(t.rows[1].median.has_value());
  EXPECT_EQ(t.rows[1].met, 1);
  // Of three, never sorts last: the median is the middle number.
  EXPECT_EQ(SweepMedian({std::nullopt, 70.0, 20.0}, "<="), 70.0);
  EXPECT_FALSE(SweepWorst({std::nullopt, 70.0, 20.0}, "<=").has_value());
  EXPECT_EQ(SweepWorst({17.0, 20.0, 12.0}, ">="), 12.0);
}

TEST(SweepTest, TheMedianSeedRanksByGoalsMetThenHelixRmse) {
  // Two seeds: the better one (rank ceil(2/2) = 1).
  EXPECT_EQ(MedianSeed({Seed("seed 1", 0.6, 50, 17), Seed("seed 2", 0.4, 50, 17)}), 1u);
  EXPECT_EQ(MedianSeed({Seed("seed 1", 0.4, 500, 17), Seed("seed 2", 0.6, 50, 17)}), 0u);
  // Three with the same count (2 met each): the median helix3d RMSE.
  EXPECT_EQ(MedianSeed({Seed("a", 0.3, 500, 17), Seed("b", 0.2, 500, 17), Seed("c", 0.45, 500, 17)}), 0u);
  // The count first: 3, 1, 1 goals met; the median is the better of the two with one.
  EXPECT_EQ(MedianSeed({Seed("a", 0.3, 50, 17), Seed("b", 0.9, 500, 17), Seed("c", 0.7, 500, 17)}), 2u);
  EXPECT_THROW(MedianSeed({}), std::invalid_argument);
  // Different goals cannot share a table.
  SweepSeed odd = Seed("odd", 0.3, 50, 17);
  odd.goals.goals.pop_back();
  EXPECT_THROW(AggregateSweep({Seed("a", 0.3, 50, 17), odd}), std::invalid_argument);
}

TEST(SweepTest, ASeedIsItsSuiteAndTheTrainingBesideIt) {
  const std::string dir = Dir();
  for (const char* seed : {"seed-4", "seed-7"}) {
    fs::create_directories(dir + "/" + seed + "/suite");
    fs::create_directories(dir + "/" + seed + "/train");
  }
  json good = testing::GoodSuite();
  std::ofstream(dir + "/seed-4/suite/suite.json") << good.dump(2);
  json bad = testing::GoodSuite();
  testing::Results(bad, "helix3d", "policy")["position_rmse_m"] = 0.9e-3;
  std::ofstream(dir + "/seed-7/suite/suite.json") << bad.dump(2);
  // seed-4 trained and was resumed once (wall_seconds restarts); seed-7's
  // stage 2 stopped on its episode limit.
  std::ofstream(dir + "/seed-4/train/config.yaml") << "seed: 4\n";
  std::ofstream(dir + "/seed-4/train/metrics.csv")
      << "stage,steps,evaluation_steps,wall_seconds,evaluation_rmse_m\n1,100,0,1.5,\n1,100,0,3,\n2,400,400,2,0.001\n"
         "2,400,0,4,\n";
  std::ofstream(dir + "/seed-4/train/stages.json")
      << R"({"finished": true, "stages": [{"stage": 1, "ending": "threshold", "reached_threshold": true, "threshold_m": 0.001, "max_episodes": 10},
             {"stage": 2, "ending": "threshold", "reached_threshold": true, "threshold_m": 0.001, "max_episodes": 10}]})";
  std::ofstream(dir + "/seed-7/train/config.yaml") << "seed: 7\n";
  std::ofstream(dir + "/seed-7/train/metrics.csv")
      << "stage,steps,evaluation_steps,wall_seconds\n1,100,0,1\n2,400,400,2\n";
  std::ofstream(dir + "/seed-7/train/stages.json")
      << R"({"finished": true, "stages": [{"stage": 1, "ending": "threshold", "reached_threshold": true, "threshold_m": 0.001, "max_episodes": 10},
             {"stage": 2, "ending": "episode limit", "reached_threshold": false, "threshold_m": 0.001, "max_episodes": 10}]})";
  const SweepTable t = RunSweep({dir + "/seed-4/suite", dir + "/seed-7/suite/"}, dir + "/sweep");
  ASSERT_EQ(t.seeds.size(), 2u);
  EXPECT_EQ(t.seeds[0].name, "seed 4");
  EXPECT_EQ(t.seeds[1].name, "seed 7");
  ASSERT_TRUE(t.seeds[0].training.has_value());
  EXPECT_DOUBLE_EQ(t.seeds[0].training->wall_seconds, 3.0 + 4.0);
  EXPECT_EQ(t.seeds[0].training->training_steps, 1000);
  EXPECT_EQ(t.seeds[0].training->check_steps, 400);
  ASSERT_EQ(t.seeds[1].training->stages.size(), 2u);
  EXPECT_EQ(t.seeds[1].training->stages[1].episodes, 1);
  EXPECT_EQ(t.seeds[1].training->stages[1].ending, "episode limit");
  EXPECT_FALSE(t.seeds[1].training->stages[1].reached_threshold);
  EXPECT_EQ(t.seeds[t.median_seed].name, "seed 4");
  // Each seed's goals.json is written beside its suite.json.
  EXPECT_TRUE(fs::exists(dir + "/seed-7/suite/goals.json"));
  const json doc = json::parse(util::ReadTextFile(dir + "/sweep/sweep.json"));
  EXPECT_EQ(doc["median_seed"], "seed 4");
  EXPECT_EQ(doc["all_goals"], (json{{"met", 1}, {"of", 2}}));
  EXPECT_EQ(doc["goals"][0]["id"], "helix3d");
  EXPECT_DOUBLE_EQ(doc["goals"][0]["values"][1].get<double>(), 0.9e-3 * 1e3);
  EXPECT_EQ(doc["goals"][0]["met"], 1);
  EXPECT_EQ(doc["seeds"][1]["training"]["stages"][1]["ending"], "episode limit");
  const std::string md = util::ReadTextFile(dir + "/sweep/sweep.md");
  EXPECT_NE(md.find("| helix3d | <= 0.5 mm | 0.400 | 0.900 (missed) | 0.650 | 0.900 | 1 of 2 |"), std::string::npos)
      << md;
  EXPECT_NE(md.find("| all goals | every goal | 8 of 8 met | 7 of 8 met | | | 1 of 2 |"), std::string::npos) << md;
  EXPECT_NE(md.find("1 episode, episode limit: threshold NOT reached"), std::string::npos) << md;
  // A suite without a training run beside it is named by its directory.
  fs::create_directories(dir + "/other/suite");
  std::ofstream(dir + "/other/suite/suite.json") << good.dump(2);
  const SweepSeed other = ReadSweepSeed(dir + "/other/suite");
  EXPECT_EQ(other.name, "other");
  EXPECT_FALSE(other.training.has_value());
  EXPECT_FALSE(other.seed.has_value());
}

// A run's late suite (OUT/late, beside OUT/suite) adds its goals to the
// seed's, judged from its suite.json.
TEST(SweepTest, ARunsLateSuiteAddsItsGoals) {
  const std::string dir = Dir();
  fs::create_directories(dir + "/suite");
  fs::create_directories(dir + "/late");
  const auto write = [](const std::string& path, const json& doc) {
    util::AtomicFile f(path);
    f.stream() << doc.dump(2);
    f.Commit();
  };
  write(dir + "/suite/suite.json", testing::GoodSuite());
  json late = testing::GoodSuite();
  late["suite"] = "late";
  late["command_delay_s"] = 0.01;
  testing::Results(late, "helix3d", "policy")["position_rmse_m"] = 0.7e-3;
  write(dir + "/late/suite.json", late);
  const SweepSeed s = ReadSweepSeed(dir + "/suite");
  ASSERT_EQ(s.goals.goals.size(), 8u + 3u);
  EXPECT_EQ(s.goals.goals[8].id, "late_helix3d");
  EXPECT_FALSE(s.goals.goals[8].met);
  EXPECT_FALSE(s.goals.all_met);
  EXPECT_TRUE(fs::exists(dir + "/late/goals.json"));
}

}  // namespace
}  // namespace armtwin::agent
