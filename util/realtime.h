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

#include "util/schema.h"

namespace armtwin::util {

/// What to ask for: the process's scheduler, memory and CPU (the first
/// keys of a twin's `twin.realtime:`, and agent_service deploy's own).
struct RealtimeRequest {
  /// SCHED_FIFO priority, 1 (lowest) to 99; 0 keeps the normal scheduler.
  int priority = 0;
  /// Lock the process's memory (mlockall(MCL_CURRENT | MCL_FUTURE)), so
  /// that no page fault stalls a period.
  bool lock_memory = false;
  /// Pin the process to this CPU; -1 lets it run on any.
  int cpu = -1;

  /// Its keys (util/schema.h).
  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("priority", &priority, Range::Closed(0, 99));
    a->Visit("lock_memory", &lock_memory);
    a->Visit("cpu", &cpu, Range::AtLeast(-1));
  }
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
