// DDS Security (docs/security.md): a secured twin and agent train and
// evaluate exactly as open ones do; a participant without an identity of the
// domain's CA sees no twin and changes nothing; an observer watches but may
// not disturb; every role's files come from scripts/make-pki.sh. Real
// processes, each test on its own DDS domain (101–106).

#include <cstdlib>
#include <fstream>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "process.h"
#include "services/protocol/convert.h"
#include "services/protocol/participant.h"
#include "services/protocol/twin_client.h"
#include "services/protocol/security.h"
#include "sim/disturbance.h"
#include "test_util.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

// Last: it includes <resolv.h>, whose macro _res would rewrite Eigen's
// parameters of that name in any header after it.
#include <httplib.h>

#include "twin_view_page.h"

namespace armtwin::testing {
namespace {

using namespace std::chrono_literals;
using services::Role;
using services::Security;

// A short training whose arm limits are out of reach, so that every episode
// runs to its end (the twin's config too).
const char kConfig[] = R"(seed: 5
checkpoint_every: 1
arm: {velocity_limit: [1000, 1000, 1000], position_min: [-100, -100, -100], position_max: [100, 100, 100]}
task:
  action_scale: [0.2, 0.6, 0.12]
  observation: {error_scale: 0.01, rate_scale: 0.1, integral_scale: 0.01, desired: true}
pair1: &pair {gamma: 0.9, actor_lr: 1.0e-4, critic_lr: 1.0e-3, batch_size: 32, buffer_size: 5000, warmup_steps: 50}
pair2: *pair
stage1: {trajectory: circle2d, threshold: 0.00001, max_episodes: 2, points: 100}
stage2: {trajectory: helix3d, threshold: 0.00001, max_episodes: 1, points: 200}
)";

// Makes a domain's security files in `dir` with scripts/make-pki.sh; its
// exit code.
int MakePki(const std::string& dir, const std::string& options = "") {
  const std::string cmd = "bash '" + std::string(ARMTWIN_SOURCE_DIR) + "/scripts/make-pki.sh' '" + dir + "' " +
                          options + " > '" + dir + ".log' 2>&1";
  return std::system(cmd.c_str()) == 0 ? 0 : 1;
}

// `twinctl wait` on a secured domain, as an observer of `pki`.
std::optional<TwinStatus> SecuredStatus(const std::string& dir, int domain, const std::string& pki,
                                        int disturbances = 0, std::string* out = nullptr) {
  std::optional<TwinStatus> status;
  WaitForTwin(dir, domain, "arm0", disturbances, 30.0, &status, out, {"ARMTWIN_SECURITY=" + pki});
  return status;
}

TEST(SecurityTest, MakePkiMakesEveryRolesFilesAndRefusesToOverwrite) {
  const std::string dir = TestDir();
  ASSERT_EQ(MakePki(dir + "/pki"), 0) << ReadText(dir + "/pki.log");
  for (Role role : {Role::kTwin, Role::kAgent, Role::kInjector, Role::kObserver, Role::kViewer}) {
    EXPECT_NO_THROW(services::SecurityFor(role, dir + "/pki")) << services::ToString(role);
    // Each role's permissions are signed by the CA and for its own subject.
    const std::string role_dir = dir + "/pki/" + services::ToString(role);
    const std::string verify = "openssl smime -verify -in '" + role_dir + "/permissions.p7s' -CAfile '" + dir +
                               "/pki/ca.pem' -out /dev/null 2>/dev/null";
    EXPECT_EQ(std::system(verify.c_str()), 0) << role_dir;
    EXPECT_TRUE(Contains(ReadText(role_dir + "/permissions.xml"),
                         "<subject_name>CN=armtwin " + services::ToString(role) + ",O=armtwin</subject_name>"));
  }
  // The CA's key is beside the directory the services load, never in it:
  // the only private keys in pki/ are the roles' own, each 0600.
  namespace fs = std::filesystem;
  for (const auto& entry : fs::recursive_directory_iterator(dir + "/pki")) {
    const std::string name = entry.path().filename().string();
    EXPECT_NE(name, "ca.key") << entry.path();
    if (name == "key.pem") {
      EXPECT_EQ(fs::status(entry.path()).permissions() & fs::perms::all, fs::perms::owner_read | fs::perms::owner_write)
          << entry.path();
    }
  }
  ASSERT_TRUE(fs::exists(dir + "/pki.ca/ca.key"));
  EXPECT_EQ(fs::status(dir + "/pki.ca").permissions() & fs::perms::all, fs::perms::owner_all);
  EXPECT_NE(MakePki(dir + "/inside", "--ca-dir '" + dir + "/inside/ca'"), 0);
  EXPECT_TRUE(Contains(ReadText(dir + "/inside.log"), "inside")) << ReadText(dir + "/inside.log");
  const std::string ca = ReadText(dir + "/pki/ca.pem");
  const std::string twin_cert = ReadText(dir + "/pki/twin/cert.pem");
  // Not over a domain's files, but --renew keeps the CA and issues anew.
  EXPECT_NE(MakePki(dir + "/pki"), 0);
  EXPECT_TRUE(Contains(ReadText(dir + "/pki.log"), "exists and is not empty")) << ReadText(dir + "/pki.log");
  EXPECT_EQ(ReadText(dir + "/pki/twin/cert.pem"), twin_cert) << "a refused run changed the files";
  ASSERT_EQ(MakePki(dir + "/pki", "--renew"), 0) << ReadText(dir + "/pki.log");
  EXPECT_EQ(ReadText(dir + "/pki/ca.pem"), ca);
  EXPECT_NE(ReadText(dir + "/pki/twin/cert.pem"), twin_cert);
  // An older directory with its CA key inside: --renew moves it out.
  fs::create_directories(dir + "/pki/private");
  fs::rename(dir + "/pki.ca/ca.key", dir + "/pki/private/ca.key");
  fs::remove_all(dir + "/pki.ca");
  ASSERT_EQ(MakePki(dir + "/pki", "--renew"), 0) << ReadText(dir + "/pki.log");
  EXPECT_TRUE(Contains(ReadText(dir + "/pki.log"), "moved the CA's key out")) << ReadText(dir + "/pki.log");
  EXPECT_FALSE(fs::exists(dir + "/pki/private"));
  EXPECT_TRUE(fs::exists(dir + "/pki.ca/ca.key"));
  EXPECT_EQ(ReadText(dir + "/pki/ca.pem"), ca);
  EXPECT_NE(MakePki(dir + "/bad", "--domains 3-300"), 0);
  EXPECT_TRUE(Contains(ReadText(dir + "/bad.log"), "--domains '3-300'")) << ReadText(dir + "/bad.log");
  EXPECT_FALSE(std::filesystem::exists(dir + "/bad"));
}

TEST(SecurityTest, MissingFilesAreNamedAndRefusedRolesSayWhatTheyMayDo) {
  const std::string dir = TestDir();
  ExpectInvalid([&] { services::SecurityFor(Role::kTwin, dir + "/none"); }, "not a directory");
  ASSERT_EQ(MakePki(dir + "/pki"), 0);
  std::filesystem::remove(dir + "/pki/injector/key.pem");
  ExpectInvalid([&] { services::SecurityFor(Role::kInjector, dir + "/pki"); }, "injector/key.pem");
  EXPECT_NO_THROW(services::SecurityFor(Role::kObserver, dir + "/pki"));
  ExpectInvalid([] { services::ParseRole("admin", "--role"); }, "--role 'admin'");
  // Without a flag, ARMTWIN_SECURITY; without either, none.
  ::unsetenv(services::kSecurityVariable);
  EXPECT_FALSE(services::SecurityFor(Role::kTwin, "").has_value());
  ::setenv(services::kSecurityVariable, (dir + "/pki").c_str(), 1);
  const std::optional<Security> from_env = services::SecurityFor(Role::kObserver, "");
  ::unsetenv(services::kSecurityVariable);
  ASSERT_TRUE(from_env.has_value());

  // DDS Security itself refuses an observer's writer, by name.
  services::Participant observer(101, "observer", from_env);
  try {
    services::DisturbanceWriter writer(observer);
    ADD_FAILURE() << "an observer created a disturbance writer";
  } catch (const services::AccessDenied& e) {
    EXPECT_TRUE(Contains(e.what(), "the observer role may not publish it")) << e.what();
    EXPECT_TRUE(Contains(e.what(), "armtwin/disturbance")) << e.what();
  }
  EXPECT_NO_THROW(services::StatusReader{observer});

  // Files for other domains give no endpoint on this one.
  ASSERT_EQ(MakePki(dir + "/narrow", "--domains 7-8"), 0);
  services::Participant outside(101, "outside", Security{dir + "/narrow", Role::kTwin});
  try {
    services::StatusWriter writer(outside);
    ADD_FAILURE() << "a status writer on domain 101 with files for domains 7-8";
  } catch (const std::runtime_error& e) {
    EXPECT_TRUE(Contains(e.what(), "may not be for domain 101")) << e.what();
  }
  std::string out;
  EXPECT_EQ(RunTool("twin_service", {"--domain", "101", "--security", dir + "/narrow"}, dir + "/narrow.log", &out), 1);
  EXPECT_TRUE(Contains(out, "may not be for domain 101")) << out;
  EXPECT_EQ(RunTool("twin_service", {"--domain", "101", "--security", dir + "/none"}, dir + "/twin.log", &out), 1);
  EXPECT_TRUE(Contains(out, "--security '" + dir + "/none': not a directory")) << out;
}

// The same seed trains and evaluates to the same bytes on a secured domain
// as on an open one.
TEST(SecurityTest, SecuredTrainingAndEvaluationAreTheOpenOnesBitForBit) {
  const std::string dir = TestDir();
  ASSERT_EQ(MakePki(dir + "/pki"), 0);
  std::ofstream(dir + "/config.yaml") << kConfig;
  std::ofstream(dir + "/scenario.yaml")
      << "disturbances:\n  - {id: kick, kind: joint_torque, values: [0, 0.05, 0], start_step: 10, end_step: 20}\n";
  const std::string config = dir + "/config.yaml";
  std::string out;
  for (const bool secured : {false, true}) {
    const std::string domain = secured ? "102" : "103";
    const std::string run = dir + (secured ? "/secured" : "/open");
    std::vector<std::string> security;
    if (secured) security = {"--security", dir + "/pki"};
    auto with = [&](std::vector<std::string> args) {
      args.insert(args.end(), security.begin(), security.end());
      return args;
    };
    Process twin("twin_service", with({"--domain", domain, "--config", config}), run + "-twin.log");
    ASSERT_EQ(RunTool("agent_service", with({"train", "--config", config, "--domain", domain, "--out", run}),
                      run + "-train.log", &out),
              0)
        << out << twin.log();
    ASSERT_EQ(RunTool("agent_service",
                      with({"evaluate", "--policy", run + "/policy.ckpt", "--trajectory", "circle3d", "--scenario",
                            dir + "/scenario.yaml", "--domain", domain, "--out", run + "/eval"}),
                      run + "-eval.log", &out),
              0)
        << out << twin.log();
    if (secured) {
      EXPECT_TRUE(Contains(twin.log(), "DDS Security on")) << twin.log();
    }
  }
  EXPECT_EQ(MetricsWithoutTimes(dir + "/open/metrics.csv"), MetricsWithoutTimes(dir + "/secured/metrics.csv"));
  EXPECT_EQ(ReadText(dir + "/open/policy.ckpt"), ReadText(dir + "/secured/policy.ckpt"))
      << "the policies trained on the open and the secured domain differ";
  EXPECT_EQ(ReadText(dir + "/open/eval/trace.csv"), ReadText(dir + "/secured/eval/trace.csv"));
  nlohmann::json open = nlohmann::json::parse(ReadText(dir + "/open/eval/summary.json"));
  nlohmann::json secured = nlohmann::json::parse(ReadText(dir + "/secured/eval/summary.json"));
  // All but the time taken, the domain and the run directory.
  for (auto* summary : {&open, &secured}) {
    for (const char* key : {"wall_seconds", "environment", "policy"}) summary->erase(key);
  }
  EXPECT_EQ(open, secured);
  EXPECT_GT(open["steps"].get<int>(), 20);
}

// Without an identity from the domain's CA (none at all, or another CA's),
// a client finds no twin, and what it publishes never reaches the twin.
TEST(SecurityTest, ParticipantsWithoutTheDomainsIdentityAreRefused) {
  const std::string dir = TestDir();
  ASSERT_EQ(MakePki(dir + "/pki"), 0);
  ASSERT_EQ(MakePki(dir + "/other"), 0);  // the same subjects, another CA
  Process twin("twin_service", {"--domain", "104", "--security", dir + "/pki"}, dir + "/twin.log");
  std::string out;
  const std::optional<TwinStatus> before = SecuredStatus(dir, 104, dir + "/pki", 0, &out);
  ASSERT_TRUE(before.has_value()) << out << twin.log();
  for (const std::vector<std::string>& security :
       {std::vector<std::string>{}, std::vector<std::string>{"--security", dir + "/other"}}) {
    const std::string who = security.empty() ? "unauthenticated" : "other CA";
    auto with = [&](std::vector<std::string> args) {
      args.insert(args.end(), security.begin(), security.end());
      return args;
    };
    EXPECT_EQ(RunTool("twinctl", with({"list", "--domain", "104", "--timeout", "2"}), dir + "/list.log", &out), 2)
        << who << ": " << out;
    EXPECT_TRUE(Contains(out, "no twins found")) << who << ": " << out;
    // Not "an empty domain": what was seen, and why it did not answer.
    EXPECT_TRUE(Contains(out, security.empty() ? "showed this one no endpoint: a twin secured with DDS Security"
                                               : "domain 104 was seen that showed this one no endpoint"))
        << who << ": " << out;
    std::vector<std::string> disturb = {"disturb",  "--domain", "104", "--joint-torque", "0,2,0", "--now",
                                        "--duration", "5",      "--id", "intruder",       "--timeout", "2"};
    if (!security.empty()) disturb.insert(disturb.end(), {"--role", "injector"});
    EXPECT_EQ(RunTool("twinctl", with(disturb), dir + "/disturb.log", &out), 2) << who << ": " << out;
    EXPECT_TRUE(Contains(out, "no twin 'arm0' answered")) << who << ": " << out;
    std::vector<std::string> replay = {"replay", "--domain", "104", "--torques", dir + "/none.csv",
                                       "--out",  dir + "/replayed.csv", "--timeout", "2"};
    std::ofstream(dir + "/none.csv") << "tau1,tau2,tau3\n0,0,0\n";
    if (!security.empty()) replay.insert(replay.end(), {"--role", "agent"});
    EXPECT_EQ(RunTool("twinctl", with(replay), dir + "/replay.log", &out), 2) << who << ": " << out;
  }
  // An open participant publishing straight at the twin for a second.
  {
    services::Participant intruder(104, "intruder", std::nullopt);
    services::DisturbanceWriter disturbances(intruder);
    services::ResetWriter resets(intruder);
    services::CommandWriter commands(intruder);
    sim::DisturbanceProfile push;
    push.values[1] = 2.0;
    msg::EpisodeReset reset;
    reset.twin_id("arm0");
    reset.episode(9);
    reset.mode(msg::TWIN_MODE_LOCKSTEP);
    msg::JointCommand command;
    command.twin_id("arm0");
    command.episode(9);
    for (int k = 0; k < 100; ++k) {
      disturbances.Write(services::ToDisturbanceMessage("arm0", "open" + std::to_string(k), push));
      resets.Write(reset);
      commands.Write(command);
      std::this_thread::sleep_for(10ms);
    }
    EXPECT_EQ(disturbances.MatchedReaders(), 0) << "the twin's reader matched an unauthenticated writer";
  }
  // Its counters have not moved: after a status period, the same status.
  std::this_thread::sleep_for(1200ms);
  const std::optional<TwinStatus> after = SecuredStatus(dir, 104, dir + "/pki", 0, &out);
  ASSERT_TRUE(after.has_value()) << out;
  EXPECT_EQ(after->resets_accepted + after->resets_rejected, before->resets_accepted + before->resets_rejected);
  EXPECT_EQ(after->commands_accepted + after->commands_rejected,
            before->commands_accepted + before->commands_rejected);
  EXPECT_EQ(after->disturbances_accepted + after->disturbances_rejected,
            before->disturbances_accepted + before->disturbances_rejected);
  EXPECT_EQ(after->active_disturbances, 0);
  EXPECT_EQ(after->episode, before->episode);
  EXPECT_TRUE(Contains(twin.log(), "DDS Security on")) << twin.log();
}

// An observer watches, but its disturbance is refused by DDS Security; an
// injector's is accepted; disturbance_service injects as an injector.
TEST(SecurityTest, AnObserverWatchesButOnlyAnInjectorDisturbs) {
  const std::string dir = TestDir();
  ASSERT_EQ(MakePki(dir + "/pki"), 0);
  const std::vector<std::string> env = {"ARMTWIN_SECURITY=" + dir + "/pki"};
  Process twin("twin_service", {"--domain", "105", "--mode", "realtime"}, dir + "/twin.log", env);
  std::string out;
  ASSERT_EQ(RunTool("twinctl", {"watch", "--domain", "105", "--count", "5", "--timeout", "30"}, dir + "/watch.log",
                    &out, 60000ms, env),
            0)
      << out << twin.log();
  EXPECT_TRUE(Contains(out, "state   arm0")) << out;
  const std::vector<std::string> disturb = {"disturb", "--domain", "105", "--joint-torque", "0,0.5,0",
                                            "--now",   "--duration", "0.5", "--id", "poke", "--timeout", "30"};
  EXPECT_EQ(RunTool("twinctl", disturb, dir + "/observer.log", &out, 60000ms, env), 4) << out;
  EXPECT_TRUE(Contains(out, "refused by DDS Security, the observer role may not publish it")) << out;
  EXPECT_TRUE(Contains(out, "--role injector")) << out;
  // Its own refusal alone: Fast DDS's SECURITY lines only with --verbose.
  EXPECT_FALSE(Contains(out, "SECURITY")) << out;
  std::vector<std::string> verbose = disturb;
  verbose.push_back("--verbose");
  EXPECT_EQ(RunTool("twinctl", verbose, dir + "/verbose.log", &out, 60000ms, env), 4) << out;
  EXPECT_TRUE(Contains(out, "Fast DDS error [SECURITY]")) << out;
  std::optional<TwinStatus> status = SecuredStatus(dir, 105, dir + "/pki");
  ASSERT_TRUE(status.has_value());
  EXPECT_EQ(status->disturbances_accepted + status->disturbances_rejected, 0);

  std::vector<std::string> as_injector = disturb;
  as_injector.insert(as_injector.end(), {"--role", "injector"});
  EXPECT_EQ(RunTool("twinctl", as_injector, dir + "/injector.log", &out, 60000ms, env), 0) << out;
  EXPECT_TRUE(Contains(out, "accepted disturbance 'poke'")) << out;

  std::ofstream(dir + "/scenario.yaml")
      << "disturbances:\n  - {id: load, kind: ee_wrench, values: [0, 0, -1, 0, 0, 0], start_step: 0}\n";
  Process loads("disturbance_service", {"--scenario", dir + "/scenario.yaml", "--domain", "105"}, dir + "/loads.log",
                env);
  // The twin holds poke (its window over) and load.
  status = SecuredStatus(dir, 105, dir + "/pki", 2, &out);
  ASSERT_TRUE(status.has_value()) << out << loads.log();
  EXPECT_EQ(status->last_disturbance, "load") << out;
  EXPECT_TRUE(Contains(loads.log(), "no status of its own")) << loads.log();
  EXPECT_EQ(loads.Stop(SIGTERM), 0) << loads.log();
}

// The twins a twin_view lists (its /api/twins), waiting up to `timeout`
// for it to list at least one; nothing if it never answered.
std::optional<std::vector<std::string>> Listed(int port, std::chrono::milliseconds timeout) {
  httplib::Client client("127.0.0.1", port);
  std::optional<std::vector<std::string>> ids;
  for (const auto deadline = std::chrono::steady_clock::now() + timeout;
       (!ids || ids->empty()) && std::chrono::steady_clock::now() < deadline; std::this_thread::sleep_for(100ms)) {
    const auto res = client.Get("/api/twins");
    if (!res) continue;  // not serving yet
    EXPECT_EQ(res->status, 200) << res->body;
    const nlohmann::json listed = nlohmann::json::parse(res->body);
    ids.emplace();
    for (const auto& twin : listed.at("twins")) ids->push_back(twin.at("id"));
  }
  return ids;
}

// twin_view on a secured domain reads and sends its form's disturbances as
// the viewer role, one identity; an open one sees no twin.
TEST(SecurityTest, TwinViewReadsAndInjectsAsTheViewer) {
  const std::string dir = TestDir();
  ASSERT_EQ(MakePki(dir + "/pki"), 0);
  Process twin("twin_service", {"--domain", "106", "--mode", "realtime", "--security", dir + "/pki"},
               dir + "/twin.log");
  const int secured_port = FreePort();
  Process view("twin_view", {"--domain", "106", "--port", std::to_string(secured_port), "--security", dir + "/pki"},
               dir + "/view.log");
  EXPECT_EQ(Listed(secured_port, 30s), std::optional(std::vector<std::string>{"arm0"})) << view.log();
  const std::optional<std::string> token = PageToken(secured_port);
  ASSERT_TRUE(token.has_value()) << view.log();
  const auto res = PostAsPage(secured_port, *token, "/api/disturb",
                              R"({"twin":"arm0","id":"viewpoke","kind":"ee_wrench","values":[0,0,-1,0,0,0],)"
                              R"("now":true,"duration":1})");
  ASSERT_TRUE(res) << view.log();
  EXPECT_EQ(res->status, 200) << res->body;
  std::string out;
  const std::optional<TwinStatus> status = SecuredStatus(dir, 106, dir + "/pki", 1, &out);
  ASSERT_TRUE(status.has_value()) << out;
  EXPECT_EQ(status->last_disturbance, "viewpoke") << out;

  const int open_port = FreePort();
  Process open_view("twin_view", {"--domain", "106", "--port", std::to_string(open_port)}, dir + "/open_view.log");
  const auto open_listed = Listed(open_port, 5s);
  ASSERT_TRUE(open_listed.has_value()) << "the open twin_view never answered: " << open_view.log();
  EXPECT_TRUE(open_listed->empty()) << "an open twin_view found a secured twin";
}

}  // namespace
}  // namespace armtwin::testing
