// What a twin pays for the samples addressed to other twins of its domain.
//
// N twin_service processes (default 64, ids fleet0..fleetN-1) share one DDS
// domain; this program drives fleet0 hard in lockstep (TwinClient: command,
// wait for the state, as a learner does) and measures the CPU time that the
// N - 1 other twins, the bystanders, spend meanwhile:
//
//   CPU per foreign sample per twin =
//       (bystanders' CPU over the drive - their CPU over an idle window of the
//        same length) / (N - 1) / (commands + resets sent to fleet0)
//
// and the driven loop's rate (steps/s) with N - 1 bystanders against the
// same twin alone in a domain of its own, as a ratio of the same run. Each
// "path" is one way of starting the fleet: `unfiltered` (twin_service
// --no-content-filter, every twin takes every sample and drops the foreign
// ones itself) and `filtered` (the default: the twin's readers are
// content-filtered on its id, docs/protocol.md, "Filtering"). Each repeat
// runs the lone twin and every path in turn (the order of the paths
// alternating between repeats), so that the paths share whatever else the
// machine is doing; the summary is the median over the repeats.
//
//   build/bin/foreign_sample_bench [--twins 64] [--seconds 10] [--repeats 3]
//                                  [--paths unfiltered,filtered]
//
// CPU time is the sum over a process's threads of /proc/PID/task/TID/schedstat
// (nanoseconds on the CPU); wake-ups, counted the same way, are the threads'
// voluntary context switches. Every process it starts, and this one, loads
// the QoS profiles as every armtwin executable does, so
// FASTRTPS_DEFAULT_PROFILES_FILE runs the comparison with other profiles (an
// older armtwin_qos.xml, say). It starts its processes on DDS domains 210 (the
// lone twin), 211 (unfiltered) and 212 (filtered) and stops every one of them,
// also on Ctrl-C or failure.

#include <signal.h>
#include <fcntl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>

#include "services/protocol/participant.h"
#include "services/protocol/twin_client.h"
#include "services/process.h"

namespace armtwin::services {
namespace {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

constexpr int kLoneDomain = 210;
constexpr int kUnfilteredDomain = 211;
constexpr int kFilteredDomain = 212;
// Steps per episode of the drive (then a reset, as a learner's episodes).
constexpr int kEpisodeSteps = 1000;
// After every twin has matched: past the participants' 2 s of initial
// announcements, so that the idle window is the fleet's steady state.
constexpr auto kSettle = 4s;

std::string BinDir() { return std::filesystem::read_symlink("/proc/self/exe").parent_path().string(); }

// CPU time of every thread of process `pid` so far, in seconds.
double CpuSeconds(pid_t pid) {
  const std::string tasks = "/proc/" + std::to_string(pid) + "/task";
  long long ns = 0;
  std::error_code error;
  for (const auto& task : std::filesystem::directory_iterator(tasks, error)) {
    std::ifstream in(task.path() / "schedstat");
    long long on_cpu = 0;
    if (in >> on_cpu) ns += on_cpu;
  }
  if (error) throw std::runtime_error("cannot read " + tasks + " (did the process exit?)");
  return static_cast<double>(ns) * 1e-9;
}

double CpuSeconds(const std::vector<pid_t>& pids) {
  double total = 0;
  for (const pid_t pid : pids) total += CpuSeconds(pid);
  return total;
}

// Context switches of every thread of the processes `pids` so far
// (voluntary ones: a thread that slept and was woken, by a sample, say).
long long Wakeups(const std::vector<pid_t>& pids) {
  long long total = 0;
  for (const pid_t pid : pids) {
    std::error_code error;
    for (const auto& task : std::filesystem::directory_iterator("/proc/" + std::to_string(pid) + "/task", error)) {
      std::ifstream in(task.path() / "status");
      std::string line;
      while (std::getline(in, line)) {
        if (line.rfind("voluntary_ctxt_switches:", 0) == 0) total += std::stoll(line.substr(line.find(':') + 1));
      }
    }
  }
  return total;
}

// This process's own CPU time (the learner's side), in seconds.
double OwnCpuSeconds() {
  rusage usage{};
  ::getrusage(RUSAGE_SELF, &usage);
  auto seconds = [](const timeval& t) { return static_cast<double>(t.tv_sec) + static_cast<double>(t.tv_usec) * 1e-6; };
  return seconds(usage.ru_utime) + seconds(usage.ru_stime);
}

// twin_service processes, each with its log in `log_dir`; stopped together
// (SIGTERM to all, then wait; SIGKILL after 10 s) when destroyed.
class Fleet {
 public:
  Fleet(int domain, int twins, const std::vector<std::string>& extra_args, const std::string& log_dir) {
    for (int i = 0; i < twins; ++i) {
      const std::string id = "fleet" + std::to_string(i);
      std::vector<std::string> argv = {BinDir() + "/twin_service", "--twin", id, "--domain", std::to_string(domain)};
      argv.insert(argv.end(), extra_args.begin(), extra_args.end());
      const std::string log = log_dir + "/" + std::to_string(domain) + "_" + id + ".log";
      const pid_t pid = ::fork();
      if (pid < 0) throw std::runtime_error("fork failed");
      if (pid == 0) {
        const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (fd >= 0) {
          ::dup2(fd, 1);
          ::dup2(fd, 2);
        }
        std::vector<char*> args;
        for (auto& a : argv) args.push_back(a.data());
        args.push_back(nullptr);
        ::execv(args[0], args.data());
        ::_exit(127);
      }
      pids_.push_back(pid);
    }
  }
  ~Fleet() {
    for (const pid_t pid : pids_) ::kill(pid, SIGTERM);
    const auto deadline = Clock::now() + 10s;
    for (const pid_t pid : pids_) {
      int status = 0;
      while (::waitpid(pid, &status, WNOHANG) == 0) {
        if (Clock::now() >= deadline) {
          ::kill(pid, SIGKILL);
          ::waitpid(pid, &status, 0);
          break;
        }
        std::this_thread::sleep_for(10ms);
      }
    }
  }
  Fleet(const Fleet&) = delete;
  Fleet& operator=(const Fleet&) = delete;

