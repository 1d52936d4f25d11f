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
//  4. realtime mode as a matrix: 100 Hz and 1 kHz, the realtime settings
//     (SCHED_FIFO 80, memory locked) off and on for the twin and the
//     receiver, an idle machine and one with a CPU hog per CPU; each run's
//     achieved rate, missed deadlines, lost states and the jitter of the
//     state stream as written and as received (goal at 1 kHz with the
//     settings, idle: p99 received < 200 us, no missed deadline).
//
//   build/bin/dds_bench [--round-trips N] [--realtime-seconds S] [--security DIR] [--realtime-only]
//
// The secured domain uses DIR's files (scripts/make-pki.sh DIR); without
// DIR it makes two temporary sets with that script, its default and one
// --no-payload-encryption, and measures both. --realtime-only runs the
// matrix alone. It starts its own processes on DDS domains 200, 201, 204
// and 205 (round trips) and 220-227 (one a realtime run) and stops them.

#include <signal.h>
#include <fcntl.h>
#include <sched.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <fastdds/dds/core/condition/WaitSet.hpp>

#include "services/protocol/convert.h"
#include "services/protocol/participant.h"
#include "services/protocol/twin_client.h"
#include "services/process.h"
#include "sim/arm_dynamics.h"
#include "sim/ode_twin.h"
#include "util/realtime.h"

namespace armtwin::services {
namespace {

namespace dds = eprosima::fastdds::dds;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

constexpr int kPingDomain = 200;
constexpr int kLockstepDomain = 201;
constexpr int kSecuredLockstepDomain = 204;
constexpr int kLeanSecuredLockstepDomain = 205;
// The realtime matrix: run k (0-7) on domain kRealtimeDomain + k, so that
// no run hears a straggler of the one before.
constexpr int kRealtimeDomain = 220;
// The realtime settings of an "on" run, for the twin and the receiver.
constexpr int kRealtimePriority = 80;
// What the realtime probe's stdout lines begin with; anything else on it
// (Fast DDS's own log) is passed on to stderr.
constexpr const char* kProbeLine = "realtime-probe ";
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

// How a child process ended, in words.
std::string DescribeExit(int status) {
  if (WIFEXITED(status)) return "exit status " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return std::string("killed by signal ") + ::strsignal(WTERMSIG(status));
  return "wait status " + std::to_string(status);
}

// A child process, killed (SIGTERM) when this goes out of scope. Its
// stdout and stderr go to `output` (a file, truncated), by default nowhere.
class Child {
 public:
  explicit Child(std::vector<std::string> argv, const std::string& output = "/dev/null") {
    // Built before the fork: the child of a process with threads (Fast
    // DDS's) should do no more than it must before exec.
    std::vector<char*> args;
    for (auto& a : argv) args.push_back(a.data());
    args.push_back(nullptr);
    pid_ = ::fork();
    if (pid_ == 0) {
      const int out = ::open(output.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(out, 1);
      ::dup2(out, 2);
      ::execv(args[0], args.data());
      ::_exit(127);
    }
    if (pid_ < 0) throw std::runtime_error(std::string("fork failed: ") + std::strerror(errno));
  }
  ~Child() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGTERM);
    int status = 0;
    ::waitpid(pid_, &status, 0);
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  pid_t pid() const { return pid_; }
  // How it ended, once it has (it is reaped then); nullopt while it runs.
  std::optional<int> Exited() {
    int status = 0;
    if (pid_ > 0 && ::waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      exited_ = status;
    }
    return exited_;
  }

 private:
  pid_t pid_ = -1;
  std::optional<int> exited_;
};

// A busy neighbour: one CPU hog per online CPU, each an endless loop at the
// normal priority (SCHED_OTHER, nice 0), so that the twin and the receiver
// share every core with a process that always wants it. Killed (SIGKILL)
// when this goes out of scope.
class Hogs {
 public:
  explicit Hogs(int count) {
    for (int k = 0; k < count; ++k) {
      const pid_t pid = ::fork();
      if (pid == 0) {
        // Gone with this process whatever ends it.
        ::prctl(PR_SET_PDEATHSIG, SIGKILL);
        // Normal priority even when the bench itself was started under
        // another (chrt, nice): the neighbour is an ordinary process.
        sched_param normal{};
        ::sched_setscheduler(0, SCHED_OTHER, &normal);
        ::setpriority(PRIO_PROCESS, 0, 0);
        volatile std::uint64_t spin = 0;
        for (;;) spin = spin + 1;
      }
      if (pid < 0) throw std::runtime_error(std::string("fork of a CPU hog failed: ") + std::strerror(errno));
      pids_.push_back(pid);
    }
  }
  ~Hogs() {
    for (const pid_t pid : pids_) ::kill(pid, SIGKILL);
    for (const pid_t pid : pids_) {
      int status = 0;
      ::waitpid(pid, &status, 0);
    }
  }
  Hogs(const Hogs&) = delete;
  Hogs& operator=(const Hogs&) = delete;

