// The DDS layer's speed, measured in one run on one machine:
//  1. the floor: a raw Fast DDS ping-pong of the command/state payload
//     between two processes (this program and a copy of it), same QoS;
//  2. the lockstep step round trip through twin_service (command ->
//     integrate one period -> state), and one period's integration measured
//     in-process, so that  lockstep p50 / (ping-pong p50 + integration p50)
//     is a ratio from the same run (goal <= 1.3);
//  3. the same lockstep round trip on a domain secured with DDS Security
//     (docs/security.md: authenticated, access-controlled, discovery and
//     data encrypted), as a ratio to the open one from the same run;
//  4. realtime mode at 100 Hz and 1 kHz: the achieved rate and the p99
//     jitter of the state stream (goal at 1 kHz: < 200 us).
//
//   build/bin/dds_bench [--round-trips N] [--realtime-seconds S] [--security DIR]
//
// The secured domain uses DIR's files (scripts/make-pki.sh DIR); without
// DIR it makes two temporary sets with that script, its default and one
// --no-payload-encryption, and measures both. It starts its own processes on DDS
// domains 200-205 and stops them.

#include <signal.h>
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <fastdds/dds/core/condition/WaitSet.hpp>

#include "services/dds/convert.h"
#include "services/dds/dds.h"
#include "services/dds/twin_client.h"
#include "sim/arm_dynamics.h"
#include "sim/ode_twin.h"

namespace armtwin::services {
namespace {

namespace dds = eprosima::fastdds::dds;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

constexpr int kPingDomain = 200;
constexpr int kLockstepDomain = 201;
constexpr int kRealtime100Domain = 202;
constexpr int kRealtime1kDomain = 203;
constexpr int kSecuredLockstepDomain = 204;
constexpr int kLeanSecuredLockstepDomain = 205;
// Round trips per block of the interleaved measurement.
constexpr int kBlock = 250;

struct Percentiles {
  double p50 = 0, p90 = 0, p99 = 0, max = 0;
};

Percentiles Summarise(std::vector<double> us) {
  Percentiles p;
  if (us.empty()) return p;
  std::sort(us.begin(), us.end());
  auto at = [&](double q) { return us[std::min(us.size() - 1, static_cast<std::size_t>(q * static_cast<double>(us.size())))]; };
  p.p50 = at(0.50);
  p.p90 = at(0.90);
  p.p99 = at(0.99);
  p.max = us.back();
  return p;
}

void Print(const char* what, const Percentiles& p) {
  std::printf("%-44s p50 %8.1f us  p90 %8.1f us  p99 %8.1f us  max %8.1f us\n", what, p.p50, p.p90, p.p99, p.max);
}

// A child process, killed (SIGTERM) when this goes out of scope.
class Child {
 public:
  explicit Child(std::vector<std::string> argv) {
    pid_ = ::fork();
    if (pid_ == 0) {
      std::vector<char*> args;
      for (auto& a : argv) args.push_back(a.data());
      args.push_back(nullptr);
      const int devnull = ::open("/dev/null", O_WRONLY);
      ::dup2(devnull, 1);
      ::dup2(devnull, 2);
      ::execv(args[0], args.data());
      ::_exit(127);
    }
  }
  ~Child() {
    ::kill(pid_, SIGTERM);
    int status = 0;
    ::waitpid(pid_, &status, 0);
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

 private:
  pid_t pid_ = -1;
};

std::string BinDir() { return std::filesystem::read_symlink("/proc/self/exe").parent_path().string(); }

// The pong side: answers every command with a state of the same step + 1.
int Pong(int domain) {
  InstallStopSignals();
  Participant participant(domain, "dds_bench_pong");
  CommandReader commands(participant, kCommandTopic, "command_reader");
  StateWriter states(participant, kStateTopic, "state_writer");
  dds::WaitSet waitset;
  waitset.attach_condition(commands.condition());
  dds::ConditionSeq active;
  msg::JointCommand c;
  msg::JointState s;
  while (!StopRequested().load()) {
    waitset.wait(active, ToDuration(100ms));
    while (commands.Take(&c)) {
      s.twin_id(c.twin_id());
      s.episode(c.episode());
      s.step(c.step() + 1);
      s.applied_torque(c.torque());
      states.Write(s);
    }
  }
  return 0;
}

// Raw round trips: command out, wait for the matching state.
class PingPong {
 public:
  PingPong()
      : pong_({BinDir() + "/dds_bench", "--pong", std::to_string(kPingDomain)}),
        participant_(kPingDomain, "dds_bench_ping"),
        commands_(participant_, kCommandTopic, "command_writer"),
        states_(participant_, kStateTopic, "state_reader") {
    waitset_.attach_condition(states_.condition());
    if (!commands_.WaitForReaders(1, 10s)) throw std::runtime_error("pong process did not match");
    while (states_.MatchedWriters() < 1) std::this_thread::sleep_for(5ms);
    command_.twin_id("arm0");
  }
  void Measure(int round_trips, std::vector<double>* us) {
    msg::JointState s;
    dds::ConditionSeq active;
    for (int k = 0; k < round_trips; ++k) {
      command_.step(command_.step() + 1);
      const auto t0 = Clock::now();
      commands_.Write(command_);
      bool got = false;
      while (!got) {
        waitset_.wait(active, ToDuration(1000ms));
        while (states_.Take(&s)) got = got || s.step() == command_.step() + 1;
      }
      us->push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
    }
  }

