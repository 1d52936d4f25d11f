// The result files' types: each JSON document written from its Serialize,
// read back the same, and described by the schemas in docs/schema/.

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "agent/experiments/envelope_suite.h"
#include "agent/experiments/evaluation.h"
#include "agent/experiments/goals.h"
#include "agent/experiments/suite_report.h"
#include "agent/experiments/sweep.h"
#include "agent/train/run_files.h"
#include "util/json_schema.h"
#include "util/schema_json.h"

namespace armtwin::agent {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Every schema of docs/schema/, by file name.
std::vector<std::pair<std::string, nlohmann::ordered_json>> Schemas() {
  return {
      {"summary", util::JsonSchemaOf<EvaluationSummary>("summary.json", "One evaluation's figures and what ran.")},
      {"suite", util::JsonSchemaOf<SuiteReport>("suite.json", "A suite's cases and every controller's results.")},
      {"goals", util::JsonSchemaOf<GoalsReport>("goals.json", "The policy's goals judged from a suite.")},
      {"sweep", util::JsonSchemaOf<SweepTable>("sweep.json", "Several seeds' goals side by side.")},
      {"stages", util::JsonSchemaOf<StagesRecord>("stages.json", "How each stage of a training ended.")},
      {"best", util::JsonSchemaOf<BestCheck>("best.json", "The check of the policy alone best.ckpt holds.")},
      {"timing", util::JsonSchemaOf<TimingRecord>("timing.json", "Where a training's time went.")},
      {"envelope", util::JsonSchemaOf<EnvelopeReport>("envelope.json", "The envelope suite's figures and rows.")},
  };
}

std::string SchemaPath(const std::string& name) {
  return std::string(ARMTWIN_SOURCE_DIR) + "/docs/schema/" + name + ".schema.json";
}

TEST(ResultSchemaTest, TheCheckedInSchemasAreThoseOfTheTypes) {
  // ARMTWIN_WRITE_SCHEMAS=1 writes them from the types instead.
  const bool write = std::getenv("ARMTWIN_WRITE_SCHEMAS") != nullptr;
  for (const auto& [name, schema] : Schemas()) {
    const std::string text = schema.dump(2) + "\n";
    if (write) {
      fs::create_directories(fs::path(SchemaPath(name)).parent_path());
      std::ofstream(SchemaPath(name)) << text;
      continue;
    }
    std::ifstream in(SchemaPath(name));
    std::stringstream file;
    file << in.rdbuf();
    EXPECT_EQ(file.str(), text) << SchemaPath(name)
                                << " differs from its type's Serialize: run ARMTWIN_WRITE_SCHEMAS=1 "
                                   "build/tests/result_schema_test";
  }
}

TEST(ResultSchemaTest, RequiredKeysAreThoseAlwaysWritten) {
  const nlohmann::ordered_json suite = util::JsonSchemaOf<SuiteReport>("", "");
  const nlohmann::ordered_json& c = suite["properties"]["cases"]["items"];
  const nlohmann::ordered_json& result = c["properties"]["results"]["additionalProperties"];
  const auto required = [](const nlohmann::ordered_json& s, const std::string& key) {
    for (const auto& k : s["required"]) {
      if (k == key) return true;
    }
    return false;
  };
  EXPECT_TRUE(required(result, "position_rmse_m"));
  EXPECT_TRUE(required(result, "dir"));
  // Only some cases carry these; older suites lack the last.
  EXPECT_TRUE(result["properties"].contains("recovery_points"));
  EXPECT_FALSE(required(result, "recovery_points"));
  EXPECT_FALSE(required(result, "rmse_from_step_m"));
  EXPECT_FALSE(required(result, "first_limit_violation"));
  EXPECT_FALSE(required(c, "scenario"));
  EXPECT_TRUE(required(c, "results"));
}

// A suite with every part a case can carry.
SuiteReport FullSuite() {
  SuiteReport s;
  s.suite = "paper";
  s.policy = "models/default.ckpt";
  s.environment = "in-process ODE twin";
  s.controllers = {"policy", "pd"};
  s.largest_cycles_under_1mm = {{"policy", 16}, {"pd", 20}};
  s.wall_seconds = 12.5;
  SuiteCaseReport plain;
  plain.name = "helix3d";
  plain.group = "tracking";
  plain.trajectory = "helix3d";
  CaseResult r;
  r.episode.position_rmse = 0.4e-3;
  r.episode.max_position_error = 1.1e-3;
  r.episode.steps = 4000;
  r.episode.first_limit_violation_step = -1;
  r.episode.max_joint_rate = sim::Vector3(1.0, 2.0, 3.0);
  r.dir = "cases/helix3d/policy";
  plain.results["policy"] = r;
  plain.results["pd"] = r;
  SuiteCaseReport impulse = plain;
  impulse.name = "impulse";
  impulse.group = "disturbance";
  impulse.scenario = "scenarios/impulse.yaml";
  impulse.windows = std::vector<ScenarioWindow>{{"push", 100, 150}, {"load", 0, std::nullopt}};
  impulse.mass_scale = sim::Vector3::Constant(1.2);
  impulse.results["policy"].window = WindowFigures{0.03, 0.5e-3, std::nullopt};
  impulse.results["pd"].window = WindowFigures{0.04, 0.6e-3, 35};
  impulse.results["pd"].from_step = RmseFromStep{0.7e-3, 500};
  s.cases = {plain, impulse};
  return s;
}

TEST(ResultSchemaTest, ASuiteReadBackIsTheSuiteWritten) {
  const json written = SuiteJson(FullSuite());
  EXPECT_FALSE(written["cases"][0].contains("scenario"));
  EXPECT_FALSE(written["cases"][0]["results"]["pd"].contains("recovery_points"));
  EXPECT_TRUE(written["cases"][1]["results"]["policy"]["recovery_points"].is_null());
  EXPECT_EQ(written["cases"][1]["windows"][1]["end_step"], nullptr);
  const SuiteReport read = ReadSuiteReport(written, "suite.json");
  EXPECT_EQ(SuiteJson(read), written);
  ASSERT_TRUE(read.cases[1].results.at("pd").window);
  EXPECT_EQ(*read.cases[1].results.at("pd").window->recovery_points, 35);
  EXPECT_FALSE(read.cases[0].results.at("pd").window);
}

TEST(ResultSchemaTest, ANewerWritersKeysPassAndAMissingFigureIsNamed) {
  json doc = SuiteJson(FullSuite());
  doc["cases"][0]["results"]["policy"]["a_figure_from_later"] = 1;
  doc["a_key_from_later"] = "x";
  EXPECT_EQ(SuiteJson(ReadSuiteReport(doc, "suite.json")), SuiteJson(FullSuite()));
  // An older suite without first_limit_violation reads as none.
  doc["cases"][0]["results"]["policy"].erase("first_limit_violation");
  EXPECT_NO_THROW(ReadSuiteReport(doc, "suite.json"));
  doc["cases"][0]["results"]["policy"].erase("max_position_error_m");
  try {
    ReadSuiteReport(doc, "old/suite.json");
    FAIL() << "read a result without its max_position_error_m";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "old/suite.json: cases[0].results.policy.max_position_error_m: missing");
  }
}