 private:
  std::vector<pid_t> pids_;
};

std::string BinDir() { return std::filesystem::read_symlink("/proc/self/exe").parent_path().string(); }

// The pong side: answers every command with a state of the same step + 1.
int Pong(int domain) {
  InstallStopSignals();
  Participant participant(domain, "dds_bench_pong");
  CommandReader commands(participant);
  StateWriter states(participant);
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
        commands_(participant_),
        states_(participant_) {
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

// Removes a file or directory on every exit from the scope.
struct Remove {
  std::string path;
  ~Remove() {
    std::error_code ignored;
    if (!path.empty()) std::filesystem::remove_all(path, ignored);
  }
};

// The last `chars` characters of the file `path` (a child's output).
std::string Tail(const std::string& path, std::size_t chars = 2000) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  const std::string all = text.str();
  return all.size() > chars ? "..." + all.substr(all.size() - chars) : all;
}

// A number for a child's command line, exactly.
std::string Show(double x) {
  char text[32];
  std::snprintf(text, sizeof text, "%.17g", x);
  return text;
}

// One state as the receiver saw it.
struct StateTimes {
  std::uint32_t episode = 0;
  std::int64_t step = 0;
  std::int64_t source_ns = 0;     // the twin's write time (source timestamp)
  std::int64_t reception_ns = 0;  // Fast DDS's reception timestamp (0: none)
  std::int64_t take_ns = 0;       // the steady clock when taken
};

struct RealtimeResult {
  double rate_hz = 0;
  Percentiles source_jitter;   // |interval - steps * period| of the twin's write times
  Percentiles arrival_jitter;  // the same as received
  std::uint64_t missed = 0;
  std::int64_t lost = 0;  // steps that never arrived
  std::size_t samples = 0;
  // As received = at Fast DDS's reception timestamps; false: at the take
  // time, because some reception timestamp was zero or implausible.
  bool reception = true;
};

// |interval - steps * period| between consecutive states of an episode, us,
// at the times `at` gives. A state lost on the way (two steps in two
// periods) is no jitter, it is counted as lost; a period the twin skipped
// after an overrun (one step in two periods) is jitter, and a missed deadline.
template <typename At>
Percentiles Jitter(const std::vector<StateTimes>& states, double period, At at) {
  std::vector<double> us;
  for (std::size_t k = 1; k < states.size(); ++k) {
    const StateTimes& a = states[k - 1];
    const StateTimes& b = states[k];
    if (b.episode != a.episode || b.step <= a.step) continue;
    us.push_back(std::abs(static_cast<double>(at(b) - at(a)) * 1e-3 -
                          static_cast<double>(b.step - a.step) * period * 1e6));
  }
  return Summarise(us);
}

// The realtime settings as process `pid` has them, seen from outside
// (/proc): on how many of its threads SCHED_FIFO, how much memory locked.
// Granted when every thread runs SCHED_FIFO and memory is locked: a thread
// created before the settings were asked for keeps the normal scheduler.
util::RealtimeOutcome Observed(const std::string& who, pid_t pid) {
  int threads = 0, fifo = 0;
  std::error_code error;
  for (const auto& task : std::filesystem::directory_iterator("/proc/" + std::to_string(pid) + "/task", error)) {
    const int policy = ::sched_getscheduler(static_cast<pid_t>(std::stol(task.path().filename().string())));
    if (policy < 0) continue;  // ended since the listing
    ++threads;
    if (policy == SCHED_FIFO) ++fifo;
  }
  long locked_kb = 0;
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(status, line);) {
    if (line.rfind("VmLck:", 0) == 0) locked_kb = std::atol(line.c_str() + 6);
  }
  util::RealtimeOutcome o;
  o.granted = threads > 0 && fifo == threads && locked_kb > 0;
  o.text = who + " runs " + std::to_string(fifo) + " of its " + std::to_string(threads) +
           " threads under SCHED_FIFO, " +
           (locked_kb > 0 ? std::to_string(locked_kb) + " kB of memory locked" : std::string("no memory locked"));
  if (!o.granted) o.text += " (wanted: every thread under SCHED_FIFO, memory locked)";
  return o;
}

// One run of the realtime matrix, in a fresh process (a copy of the bench,
// --realtime-probe), so that nothing of an earlier run (Fast DDS's threads,
// a scheduler) carries over and so that the settings can be asked for
// before any thread exists. Starts twin_service in realtime mode at
// `period` on `domain`, with the realtime settings in its config when
// `settings`, and receives its states for `seconds`. With the settings
// this process asks for them too, before it creates its participant, so
// that Fast DDS's threads (which receive the states and stamp them) inherit
// SCHED_FIFO: "as received" includes the receiver's scheduling. Prints its
// figures as kProbeLine lines for the parent.
int RealtimeProbe(int domain, double period, double seconds, bool settings) {
  const std::string base = "/tmp/dds_bench_rt_" + std::to_string(::getpid());
  const std::string config = base + ".yaml", log = base + ".log";
  const Remove remove_config{config}, remove_log{log};
  {
    std::ofstream yaml(config);
    yaml << "twin:\n  control_period: " << Show(period) << "\n";
    if (settings) yaml << "  realtime:\n    priority: " << kRealtimePriority << "\n    lock_memory: true\n";
  }
  // Forked before this process asks for anything: the twin has the
  // settings from its config or not at all, never by inheritance.
  Child twin({BinDir() + "/twin_service", "--domain", std::to_string(domain), "--mode", "realtime", "--config",
              config},
             log);
  std::vector<util::RealtimeOutcome> outcomes;
  if (settings) {
    for (const auto& o : util::ApplyRealtime({kRealtimePriority, true, -1}).outcomes) {
      outcomes.push_back({o.granted, "receiver: " + o.text});
    }
  }
  Participant participant(domain, "dds_bench_realtime");
  StateReader states(participant);
  StatusReader statuses(participant);
  dds::WaitSet waitset;
  waitset.attach_condition(states.condition());
  const auto give_up = Clock::now() + 20s;
  while (states.MatchedWriters() < 1) {
    if (const auto exited = twin.Exited()) {
      throw std::runtime_error("twin_service ended (" + DescribeExit(*exited) +
                               ") before it published a state; its output:\n" + Tail(log));
    }
    if (Clock::now() > give_up) throw std::runtime_error("twin_service published no state in 20 s; its output:\n" + Tail(log));
    std::this_thread::sleep_for(5ms);
  }
  std::this_thread::sleep_for(500ms);
  msg::JointState s;
  dds::SampleInfo info;
  while (states.Take(&s)) {
  }
  msg::ServiceStatus status;
  std::uint64_t missed0 = 0;
  while (statuses.Take(&status)) missed0 = status.missed_deadlines();
  // Room for the whole run: no allocation (nor, memory locked, page
  // fault) in the middle of it.
  std::vector<StateTimes> seen;
  seen.reserve(static_cast<std::size_t>(1.5 * seconds / period) + 1000);
  const auto start = Clock::now();
  dds::ConditionSeq active;
  while (Clock::now() - start < std::chrono::duration<double>(seconds)) {
    waitset.wait(active, ToDuration(100ms));
    while (states.Take(&s, &info)) {
      const auto now = Clock::now();
      seen.push_back({s.episode(), s.step(), info.source_timestamp.to_ns(), info.reception_timestamp.to_ns(),
                      std::chrono::duration_cast<std::chrono::nanoseconds>(now - start).count()});
    }
  }
  const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
  std::this_thread::sleep_for(1100ms);  // the next periodic status
  std::uint64_t missed1 = missed0;
  while (statuses.Take(&status)) missed1 = status.missed_deadlines();
  if (settings) {
    outcomes.push_back(Observed("receiver", ::getpid()));
    outcomes.push_back(Observed("twin_service", twin.pid()));
  }
  if (const auto exited = twin.Exited()) {
    throw std::runtime_error("twin_service ended (" + DescribeExit(*exited) + ") during the run; its output:\n" +
                             Tail(log));
  }

  RealtimeResult r;
  r.samples = seen.size();
  r.rate_hz = static_cast<double>(seen.size()) / elapsed;
  r.missed = missed1 - missed0;
  for (std::size_t k = 1; k < seen.size(); ++k) {
    if (seen[k].episode == seen[k - 1].episode && seen[k].step > seen[k - 1].step) {
      r.lost += seen[k].step - seen[k - 1].step - 1;
    }
  }
  // Fast DDS stamps a sample as its receiving thread gets it, on the same
  // (wall) clock as the writer's source timestamp; a stamp that is missing
  // or not after the write (by under a second) is not one, and then the
  // whole run is timed when taken instead.
  std::size_t implausible = 0;
  for (const StateTimes& t : seen) {
    if (t.reception_ns <= 0 || t.reception_ns < t.source_ns || t.reception_ns - t.source_ns > 1'000'000'000) {
      ++implausible;
    }
  }
  r.reception = !seen.empty() && implausible == 0;
  r.source_jitter = Jitter(seen, period, [](const StateTimes& t) { return t.source_ns; });
  r.arrival_jitter = r.reception ? Jitter(seen, period, [](const StateTimes& t) { return t.reception_ns; })
                                 : Jitter(seen, period, [](const StateTimes& t) { return t.take_ns; });
  for (const auto& o : outcomes) std::printf("%soutcome %d %s\n", kProbeLine, o.granted ? 1 : 0, o.text.c_str());
  std::printf("%sresult rate=%.6f samples=%zu missed=%llu lost=%lld reception=%d implausible=%zu "
              "wp50=%.3f wp99=%.3f wmax=%.3f rp50=%.3f rp99=%.3f rmax=%.3f\n",
              kProbeLine, r.rate_hz, r.samples, static_cast<unsigned long long>(r.missed),
              static_cast<long long>(r.lost), r.reception ? 1 : 0, implausible, r.source_jitter.p50,
              r.source_jitter.p99, r.source_jitter.max, r.arrival_jitter.p50, r.arrival_jitter.p99,
              r.arrival_jitter.max);
  return 0;
}

// Runs `argv` to its end; returns its stdout (its stderr is this
// process's) and sets `status` to its wait status.
std::string RunToEnd(std::vector<std::string> argv, int* status) {
  std::vector<char*> args;
  for (auto& a : argv) args.push_back(a.data());
  args.push_back(nullptr);
  int out[2];
  if (::pipe(out) != 0) throw std::runtime_error(std::string("pipe failed: ") + std::strerror(errno));
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::dup2(out[1], 1);
    ::close(out[0]);
    ::close(out[1]);
    ::execv(args[0], args.data());
    ::_exit(127);
  }
  ::close(out[1]);
  if (pid < 0) {
    ::close(out[0]);
    throw std::runtime_error(std::string("fork failed: ") + std::strerror(errno));
  }
  std::string text;
  char buffer[4096];
  for (;;) {
    const ssize_t n = ::read(out[0], buffer, sizeof buffer);
    if (n > 0) {
      text.append(buffer, static_cast<std::size_t>(n));
    } else if (n == 0 || errno != EINTR) {
      break;
    }
  }
  ::close(out[0]);
  while (::waitpid(pid, status, 0) < 0 && errno == EINTR) {
  }
  return text;
}

// One run of the realtime matrix, as its probe reported it.
struct RealtimeRun {
  double period = 0;
  bool settings = false;
  bool busy = false;
  std::optional<RealtimeResult> result;  // none: the probe failed (error)
  std::vector<util::RealtimeOutcome> outcomes;
  std::string error;
  // Some setting was refused: the run went (partly) without it.
  bool Refused() const {
    return std::any_of(outcomes.begin(), outcomes.end(), [](const auto& o) { return !o.granted; });
  }
};

// Reads a probe's kProbeLine lines into `run`; passes the others (Fast
// DDS's log) on to stderr.
void ParseProbe(const std::string& output, RealtimeRun* run) {
  std::istringstream lines(output);
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind(kProbeLine, 0) != 0) {
      std::fprintf(stderr, "%s\n", line.c_str());
      continue;
    }
    std::istringstream words(line.substr(std::strlen(kProbeLine)));
    std::string kind;
    words >> kind;
    if (kind == "outcome") {
      int granted = 0;
      std::string text;
      words >> granted;
      std::getline(words >> std::ws, text);
      run->outcomes.push_back({granted != 0, text});
    } else if (kind == "result") {
      std::map<std::string, double> v;
      for (std::string pair; words >> pair;) {
        const auto eq = pair.find('=');
        if (eq != std::string::npos) v[pair.substr(0, eq)] = std::strtod(pair.c_str() + eq + 1, nullptr);
      }
      auto get = [&](const char* key) {
        const auto it = v.find(key);
        if (it == v.end()) throw std::runtime_error(std::string("the realtime probe's result lacks ") + key + ": " + line);
        return it->second;
      };
      RealtimeResult r;
      r.rate_hz = get("rate");
      r.samples = static_cast<std::size_t>(get("samples"));
      r.missed = static_cast<std::uint64_t>(get("missed"));
      r.lost = static_cast<std::int64_t>(get("lost"));
      r.reception = get("reception") != 0;
      r.source_jitter = {get("wp50"), 0, get("wp99"), get("wmax")};
      r.arrival_jitter = {get("rp50"), 0, get("rp99"), get("rmax")};
      run->result = r;
    }
  }
}

