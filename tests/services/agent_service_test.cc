// agent_service as a separate process: in-process and over DDS (against a
// real twin_service), each test on its own DDS domain.

#include <cstdio>
#include <cstdlib>
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "agent/train/checkpoint.h"
#include "agent/train/training_config.h"
#include "process.h"
#include "sim/csv.h"
#include "sim/scenario.h"
#include "test_util.h"

namespace armtwin::testing {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

// A short run whose arm limits are out of reach, so every episode runs to
// its end; the same file configures the twin (arm:, twin:) and the agent.
const char kConfig[] = R"(seed: 4
checkpoint_every: 1
arm: {velocity_limit: [1000, 1000, 1000], position_min: [-100, -100, -100], position_max: [100, 100, 100]}
task:
  action_scale: [0.2, 0.6, 0.12]
  observation: {error_scale: 0.01, rate_scale: 0.1, integral_scale: 0.01, desired: true}
pair1: &pair {gamma: 0.9, actor_lr: 1.0e-4, critic_lr: 1.0e-3, batch_size: 32, buffer_size: 5000, warmup_steps: 50}
pair2: *pair
stage1: {trajectory: circle2d, threshold: 0.00001, max_episodes: 2, points: 100}
stage2: {trajectory: helix3d, threshold: 0.00001, max_episodes: 2, points: 400}
)";

// Small random tip torques about x and y, a new value every 30 steps: the
// training loads of the tests that train under a scenario.
const char kRandomTipLoads[] =
    "disturbances:\n  - {id: loads, kind: ee_wrench, shape: random_hold, "
    "values: [0, 0, 0, 0.05, 0.05, 0], hold_steps: 30, seed: 9}\n";

std::string WriteConfig(const std::string& dir, const std::string& text = kConfig) {
  std::ofstream(dir + "/config.yaml") << text;
  return dir + "/config.yaml";
}


// The episodes metrics.csv holds (its rows but the header; 0 when absent).
int Episodes(const std::string& metrics_path) {
  const std::string text = ReadText(metrics_path);
  const auto lines = std::count(text.begin(), text.end(), '\n');
  return lines > 0 ? static_cast<int>(lines) - 1 : 0;
}

// The last line of a text file.
std::string LastLine(const std::string& path) {
  std::istringstream in(ReadText(path));
  std::string line, last;
  while (std::getline(in, line)) {
    if (!line.empty()) last = line;
  }
  return last;
}

TEST(AgentServiceTest, TrainingInProcessAndOverDdsIsBitIdentical) {
  const std::string dir = TestDir();
  const std::string config = WriteConfig(dir);
  std::string out;
  ASSERT_EQ(RunTool("agent_service", {"train", "--config", config, "--in-process", "--domain", "91", "--out",
                                      dir + "/local"},
                    dir + "/local.log", &out),
            0)
      << out;
  Process twin("twin_service", {"--domain", "92", "--config", config}, dir + "/twin.log");
  ASSERT_EQ(WaitForTwin(dir, 92), 0) << twin.log();
  ASSERT_EQ(RunTool("agent_service", {"train", "--config", config, "--domain", "92", "--out", dir + "/dds"},
                    dir + "/dds.log", &out),
            0)
      << out << twin.log();
  EXPECT_NE(out.find("env steps/s"), std::string::npos);
  // It trained on that twin: one reset an episode, commands, none refused.
  std::optional<TwinStatus> status;
  ASSERT_EQ(WaitForTwin(dir, 92, "arm0", 0, 60.0, &status, &out), 0) << out;
  ASSERT_TRUE(status.has_value()) << out;
  EXPECT_EQ(status->resets_accepted, 4) << out;
  EXPECT_GT(status->commands_accepted, 0) << out;
  EXPECT_EQ(status->resets_rejected + status->commands_rejected, 0) << out;
  // Two episodes of stage 1, two of stage 2.
  const std::string local = MetricsWithoutTimes(dir + "/local/metrics.csv");
  EXPECT_EQ(std::count(local.begin(), local.end(), '\n'), 5);
  EXPECT_EQ(Episodes(dir + "/dds/metrics.csv"), 4);
  EXPECT_EQ(LastLine(dir + "/dds/metrics.csv").substr(0, 2), "2,");
  EXPECT_EQ(local, MetricsWithoutTimes(dir + "/dds/metrics.csv"));
  EXPECT_EQ(ReadText(dir + "/local/policy.ckpt"), ReadText(dir + "/dds/policy.ckpt"))
      << "the policies trained in-process and over DDS differ";
}

