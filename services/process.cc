#include "services/process.h"

#include <csignal>

#include <spdlog/spdlog.h>

namespace armtwin::services {
namespace {

std::atomic<bool> g_stop{false};

void OnStopSignal(int) { g_stop.store(true); }

}  // namespace

const std::atomic<bool>& StopRequested() { return g_stop; }

util::RealtimeReport ApplyAndLogRealtime(const util::RealtimeRequest& request) {
  const util::RealtimeReport report = util::ApplyRealtime(request);
  for (const util::RealtimeOutcome& outcome : report.outcomes) {
    if (outcome.granted) {
      spdlog::info("realtime settings: {}", outcome.text);
    } else {
      spdlog::warn("realtime settings: {}", outcome.text);
    }
  }
  return report;
}

void InstallStopSignals() {
  struct sigaction action = {};
  action.sa_handler = OnStopSignal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

}  // namespace armtwin::services
