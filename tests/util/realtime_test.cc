// util/realtime: each setting is granted, or refused with the process left
// as it was and a reason. Each case runs in a forked child, so that the
// test process itself keeps its scheduler, memory and CPUs; whether this
// machine grants SCHED_FIFO (root, CAP_SYS_NICE) or not (a container
// without it), the report must agree with what the process got.

#include "util/realtime.h"

#include <sched.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <functional>
#include <string>

#include <gtest/gtest.h>

namespace armtwin::util {
namespace {

// Runs `check` in a child process; its failures come back as the exit
// code and the text the child wrote.
void InChild(const std::function<std::string()>& check) {
  int pipe_fds[2];
  ASSERT_EQ(::pipe(pipe_fds), 0);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::close(pipe_fds[0]);
    const std::string failure = check();
    if (!failure.empty() && ::write(pipe_fds[1], failure.data(), failure.size()) < 0) ::_exit(2);
    ::_exit(failure.empty() ? 0 : 1);
  }
  ::close(pipe_fds[1]);
  std::string text;
  char buffer[512];
  for (ssize_t n; (n = ::read(pipe_fds[0], buffer, sizeof buffer)) > 0;) text.append(buffer, static_cast<std::size_t>(n));
  ::close(pipe_fds[0]);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << text;
}

std::string Contains(const std::string& text, const std::string& part) {
  return text.find(part) == std::string::npos ? "'" + text + "' does not say '" + part + "'\n" : "";
}

TEST(RealtimeTest, NothingAskedChangesNothing) {
  InChild([] {
    const std::string before = CurrentScheduler();
    const RealtimeReport report = ApplyRealtime({});
    std::string failure;
    if (!report.outcomes.empty() || report.fifo || report.memory_locked || report.pinned) failure += "reported a setting\n";
    if (CurrentScheduler() != before) failure += "the scheduler changed to " + CurrentScheduler() + "\n";
    return failure;
  });
}

TEST(RealtimeTest, FifoIsGrantedOrRefusedAsTheProcessFindsIt) {
  InChild([] {
    const RealtimeReport report = ApplyRealtime({10, false, -1});
    std::string failure;
    if (report.outcomes.size() != 1) return std::string("not one outcome\n");
    const RealtimeOutcome& o = report.outcomes[0];
    const bool fifo_now = sched_getscheduler(0) == SCHED_FIFO;
    if (o.granted != report.fifo || o.granted != fifo_now) failure += "report and scheduler disagree: " + o.text + "\n";
    if (o.granted) {
      failure += Contains(o.text, "SCHED_FIFO priority 10 granted");
      failure += Contains(CurrentScheduler(), "SCHED_FIFO priority 10");
    } else {
      failure += Contains(o.text, "refused");
      failure += Contains(o.text, "CAP_SYS_NICE");
    }
    return failure;
  });
}

TEST(RealtimeTest, AnImpossiblePriorityOrCpuIsRefusedNamingWhy) {
  InChild([] {
    const std::string before = CurrentScheduler();
    const RealtimeReport report = ApplyRealtime({100, false, 100000});
    std::string failure;
    if (report.outcomes.size() != 2) return std::string("not two outcomes\n");
    if (report.fifo || report.pinned) failure += "granted the impossible\n";
    failure += Contains(report.outcomes[0].text, "must be in [1, 99]");
    failure += Contains(report.outcomes[1].text, "pinning to CPU 100000 refused: the process may run on CPUs");
    if (CurrentScheduler() != before) failure += "the scheduler changed\n";
    return failure;
  });
}

TEST(RealtimeTest, PinsToACpuOfItsSet) {
  InChild([] {
    cpu_set_t allowed;
    CPU_ZERO(&allowed);
    sched_getaffinity(0, sizeof(allowed), &allowed);
    int cpu = 0;
    while (!CPU_ISSET(cpu, &allowed)) ++cpu;
    const RealtimeReport report = ApplyRealtime({0, false, cpu});
    std::string failure;
    if (!report.pinned) return "refused CPU " + std::to_string(cpu) + " of its own set\n";
    cpu_set_t now;
    CPU_ZERO(&now);
    sched_getaffinity(0, sizeof(now), &now);
    if (CPU_COUNT(&now) != 1 || !CPU_ISSET(cpu, &now)) failure += "not pinned to CPU " + std::to_string(cpu) + "\n";
    return failure;
  });
}

TEST(RealtimeTest, MemoryLockIsGrantedOrRefusedWithTheLimit) {
  InChild([] {
    const RealtimeReport report = ApplyRealtime({0, true, -1});
    if (report.outcomes.size() != 1) return std::string("not one outcome\n");
    const RealtimeOutcome& o = report.outcomes[0];
    if (o.granted != report.memory_locked) return std::string("report disagrees with itself\n");
    return o.granted ? Contains(o.text, "memory locked") : Contains(o.text, "RLIMIT_MEMLOCK");
  });
}

}  // namespace
}  // namespace armtwin::util