// Training under draws from the load envelope: over DDS the trainer
// publishes each episode's draw to the twin and withdraws it at the
// episode's end, and the training is the in-process one bit for bit. Stage
// 1 on time under the scenario and a draw (stageN.envelope_fraction);
// stage 2 a period late, calm but for a draw of its own
// (late_envelope_fraction: EpisodeReset.undisturbed_except). The draws act
// (the run without them differs) and none is left held.
TEST(AgentServiceTest, TrainingUnderEnvelopeDrawsIsTheSameOverDds) {
  const std::string dir = TestDir();
  std::string text = kConfig;
  text.replace(text.find("max_episodes: 2, points: 100"), 28, "max_episodes: 2, points: 100, envelope_fraction: 1");
  std::string plain = text;
  text.replace(text.find("max_episodes: 2, points: 400"), 28,
               "max_episodes: 2, points: 400, command_delays: [0.01], late_calm_fraction: 1, "
               "late_envelope_fraction: 1");
  plain.replace(plain.find("max_episodes: 2, points: 400"), 28,
                "max_episodes: 2, points: 400, command_delays: [0.01], late_calm_fraction: 1");
  const std::string config = WriteConfig(dir, text);
  std::ofstream(dir + "/loads.yaml") << kRandomTipLoads;
  std::string out;
  ASSERT_EQ(RunTool("agent_service", {"train", "--config", config, "--scenario", dir + "/loads.yaml", "--in-process",
                                      "--out", dir + "/local"},
                    dir + "/local.log", &out),
            0)
      << out;
  std::ofstream(dir + "/calm.yaml") << plain;
  ASSERT_EQ(RunTool("agent_service", {"train", "--config", dir + "/calm.yaml", "--scenario", dir + "/loads.yaml",
                                      "--in-process", "--out", dir + "/calm"},
                    dir + "/calm.log", &out),
            0)
      << out;
  // Stage 1 is the same in both; stage 2's late episodes differ by their draws.
  const std::string local = MetricsWithoutTimes(dir + "/local/metrics.csv");
  const std::string calm = MetricsWithoutTimes(dir + "/calm/metrics.csv");
  EXPECT_EQ(local.substr(0, local.find("\n2,")), calm.substr(0, calm.find("\n2,")));
  EXPECT_NE(local, calm);
  Process twin("twin_service", {"--domain", "155", "--config", config}, dir + "/twin.log");
  ASSERT_EQ(WaitForTwin(dir, 155), 0) << twin.log();
  ASSERT_EQ(RunTool("agent_service", {"train", "--config", config, "--scenario", dir + "/loads.yaml", "--domain", "155",
                                      "--out", dir + "/dds"},
                    dir + "/dds.log", &out),
            0)
      << out << twin.log();
  EXPECT_EQ(Episodes(dir + "/dds/metrics.csv"), 4);
  EXPECT_EQ(MetricsWithoutTimes(dir + "/local/metrics.csv"), MetricsWithoutTimes(dir + "/dds/metrics.csv"));
  EXPECT_EQ(ReadText(dir + "/local/policy.ckpt"), ReadText(dir + "/dds/policy.ckpt"));
  std::optional<TwinStatus> status;
  ASSERT_EQ(WaitForTwin(dir, 155, "arm0", 0, 60.0, &status, &out), 0) << out;
  ASSERT_TRUE(status.has_value()) << out;
  EXPECT_EQ(status->active_disturbances, 0) << out;  // the scenario's withdrawn at the end too
  EXPECT_GT(status->disturbances_accepted, 4) << out;
  EXPECT_EQ(status->resets_rejected, 0) << out;
}

// Training under random_hold loads: in-process with --scenario, and over DDS
// with the loads published by a separate disturbance_service and training
// held back until the twin has them. The same loads every episode in both
// (drawn from seed, episode and block), so the same training bit for bit.
TEST(AgentServiceTest, TrainingUnderDisturbanceServiceLoadsIsTheSameOverDds) {
  const std::string dir = TestDir();
  // Stage 2's checks on the calm arm: over DDS the resets ask the twin.
  std::string text = kConfig;
  text.replace(text.find("max_episodes: 2, points: 400"), 28,
               "max_episodes: 2, points: 400, evaluate_every: 1, evaluate_undisturbed: true");
  const std::string config = WriteConfig(dir, text);
  std::ofstream(dir + "/loads.yaml") << kRandomTipLoads;
  std::string out;
  ASSERT_EQ(RunTool("agent_service", {"train", "--config", config, "--scenario", dir + "/loads.yaml",
                                      "--in-process", "--domain", "88", "--out", dir + "/local"},
                    dir + "/local.log", &out),
            0)
      << out;
  EXPECT_EQ(ReadText(dir + "/local/scenario.yaml"), ReadText(dir + "/loads.yaml")) << "the run keeps its scenario";
  // Without the loads the same seed trains differently: they do act.
  ASSERT_EQ(RunTool("agent_service", {"train", "--config", config, "--in-process", "--domain", "88", "--out",
                                      dir + "/calm"},
                    dir + "/calm.log", &out),
            0);
  EXPECT_NE(MetricsWithoutTimes(dir + "/local/metrics.csv"), MetricsWithoutTimes(dir + "/calm/metrics.csv"));

  Process twin("twin_service", {"--domain", "89", "--config", config}, dir + "/twin.log");
  ASSERT_EQ(WaitForTwin(dir, 89), 0) << twin.log();
  Process loads("disturbance_service", {"--domain", "89", "--scenario", dir + "/loads.yaml"}, dir + "/loads.log");
  ASSERT_EQ(RunTool("agent_service", {"train", "--config", config, "--domain", "89", "--wait-disturbances", "1",
                                      "--out", dir + "/dds"},
                    dir + "/dds.log", &out),
            0)
      << out << twin.log();
  // The twin held the loads, and only them; the training is the one under
  // them from the first episode on (bit for bit the in-process one).
  std::optional<TwinStatus> status;
  ASSERT_EQ(WaitForTwin(dir, 89, "arm0", 1, 60.0, &status, &out), 0) << out;
  ASSERT_TRUE(status.has_value()) << out;
  EXPECT_EQ(status->active_disturbances, 1);
  EXPECT_EQ(status->disturbances_accepted, 1);
  EXPECT_EQ(status->last_disturbance, "loads");
  EXPECT_EQ(MetricsWithoutTimes(dir + "/local/metrics.csv"), MetricsWithoutTimes(dir + "/dds/metrics.csv"));
  EXPECT_EQ(ReadText(dir + "/local/policy.ckpt"), ReadText(dir + "/dds/policy.ckpt"));

  // --wait-disturbances gives up, by name, when the twin never gets them
  // (5 s: long enough to find the twin on a loaded machine, where 1 s was
  // not, so that it is the disturbances it gives up on).
  ASSERT_EQ(RunTool("agent_service", {"train", "--config", config, "--domain", "89", "--wait-disturbances", "2",
                                      "--timeout", "5", "--out", dir + "/short"},
                    dir + "/short.log", &out),
            2);
  EXPECT_NE(out.find("--wait-disturbances: the twin holds 1 disturbance(s)"), std::string::npos) << out;
  EXPECT_EQ(Episodes(dir + "/short/metrics.csv"), 0) << "it trained without the disturbances it waited for";
}

