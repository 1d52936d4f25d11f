#pragma once

/// @file
/// What every service process does beside DDS: stopping cleanly on a
/// signal, and asking Linux for its realtime settings with a log line each.

#include <atomic>

#include "util/realtime.h"

namespace armtwin::services {

/// Set by SIGINT/SIGTERM once InstallStopSignals() has run.
const std::atomic<bool>& StopRequested();
/// Makes SIGINT and SIGTERM set StopRequested() instead of killing the
/// process, so services can close their DDS entities cleanly.
void InstallStopSignals();

/// Asks Linux for `request` (util::ApplyRealtime) and logs each outcome:
/// granted as info, refused as a warning with the reason. Call it before
/// the Participant, whose threads then inherit the scheduler and the CPU.
util::RealtimeReport ApplyAndLogRealtime(const util::RealtimeRequest& request);

}  // namespace armtwin::services