std::string RateLabel(double period) {
  char text[32];
  const double hz = 1.0 / period;
  if (hz >= 1000) {
    std::snprintf(text, sizeof text, "%g kHz", hz / 1000);
  } else {
    std::snprintf(text, sizeof text, "%g Hz", hz);
  }
  return text;
}

// The realtime matrix: rate x settings x neighbour, one probe process each
// on its own domain; prints one table. 1 when a run failed.
int RealtimeMatrix(double seconds) {
  const int cpus = static_cast<int>(::sysconf(_SC_NPROCESSORS_ONLN));
  std::vector<RealtimeRun> runs;
  for (const double period : {0.01, 0.001}) {
    for (const bool settings : {false, true}) {
      for (const bool busy : {false, true}) {
        RealtimeRun run;
        run.period = period;
        run.settings = settings;
        run.busy = busy;
        runs.push_back(run);
      }
    }
  }
  auto describe = [](const RealtimeRun& run) {
    return RateLabel(run.period) + ", settings " + (run.settings ? "on" : "off") + ", " +
           (run.busy ? "busy" : "idle") + " neighbour";
  };
  for (std::size_t k = 0; k < runs.size(); ++k) {
    RealtimeRun& run = runs[k];
    const int domain = kRealtimeDomain + static_cast<int>(k);
    std::fprintf(stderr, "dds_bench: realtime run %zu of %zu: %s (domain %d)\n", k + 1, runs.size(),
                 describe(run).c_str(), domain);
    std::vector<std::string> args = {BinDir() + "/dds_bench", "--realtime-probe", std::to_string(domain),
                                     "--probe-period", Show(run.period), "--realtime-seconds", Show(seconds)};
    if (run.settings) args.push_back("--probe-settings");
    int status = 0;
    std::string output;
    {
      // Started before the probe (and so before its twin), killed after it.
      const Hogs hogs(run.busy ? cpus : 0);
      output = RunToEnd(args, &status);
    }
    try {
      ParseProbe(output, &run);
    } catch (const std::exception& e) {
      run.error = e.what();
    }
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
      run.error = "its probe failed (" + DescribeExit(status) + "; the probe's error is above)";
    } else if (run.error.empty() && !run.result) {
      run.error = "its probe printed no result";
    }
    if (!run.error.empty()) {
      run.result.reset();
      std::fprintf(stderr, "dds_bench: realtime run %s: %s\n", describe(run).c_str(), run.error.c_str());
    }
  }

  const bool all_reception = std::all_of(runs.begin(), runs.end(), [](const RealtimeRun& r) {
    return !r.result || r.result->reception;
  });
  const bool no_reception = std::none_of(runs.begin(), runs.end(), [](const RealtimeRun& r) {
    return r.result && r.result->reception;
  });
  const char* received = all_reception ? "reception timestamps"
                         : no_reception
                             ? "the steady clock when taken, Fast DDS's reception timestamps being zero or implausible"
                             : "reception timestamps, in the rows marked * the steady clock when taken";
  std::printf("realtime twin: %.1f s a run (source: the twin's write times; received: %s)\n", seconds, received);
  std::printf("busy neighbour: %d CPU hog%s (one per online CPU, SCHED_OTHER, nice 0); settings on: SCHED_FIFO %d, "
              "memory locked, for the twin and the receiver\n",
              cpus, cpus == 1 ? "" : "s", kRealtimePriority);
  std::printf("%-7s  %-12s  %-9s  %11s  %6s  %5s  %-26s  %s\n", "rate", "settings", "neighbour", "achieved Hz",
              "missed", "lost", "write p50/p99/max us", "received p50/p99/max us");
  for (const RealtimeRun& run : runs) {
    const std::string settings = run.settings ? (run.Refused() ? "on (refused)" : "on") : "off";
    std::printf("%-7s  %-12s  %-9s  ", RateLabel(run.period).c_str(), settings.c_str(), run.busy ? "busy" : "idle");
    if (!run.result) {
      std::printf("failed: %s\n", run.error.c_str());
      continue;
    }
    const RealtimeResult& r = *run.result;
    std::printf("%11.2f  %6llu  %5lld  %7.1f /%7.1f /%8.1f  %7.1f /%7.1f /%8.1f%s\n", r.rate_hz,
                static_cast<unsigned long long>(r.missed), static_cast<long long>(r.lost), r.source_jitter.p50,
                r.source_jitter.p99, r.source_jitter.max, r.arrival_jitter.p50, r.arrival_jitter.p99,
                r.arrival_jitter.max, !r.reception && !no_reception ? " *" : "");
  }
  std::printf("goal at 1 kHz with the settings granted, idle: p99 received < 200 us and 0 missed deadlines: ");
  const auto goal = std::find_if(runs.begin(), runs.end(), [](const RealtimeRun& r) {
    return r.period == 0.001 && r.settings && !r.busy;
  });
  if (!goal->result) {
    std::printf("not judged (the run failed)\n");
  } else {
    const RealtimeResult& r = *goal->result;
    const bool met = r.arrival_jitter.p99 < 200.0 && r.missed == 0;
    std::printf("%s (p99 received %.1f us, %llu missed)\n",
                goal->Refused() ? "not judged, the settings were refused" : met ? "met" : "NOT met",
                r.arrival_jitter.p99, static_cast<unsigned long long>(r.missed));
  }
  for (const RealtimeRun& run : runs) {
    if (!run.settings || run.outcomes.empty()) continue;
    std::printf("settings on, %s, %s neighbour%s:\n", RateLabel(run.period).c_str(), run.busy ? "busy" : "idle",
                run.Refused() ? " (refused: the row ran without them)" : "");
    for (const auto& o : run.outcomes) std::printf("  %s\n", o.text.c_str());
  }
  return std::any_of(runs.begin(), runs.end(), [](const RealtimeRun& r) { return !r.result; }) ? 1 : 0;
}