// OUT/best.ckpt is the policy of the last stage's best check: the same
// policy a run stopped right after that check ends with.
TEST(AgentServiceTest, BestCheckpointIsThePolicyOfTheBestCheck) {
  const std::string dir = TestDir();
  std::string text = kConfig;
  text.replace(text.find("max_episodes: 2, points: 400"), 28, "max_episodes: 3, points: 120, evaluate_every: 1");
  const std::string config = WriteConfig(dir, text);
  std::string out;
  ASSERT_EQ(RunTool("agent_service", {"train", "--config", config, "--in-process", "--domain", "87", "--out",
                                      dir + "/full"},
                    dir + "/full.log", &out),
            0)
      << out;
  ASSERT_TRUE(fs::exists(dir + "/full/best.ckpt"));
  // The stage-2 episode of the best check.
  std::istringstream metrics(ReadText(dir + "/full/metrics.csv"));
  std::string line;
  std::getline(metrics, line);
  int best_episode = 0;
  double best = 1e9;
  while (std::getline(metrics, line)) {
    std::vector<std::string> f;
    std::istringstream row(line);
    for (std::string x; std::getline(row, x, ',');) f.push_back(x);
    ASSERT_GE(f.size(), 13u) << line;
    // Only checks that ran the whole 120 points (119 steps) are candidates.
    if (f[0] == "2" && !f[12].empty() && f[13] == "119" && std::stod(f[12]) < best) {
      best = std::stod(f[12]);
      best_episode = std::stoi(f[2]);
    }
  }
  ASSERT_GT(best_episode, 0);
  ASSERT_EQ(RunTool("agent_service", {"train", "--config", config, "--in-process", "--domain", "87", "--set",
                                      "stage2.max_episodes=" + std::to_string(best_episode), "--out", dir + "/cut"},
                    dir + "/cut.log", &out),
            0)
      << out;
  for (const std::string& policy : {dir + "/full/best.ckpt", dir + "/cut/policy.ckpt"}) {
    const std::string eval = dir + (policy.find("best") != std::string::npos ? "/eval_best" : "/eval_cut");
    ASSERT_EQ(RunTool("agent_service", {"evaluate", "--policy", policy, "--trajectory", "circle3d", "--in-process",
                                        "--domain", "87", "--out", eval},
                      dir + "/eval.log", &out),
              0)
        << out;
  }
  const nlohmann::json best_json = nlohmann::json::parse(ReadText(dir + "/full/best.json"));
  EXPECT_EQ(best_json["stage_episode"].get<int>(), best_episode);
  EXPECT_EQ(best_json["evaluation_rmse_m"].get<double>(), best);
  EXPECT_EQ(ReadText(dir + "/eval_best/trace.csv"), ReadText(dir + "/eval_cut/trace.csv"))
      << "best.ckpt is not the policy of stage-2 episode " << best_episode;
  EXPECT_NE(ReadText(dir + "/cut/config.yaml").find("max_episodes: " + std::to_string(best_episode)), std::string::npos)
      << "--set is not in the run's config.yaml";
}

TEST(AgentServiceTest, EvaluateWritesSummaryAndTraceWithTheScenario) {
  const std::string dir = TestDir();
  const std::string config = WriteConfig(dir);
  std::string out;
  ASSERT_EQ(RunTool("agent_service", {"train", "--config", config, "--in-process", "--domain", "93", "--out",
                                      dir + "/run"},
                    dir + "/train.log", &out),
            0)
      << out;
  std::ofstream(dir + "/scenario.yaml")
      << "disturbances:\n  - {id: kick, kind: joint_torque, values: [0, 0.05, 0], start_step: 10, end_step: 20}\n";
  for (const bool dds : {false, true}) {
    const std::string eval = dir + (dds ? "/eval_dds" : "/eval_local");
    std::vector<std::string> args = {"evaluate", "--policy", dir + "/run/policy.ckpt", "--trajectory", "circle3d",
                                     "--scenario", dir + "/scenario.yaml", "--domain", "94", "--out", eval};
    std::unique_ptr<Process> twin;
    if (dds) {
      twin = std::make_unique<Process>("twin_service", std::vector<std::string>{"--domain", "94", "--config", config},
                                       dir + "/twin.log");
    } else {
      args.push_back("--in-process");
    }
    ASSERT_EQ(RunTool("agent_service", args, dir + "/eval.log", &out), 0) << out;
    const nlohmann::json summary = nlohmann::json::parse(ReadText(eval + "/summary.json"));
    // An untrained policy may fling the arm out of even these limits before
    // the end; the trace has a row for every step it took.
    const int steps = summary["steps"].get<int>();
    EXPECT_GT(steps, 20);
    EXPECT_LE(steps, 1999);
    EXPECT_GT(summary["position_rmse_m"].get<double>(), 0.0);
    EXPECT_GE(summary["max_position_error_m"].get<double>(), summary["position_rmse_m"].get<double>());
    // What acted, as the twin held it: the scenario's one load, brought.
    ASSERT_EQ(summary["disturbances"].size(), 1u) << summary.dump();
    const nlohmann::json& kick = summary["disturbances"][0];
    EXPECT_EQ(kick["id"], "kick");
    EXPECT_EQ(kick["kind"], "joint_torque");
    EXPECT_EQ(kick["start_step"], 10);
    EXPECT_EQ(kick["end_step"], 20);
    EXPECT_EQ(kick["values"][1], 0.05);
    EXPECT_TRUE(kick["brought"].get<bool>());
    EXPECT_EQ(kick["publisher"], dds ? "agent_service:arm0" : "") << kick.dump();
    EXPECT_EQ(summary["foreign_disturbances"], 0);
    const Eigen::MatrixXd trace = sim::ReadCsvColumns(eval + "/trace.csv", {"step", "position_error_m", "dist2"});
    ASSERT_EQ(trace.rows(), steps);
    for (Eigen::Index k = 0; k < trace.rows(); ++k) {
      // Row k is the state after period k (step k + 1) and its disturbance.
      const bool in_window = k >= 10 && k < 20;
      EXPECT_EQ(trace(k, 2), in_window ? 0.05 : 0.0) << (dds ? "dds" : "local") << " row " << k;
    }
  }
  EXPECT_EQ(ReadText(dir + "/eval_local/trace.csv"), ReadText(dir + "/eval_dds/trace.csv"));
}

