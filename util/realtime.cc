#include "util/realtime.h"

#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace armtwin::util {
namespace {

std::string Errno(int error) { return std::strerror(error); }

RealtimeOutcome AskForFifo(int priority) {
  const int max = sched_get_priority_max(SCHED_FIFO);
  const int min = sched_get_priority_min(SCHED_FIFO);
  const std::string what = "SCHED_FIFO priority " + std::to_string(priority);
  if (priority < min || priority > max) {
    return {false, what + " refused: the priority must be in [" + std::to_string(min) + ", " + std::to_string(max) +
                       "]; running on the normal scheduler"};
  }
  sched_param param{};
  param.sched_priority = priority;
  // pid 0: the calling thread; threads it creates later inherit the policy.
  if (sched_setscheduler(0, SCHED_FIFO, &param) != 0) {
    const int error = errno;
    rlimit limit{};
    getrlimit(RLIMIT_RTPRIO, &limit);
    return {false, what + " refused: " + Errno(error) + " (needs CAP_SYS_NICE, or an RLIMIT_RTPRIO of at least " +
                       std::to_string(priority) + "; this one is " +
                       (limit.rlim_cur == RLIM_INFINITY ? std::string("unlimited") : std::to_string(limit.rlim_cur)) +
                       "); running on the normal scheduler"};
  }
  return {true, what + " granted"};
}

RealtimeOutcome AskForMemoryLock() {
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    const int error = errno;
    rlimit limit{};
    getrlimit(RLIMIT_MEMLOCK, &limit);
    return {false, "memory lock (mlockall) refused: " + Errno(error) +
                       " (needs CAP_IPC_LOCK, or an RLIMIT_MEMLOCK above the process's size; this one is " +
                       (limit.rlim_cur == RLIM_INFINITY ? std::string("unlimited")
                                                        : std::to_string(limit.rlim_cur / 1024) + " KiB") +
                       "); pages may be swapped out"};
  }
  return {true, "memory locked (mlockall, current and future pages)"};
}

RealtimeOutcome AskForCpu(int cpu) {
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  const std::string what = "pinning to CPU " + std::to_string(cpu);
  if (sched_getaffinity(0, sizeof(allowed), &allowed) != 0) {
    return {false, what + " refused: " + Errno(errno) + "; running on any CPU"};
  }
  if (cpu >= CPU_SETSIZE || !CPU_ISSET(cpu, &allowed)) {
    std::string cpus;
    for (int c = 0; c < CPU_SETSIZE; ++c) {
      if (CPU_ISSET(c, &allowed)) cpus += (cpus.empty() ? "" : ",") + std::to_string(c);
    }
    return {false, what + " refused: the process may run on CPUs " + cpus + " only; running on any of them"};
  }
  cpu_set_t one;
  CPU_ZERO(&one);
  CPU_SET(cpu, &one);
  if (sched_setaffinity(0, sizeof(one), &one) != 0) {
    return {false, what + " refused: " + Errno(errno) + "; running on any CPU"};
  }
  return {true, what + " granted"};
}

}  // namespace

RealtimeReport ApplyRealtime(const RealtimeRequest& request) {
  RealtimeReport report;
  if (request.priority != 0) {
    report.outcomes.push_back(AskForFifo(request.priority));
    report.fifo = report.outcomes.back().granted;
  }
  if (request.lock_memory) {
    report.outcomes.push_back(AskForMemoryLock());
    report.memory_locked = report.outcomes.back().granted;
  }
  if (request.cpu >= 0) {
    report.outcomes.push_back(AskForCpu(request.cpu));
    report.pinned = report.outcomes.back().granted;
  }
  return report;
}

std::string CurrentScheduler() {
  const int policy = sched_getscheduler(0);
  sched_param param{};
  sched_getparam(0, &param);
  switch (policy) {
    case SCHED_FIFO:
      return "SCHED_FIFO priority " + std::to_string(param.sched_priority);
    case SCHED_RR:
      return "SCHED_RR priority " + std::to_string(param.sched_priority);
    case SCHED_OTHER:
      return "SCHED_OTHER";
    default:
      return "policy " + std::to_string(policy);
  }
}

}  // namespace armtwin::util
