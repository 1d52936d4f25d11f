// A fleet over DDS: agent_service training on several twin_service
// processes at once (--twins, --fleet) and the suite spread over them,
// against the same in-process (--envs), each test on its own domain
// (140-142).

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "process.h"
#include "test_util.h"

namespace armtwin::testing {
namespace {

namespace fs = std::filesystem;

// A short run whose arm limits are out of reach (every episode runs to its
// end); the same file configures the twins (arm:, twin:) and the agent.
const char kConfig[] = R"(seed: 4
checkpoint_every: 1
arm: {velocity_limit: [1000, 1000, 1000], position_min: [-100, -100, -100], position_max: [100, 100, 100]}
task:
  action_scale: [0.2, 0.6, 0.12]
  observation: {error_scale: 0.01, rate_scale: 0.1, integral_scale: 0.01, desired: true}
pair1: &pair {gamma: 0.9, actor_lr: 1.0e-4, critic_lr: 1.0e-3, batch_size: 32, buffer_size: 5000, warmup_steps: 50,
              n_step: 3, noise: ou}
pair2: *pair
stage1: {trajectory: circle2d, threshold: 0.00001, max_episodes: 3, points: 100}
stage2: {trajectory: helix3d, threshold: 0.00001, max_episodes: 3, points: 300, evaluate_every: 2}
)";


// suite.json without what names the twins or the time: the environment,
// the wall time, and each result's directory (under OUT).
nlohmann::json SuiteFigures(const std::string& suite_dir) {
  nlohmann::json suite = nlohmann::json::parse(ReadText(suite_dir + "/suite.json"));
  suite.erase("environment");
  suite.erase("wall_seconds");
  for (auto& c : suite["cases"]) {
    if (c.contains("scenario")) c.erase("scenario");
    for (auto& [controller, result] : c["results"].items()) result.erase("dir");
  }
  return suite;
}

// Every trace.csv of a suite, case/controller -> text.
std::vector<std::pair<std::string, std::string>> Traces(const std::string& suite_dir) {
  std::vector<std::pair<std::string, std::string>> traces;
  for (const auto& entry : fs::recursive_directory_iterator(suite_dir + "/cases")) {
    if (entry.path().filename() != "trace.csv") continue;
    traces.emplace_back(fs::relative(entry.path(), suite_dir).string(), ReadText(entry.path().string()));
  }
  std::sort(traces.begin(), traces.end());
  return traces;
}

TEST(FleetServiceTest, TrainingOnTwoTwinsOverDdsIsTwoInProcessTwinsBitForBit) {
  const std::string dir = TestDir();
  std::ofstream(dir + "/config.yaml") << kConfig;
  const std::string config = dir + "/config.yaml";
  std::string out;
  ASSERT_EQ(RunTool("agent_service", {"train", "--config", config, "--in-process", "--envs", "2", "--domain", "140",
                                      "--out", dir + "/local"},
                    dir + "/local.log", &out),
            0)
      << out;
  Process a("twin_service", {"--twin", "armA", "--domain", "140", "--config", config}, dir + "/armA.log");
  Process b("twin_service", {"--twin", "armB", "--domain", "140", "--config", config}, dir + "/armB.log");
  ASSERT_EQ(WaitForTwin(dir, 140, "armA"), 0) << a.log();
  ASSERT_EQ(WaitForTwin(dir, 140, "armB"), 0) << b.log();
  ASSERT_EQ(RunTool("agent_service", {"train", "--config", config, "--twins", "armA,armB", "--domain", "140", "--out",
                                      dir + "/dds"},
                    dir + "/dds.log", &out, std::chrono::minutes(3)),
            0)
      << out << a.log() << b.log();
  // Six episodes, three a twin, in the twins' order.
  const std::string local = MetricsWithoutTimes(dir + "/local/metrics.csv");
  EXPECT_EQ(std::count(local.begin(), local.end(), '\n'), 7);
  EXPECT_EQ(local, MetricsWithoutTimes(dir + "/dds/metrics.csv"));
  EXPECT_EQ(ReadText(dir + "/local/policy.ckpt"), ReadText(dir + "/dds/policy.ckpt"))
      << "two twins over DDS and two in-process trained different policies";
  // Both twins ran episodes: each stage's three in rounds of two and one,
  // so armA four (and stage 2's check), armB two.
  for (const auto& [twin, episodes] : {std::pair<std::string, int>{"armA", 5}, {"armB", 2}}) {
    std::optional<TwinStatus> status;
    ASSERT_EQ(WaitForTwin(dir, 140, twin, 0, 60.0, &status, &out), 0) << out;
    ASSERT_TRUE(status.has_value()) << out;
    EXPECT_EQ(status->resets_accepted, episodes) << twin;
    EXPECT_EQ(status->commands_rejected + status->resets_rejected, 0) << twin;
  }
}

// A fleet file gives one twin a scenario and a mass scale of its own: over
// DDS that twin takes the loads (released at the end), the other none, and the training is the in-process one with the same file.
TEST(FleetServiceTest, EachTwinOfAFleetFileTrainsUnderItsOwnSettings) {
  const std::string dir = TestDir();
  std::ofstream(dir + "/config.yaml") << kConfig;
  const std::string config = dir + "/config.yaml";
  std::ofstream(dir + "/loads.yaml") << "disturbances:\n  - {id: loads, kind: ee_wrench, shape: random_hold, "
                                        "values: [0, 0, 0, 0.05, 0.05, 0], hold_steps: 30, seed: 9}\n";
  std::ofstream(dir + "/fleet.yaml") << "twins:\n  - id: armC\n"
                                        "  - {id: armD, scenario: loads.yaml, mass_scale: [1.1, 1.2, 1.3]}\n";
  std::string out;
  ASSERT_EQ(RunTool("agent_service", {"train", "--config", config, "--in-process", "--fleet", dir + "/fleet.yaml",
                                      "--domain", "141", "--out", dir + "/local"},
                    dir + "/local.log", &out),
            0)
      << out;
  ASSERT_EQ(RunTool("agent_service", {"train", "--config", config, "--in-process", "--envs", "2", "--domain", "141",
                                      "--out", dir + "/plain"},
                    dir + "/plain.log", &out),
            0)
      << out;
  EXPECT_NE(ReadText(dir + "/local/policy.ckpt"), ReadText(dir + "/plain/policy.ckpt")) << "the settings do act";
  EXPECT_EQ(ReadText(dir + "/local/fleet/twin-1.yaml"), ReadText(dir + "/loads.yaml")) << "the run keeps them";

  Process c("twin_service", {"--twin", "armC", "--domain", "141", "--config", config}, dir + "/armC.log");
  Process d("twin_service", {"--twin", "armD", "--domain", "141", "--config", config}, dir + "/armD.log");
  ASSERT_EQ(WaitForTwin(dir, 141, "armC"), 0) << c.log();
  ASSERT_EQ(WaitForTwin(dir, 141, "armD"), 0) << d.log();
  ASSERT_EQ(RunTool("agent_service", {"train", "--config", config, "--fleet", dir + "/fleet.yaml", "--domain", "141",
                                      "--out", dir + "/dds"},
                    dir + "/dds.log", &out, std::chrono::minutes(3)),
            0)
      << out << c.log() << d.log();
  // armD took the loads (and they were released at the end), armC none.
  std::optional<TwinStatus> status;
  ASSERT_EQ(WaitForTwin(dir, 141, "armC", 0, 60.0, &status, &out), 0) << out;
  ASSERT_TRUE(status.has_value()) << out;
  EXPECT_EQ(status->disturbances_accepted, 0);
  ASSERT_EQ(WaitForTwin(dir, 141, "armD", 0, 60.0, &status, &out), 0) << out;
  ASSERT_TRUE(status.has_value()) << out;
  EXPECT_EQ(status->disturbances_accepted, 2);  // the loads, and their cancel at the end
  EXPECT_EQ(status->last_disturbance, "loads");
  EXPECT_EQ(status->active_disturbances, 0) << "released at the end";
  EXPECT_EQ(MetricsWithoutTimes(dir + "/local/metrics.csv"), MetricsWithoutTimes(dir + "/dds/metrics.csv"));
  EXPECT_EQ(ReadText(dir + "/local/policy.ckpt"), ReadText(dir + "/dds/policy.ckpt"));
}

// The suite spread over twins gives the one-twin suite: in-process, the
// whole paper suite with a policy on two twins against one; over DDS, a
// part of it on two twin_service processes against in-process.
TEST(FleetServiceTest, TheSuiteSpreadOverTwinsIsTheOneTwinSuite) {
  const std::string dir = TestDir();
  const std::string policy = std::string(ARMTWIN_SOURCE_DIR) + "/models/default.ckpt";
  std::string out;
  for (const auto& [name, envs] : {std::pair<std::string, std::string>{"one", "1"}, {"two", "2"}}) {
    ASSERT_EQ(RunTool("agent_service", {"evaluate", "--suite", "paper", "--policy", policy, "--in-process", "--envs",
                                        envs, "--domain", "142", "--out", dir + "/" + name},
                      dir + "/" + name + ".log", &out, std::chrono::minutes(10)),
              0)
        << out;
  }
  EXPECT_EQ(SuiteFigures(dir + "/one"), SuiteFigures(dir + "/two"));
  EXPECT_EQ(ReadText(dir + "/one/goals.json"), ReadText(dir + "/two/goals.json"));
  const auto traces = Traces(dir + "/one");
  EXPECT_EQ(traces.size(), 28u * 5u);
  EXPECT_TRUE(traces == Traces(dir + "/two")) << "a trace differs";

  const std::vector<std::string> part{"--suite", "paper", "--cases", "impulse,mismatch,cycles_3", "--policy", policy};
  auto args = [&](std::vector<std::string> where, const std::string& name) {
    std::vector<std::string> a{"evaluate"};
    a.insert(a.end(), part.begin(), part.end());
    a.insert(a.end(), where.begin(), where.end());
    a.insert(a.end(), {"--domain", "142", "--out", dir + "/" + name});
    return a;
  };
  ASSERT_EQ(RunTool("agent_service", args({"--in-process"}, "part"), dir + "/part.log", &out), 0) << out;
  Process e("twin_service", {"--twin", "armE", "--domain", "142"}, dir + "/armE.log");
  Process f("twin_service", {"--twin", "armF", "--domain", "142"}, dir + "/armF.log");
  ASSERT_EQ(WaitForTwin(dir, 142, "armE"), 0) << e.log();
  ASSERT_EQ(WaitForTwin(dir, 142, "armF"), 0) << f.log();
  ASSERT_EQ(RunTool("agent_service", args({"--twins", "armE,armF"}, "dds"), dir + "/dds.log", &out,
                    std::chrono::minutes(5)),
            0)
      << out << e.log() << f.log();
  EXPECT_EQ(SuiteFigures(dir + "/part"), SuiteFigures(dir + "/dds"));
  EXPECT_EQ(Traces(dir + "/part").size(), 3u * 5u);
  EXPECT_TRUE(Traces(dir + "/part") == Traces(dir + "/dds")) << "a trace differs";
  EXPECT_FALSE(fs::exists(dir + "/part/goals.json")) << "a part of the suite judges no goals";
  // Both twins ran cases, and suite.json names them both.
  const std::string environment = nlohmann::json::parse(ReadText(dir + "/dds/suite.json"))["environment"];
  EXPECT_TRUE(Contains(environment, "armE")) << environment;
  EXPECT_TRUE(Contains(environment, "armF")) << environment;
}

TEST(FleetServiceTest, FleetOptionsAreCheckedWithTheProblemNamed) {
  const std::string dir = TestDir();
  std::ofstream(dir + "/config.yaml") << kConfig;
  std::ofstream(dir + "/fleet.yaml") << "twins:\n  - {id: a}\n  - {mass_scale: [1, 1, 1]}\n";
  const auto error = [&](const std::vector<std::string>& args) {
    std::string out;
    EXPECT_NE(RunTool("agent_service", args, dir + "/bad.log", &out), 0) << out;
    return out;
  };
  const std::string config = dir + "/config.yaml";
  EXPECT_TRUE(Contains(error({"train", "--config", config, "--twins", "a,a", "--out", dir + "/x"}),
                       "twin 'a' is named twice"));
  EXPECT_TRUE(Contains(error({"train", "--config", config, "--twins", "a,b c", "--out", dir + "/x"}), "--twins"));
  EXPECT_TRUE(Contains(error({"train", "--config", config, "--envs", "2", "--out", dir + "/x"}), "--in-process"));
  EXPECT_TRUE(Contains(error({"train", "--config", config, "--fleet", dir + "/fleet.yaml", "--out", dir + "/x"}),
                       "twins[1] has no id"));
  EXPECT_TRUE(Contains(error({"train", "--config", config, "--in-process", "--envs", "3", "--fleet",
                              dir + "/fleet.yaml", "--out", dir + "/x"}),
                       "excludes"));
  EXPECT_TRUE(Contains(error({"evaluate", "--trajectory", "helix3d", "--controller", "pd", "--in-process", "--envs",
                              "2", "--out", dir + "/x"}),
                       "--twins and --envs are for --suite"));
  EXPECT_TRUE(Contains(error({"evaluate", "--suite", "paper", "--cases", "helix3d,nope", "--in-process", "--out",
                              dir + "/x"}),
                       "no case 'nope'"));
}

}  // namespace
}  // namespace armtwin::testing