// Loads another client left on the twin (a disturbance_service since
// stopped: they outlive it by design) act on an evaluation: it names them
// on its line and in summary.json, with who published them; --require-calm
// refuses to run under them; twinctl cancel of an id the twin does not
// hold says so (exit 3) and sends nothing. Domain 152.
TEST(AgentServiceTest, LoadsLeftOnTheTwinAreRecordedAndACalmEvaluationRefusesThem) {
  const std::string dir = TestDir();
  const std::string domain = "152";
  Process twin("twin_service", {"--domain", domain}, dir + "/twin.log");
  {
    Process loads("disturbance_service", {"--scenario", std::string(ARMTWIN_SOURCE_DIR) + "/scenarios/fig7_impulse.yaml", "--domain", domain},
                  dir + "/loads.log");
    ASSERT_EQ(WaitForTwin(dir, 152, "arm0", 1), 0) << twin.log() << loads.log();
    EXPECT_EQ(loads.Stop(SIGTERM), 0);
  }
  std::string out;
  EXPECT_EQ(RunTool("twinctl", {"cancel", "--domain", domain, "--id", "nosuch"}, dir + "/nosuch.log", &out), 3) << out;
  EXPECT_NE(out.find("holds no disturbance 'nosuch'"), std::string::npos) << out;
  const auto evaluate = [&](const std::string& name, std::vector<std::string> extra) {
    std::vector<std::string> args = {"evaluate", "--controller", "pd", "--trajectory", "helix3d", "--domain", domain,
                                     "--out", dir + "/" + name};
    args.insert(args.end(), extra.begin(), extra.end());
    return RunTool("agent_service", args, dir + "/" + name + ".log", &out);
  };
  ASSERT_EQ(evaluate("loaded", {}), 0) << out;
  EXPECT_NE(out.find("under 1 disturbance(s) it did not bring ('fig7_impulse'"), std::string::npos) << out;
  const nlohmann::json loaded = nlohmann::json::parse(ReadText(dir + "/loaded/summary.json"));
  EXPECT_EQ(loaded["scenario"], "");
  EXPECT_EQ(loaded["foreign_disturbances"], 1);
  ASSERT_EQ(loaded["disturbances"].size(), 1u) << loaded.dump();
  const nlohmann::json& left = loaded["disturbances"][0];
  EXPECT_EQ(left["id"], "fig7_impulse");
  EXPECT_EQ(left["shape"], "impulse");
  EXPECT_EQ(left["start_step"], 500);
  EXPECT_EQ(left["end_step"], 550);
  EXPECT_FALSE(left["brought"].get<bool>());
  EXPECT_EQ(left["publisher"].get<std::string>().rfind("disturbance_service", 0), 0u) << left.dump();

  EXPECT_EQ(evaluate("calm", {"--require-calm"}), 1) << out;
  EXPECT_NE(out.find("holds 1 disturbance(s) this evaluation did not bring"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir + "/calm/summary.json"));

  ASSERT_EQ(RunTool("twinctl", {"cancel", "--domain", domain, "--id", "fig7_impulse"}, dir + "/cancel.log", &out), 0)
      << out;
  ASSERT_EQ(evaluate("calm_again", {"--require-calm"}), 0) << out;
  const nlohmann::json calm = nlohmann::json::parse(ReadText(dir + "/calm_again/summary.json"));
  EXPECT_EQ(calm["foreign_disturbances"], 0);
  EXPECT_TRUE(calm["disturbances"].empty());
  // The same with less error than under the impulse.
  EXPECT_LT(calm["position_rmse_m"].get<double>(), loaded["position_rmse_m"].get<double>());
}

TEST(AgentServiceTest, ResumeAfterAnInterruptionEndsWhereAnUninterruptedRunEnds) {
  const std::string dir = TestDir();
  std::string text = kConfig;
  // Long enough (some 30 ms an episode here) that the interrupt, sent at the
  // first checkpoint, comes well before the end.
  text.replace(text.find("max_episodes: 2, points: 400"), 28, "max_episodes: 60, points: 400");
  const std::string config = WriteConfig(dir, text);
  std::string out;
  ASSERT_EQ(RunTool("agent_service", {"train", "--config", config, "--in-process", "--domain", "95", "--out",
                                      dir + "/straight"},
                    dir + "/straight.log", &out),
            0);
  // Two episodes of stage 1 and sixty of stage 2.
  const int budget = 62;
  ASSERT_EQ(Episodes(dir + "/straight/metrics.csv"), budget);
  Process interrupted("agent_service", {"train", "--config", config, "--in-process", "--domain", "95", "--out",
                                        dir + "/resumed"},
                      dir + "/interrupted.log");
  // Let it train an episode (its first checkpoint), then interrupt it.
  for (const auto deadline = std::chrono::steady_clock::now() + 120s;
       interrupted.running() && !fs::exists(dir + "/resumed/checkpoint.ckpt") &&
       std::chrono::steady_clock::now() < deadline;) {
    std::this_thread::sleep_for(10ms);
  }
  ASSERT_TRUE(fs::exists(dir + "/resumed/checkpoint.ckpt")) << interrupted.log();
  const int code = interrupted.Stop(SIGINT, 60000ms);
  // The interrupt arrived before the run finished: it stopped by it (130),
  // short of its budget; otherwise the resume below would prove nothing.
  ASSERT_EQ(code, 130) << "the run was not interrupted (it finished, or failed, first): " << interrupted.log();
  const int done = Episodes(dir + "/resumed/metrics.csv");
  EXPECT_GE(done, 1);
  ASSERT_LT(done, budget) << "the interrupted run trained every episode";
  EXPECT_NE(interrupted.log().find("resume with --resume"), std::string::npos);
  ASSERT_EQ(RunTool("agent_service", {"train", "--resume", "--in-process", "--domain", "95", "--out", dir + "/resumed"},
                    dir + "/resume.log", &out),
            0)
      << out;
  EXPECT_EQ(Episodes(dir + "/resumed/metrics.csv"), budget);
  EXPECT_EQ(ReadText(dir + "/straight/policy.ckpt"), ReadText(dir + "/resumed/policy.ckpt"));
  EXPECT_EQ(MetricsWithoutTimes(dir + "/straight/metrics.csv"), MetricsWithoutTimes(dir + "/resumed/metrics.csv"));
}