  /// The driven twin (fleet0) and the others.
  pid_t driven() const { return pids_.front(); }
  std::vector<pid_t> bystanders() const { return {pids_.begin() + 1, pids_.end()}; }

 private:
  std::vector<pid_t> pids_;
};

void CheckStop() {
  if (StopRequested().load()) throw std::runtime_error("interrupted");
}

// Steps fleet0 in lockstep for `seconds`, a reset every kEpisodeSteps.
struct Drive {
  long long steps = 0;
  long long resets = 0;
  double elapsed = 0;
};

Drive DriveFor(TwinClient& client, double seconds, std::uint32_t* episode) {
  Drive d;
  msg::EpisodeReset reset;
  reset.mode(msg::TWIN_MODE_LOCKSTEP);
  const auto start = Clock::now();
  const auto end = start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
  while (Clock::now() < end) {
    reset.episode(++*episode);
    client.Reset(reset);
    ++d.resets;
    for (int k = 0; k < kEpisodeSteps && Clock::now() < end; ++k) {
      client.Step(sim::Vector3(0.0, 0.05, 0.01));
      ++d.steps;
    }
    CheckStop();
  }
  d.elapsed = std::chrono::duration<double>(Clock::now() - start).count();
  return d;
}

// One path's figures from one repeat.
struct PathRun {
  double us_per_foreign_sample = 0;  // per bystander
  double steps_per_second = 0;
  double idle_share_per_twin = 0;  // a bystander's idle CPU, share of a core
  double wakeups_per_foreign_sample = 0;  // per bystander, idle ones subtracted
  double learner_us_per_step = 0;  // this process
  double driven_us_per_step = 0;   // fleet0
  long long foreign_samples = 0;
};

// Waits until the client's command writer matches `twins` readers (every
// twin's command reader) and fleet0 answers; then lets discovery settle.
void AwaitFleet(Participant& participant, TwinClient& client, int twins) {
  const auto deadline = Clock::now() + 180s;
  while (client.CommandReaders() < twins) {
    CheckStop();
    if (Clock::now() >= deadline) {
      throw std::runtime_error("only " + std::to_string(client.CommandReaders()) + " of " + std::to_string(twins) +
                               " twins matched on DDS domain " + std::to_string(participant.domain()) +
                               " within 180 s");
    }
    std::this_thread::sleep_for(100ms);
  }
  client.WaitForTwin();
  std::this_thread::sleep_for(kSettle);
}

PathRun RunPath(int domain, int twins, const std::vector<std::string>& args, double seconds,
                const std::string& log_dir) {
  Fleet fleet(domain, twins, args, log_dir);
  Participant participant(domain, "foreign_sample_bench");
  TwinClient client(participant, "fleet0", 10s);
  AwaitFleet(participant, client, twins);
  const std::vector<pid_t> bystanders = fleet.bystanders();
  std::uint32_t episode = 0;
  // A short warm-up drive, not recorded.
  DriveFor(client, 1.0, &episode);
  std::this_thread::sleep_for(1s);

  // The idle window: nothing driven.
  const double idle0 = CpuSeconds(bystanders);
  const long long idle_wakeups0 = Wakeups(bystanders);
  const auto idle_start = Clock::now();
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
  const double idle = CpuSeconds(bystanders) - idle0;
  const auto idle_wakeups = static_cast<double>(Wakeups(bystanders) - idle_wakeups0);
  const double idle_elapsed = std::chrono::duration<double>(Clock::now() - idle_start).count();

  // The drive.
  const double by0 = CpuSeconds(bystanders), driven0 = CpuSeconds(fleet.driven()), own0 = OwnCpuSeconds();
  const long long wakeups0 = Wakeups(bystanders);
  const Drive d = DriveFor(client, seconds, &episode);
  const double busy = CpuSeconds(bystanders) - by0;
  const auto wakeups = static_cast<double>(Wakeups(bystanders) - wakeups0);
  const double driven = CpuSeconds(fleet.driven()) - driven0, own = OwnCpuSeconds() - own0;

  PathRun r;
  r.foreign_samples = d.steps + d.resets;
  const double extra = busy - idle * d.elapsed / idle_elapsed;
  r.us_per_foreign_sample = extra * 1e6 / static_cast<double>(bystanders.size()) / static_cast<double>(r.foreign_samples);
  r.wakeups_per_foreign_sample = (wakeups - idle_wakeups * d.elapsed / idle_elapsed) /
                                 static_cast<double>(bystanders.size()) / static_cast<double>(r.foreign_samples);
  r.steps_per_second = static_cast<double>(d.steps) / d.elapsed;
  r.idle_share_per_twin = idle / idle_elapsed / static_cast<double>(bystanders.size());
  r.learner_us_per_step = own * 1e6 / static_cast<double>(d.steps);
  r.driven_us_per_step = driven * 1e6 / static_cast<double>(d.steps);
  return r;
}

// The same drive against fleet0 alone in its domain: the rate without
// bystanders.
double RunLone(double seconds, const std::string& log_dir) {
  Fleet lone(kLoneDomain, 1, {}, log_dir);
  Participant participant(kLoneDomain, "foreign_sample_bench");
  TwinClient client(participant, "fleet0", 10s);
  AwaitFleet(participant, client, 1);
  std::uint32_t episode = 0;
  DriveFor(client, 1.0, &episode);
  const Drive d = DriveFor(client, seconds, &episode);
  return static_cast<double>(d.steps) / d.elapsed;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

struct Path {
  std::string name;
  int domain;
  std::vector<std::string> args;
  std::vector<PathRun> runs;
};

int Main(int argc, char** argv) {
  CLI::App app{"foreign_sample_bench: what a twin pays for the samples addressed to other twins of its domain"};
  int twins = 64, repeats = 3;
  double seconds = 10.0;
  std::vector<std::string> paths = {"unfiltered", "filtered"};
  app.add_option("--twins", twins, "twins in the domain: one driven, the others bystanders")
      ->check(CLI::Range(2, 256))
      ->capture_default_str();
  app.add_option("--seconds", seconds, "length of each drive and of each idle window")
      ->check(CLI::Range(1.0, 600.0))
      ->capture_default_str();
  app.add_option("--repeats", repeats, "repeats; the summary is their median")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  app.add_option("--paths", paths,
                 "how the fleet is started: unfiltered (twin_service --no-content-filter), filtered (the default), "
                 "or default (twin_service with no option: for a build older than the filter)")
      ->delimiter(',')
      ->check(CLI::IsMember({"unfiltered", "filtered", "default"}))
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  InstallStopSignals();

  std::vector<Path> runs;
  for (const std::string& name : paths) {
    if (name == "unfiltered") runs.push_back({name, kUnfilteredDomain, {"--no-content-filter"}, {}});
    if (name == "filtered") runs.push_back({name, kFilteredDomain, {}, {}});
    if (name == "default") runs.push_back({name, kFilteredDomain, {}, {}});
  }
  const std::string log_dir =
      (std::filesystem::temp_directory_path() / ("foreign_sample_bench." + std::to_string(::getpid()))).string();
  std::filesystem::create_directories(log_dir);

  std::printf("foreign_sample_bench: %d twins in one domain (1 driven in lockstep, %d bystanders), drives and idle "
              "windows of %.1f s, %d repeat(s), %u cores; twin logs in %s\n\n",
              twins, twins - 1, seconds, repeats, std::thread::hardware_concurrency(), log_dir.c_str());
  std::vector<double> lone_rates;
  for (int r = 0; r < repeats; ++r) {
    lone_rates.push_back(RunLone(seconds, log_dir));
    std::printf("repeat %d: alone        %8.0f steps/s\n", r + 1, lone_rates.back());
    std::fflush(stdout);
    std::vector<std::size_t> order(runs.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = r % 2 == 0 ? i : order.size() - 1 - i;
    for (const std::size_t i : order) {
      Path& p = runs[i];
      p.runs.push_back(RunPath(p.domain, twins, p.args, seconds, log_dir));
      const PathRun& x = p.runs.back();
      std::printf("repeat %d: %-12s %8.0f steps/s (%.3f of alone); bystander %7.2f us and %.2f wake-ups per "
                  "foreign sample (%lld samples), idle %.2f %% of a core; per step: learner %.1f us, driven twin "
                  "%.1f us\n",
                  r + 1, p.name.c_str(), x.steps_per_second, x.steps_per_second / lone_rates.back(),
                  x.us_per_foreign_sample, x.wakeups_per_foreign_sample, x.foreign_samples,
                  100.0 * x.idle_share_per_twin, x.learner_us_per_step, x.driven_us_per_step);
      std::fflush(stdout);
    }
  }

  auto median_of = [](const std::vector<PathRun>& v, double PathRun::*field) {
    std::vector<double> values;
    for (const PathRun& x : v) values.push_back(x.*field);
    return Median(values);
  };
  // A rate against the lone twin's of the same repeat, then the median.
  auto of_alone = [&](const std::vector<PathRun>& v) {
    std::vector<double> ratios;
    for (std::size_t r = 0; r < v.size(); ++r) ratios.push_back(v[r].steps_per_second / lone_rates[r]);
    return Median(ratios);
  };
  std::printf("\nmedian of %d repeat(s) (a ratio: the median of the per-repeat ratios):\n", repeats);
  std::printf("  %-12s %8.0f steps/s\n", "alone", Median(lone_rates));
  for (const Path& p : runs) {
    std::printf("  %-12s %8.0f steps/s (%.3f of alone); bystander %7.2f us CPU and %.2f wake-ups per foreign "
                "sample; idle %.2f %% of a core; per step: learner %.1f us, driven twin %.1f us\n",
                p.name.c_str(), median_of(p.runs, &PathRun::steps_per_second), of_alone(p.runs),
                median_of(p.runs, &PathRun::us_per_foreign_sample),
                median_of(p.runs, &PathRun::wakeups_per_foreign_sample),
                100.0 * median_of(p.runs, &PathRun::idle_share_per_twin), median_of(p.runs, &PathRun::learner_us_per_step),
                median_of(p.runs, &PathRun::driven_us_per_step));
  }
  if (runs.size() == 2) {
    // Ratios within each repeat, then their median.
    std::vector<double> cost, rate;
    for (int r = 0; r < repeats; ++r) {
      cost.push_back(runs[1].runs[r].us_per_foreign_sample / runs[0].runs[r].us_per_foreign_sample);
      rate.push_back(runs[1].runs[r].steps_per_second / runs[0].runs[r].steps_per_second);
    }
    std::printf("  %s / %s: CPU per foreign sample %.3f, rate %.3f\n",
                runs[1].name.c_str(), runs[0].name.c_str(), Median(cost), Median(rate));
  }
  std::filesystem::remove_all(log_dir);
  return 0;
}

}  // namespace
}  // namespace armtwin::services

int main(int argc, char** argv) {
  try {
    return armtwin::services::Main(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "foreign_sample_bench: %s\n", e.what());
    return 1;
  }
}
