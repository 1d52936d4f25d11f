#pragma once

/// @file
/// Real child processes for the integration tests: start a built
/// executable with its output in a log file, stop it with a signal, read
/// what it printed.

#include <signal.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <fcntl.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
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
  int exit_code() const { return code_; }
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

/// A fresh directory for one test's files.
inline std::string TestDir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::string dir = ::testing::TempDir() + "/" + info->test_suite_name() + "_" + info->name();
  std::string cmd = "rm -rf '" + dir + "' && mkdir -p '" + dir + "'";
  if (std::system(cmd.c_str()) != 0) throw std::runtime_error("cannot make " + dir);
  return dir;
}

}  // namespace armtwin::testing