// train --resume --set: the stages' keys can change from the checkpoint on
// (a curriculum carried on with new delays, episodes, loads), and the run
// records them; a key the networks were made from cannot.
TEST(AgentServiceTest, AResumeCanChangeTheStagesAndNothingElse) {
  const std::string dir = TestDir();
  std::string text = kConfig;
  text.replace(text.find("max_episodes: 2, points: 400"), 28, "max_episodes: 60, points: 400");
  const std::string config = WriteConfig(dir, text);
  const std::string run = dir + "/run";
  Process interrupted("agent_service", {"train", "--config", config, "--in-process", "--domain", "154", "--out", run},
                      dir + "/interrupted.log");
  for (const auto deadline = std::chrono::steady_clock::now() + 120s;
       interrupted.running() && !fs::exists(run + "/checkpoint.ckpt") && std::chrono::steady_clock::now() < deadline;) {
    std::this_thread::sleep_for(10ms);
  }
  ASSERT_TRUE(fs::exists(run + "/checkpoint.ckpt")) << interrupted.log();
  ASSERT_EQ(interrupted.Stop(SIGINT, 60000ms), 130) << interrupted.log();
  ASSERT_LT(Episodes(run + "/metrics.csv"), 62);
  std::string out;
  // A key outside the stages: refused, named, and the run left as it was.
  const std::string before = ReadText(run + "/checkpoint.ckpt");
  EXPECT_EQ(RunTool("agent_service", {"train", "--resume", "--in-process", "--domain", "154", "--out", run, "--set",
                                      "pair1.gamma=0.5"},
                    dir + "/refused.log", &out),
            1);
  EXPECT_NE(out.find("--set 'pair1.gamma=0.5' on --resume: only stage1.* and stage2.*"), std::string::npos) << out;
  EXPECT_EQ(ReadText(run + "/checkpoint.ckpt"), before);
  // Stage 2 made longer: the run trains to the new limit and says so.
  ASSERT_EQ(RunTool("agent_service", {"train", "--resume", "--in-process", "--domain", "154", "--out", run, "--set",
                                      "stage2.max_episodes=70"},
                    dir + "/resume.log", &out),
            0)
      << out;
  EXPECT_EQ(Episodes(run + "/metrics.csv"), 72);
  EXPECT_EQ(agent::ParseTrainingConfig(ReadText(run + "/config.yaml")).stage2.max_episodes, 70);
  EXPECT_EQ(agent::ParseTrainingConfig(agent::ReadCheckpointConfig(run + "/checkpoint.ckpt")).stage2.max_episodes, 70);
}

TEST(AgentServiceTest, SaysSoWhenTheTwinStopsAnswering) {
  const std::string dir = TestDir();
  std::string text = kConfig;
  text.replace(text.find("max_episodes: 2, points: 400"), 28, "max_episodes: 50, points: 400");
  const std::string config = WriteConfig(dir, text);
  auto twin = std::make_unique<Process>("twin_service", std::vector<std::string>{"--domain", "96", "--config", config},
                                        dir + "/twin.log");
  ASSERT_EQ(WaitForTwin(dir, 96), 0) << twin->log();
  Process agent("agent_service",
                {"train", "--config", config, "--domain", "96", "--timeout", "2", "--reconnect-timeout", "1", "--out",
                 dir + "/run"},
                dir + "/agent.log");
  // Kill the twin once training is under way: an episode is in metrics.csv.
  for (const auto deadline = std::chrono::steady_clock::now() + 120s;
       agent.running() && Episodes(dir + "/run/metrics.csv") < 1 && std::chrono::steady_clock::now() < deadline;) {
    std::this_thread::sleep_for(10ms);
  }
  ASSERT_GE(Episodes(dir + "/run/metrics.csv"), 1) << agent.log();
  twin->Stop(SIGKILL);
  ASSERT_TRUE(agent.WaitExit(15000ms)) << agent.log();
  EXPECT_EQ(agent.exit_code(), 2) << agent.log();
  EXPECT_NE(agent.log().find("did not answer"), std::string::npos) << agent.log();
  EXPECT_NE(agent.log().find("waiting up to 1 s"), std::string::npos) << agent.log();
  EXPECT_NE(agent.log().find("nothing was trained on a stale state"), std::string::npos);
  // And with no twin at all it says so up front.
  std::string out;
  EXPECT_EQ(RunTool("agent_service", {"train", "--config", config, "--domain", "97", "--timeout", "1", "--out",
                                      dir + "/none"},
                    dir + "/none.log", &out),
            2);
  EXPECT_NE(out.find("no twin 'arm0' answered on DDS domain 97"), std::string::npos) << out;
}

// twin_service killed (SIGKILL) in the middle of stage 2 and a new one
// started: the agent waits for it, runs the interrupted episode again from
// its reset with the learner as it was before it, and ends with the policy
// of a training that was never interrupted, bit for bit (the in-process one:
// over DDS they are the same). Domains 80 (DDS) and 86 (in-process).
TEST(AgentServiceTest, TrainingGoesOnWhenItsTwinIsRestarted) {
  const std::string dir = TestDir();
  std::string text = kConfig;
  text.replace(text.find("max_episodes: 2, points: 400"), 28, "max_episodes: 40, points: 400");
  constexpr int kEpisodes = 42;
  const std::string config = WriteConfig(dir, text);
  std::string out;
  ASSERT_EQ(RunTool("agent_service", {"train", "--config", config, "--in-process", "--domain", "86", "--out",
                                      dir + "/local"},
                    dir + "/local.log", &out),
            0)
      << out;
  const std::vector<std::string> twin_args = {"--domain", "80", "--config", config};
  auto twin = std::make_unique<Process>("twin_service", twin_args, dir + "/twin1.log");
  ASSERT_EQ(WaitForTwin(dir, 80), 0) << twin->log();
  Process agent("agent_service",
                {"train", "--config", config, "--domain", "80", "--timeout", "2", "--reconnect-timeout", "60", "--out",
                 dir + "/dds"},
                dir + "/agent.log");
  // Kill the twin once stage 2 is under way: a stage-2 episode is in metrics.csv.
  for (const auto deadline = std::chrono::steady_clock::now() + 120s;
       agent.running() && LastLine(dir + "/dds/metrics.csv").substr(0, 2) != "2," &&
       std::chrono::steady_clock::now() < deadline;) {
    std::this_thread::sleep_for(5ms);
  }
  ASSERT_EQ(LastLine(dir + "/dds/metrics.csv").substr(0, 2), "2,") << agent.log();
  // A little later, in the middle of the next episode (they last about 0.1 s).
  std::this_thread::sleep_for(40ms);
  const int episodes_at_kill = Episodes(dir + "/dds/metrics.csv");
  ASSERT_LT(episodes_at_kill, kEpisodes - 5) << "the training was nearly over before the twin could be killed";
  twin->Stop(SIGKILL);
  std::this_thread::sleep_for(500ms);
  twin = std::make_unique<Process>("twin_service", twin_args, dir + "/twin2.log");
  ASSERT_TRUE(agent.WaitExit(120000ms)) << agent.log();
  ASSERT_EQ(agent.exit_code(), 0) << agent.log();
  EXPECT_NE(agent.log().find("lost a twin"), std::string::npos) << agent.log();
  // The new twin trained the rest: the interrupted episode again and those after it.
  std::optional<TwinStatus> status;
  ASSERT_EQ(WaitForTwin(dir, 80, "arm0", 0, 60.0, &status, &out), 0) << out;
  ASSERT_TRUE(status.has_value());
  // (Another episode may have ended between the count and the kill.)
  EXPECT_GE(status->resets_accepted, kEpisodes - episodes_at_kill - 1) << out;
  EXPECT_LE(status->resets_accepted, kEpisodes - episodes_at_kill) << out;
  // Nothing of the training's was refused; the only rejections may be the
  // repeats of the lost episode's command that reached the new twin before
  // the agent saw it was new (it has no episode yet).
  EXPECT_EQ(status->resets_rejected, 0) << out;
  if (status->commands_rejected > 0) {
    EXPECT_NE(out.find("no episode yet"), std::string::npos) << out;
  }
  EXPECT_LE(status->commands_rejected, 100) << out;
  EXPECT_EQ(MetricsWithoutTimes(dir + "/local/metrics.csv"), MetricsWithoutTimes(dir + "/dds/metrics.csv"));
  EXPECT_EQ(ReadText(dir + "/local/policy.ckpt"), ReadText(dir + "/dds/policy.ckpt"))
      << "the training interrupted by the twin's restart ended elsewhere than an uninterrupted one";
  // And its policy evaluates as any other.
  ASSERT_EQ(RunTool("agent_service", {"evaluate", "--policy", dir + "/dds/policy.ckpt", "--trajectory", "helix3d",
                                      "--domain", "80", "--out", dir + "/eval"},
                    dir + "/eval.log", &out),
            0)
      << out;
  EXPECT_TRUE(fs::exists(dir + "/eval/trace.csv"));
}

