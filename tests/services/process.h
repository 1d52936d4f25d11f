#pragma once

/// @file
/// Real child processes for the integration tests: start a built
/// executable with its output in a log file, stop it with a signal, read
/// what it printed; wait for a twin through its status (`twinctl wait`).

#include <signal.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <fcntl.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "test_util.h"

namespace armtwin::testing {

/// Reads a whole text file ("" when absent).
inline std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

/// A run's metrics.csv without its wall-time columns, episode_seconds and
/// wall_seconds (the 11th and 12th): what two runs of the same training
/// share.
inline std::string MetricsWithoutTimes(const std::string& path) {
  std::istringstream in(ReadText(path));
  std::string line, out;
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    std::string field, kept;
    for (int i = 1; std::getline(fields, field, ','); ++i) {
      if (i != 11 && i != 12) kept += field + ",";
    }
    out += kept + "\n";
  }
  return out;
}

/// A child process running build/bin/<name> with `args`, stdout and stderr
/// to `log_path`, and `env` ("NAME=VALUE" each) added to its environment.
/// Stopped (SIGTERM, then SIGKILL) when destroyed.
class Process {
 public:
  Process(const std::string& name, const std::vector<std::string>& args, std::string log_path,
          const std::vector<std::string>& env = {})
      : log_path_(std::move(log_path)) {
    std::vector<std::string> argv_text = {BinDir() + "/" + name};
    argv_text.insert(argv_text.end(), args.begin(), args.end());
    pid_ = ::fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      const int fd = ::open(log_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (fd >= 0) {
        ::dup2(fd, 1);
        ::dup2(fd, 2);
      }
      for (const auto& entry : env) {
        const auto eq = entry.find('=');
        if (eq != std::string::npos) ::setenv(entry.substr(0, eq).c_str(), entry.substr(eq + 1).c_str(), 1);
      }
      std::vector<char*> argv;
      for (auto& a : argv_text) argv.push_back(a.data());
      argv.push_back(nullptr);
      ::execv(argv[0], argv.data());
      ::_exit(127);
    }
  }
  ~Process() {
    if (pid_ > 0 && !exited_) Stop(SIGTERM, std::chrono::milliseconds(2000));
  }
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;

  /// Sends `signal` and waits up to `grace` for the exit, then SIGKILL.
  /// @return the exit code, 128 + signal number if killed by one.
  int Stop(int signal = SIGTERM, std::chrono::milliseconds grace = std::chrono::milliseconds(2000)) {
    if (exited_) return code_;
    ::kill(pid_, signal);
    if (!WaitExit(grace)) {
      ::kill(pid_, SIGKILL);
      WaitExit(std::chrono::milliseconds(5000));
    }
    return code_;
  }

  /// Waits up to `timeout` for the process to end by itself.
  bool WaitExit(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (!exited_) {
      int status = 0;
      const pid_t r = ::waitpid(pid_, &status, WNOHANG);
      if (r == pid_) {
        exited_ = true;
        code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        break;
      }
      if (std::chrono::steady_clock::now() >= deadline) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return true;
  }

  bool running() { return !WaitExit(std::chrono::milliseconds(0)); }
  /// Sends `signal` without waiting (SIGSTOP and SIGCONT, say).
  void Signal(int signal) {
    if (!exited_) ::kill(pid_, signal);
  }
  int exit_code() const { return code_; }
  pid_t pid() const { return pid_; }
  std::string log() const { return ReadText(log_path_); }

 private:
  std::string log_path_;
  pid_t pid_ = -1;
  bool exited_ = false;
  int code_ = -1;
};

/// Runs build/bin/<name> to completion; returns its exit code and fills
/// `output` with what it printed.
inline int RunTool(const std::string& name, const std::vector<std::string>& args, const std::string& log_path,
                   std::string* output = nullptr,
                   std::chrono::milliseconds timeout = std::chrono::milliseconds(60000),
                   const std::vector<std::string>& env = {}) {
  Process p(name, args, log_path, env);
  if (!p.WaitExit(timeout)) p.Stop(SIGKILL);
  if (output != nullptr) *output = p.log();
  return p.exit_code();
}

/// A twin's status as `twinctl wait` prints it (twinctl's status line).
struct TwinStatus {
  std::string twin_id, mode;
  long long episode = -1, step = -1;
  long long commands_accepted = -1, commands_rejected = -1, resets_accepted = -1, resets_rejected = -1;
  long long active_disturbances = -1, disturbances_accepted = -1, disturbances_rejected = -1;
  long long missed_deadlines = -1;
  std::string last_disturbance;  // "" when the twin has none
};

/// Parses the status line `status  ID twin_service HEALTH MODE episode E
/// step S commands A/R rejected resets A/R disturbances N active (A
/// accepted, R rejected) missed M [last disturbance 'ID']`; nothing if
/// `line` holds none.
inline std::optional<TwinStatus> ParseTwinStatus(const std::string& line) {
  const auto at = line.find("status  ");
  if (at == std::string::npos) return std::nullopt;
  TwinStatus s;
  char id[80] = {}, health[16] = {}, mode[16] = {};
  const int n = std::sscanf(line.c_str() + at,
                            "status  %79s twin_service %15s %15s episode %lld step %lld commands %lld/%lld rejected "
                            "resets %lld/%lld disturbances %lld active (%lld accepted, %lld rejected) missed %lld",
                            id, health, mode, &s.episode, &s.step, &s.commands_accepted, &s.commands_rejected,
                            &s.resets_accepted, &s.resets_rejected, &s.active_disturbances,
                            &s.disturbances_accepted, &s.disturbances_rejected, &s.missed_deadlines);
  if (n != 13) return std::nullopt;
  s.twin_id = id;
  s.mode = mode;
  const std::string key = " last disturbance '";
  const auto last = line.find(key, at);
  if (last != std::string::npos) {
    const auto from = last + key.size();
    s.last_disturbance = line.substr(from, line.find('\'', from) - from);
  }
  return s;
}

/// `twinctl wait`: waits up to `timeout_s` for twin `twin` on DDS `domain` to
/// answer holding at least `disturbances` disturbances; its exit code (0:
/// it does; 2: no twin answered; 3: too few). `status` gets the twin's status
/// on success, `output` what twinctl printed; its log goes to `dir`.
inline int WaitForTwin(const std::string& dir, int domain, const std::string& twin = "arm0", int disturbances = 0,
                       double timeout_s = 60.0, std::optional<TwinStatus>* status = nullptr,
                       std::string* output = nullptr, const std::vector<std::string>& env = {}) {
  std::string out;
  const int code = RunTool("twinctl",
                           {"wait", "--domain", std::to_string(domain), "--twin", twin, "--disturbances",
                            std::to_string(disturbances), "--timeout", std::to_string(timeout_s)},
                           dir + "/wait_" + twin + "_" + std::to_string(domain) + ".log", &out,
                           std::chrono::milliseconds(static_cast<long>(timeout_s * 1000.0) + 60000), env);
  if (status != nullptr) *status = code == 0 ? ParseTwinStatus(out) : std::nullopt;
  if (output != nullptr) *output = out;
  return code;
}

/// A fresh directory for one test's files.
inline std::string TestDir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::string dir = ::testing::TempDir() + "/" + info->test_suite_name() + "_" + info->name();
  std::string cmd = "rm -rf '" + dir + "' && mkdir -p '" + dir + "'";
  if (std::system(cmd.c_str()) != 0) throw std::runtime_error("cannot make " + dir);
  return dir;
}

}  // namespace armtwin::testing