TEST(ResultSchemaTest, ASummaryCarriesItsDeploymentOnlyWhenDeployed) {
  EvaluationSummary s;
  s.controller = "pd";
  json doc = util::ToJsonObject(s);
  EXPECT_FALSE(doc.contains("deployed"));
  EXPECT_FALSE(doc.contains("stale_periods"));
  s.deployment = DeploymentSummary{true, 0.01, 0.006, CommandFigures{1e-4, 2e-4, 3e-4, 2, 1}};
  doc = util::ToJsonObject(s);
  EXPECT_EQ(doc["deployed"], true);
  EXPECT_EQ(doc["stale_periods"], 2);
  EXPECT_DOUBLE_EQ(doc["agent_delay_s"].get<double>(), 0.006);
  EvaluationSummary read;
  util::ReadFields(doc, "", &read, util::JsonReadRules{true, false});
  EXPECT_EQ(util::ToJsonObject(read), doc);
}

TEST(ResultSchemaTest, StagesAndTimingRoundTrip) {
  StagesRecord stages;
  stages.finished = true;
  stages.stages = {{1, "threshold", true, 1e-3, 300}, {2, "episode limit", false, 0.5e-3, 200}};
  StagesRecord read;
  util::ReadFields(util::ToJsonObject(stages), "", &read, util::JsonReadRules{true, false});
  EXPECT_EQ(util::ToJsonObject(read), util::ToJsonObject(stages));
  TimingRecord timing;
  timing.twins = 2;
  timing.times.update = 3.5;
  timing.pair2_updates = 7;
  const json t = util::ToJsonObject(timing);
  EXPECT_DOUBLE_EQ(t["seconds"]["update"].get<double>(), 3.5);
  EXPECT_EQ(t["updates"]["pair2"], 7);
  TimingRecord timing_read;
  util::ReadFields(t, "", &timing_read, util::JsonReadRules{true, false});
  EXPECT_EQ(util::ToJsonObject(timing_read), t);
}

}  // namespace
}  // namespace armtwin::agent