 private:
  Child pong_;
  Participant participant_;
  CommandWriter commands_;
  StateReader states_;
  dds::WaitSet waitset_;
  msg::JointCommand command_;
};

// Lockstep round trips through twin_service, holding the arm near a pose.
// Secured: both sides with `security`'s files, the twin as the twin role and
// this side as the agent.
class Lockstep {
 public:
  explicit Lockstep(int domain, const std::optional<Security>& security = std::nullopt)
      : twin_(TwinArgs(domain, security)),
        participant_(domain, "dds_bench_lockstep",
                     security ? std::optional<Security>(Security{security->dir, Role::kAgent}) : std::nullopt),
        client_(participant_, "arm0", 10s) {
    client_.WaitForTwin();
    reset_.q0({0.0, 0.3, -0.8});
    NewEpisode();
  }
  void Measure(int round_trips, std::vector<double>* us) {
    for (int k = 0; k < round_trips; ++k) {
      if (client_.last_state().step() >= 1000) NewEpisode();
      const sim::Vector3 tau = sim::GravityTorque(model_, ToVector(client_.last_state().q()));
      const auto t0 = Clock::now();
      client_.Step(tau);
      us->push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
    }
  }

 private:
  static std::vector<std::string> TwinArgs(int domain, const std::optional<Security>& security) {
    std::vector<std::string> args = {BinDir() + "/twin_service", "--domain", std::to_string(domain)};
    if (security) args.insert(args.end(), {"--security", security->dir});
    return args;
  }
  void NewEpisode() {
    reset_.episode(reset_.episode() + 1);
    client_.Reset(reset_);
  }
  Child twin_;
  Participant participant_;
  TwinClient client_;
  msg::EpisodeReset reset_;
  sim::ArmModel model_;
};

// One control period of the ODE twin in-process (what twin_service does
// between receiving a command and publishing the state).
class Integration {
 public:
  Integration() { twin_.Reset(sim::Vector3(0.0, 0.3, -0.8), sim::Vector3::Zero()); }
  void Measure(int periods, std::vector<double>* us) {
    for (int k = 0; k < periods; ++k) {
      if (twin_.state().step >= 1000) twin_.Reset(sim::Vector3(0.0, 0.3, -0.8), sim::Vector3::Zero());
      sim::TwinInput input;
      input.torque = sim::GravityTorque(twin_.model(), twin_.state().q);
      const auto t0 = Clock::now();
      twin_.Step(input);
      us->push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
    }
  }

