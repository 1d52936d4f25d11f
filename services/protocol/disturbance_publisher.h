#pragma once

/// @file
/// Publishing a disturbance (or a cancel) to one twin and hearing its
/// verdict: the one rule for "did the twin take it", read from the twin's
/// status (docs/protocol.md, "Rejections"), used by twinctl, the agent's DDS
/// environment and twin_view.

#include <chrono>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "services/protocol/topics.h"
#include "services/protocol/twin_client.h"

namespace armtwin::services {

/// What a twin said of the disturbance samples published to it.
struct DisturbanceVerdict {
  enum class Outcome {
    /// Every sample was taken (a cancel is taken even for an id not held).
    kAccepted,
    /// At least one was rejected; `reason` is the twin's.
    kRejected,
    /// The twin did not answer them all before the deadline.
    kNoAnswer,
  };
  Outcome outcome = Outcome::kNoAnswer;
  std::string reason;
  /// The twin's status that told it (the latest one for kNoAnswer).
  std::optional<msg::ServiceStatus> status;
};

/// The twin's verdict on the disturbance samples with ids `ids` (one
/// each) published after its status `before`, as its status `now` tells
/// it; none while it has not answered them all (its counters have not grown
/// by their number, or its last disturbance is none of them). The twin may
/// take samples of different ids in any order (each id is its own DDS
/// instance), so the last one it answered may be any of them.
std::optional<DisturbanceVerdict> VerdictOf(const msg::ServiceStatus& before, const msg::ServiceStatus& now,
                                            const std::vector<std::string>& ids);
/// The same for one sample, of id `id`.
std::optional<DisturbanceVerdict> VerdictOf(const msg::ServiceStatus& before, const msg::ServiceStatus& now,
                                            const std::string& id);

/// Publishes disturbances to one twin and waits for its verdict.
class DisturbancePublisher {
 public:
  /// @param writer the disturbance writer to publish with, and
  /// @param statuses the twin's statuses to hear it by; both must outlive
  ///   this.
  DisturbancePublisher(DisturbanceWriter& writer, TwinStatuses& statuses) : writer_(writer), statuses_(statuses) {}

  /// Waits until the twin answers and its own disturbance reader is matched
  /// with the writer (not another twin's); false at `deadline`.
  bool AwaitTwin(std::chrono::steady_clock::time_point deadline);

  /// Publishes `messages` (each for this twin, in order) and waits until
  /// the twin has answered them all, or `deadline`.
  DisturbanceVerdict Publish(const std::vector<msg::Disturbance>& messages,
                             std::chrono::steady_clock::time_point deadline);

  /// The twin's statuses (its latest: last()).
  TwinStatuses& statuses() { return statuses_; }

 private:
  DisturbanceWriter& writer_;
  TwinStatuses& statuses_;
};

}  // namespace armtwin::services
