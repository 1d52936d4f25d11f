// twinctl against a real twin_service process, each test on its own domain.

#include <fstream>
#include <optional>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "process.h"
#include "sim/csv.h"
#include "test_util.h"
#include "util/format.h"

namespace armtwin::testing {
namespace {

using namespace std::chrono_literals;

std::string TorqueCsv(int n) {
  std::ostringstream out;
  out << "tau1,tau2,tau3\n";
  for (int k = 0; k < n; ++k) {
    const double t = 0.01 * k;
    out << util::FormatDouble(3e-4 * std::sin(2 * t)) << ',' << util::FormatDouble(0.2 + 0.14 * std::sin(3 * t))
        << ',' << util::FormatDouble(0.05 + 0.02 * std::sin(5 * t)) << '\n';
  }
  return out.str();
}

TEST(TwinctlTest, ReplayOverDdsIsBitIdenticalToArmSim) {
  const std::string dir = TestDir();
  std::ofstream(dir + "/in.csv") << TorqueCsv(300);
  Process twin("twin_service", {"--domain", "61"}, dir + "/twin.log");
  std::string out;
  const std::vector<std::string> initial = {"--q0", "0.2,-1.1,0.4", "--qd0", "0.1,0,-0.3"};
  std::vector<std::string> replay = {"replay", "--domain", "61", "--torques", dir + "/in.csv", "--out",
                                     dir + "/dds.csv"};
  replay.insert(replay.end(), initial.begin(), initial.end());
  ASSERT_EQ(RunTool("twinctl", replay, dir + "/replay.log", &out), 0) << out;
  std::vector<std::string> sim = {"--torques", dir + "/in.csv", "--out", dir + "/sim.csv"};
  sim.insert(sim.end(), initial.begin(), initial.end());
  ASSERT_EQ(RunTool("arm_sim", sim, dir + "/sim.log", &out), 0) << out;
  const std::string a = ReadText(dir + "/dds.csv"), b = ReadText(dir + "/sim.csv");
  EXPECT_EQ(std::count(a.begin(), a.end(), '\n'), 302);
  EXPECT_EQ(a, b) << "the DDS replay and the in-process replay differ";
}

TEST(TwinctlTest, DisturbCancelWatchAndList) {
  const std::string dir = TestDir();
  Process twin("twin_service", {"--domain", "62", "--twin", "armX"}, dir + "/twin.log");
  std::string out;
  EXPECT_EQ(RunTool("twinctl", {"disturb", "--domain", "62", "--twin", "armX", "--ee-wrench", "0,0,0,0,1,0",
                                "--steps", "500:550", "--id", "fig7"},
                    dir + "/d1.log", &out),
            0)
      << out;
  EXPECT_NE(out.find("accepted disturbance 'fig7' (1 active)"), std::string::npos) << out;
  EXPECT_EQ(RunTool("twinctl", {"disturb", "--domain", "62", "--twin", "armX", "--joint-torque", "0,0.1,0",
                                "--now", "--duration", "0.5"},
                    dir + "/d2.log", &out),
            0)
      << out;
  // Rejected by the twin: a window that ends before it starts.
  EXPECT_EQ(RunTool("twinctl", {"disturb", "--domain", "62", "--twin", "armX", "--joint-torque", "0,0.1,0",
                                "--steps", "9:3"},
                    dir + "/d3.log", &out),
            1);
  EXPECT_NE(out.find("rejected"), std::string::npos) << out;
  EXPECT_NE(out.find("end_step"), std::string::npos) << out;
  // Refused before sending.
  EXPECT_EQ(RunTool("twinctl", {"disturb", "--domain", "62", "--twin", "armX", "--joint-torque", "0,nan,0",
                                "--steps", "1:3"},
                    dir + "/d4.log", &out),
            1);
  EXPECT_NE(out.find("--joint-torque"), std::string::npos) << out;
  EXPECT_EQ(RunTool("twinctl", {"cancel", "--domain", "62", "--twin", "armX", "--id", "fig7"}, dir + "/c.log", &out),
            0)
      << out;
  EXPECT_NE(out.find("(1 active)"), std::string::npos) << out;
  EXPECT_EQ(RunTool("twinctl", {"cancel", "--domain", "62", "--twin", "armX", "--all"}, dir + "/c2.log", &out), 0);
  EXPECT_NE(out.find("(0 active)"), std::string::npos) << out;

  EXPECT_EQ(RunTool("twinctl", {"list", "--domain", "62", "--timeout", "3"}, dir + "/list.log", &out), 0) << out;
  EXPECT_NE(out.find("armX"), std::string::npos) << out;
  EXPECT_NE(out.find("lockstep"), std::string::npos) << out;
  EXPECT_EQ(RunTool("twinctl", {"watch", "--domain", "62", "--count", "2"}, dir + "/watch.log", &out), 0) << out;
  EXPECT_NE(out.find("status  armX twin_service"), std::string::npos) << out;
}

// `twinctl wait` answers as soon as the twin holds what is awaited (well
// before its timeout), and says plainly, naming the twin and the domain,
// when it does not or when no such twin answers.
TEST(TwinctlTest, WaitAnswersOnceTheTwinHoldsTheDisturbancesAndTimesOutPlainly) {
  const std::string dir = TestDir();
  Process twin("twin_service", {"--domain", "64", "--twin", "armW"}, dir + "/twin.log");
  std::string out;
  std::optional<TwinStatus> status;
  // The twin answers: its status, with no disturbance. The tool is stopped
  // long before wait's own timeout, so an exit 0 means it did not wait it out.
  ASSERT_EQ(RunTool("twinctl", {"wait", "--domain", "64", "--twin", "armW", "--timeout", "600"}, dir + "/w0.log", &out,
                    120000ms),
            0)
      << out;
  status = ParseTwinStatus(out);
  ASSERT_TRUE(status.has_value()) << out;
  EXPECT_EQ(status->twin_id, "armW");
  EXPECT_EQ(status->mode, "lockstep");
  EXPECT_EQ(status->active_disturbances, 0);
  EXPECT_EQ(status->last_disturbance, "");

  ASSERT_EQ(RunTool("twinctl", {"disturb", "--domain", "64", "--twin", "armW", "--joint-torque", "0,0.1,0", "--steps",
                                "100:", "--id", "held"},
                    dir + "/d.log", &out),
            0)
      << out;
  ASSERT_EQ(RunTool("twinctl", {"wait", "--domain", "64", "--twin", "armW", "--disturbances", "1", "--timeout", "600"},
                    dir + "/w1.log", &out, 120000ms),
            0)
      << out;
  status = ParseTwinStatus(out);
  ASSERT_TRUE(status.has_value()) << out;
  EXPECT_EQ(status->active_disturbances, 1);
  EXPECT_EQ(status->disturbances_accepted, 1);
  EXPECT_EQ(status->last_disturbance, "held");

  // Two are never held: non-zero at the timeout, naming what it waited for.
  EXPECT_EQ(RunTool("twinctl", {"wait", "--domain", "64", "--twin", "armW", "--disturbances", "2", "--timeout", "2"},
                    dir + "/w2.log", &out),
            3);
  EXPECT_TRUE(Contains(out, "twin 'armW' on DDS domain 64 holds 1 disturbance(s), not the 2 awaited, after 2 s"))
      << out;
  // Another twin id on the same domain is not this one.
  EXPECT_EQ(RunTool("twinctl", {"wait", "--domain", "64", "--twin", "armV", "--timeout", "2"}, dir + "/w3.log", &out),
            2);
  EXPECT_TRUE(Contains(out, "no twin 'armV' answered on DDS domain 64 within 2 s")) << out;
  EXPECT_EQ(RunTool("twinctl", {"wait", "--domain", "64", "--twin", "no spaces"}, dir + "/w4.log", &out), 1);
  EXPECT_TRUE(Contains(out, "--twin")) << out;
}

TEST(TwinctlTest, SaysPlainlyWhenNoTwinAnswers) {
  const std::string dir = TestDir();
  std::ofstream(dir + "/in.csv") << TorqueCsv(3);
  std::string out;
  EXPECT_EQ(RunTool("twinctl", {"replay", "--domain", "63", "--timeout", "1", "--torques", dir + "/in.csv",
                                "--out", dir + "/out.csv"},
                    dir + "/replay.log", &out),
            2);
  EXPECT_NE(out.find("no twin 'arm0' answered on DDS domain 63"), std::string::npos) << out;
  EXPECT_FALSE(std::ifstream(dir + "/out.csv").good());
  EXPECT_EQ(RunTool("twinctl", {"disturb", "--domain", "63", "--timeout", "1", "--joint-torque", "0,0.1,0",
                                "--steps", "1:3"},
                    dir + "/d.log", &out),
            2);
  EXPECT_NE(out.find("no twin 'arm0' answered"), std::string::npos) << out;
  EXPECT_EQ(RunTool("twinctl", {"list", "--domain", "63", "--timeout", "1"}, dir + "/l.log", &out), 2);
  EXPECT_NE(out.find("no twins found on DDS domain 63"), std::string::npos) << out;
  EXPECT_EQ(RunTool("twinctl", {"watch", "--domain", "63", "--timeout", "1"}, dir + "/w.log", &out), 2);
  EXPECT_NE(out.find("nothing heard"), std::string::npos) << out;
  EXPECT_EQ(RunTool("twinctl", {"wait", "--domain", "63", "--timeout", "1"}, dir + "/wait.log", &out), 2);
  EXPECT_NE(out.find("no twin 'arm0' answered on DDS domain 63 within 1 s"), std::string::npos) << out;
}

// ARMTWIN_TRANSPORT picks the participant's transports: a replay over UDP
// only, over shared memory only, or over Fast DDS's built-ins (both), is the
// same as in-process; a twin on one and a client on the other cannot hear
// each other, which shows the setting really leaves the other transport
// out, and a twin on the built-ins hears a UDP client.
struct TransportCase {
  std::string transport;
  std::string domain;
};
void PrintTo(const TransportCase& c, std::ostream* os) { *os << c.transport << " on domain " << c.domain; }

class TransportTest : public ::testing::TestWithParam<TransportCase> {};

TEST_P(TransportTest, ReplayIsBitIdenticalToArmSim) {
  const std::string dir = TestDir();
  const auto& c = GetParam();
  const std::vector<std::string> env = {"ARMTWIN_TRANSPORT=" + c.transport};
  std::ofstream(dir + "/in.csv") << TorqueCsv(100);
  Process twin("twin_service", {"--domain", c.domain}, dir + "/twin.log", env);
  std::string out;
  ASSERT_EQ(RunTool("twinctl", {"replay", "--domain", c.domain, "--torques", dir + "/in.csv", "--out", dir + "/dds.csv"},
                    dir + "/replay.log", &out, 60000ms, env),
            0)
      << out;
  ASSERT_EQ(RunTool("arm_sim", {"--torques", dir + "/in.csv", "--out", dir + "/sim.csv"}, dir + "/sim.log", &out), 0)
      << out;
  EXPECT_EQ(ReadText(dir + "/dds.csv"), ReadText(dir + "/sim.csv"));
  if (c.transport == "builtin") {
    // UDPv4 is among the built-ins. (A shared-memory-only client does not
    // find it: Fast DDS's built-in participant announces itself on UDPv4
    // multicast only.)
    EXPECT_EQ(WaitForTwin(dir, std::stoi(c.domain), "arm0", 0, 30.0, nullptr, &out, {"ARMTWIN_TRANSPORT=udp"}), 0)
        << "a client on udp did not reach a twin on the built-ins: " << out;
    return;
  }
  // The twin uses that transport alone: a client on the other one does not
  // reach it.
  const std::string other = c.transport == "udp" ? "shm" : "udp";
  EXPECT_EQ(WaitForTwin(dir, std::stoi(c.domain), "arm0", 0, 3.0, nullptr, &out, {"ARMTWIN_TRANSPORT=" + other}), 2)
      << "a client on " << other << " reached a twin on " << c.transport << ": " << out;
}

INSTANTIATE_TEST_SUITE_P(Transports, TransportTest,
                         ::testing::Values(TransportCase{"udp", "114"}, TransportCase{"shm", "115"},
                                           TransportCase{"builtin", "128"}),
                         [](const auto& param_info) { return param_info.param.transport; });

TEST(TwinctlTest, UdpOnlyAndShmOnlyParticipantsDoNotMeet) {
  const std::string dir = TestDir();
  Process twin("twin_service", {"--domain", "116"}, dir + "/twin.log", {"ARMTWIN_TRANSPORT=shm"});
  std::string out;
  EXPECT_EQ(RunTool("twinctl", {"list", "--domain", "116", "--timeout", "3"}, dir + "/udp.log", &out, 60000ms,
                    {"ARMTWIN_TRANSPORT=udp"}),
            2)
      << out;
  EXPECT_NE(out.find("no twins found on DDS domain 116"), std::string::npos) << out;
  // The same twin answers a client on its own transport.
  EXPECT_EQ(RunTool("twinctl", {"list", "--domain", "116", "--timeout", "3"}, dir + "/shm.log", &out, 60000ms,
                    {"ARMTWIN_TRANSPORT=shm"}),
            0)
      << out;
  EXPECT_NE(out.find("arm0"), std::string::npos) << out;
  // The default is UDPv4 only: without shared memory it does not meet it.
  EXPECT_EQ(RunTool("twinctl", {"list", "--domain", "116", "--timeout", "3"}, dir + "/default.log", &out, 60000ms,
                    {"ARMTWIN_TRANSPORT=default"}),
            2)
      << out;
}

TEST(TwinctlTest, RefusesAnUnknownTransportByName) {
  const std::string dir = TestDir();
  std::string out;
  EXPECT_NE(RunTool("twinctl", {"list", "--domain", "117", "--timeout", "1"}, dir + "/list.log", &out, 60000ms,
                    {"ARMTWIN_TRANSPORT=tcp"}),
            0);
  EXPECT_NE(out.find("ARMTWIN_TRANSPORT='tcp': expected default, udp, shm or builtin"), std::string::npos) << out;
  Process twin("twin_service", {"--domain", "117"}, dir + "/twin.log", {"ARMTWIN_TRANSPORT=tcp"});
  ASSERT_TRUE(twin.WaitExit(10000ms)) << "twin_service kept running with a bad ARMTWIN_TRANSPORT";
  EXPECT_NE(twin.exit_code(), 0);
  EXPECT_NE(twin.log().find("ARMTWIN_TRANSPORT='tcp'"), std::string::npos) << twin.log();
}

}  // namespace
}  // namespace armtwin::testing