// The classical baselines run through the same evaluation as a policy: over
// DDS against a twin_service exactly as in-process, and on a drifted twin
// (links 20 % heavier) while they keep Table I's model.
TEST(AgentServiceTest, BaselinesEvaluateOverDdsExactlyAsInProcess) {
  const std::string dir = TestDir();
  std::ofstream(dir + "/heavy.yaml") << "arm:\n  mass_scale: [1.2, 1.2, 1.2]\n";
  std::string out;
  for (const std::string controller : {"pd", "ctc"}) {
    for (const bool heavy : {false, true}) {
      const std::string name = controller + (heavy ? "_heavy" : "");
      std::vector<std::string> base = {"evaluate", "--controller", controller, "--trajectory", "circle3d",
                                       "--domain", "99"};
      std::vector<std::string> local = base, dds = base;
      local.insert(local.end(), {"--in-process", "--out", dir + "/" + name + "_local"});
      if (heavy) local.insert(local.end(), {"--twin-config", dir + "/heavy.yaml"});
      dds.insert(dds.end(), {"--out", dir + "/" + name + "_dds"});
      ASSERT_EQ(RunTool("agent_service", local, dir + "/local.log", &out), 0) << out;
      {
        std::vector<std::string> twin_args = {"--domain", "99"};
        if (heavy) twin_args.insert(twin_args.end(), {"--config", dir + "/heavy.yaml"});
        Process twin("twin_service", twin_args, dir + "/twin.log");
        ASSERT_EQ(RunTool("agent_service", dds, dir + "/dds.log", &out), 0) << out;
      }
      EXPECT_EQ(ReadText(dir + "/" + name + "_local/trace.csv"), ReadText(dir + "/" + name + "_dds/trace.csv"))
          << name;
      const nlohmann::json summary = nlohmann::json::parse(ReadText(dir + "/" + name + "_local/summary.json"));
      EXPECT_EQ(summary["controller"], controller);
      EXPECT_EQ(summary["steps"].get<int>(), 1999);
      // Nominal: well under a millimetre; drifted: over one.
      if (heavy) {
        EXPECT_GT(summary["position_rmse_m"].get<double>(), 1e-3) << name;
      } else {
        EXPECT_LT(summary["position_rmse_m"].get<double>(), 0.5e-3) << name;
      }
    }
  }
  EXPECT_EQ(RunTool("agent_service", {"evaluate", "--controller", "pd", "--policy", dir + "/x.ckpt", "--trajectory",
                                      "helix3d", "--in-process", "--out", dir + "/x"},
                    dir + "/bad.log", &out),
            1);
  EXPECT_NE(out.find("--policy is for --controller policy"), std::string::npos) << out;
  EXPECT_NE(RunTool("agent_service", {"evaluate", "--controller", "lqr", "--trajectory", "helix3d", "--in-process",
                                      "--out", dir + "/x"},
                    dir + "/bad.log", &out),
            0);
  EXPECT_NE(out.find("lqr"), std::string::npos) << out;
}