// The round-trip measurements (1-3 of the header).
void RoundTrips(int round_trips, std::string security_dir) {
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
  const Remove remove_temporary{temporary};
  const std::optional<Security> security = SecurityFor(Role::kTwin, security_dir);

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
  std::fflush(stdout);
}

int Main(int argc, char** argv) {
  CLI::App app{"dds_bench: Fast DDS floor, lockstep round trip through twin_service, realtime jitter"};
  int round_trips = 5000, pong_domain = -1, probe_domain = -1;
  double realtime_seconds = 10.0, probe_period = 0.001;
  bool realtime_only = false, probe_settings = false;
  app.add_option("--round-trips", round_trips, "round trips per measurement")->capture_default_str();
  app.add_option("--realtime-seconds", realtime_seconds, "seconds of each realtime run")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_flag("--realtime-only", realtime_only, "run only the realtime matrix (no round trips)");
  app.add_option("--pong", pong_domain, "(internal) run as the pong process on this domain");
  app.add_option("--realtime-probe", probe_domain, "(internal) run one realtime measurement on this domain");
  app.add_option("--probe-period", probe_period, "(internal) the realtime probe's control period, s")
      ->check(CLI::PositiveNumber);
  app.add_flag("--probe-settings", probe_settings, "(internal) the realtime probe with the realtime settings");
  std::string security_dir;
  app.add_option("--security", security_dir,
                 "DDS Security files for the secured round trip (default: a temporary set, scripts/make-pki.sh)");
  CLI11_PARSE(app, argc, argv);
  if (pong_domain >= 0) return Pong(pong_domain);
  if (probe_domain >= 0) return RealtimeProbe(probe_domain, probe_period, realtime_seconds, probe_settings);

  if (realtime_only) {
    std::printf("dds_bench: realtime runs of %.1f s only\n\n", realtime_seconds);
  } else {
    std::printf("dds_bench: %d round trips each, realtime runs of %.1f s\n", round_trips, realtime_seconds);
    // Its processes and participants are gone before the realtime runs.
    RoundTrips(round_trips, security_dir);
  }
  std::fflush(stdout);
  return RealtimeMatrix(realtime_seconds);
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
