// agent_service deploy: a policy against realtime twin_services on their
// clock, each a separate process, beside a lockstep evaluation of the same
// policy on the same trajectory. Domains 108 and 109.

#include <cmath>
#include <memory>
#include <optional>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "process.h"
#include "sim/csv.h"
#include "test_util.h"

namespace armtwin::testing {
namespace {

using namespace std::chrono_literals;

constexpr int kDomain = 108;
// One period at 100 Hz is 10 ms and a command is due half-way (the
// default twin.realtime.command_deadline): this delay makes every command
// late, by one period.
constexpr char kSlowDelay[] = "0.007";
// A policy's evaluation, and so its deployment, runs under an episode id
// from sim::kEvaluationEpisodeBase on (plus the episodes it trained).
constexpr long long kEvaluationEpisodeBase = 1000000;

std::string Source(const std::string& path) { return std::string(ARMTWIN_SOURCE_DIR) + "/" + path; }

nlohmann::json Summary(const std::string& out) { return nlohmann::json::parse(ReadText(out + "/summary.json")); }

// The trace's column `name`, one value a row.
std::vector<double> Column(const std::string& out, const std::string& name) {
  const Eigen::MatrixXd column = sim::ReadCsvColumns(out + "/trace.csv", {name});
  return std::vector<double>(column.data(), column.data() + column.rows());
}

TEST(DeployTest, TracksAsInLockstepAndLosesAccuracyWhenTheAgentIsSlow) {
  const std::string dir = TestDir();
  // A policy trained without delays: a period late costs it many times its
  // RMSE (the default, trained with them, loses less).
  const std::string policy = Source("models/tip-xy-s5.ckpt");
  const std::string scenario = Source("scenarios/fig8_constant.yaml");
  Process lockstep("twin_service", {"--domain", std::to_string(kDomain), "--twin", "lockstep"},
                   dir + "/lockstep_twin.log");
  std::vector<std::unique_ptr<Process>> twins;
  for (const char* id : {"fast", "slow", "disturbed"}) {
    twins.push_back(std::make_unique<Process>(
        "twin_service", std::vector<std::string>{"--domain", std::to_string(kDomain), "--twin", id, "--mode", "realtime"},
        dir + "/" + id + "_twin.log"));
  }
  for (const char* id : {"lockstep", "fast", "slow", "disturbed"}) {
    ASSERT_EQ(WaitForTwin(dir, kDomain, id), 0) << id;
  }
  std::string out;
  const auto evaluate = [&](const std::string& name, const std::vector<std::string>& extra) {
    std::vector<std::string> args = {"evaluate", "--policy", policy, "--trajectory", "helix3d", "--twin", "lockstep",
                                     "--domain", std::to_string(kDomain), "--out", dir + "/" + name};
    args.insert(args.end(), extra.begin(), extra.end());
    ASSERT_EQ(RunTool("agent_service", args, dir + "/" + name + ".log", &out), 0) << out;
  };
  evaluate("lockstep", {});
  evaluate("lockstep_scenario", {"--scenario", scenario});
  // Deploying on the lockstep twin is refused, and leaves it in lockstep
  // (it used to run, say "realtime DDS twin", and leave it realtime).
  EXPECT_EQ(RunTool("agent_service",
                    {"deploy", "--policy", policy, "--trajectory", "helix3d", "--twin", "lockstep", "--domain",
                     std::to_string(kDomain), "--out", dir + "/refused"},
                    dir + "/refused.log", &out),
            1)
      << out;
  EXPECT_NE(out.find("runs in lockstep mode"), std::string::npos) << out;
  std::optional<TwinStatus> kept;
  ASSERT_EQ(WaitForTwin(dir, kDomain, "lockstep", 0, 10.0, &kept), 0);
  ASSERT_TRUE(kept.has_value());
  EXPECT_EQ(kept->mode, "lockstep");
  EXPECT_FALSE(std::filesystem::exists(dir + "/refused/summary.json"));

  // The three deployments run at once, each on its twin's clock.
  const auto deploy = [&](const std::string& twin, const std::vector<std::string>& extra) {
    std::vector<std::string> args = {"deploy", "--policy", policy, "--trajectory", "helix3d", "--twin", twin,
                                     "--domain", std::to_string(kDomain), "--out", dir + "/" + twin};
    args.insert(args.end(), extra.begin(), extra.end());
    return std::make_unique<Process>("agent_service", args, dir + "/" + twin + ".log");
  };
  auto fast = deploy("fast", {});
  auto slow = deploy("slow", {"--agent-delay", kSlowDelay});
  auto disturbed = deploy("disturbed", {"--scenario", scenario});
  // By hand, while it runs: a 0.005 N*m torque on joint 1 for 1 s (100
  // periods; the policy's own torque on joint 1 is bounded at 0.015 N*m). The scenario's wrench is a torque about the world's y axis,
  // which joint 1 (about z) does not feel, so joint 1's column shows only
  // this one.
  // Once the deployment's episode is 2 s in, as the twin's status says.
  const auto deadline = std::chrono::steady_clock::now() + 60s;
  std::optional<TwinStatus> status;
  while (!(status && status->episode >= kEvaluationEpisodeBase && status->step >= 200)) {
    ASSERT_LT(std::chrono::steady_clock::now(), deadline) << "the deployment's episode did not start: "
                                                          << disturbed->log();
    std::this_thread::sleep_for(200ms);
    ASSERT_EQ(WaitForTwin(dir, kDomain, "disturbed", 0, 10.0, &status), 0);
  }
  ASSERT_EQ(RunTool("twinctl",
                    {"disturb", "--twin", "disturbed", "--domain", std::to_string(kDomain), "--now", "--duration",
                     "1", "--shape", "constant", "--joint-torque", "0.005,0,0", "--id", "by-hand"},
                    dir + "/by_hand.log", &out),
            0)
      << out;
  for (auto* p : {fast.get(), slow.get(), disturbed.get()}) {
    ASSERT_TRUE(p->WaitExit(120s)) << p->log();
    ASSERT_EQ(p->exit_code(), 0) << p->log();
  }

  const nlohmann::json locked = Summary(dir + "/lockstep");
  const nlohmann::json f = Summary(dir + "/fast");
  const nlohmann::json s = Summary(dir + "/slow");
  const nlohmann::json d = Summary(dir + "/disturbed");
  const double lockstep_rmse = locked["position_rmse_m"].get<double>();
  const std::int64_t steps = locked["steps"].get<std::int64_t>();
  // On time, the deployed policy tracks as in lockstep.
  EXPECT_TRUE(f["deployed"].get<bool>());
  EXPECT_LE(f["position_rmse_m"].get<double>(), 1.5 * lockstep_rmse) << f.dump(2);
  EXPECT_EQ(f["steps"].get<std::int64_t>(), steps);
  const std::int64_t fast_stale = f["stale_periods"].get<std::int64_t>();
  EXPECT_LT(fast_stale, steps / 10) << f.dump(2);
  EXPECT_GE(f["command_latency_p50_s"].get<double>(), 0.0);
  EXPECT_LT(f["command_latency_p50_s"].get<double>(), 0.005) << "the median command misses the deadline";
  // Rows say which command each period applied: the one answering the
  // state before, on time, for nearly every row.
  const std::vector<double> row_step = Column(dir + "/fast", "step");
  const std::vector<double> command_step = Column(dir + "/fast", "command_step");
  const std::vector<double> latency = Column(dir + "/fast", "command_latency_s");
  const std::vector<double> stale = Column(dir + "/fast", "command_stale");
  std::int64_t answered = 0, stale_rows = 0;
  for (std::size_t k = 0; k < row_step.size(); ++k) {
    if (command_step[k] == row_step[k] - 1) {
      ++answered;
      EXPECT_GE(latency[k], 0.0) << "row " << k;
    }
    stale_rows += stale[k] == 1.0 ? 1 : 0;
  }
  EXPECT_EQ(stale_rows, fast_stale);
  EXPECT_GT(answered, static_cast<std::int64_t>(row_step.size()) * 9 / 10);

  // Too slow for the deadline: every period holds the command before, and
  // the accuracy falls.
  const std::int64_t slow_stale = s["stale_periods"].get<std::int64_t>();
  EXPECT_GT(slow_stale, fast_stale);
  EXPECT_GT(slow_stale, steps * 9 / 10) << s.dump(2);
  EXPECT_GT(s["command_latency_p50_s"].get<double>(), 0.005) << s.dump(2);
  EXPECT_GT(s["position_rmse_m"].get<double>(), 3.0 * f["position_rmse_m"].get<double>()) << s.dump(2);
  EXPECT_DOUBLE_EQ(s["agent_delay_s"].get<double>(), 0.007);

  // The scenario acts as in evaluation, and the disturbance by hand on top.
  const std::vector<double> dist1 = Column(dir + "/disturbed", "dist1");
  const std::vector<double> dist2 = Column(dir + "/disturbed", "dist2");
  const std::vector<double> lockstep_dist2 = Column(dir + "/lockstep_scenario", "dist2");
  std::int64_t by_hand = 0;
  for (double v : dist1) by_hand += std::abs(v - 0.005) < 1e-12 ? 1 : 0;
  EXPECT_GE(by_hand, 99);
  EXPECT_LE(by_hand, 101);
  ASSERT_EQ(dist2.size(), lockstep_dist2.size());
  std::int64_t scenario_rows = 0;
  for (double v : dist2) scenario_rows += v != 0.0 ? 1 : 0;
  EXPECT_EQ(scenario_rows, static_cast<std::int64_t>(dist2.size()));
  EXPECT_GT(d["position_rmse_m"].get<double>(), f["position_rmse_m"].get<double>());
}

// Bad options are refused naming them, and a twin that is not there is
// exit 2 (the twin stopped answering), with nothing written.
TEST(DeployTest, RefusesBadOptionsAndAMissingTwinNamingThem) {
  const std::string dir = TestDir();
  const std::string policy = Source("models/default.ckpt");
  std::string out;
  EXPECT_EQ(RunTool("agent_service", {"deploy", "--trajectory", "helix3d", "--twin", "a", "--domain", "109", "--out",
                                      dir + "/none"},
                    dir + "/no_policy.log", &out),
            1);
  EXPECT_NE(out.find("deploy: --controller policy needs --policy FILE"), std::string::npos) << out;
  EXPECT_NE(RunTool("agent_service", {"deploy", "--policy", policy, "--trajectory", "helix3d", "--out", dir + "/none"},
                    dir + "/no_twin.log", &out),
            0);
  EXPECT_NE(out.find("--twin is required"), std::string::npos) << out;
  EXPECT_NE(RunTool("agent_service", {"deploy", "--policy", policy, "--trajectory", "helix3d", "--twin", "a",
                                      "--agent-delay", "-1", "--out", dir + "/none"},
                    dir + "/negative_delay.log", &out),
            0);
  EXPECT_NE(out.find("--agent-delay"), std::string::npos) << out;
  EXPECT_EQ(RunTool("agent_service", {"deploy", "--policy", policy, "--trajectory", "helix3d", "--twin", "nobody",
                                      "--domain", "109", "--timeout", "1", "--out", dir + "/none"},
                    dir + "/absent.log", &out),
            2);
  EXPECT_NE(out.find("no twin 'nobody' answered on DDS domain 109 within 1 s"), std::string::npos) << out;
  // Not a training's words: nothing is trained here.
  EXPECT_EQ(out.find("trained"), std::string::npos) << out;
  EXPECT_FALSE(std::filesystem::exists(dir + "/none/summary.json"));
}

}  // namespace
}  // namespace armtwin::testing
