#pragma once

/// @file
/// What Linux offers a process that must keep time: the SCHED_FIFO
/// scheduler at a priority, memory locked against paging, and a CPU of its
/// own. Each is asked for separately and may be refused (no CAP_SYS_NICE or
/// RLIMIT_RTPRIO, no CAP_IPC_LOCK or RLIMIT_MEMLOCK, a CPU outside the
/// process's set); a refused one leaves the process as it was, and the
/// report says which and why, so that the process runs on and says so.
/// Threads created after the call inherit the scheduler and the CPU: call it
/// before starting any (a DDS participant's).

#include <string>
#include <vector>

namespace armtwin::util {

/// What to ask for.
struct RealtimeRequest {
  /// SCHED_FIFO priority 1–99; 0 asks for nothing.
  int priority = 0;
  /// mlockall(MCL_CURRENT | MCL_FUTURE).
  bool lock_memory = false;
  /// The CPU to pin the process to; -1 asks for nothing.
  int cpu = -1;
};

/// One setting's outcome, in words for the log.
struct RealtimeOutcome {
  /// true: granted; false: refused (the process runs without it).
  bool granted = false;
  /// "SCHED_FIFO priority 80 granted", "memory lock refused: ... (needs
  /// CAP_IPC_LOCK or a larger RLIMIT_MEMLOCK)".
  std::string text;
};

/// What the process got.
struct RealtimeReport {
  bool fifo = false;
  bool memory_locked = false;
  bool pinned = false;
  /// One outcome per setting asked for, in the order scheduler, memory,
  /// CPU; empty when nothing was asked for.
  std::vector<RealtimeOutcome> outcomes;
};

/// Asks for each setting of `request` and reports what was granted.
/// Never throws for a refusal: a refusal is an outcome.
RealtimeReport ApplyRealtime(const RealtimeRequest& request);

/// The scheduler the calling thread runs under now, in words ("SCHED_FIFO
/// priority 80", "SCHED_OTHER").
std::string CurrentScheduler();

}  // namespace armtwin::util