// The paper suite with the two baselines (no policy given), in-process:
// every case and controller present, the disturbances where the paper puts
// them, the drifted twin drifted, and the frequency sweep's summary.
TEST(AgentServiceTest, PaperSuiteRunsEveryCaseWithTheDisturbancesInPlace) {
  const std::string dir = TestDir();
  std::string out;
  // 112 episodes: about 40 s alone on 2 cores, longer beside other tests;
  // the kill is only a guard against a hang.
  ASSERT_EQ(RunTool("agent_service", {"evaluate", "--suite", "paper", "--in-process", "--domain", "90", "--out",
                                      dir + "/suite"},
                    dir + "/suite.log", &out, std::chrono::minutes(10)),
            0)
      << out;
  const nlohmann::json suite = nlohmann::json::parse(ReadText(dir + "/suite/suite.json"));
  ASSERT_EQ(suite["cases"].size(), 8u + 20u);
  // Each line names its case, not only the trajectory it runs on.
  for (const char* line : {"evaluate impulse: helix3d (pd)", "evaluate constant: helix3d (pd)",
                           "evaluate mismatch: helix3d (pd)"}) {
    EXPECT_NE(out.find(line), std::string::npos) << line << "\n" << out;
  }
  for (const auto& c : suite["cases"]) {
    for (const char* controller : {"pd", "ctc"}) {
      ASSERT_TRUE(c["results"].contains(controller)) << c["name"];
      EXPECT_GT(c["results"][controller]["steps"].get<int>(), 0) << c["name"];
    }
    EXPECT_FALSE(c["results"].contains("policy"));
  }
  // The suite's scenarios are the repository's Fig. 7 and Fig. 8 files.
  for (const auto& [name, file] : {std::pair<std::string, std::string>{"impulse", "fig7_impulse.yaml"},
                                   {"constant", "fig8_constant.yaml"}}) {
    const auto mine = sim::LoadScenario(dir + "/suite/scenarios/" + name + ".yaml", 50.0);
    const auto repo = sim::LoadScenario(std::string(ARMTWIN_SOURCE_DIR) + "/scenarios/" + file, 50.0);
    ASSERT_EQ(mine.size(), 1u);
    ASSERT_EQ(repo.size(), 1u);
    EXPECT_EQ(mine[0].id, repo[0].id);
    EXPECT_EQ(mine[0].profile.values, repo[0].profile.values);
    EXPECT_EQ(mine[0].profile.start_step, repo[0].profile.start_step);
    EXPECT_EQ(mine[0].profile.end_step, repo[0].profile.end_step);
    EXPECT_EQ(mine[0].profile.shape, repo[0].profile.shape);
  }
  // The impulse acts on points 500-549 exactly: the trace's disturbance
  // columns are non-zero on those rows (row k is period k) and zero before.
  const Eigen::MatrixXd trace =
      sim::ReadCsvColumns(dir + "/suite/cases/impulse/ctc/trace.csv", {"step", "dist1", "dist2", "dist3"});
  for (Eigen::Index k = 0; k < trace.rows(); ++k) {
    const bool on = k >= 500 && k < 550;
    EXPECT_EQ(trace.row(k).tail<3>().norm() > 0.0, on) << "row " << k;
  }
  // The drifted twin is drifted, and costs the baselines accuracy.
  const nlohmann::json drifted =
      nlohmann::json::parse(ReadText(dir + "/suite/cases/mismatch/pd/summary.json"));
  EXPECT_EQ(drifted["mass_scale"], nlohmann::json::array({1.2, 1.2, 1.2}));
  const auto rmse = [&](const std::string& name, const char* controller) {
    for (const auto& c : suite["cases"]) {
      if (c["name"] == name) return c["results"][controller]["position_rmse_m"].get<double>();
    }
    return -1.0;
  };
  EXPECT_LT(rmse("helix3d", "pd"), 0.2e-3);
  EXPECT_GT(rmse("mismatch", "pd"), 10.0 * rmse("helix3d", "pd"));
  EXPECT_EQ(suite["largest_cycles_under_1mm"]["ctc"], 20);
  // Each disturbed case carries its scenario's windows: the impulse's
  // [500, 550), the constant load's from point 0 to the end (null).
  for (const auto& c : suite["cases"]) {
    if (c["name"] == "impulse") {
      EXPECT_EQ(c["windows"], nlohmann::json::parse(R"([{"id": "fig7_impulse", "start_step": 500, "end_step": 550}])"));
    } else if (c["name"] == "constant") {
      EXPECT_EQ(c["windows"], nlohmann::json::parse(R"([{"id": "fig8_constant", "start_step": 0, "end_step": null}])"));
    } else {
      EXPECT_FALSE(c.contains("windows")) << c["name"];
    }
  }
  // The goals are the policy's: without one, no goals.json, and `goals` says why.
  EXPECT_FALSE(fs::exists(dir + "/suite/goals.json"));
  EXPECT_EQ(RunTool("agent_service", {"goals", dir + "/suite"}, dir + "/goals.log", &out), 1);
  EXPECT_NE(out.find("no policy among its controllers"), std::string::npos) << out;

  // The report from it: every section, every figure it references a real
  // PNG, and its table's numbers those of suite.json.
  const std::string script = std::string(ARMTWIN_SOURCE_DIR) + "/scripts/report.py";
  ASSERT_EQ(std::system((script + " " + dir + "/suite --note 'a test run' > " + dir + "/report.log 2>&1").c_str()), 0)
      << ReadText(dir + "/report.log");
  const std::string report = ReadText(dir + "/suite/report.md");
  for (const char* section : {"# armtwin: the paper suite", "**a test run**", "- machine:", "- commit:",
                              "## Results", "## Goals (the policy)", "## Figures",
                              "- no policy was evaluated: the goals are the policy's"}) {
    EXPECT_TRUE(Contains(report, section)) << section;
  }
  std::size_t figures = 0;
  for (std::size_t at = report.find("](figures/"); at != std::string::npos; at = report.find("](figures/", at + 1)) {
    const std::string name = report.substr(at + 2, report.find(')', at) - at - 2);
    const std::string png = ReadText(dir + "/suite/" + name);
    EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8)) << name;
    ++figures;
  }
  EXPECT_EQ(figures, 5u + 2u + 2u + 1u);  // paths of 5 tracking cases and the mismatch; 3 error plots; sweep
  // The helix row: PD+g's RMSE as suite.json has it, to the micrometre.
  char helix_pd[32];
  std::snprintf(helix_pd, sizeof(helix_pd), "%.3f", rmse("helix3d", "pd") * 1e3);
  const std::size_t row = report.find("| helix3d |");
  ASSERT_NE(row, std::string::npos);
  EXPECT_TRUE(Contains(report.substr(row, report.find('\n', row) - row), helix_pd)) << helix_pd;
  // Every table renders: a rule under each header, every row as wide as it
  // (the results' rule had five columns under a header of seven).
  const std::string check = "PYTHONPATH='" + std::string(ARMTWIN_SOURCE_DIR) +
                            "/scripts' /usr/bin/python3 -m armtwin_tools.tables check-tables '" + dir +
                            "/suite/report.md' > '" + dir + "/tables.log' 2>&1";
  EXPECT_EQ(std::system(check.c_str()), 0) << ReadText(dir + "/tables.log");
}