 private:
  sim::OdeTwin twin_;
};

struct RealtimeResult {
  double rate_hz = 0;
  Percentiles source_jitter;   // |interval - period| of the twin's write times
  Percentiles arrival_jitter;  // |interval - period| as received
  std::uint64_t missed = 0;
  std::size_t samples = 0;
};

RealtimeResult Realtime(int domain, double period, double seconds) {
  const std::string config = "/tmp/dds_bench_rt_" + std::to_string(::getpid()) + ".yaml";
  std::ofstream(config) << "twin:\n  control_period: " << period << "\n";
  Child twin({BinDir() + "/twin_service", "--domain", std::to_string(domain), "--mode", "realtime", "--config",
              config});
  Participant participant(domain, "dds_bench_realtime");
  StateReader states(participant, kStateTopic, "state_reader");
  StatusReader statuses(participant, kStatusTopic, "status_reader");
  dds::WaitSet waitset;
  waitset.attach_condition(states.condition());
  while (states.MatchedWriters() < 1) std::this_thread::sleep_for(5ms);
  std::this_thread::sleep_for(500ms);
  msg::JointState s;
  dds::SampleInfo info;
  while (states.Take(&s)) {
  }
  msg::ServiceStatus status;
  std::uint64_t missed0 = 0;
  while (statuses.Take(&status)) missed0 = status.missed_deadlines();
  std::vector<double> source_ns, arrival_ns;
  const auto start = Clock::now();
  dds::ConditionSeq active;
  while (Clock::now() - start < std::chrono::duration<double>(seconds)) {
    waitset.wait(active, ToDuration(100ms));
    while (states.Take(&s, &info)) {
      arrival_ns.push_back(std::chrono::duration<double, std::nano>(Clock::now() - start).count());
      source_ns.push_back(static_cast<double>(info.source_timestamp.to_ns()));
    }
  }
  const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
  std::this_thread::sleep_for(1100ms);  // the next periodic status
  std::uint64_t missed1 = missed0;
  while (statuses.Take(&status)) missed1 = status.missed_deadlines();
  std::filesystem::remove(config);
  auto jitter = [&](const std::vector<double>& t) {
    std::vector<double> us;
    for (std::size_t k = 1; k < t.size(); ++k) us.push_back(std::abs((t[k] - t[k - 1]) * 1e-3 - period * 1e6));
    return Summarise(us);
  };
  RealtimeResult r;
  r.samples = arrival_ns.size();
  r.rate_hz = static_cast<double>(arrival_ns.size()) / elapsed;
  r.source_jitter = jitter(source_ns);
  r.arrival_jitter = jitter(arrival_ns);
  r.missed = missed1 - missed0;
  return r;
}

int Main(int argc, char** argv) {
  CLI::App app{"dds_bench: Fast DDS floor, lockstep round trip through twin_service, realtime jitter"};
  int round_trips = 5000, pong_domain = -1;
  double realtime_seconds = 5.0;
  app.add_option("--round-trips", round_trips, "round trips per measurement")->capture_default_str();
  app.add_option("--realtime-seconds", realtime_seconds, "seconds of each realtime run")->capture_default_str();
  app.add_option("--pong", pong_domain, "(internal) run as the pong process on this domain");
  std::string security_dir;
  app.add_option("--security", security_dir,
                 "DDS Security files for the secured round trip (default: a temporary set, scripts/make-pki.sh)");
  CLI11_PARSE(app, argc, argv);
  if (pong_domain >= 0) return Pong(pong_domain);
  // Without --security: make-pki.sh's default files, and its files with
  // --no-payload-encryption for a second secured figure.
  std::string temporary, lean_dir;
  if (security_dir.empty()) {
    temporary = "/tmp/dds_bench_pki_" + std::to_string(::getpid());
    const std::string make = std::string("bash '") + ARMTWIN_MAKE_PKI + "' '" + temporary;
    if (std::system((make + "/full' > /dev/null").c_str()) != 0 ||
        std::system((make + "/lean' --no-payload-encryption > /dev/null").c_str()) != 0) {
      std::filesystem::remove_all(temporary);
      throw std::runtime_error("scripts/make-pki.sh failed: give --security DIR");
    }
    security_dir = temporary + "/full";
    lean_dir = temporary + "/lean";
  }
  // Removed on every exit from here.
  struct Remove {
    std::string dir;
    ~Remove() {
      if (!dir.empty()) std::filesystem::remove_all(dir);
    }
  } remove_temporary{temporary};
  const std::optional<Security> security = SecurityFor(Role::kTwin, security_dir);

  std::printf("dds_bench: %d round trips each, realtime runs of %.1f s\n", round_trips, realtime_seconds);
  std::printf("(the round-trip measurements run interleaved, in blocks of %d, so that they share\n"
              " whatever else the machine is doing)\n\n", kBlock);
  PingPong ping_pong;
  Lockstep lockstep_client(kLockstepDomain);
  Lockstep secured_client(kSecuredLockstepDomain, security);
  std::unique_ptr<Lockstep> lean_client;
  if (!lean_dir.empty()) {
    lean_client = std::make_unique<Lockstep>(kLeanSecuredLockstepDomain, SecurityFor(Role::kTwin, lean_dir));
  }
  Integration integration_run;
  std::this_thread::sleep_for(300ms);
  // Warm-up, not recorded.
  std::vector<double> ping_us, integration_us, lockstep_us, secured_us, lean_us, ignored;
  ping_pong.Measure(kBlock, &ignored);
  lockstep_client.Measure(kBlock, &ignored);
  secured_client.Measure(kBlock, &ignored);
  if (lean_client) lean_client->Measure(kBlock, &ignored);
  for (int done = 0; done < round_trips; done += kBlock) {
    ping_pong.Measure(kBlock, &ping_us);
    integration_run.Measure(kBlock, &integration_us);
    lockstep_client.Measure(kBlock, &lockstep_us);
    secured_client.Measure(kBlock, &secured_us);
    if (lean_client) lean_client->Measure(kBlock, &lean_us);
  }
  const Percentiles ping = Summarise(ping_us);
  const Percentiles integration = Summarise(integration_us);
  const Percentiles lockstep = Summarise(lockstep_us);
  const Percentiles secured = Summarise(secured_us);
  Print("raw DDS ping-pong (command -> state)", ping);
  Print("one control period integrated in-process", integration);
  Print("lockstep step through twin_service", lockstep);
  Print("lockstep step, DDS Security on", secured);
  const double floor = ping.p50 + integration.p50;
  std::printf("\nlockstep p50 / (ping-pong p50 + integration p50) = %.1f / (%.1f + %.1f) = %.3f (goal <= 1.3)\n",
              lockstep.p50, ping.p50, integration.p50, lockstep.p50 / floor);
  std::printf("secured lockstep / open lockstep: p50 %.1f / %.1f = %.3f, p99 %.1f / %.1f = %.3f\n", secured.p50,
              lockstep.p50, secured.p50 / lockstep.p50, secured.p99, lockstep.p99, secured.p99 / lockstep.p99);
  if (lean_client) {
    const Percentiles lean = Summarise(lean_us);
    Print("lockstep step, security, one encryption", lean);
    std::printf("secured lockstep without payload encryption / open lockstep: p50 %.1f / %.1f = %.3f, "
                "p99 %.1f / %.1f = %.3f\n", lean.p50, lockstep.p50, lean.p50 / lockstep.p50, lean.p99, lockstep.p99,
                lean.p99 / lockstep.p99);
  }
  std::printf("\n");

  for (const auto& [domain, period] : {std::pair<int, double>{kRealtime100Domain, 0.01}, {kRealtime1kDomain, 0.001}}) {
    const RealtimeResult r = Realtime(domain, period, realtime_seconds);
    std::printf("realtime %5.0f Hz: achieved %8.2f Hz over %zu states, missed deadlines %llu\n", 1.0 / period,
                r.rate_hz, r.samples, static_cast<unsigned long long>(r.missed));
    Print("  jitter of the twin's write times", r.source_jitter);
    Print("  jitter as received", r.arrival_jitter);
  }
  return 0;
}

}  // namespace
}  // namespace armtwin::services

int main(int argc, char** argv) {
  try {
    return armtwin::services::Main(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dds_bench: %s\n", e.what());
    return 1;
  }
}