TEST(AgentServiceTest, BadConfigsAreRejectedWithTheKeyNamed) {
  const std::string dir = TestDir();
  std::string text = kConfig;
  text.replace(text.find("gamma: 0.9"), 10, "gamma: 1.9");
  const std::string config = WriteConfig(dir, text);
  std::string out;
  EXPECT_EQ(RunTool("agent_service", {"train", "--config", config, "--in-process", "--domain", "98", "--out",
                                      dir + "/run"},
                    dir + "/bad.log", &out),
            1);
  EXPECT_NE(out.find("pair1.gamma"), std::string::npos) << out;
  std::ofstream(dir + "/junk.ckpt") << "junk";
  EXPECT_EQ(RunTool("agent_service", {"evaluate", "--policy", dir + "/junk.ckpt", "--trajectory", "helix3d",
                                      "--in-process", "--domain", "98", "--out", dir + "/eval"},
                    dir + "/junk.log", &out),
            1);
  EXPECT_NE(out.find("not an armtwin checkpoint"), std::string::npos) << out;
}

}  // namespace
}  // namespace armtwin::testing

namespace armtwin::testing {
namespace {

// --command-delay: the reset asks the DDS twin for the delay, and the
// episode is the in-process one bit for bit; one period late, PD+g's
// tracking is worse than on time; a delay beyond two periods is refused,
// naming the key, and the twin serves on.
TEST(AgentServiceTest, ACommandDelayOverDdsIsTheInProcessOne) {
  const std::string dir = TestDir();
  std::string out;
  const std::vector<std::string> base = {"evaluate", "--controller", "pd",     "--trajectory",
                                         "circle3d", "--domain",     "144"};
  std::vector<std::string> local = base, dds = base, on_time = base;
  local.insert(local.end(), {"--command-delay", "0.01", "--in-process", "--out", dir + "/local"});
  dds.insert(dds.end(), {"--command-delay", "0.01", "--out", dir + "/dds"});
  on_time.insert(on_time.end(), {"--in-process", "--out", dir + "/on_time"});
  ASSERT_EQ(RunTool("agent_service", local, dir + "/local.log", &out), 0) << out;
  ASSERT_EQ(RunTool("agent_service", on_time, dir + "/on_time.log", &out), 0) << out;
  {
    Process twin("twin_service", {"--domain", "144"}, dir + "/twin.log");
    ASSERT_EQ(RunTool("agent_service", dds, dir + "/dds.log", &out), 0) << out;
    // The same twin, asked for a delay beyond two periods: refused, named.
    std::vector<std::string> too_late = base;
    too_late.insert(too_late.end(), {"--command-delay", "0.05", "--out", dir + "/late"});
    EXPECT_NE(RunTool("agent_service", too_late, dir + "/late.log", &out), 0);
    EXPECT_NE(out.find("twin.command_delay"), std::string::npos) << out;
  }
  EXPECT_EQ(ReadText(dir + "/local/trace.csv"), ReadText(dir + "/dds/trace.csv"));
  const auto rmse = [&](const std::string& name) {
    return nlohmann::json::parse(ReadText(dir + "/" + name + "/summary.json"))["position_rmse_m"].get<double>();
  };
  EXPECT_GT(rmse("local"), rmse("on_time"));
}

}  // namespace
}  // namespace armtwin::testing

namespace armtwin::testing {
namespace {

// The envelope suite: a policy trained under tip torques about x and y
// only (models/tip-xy-s5.ckpt), whose yaw is bounded at 0.02 N*m, cannot
// hold loads about the base axis and misses the envelope's
// goals where PID+g holds them; over a DDS twin the suite is the
// in-process one, row for row and trace for trace (scenario 2 of the seed
// holds two loads at once, which the twin may take in either order).
TEST(AgentServiceTest, TheEnvelopeSuiteFailsAPolicyWithoutLoadAuthorityAndIsTheSameOverDds) {
  const std::string dir = TestDir();
  std::string out;
  const std::string policy = std::string(ARMTWIN_SOURCE_DIR) + "/models/tip-xy-s5.ckpt";
  const std::vector<std::string> base = {"evaluate", "--suite", "envelope", "--count", "3", "--seed", "42",
                                         "--policy", policy,     "--domain", "145"};
  std::vector<std::string> local = base, dds = base;
  local.insert(local.end(), {"--in-process", "--out", dir + "/local"});
  dds.insert(dds.end(), {"--out", dir + "/dds"});
  ASSERT_EQ(RunTool("agent_service", local, dir + "/local.log", &out), 0) << out;
  {
    Process twin("twin_service", {"--domain", "145"}, dir + "/twin.log");
    ASSERT_EQ(RunTool("agent_service", dds, dir + "/dds.log", &out), 0) << out;
  }
  const nlohmann::json a = nlohmann::json::parse(ReadText(dir + "/local/envelope.json"));
  const nlohmann::json b = nlohmann::json::parse(ReadText(dir + "/dds/envelope.json"));
  EXPECT_EQ(a["scenarios"], 3);
  EXPECT_EQ(a["seed"], 42);
  ASSERT_EQ(a["rows"].size(), 15u);  // 3 scenarios x (policy and four baselines)
  EXPECT_NE(a["rows"][10]["loads"].get<std::string>().find("; "), std::string::npos) << a["rows"][10]["loads"];
  for (std::size_t i = 0; i < a["rows"].size(); ++i) {
    EXPECT_EQ(a["rows"][i]["position_rmse_m"], b["rows"][i]["position_rmse_m"]) << i;
    const std::string tail = "/cases/00" + std::to_string(a["rows"][i]["scenario"].get<int>()) + "/" +
                             a["rows"][i]["controller"].get<std::string>() + "/trace.csv";
    EXPECT_EQ(ReadText(dir + "/local" + tail), ReadText(dir + "/dds" + tail)) << tail;
  }
  EXPECT_EQ(a["controllers"], b["controllers"]);
  const nlohmann::json& policy_figures = a["controllers"]["policy"];
  EXPECT_GT(policy_figures["worst_m"].get<double>(), 10 * a["controllers"]["pid"]["worst_m"].get<double>());
  EXPECT_FALSE(a["all_met"].get<bool>());
  bool worst_missed = false;
  for (const auto& g : a["goals"]) worst_missed |= g["id"] == "envelope_worst" && !g["met"].get<bool>();
  EXPECT_TRUE(worst_missed);
  EXPECT_NE(out.find("goal envelope_worst: MISSED"), std::string::npos) << out;
}

}  // namespace
}  // namespace armtwin::testing
