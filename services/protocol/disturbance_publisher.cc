#include "services/protocol/disturbance_publisher.h"

namespace armtwin::services {

std::optional<DisturbanceVerdict> VerdictOf(const msg::ServiceStatus& before, const msg::ServiceStatus& now,
                                            const std::string& last_id, std::size_t count) {
  // Counters that went down belong to a restarted twin: not an answer.
  if (now.disturbances_accepted() < before.disturbances_accepted() ||
      now.disturbances_rejected() < before.disturbances_rejected()) {
    return std::nullopt;
  }
  const std::uint64_t answered = (now.disturbances_accepted() - before.disturbances_accepted()) +
                                 (now.disturbances_rejected() - before.disturbances_rejected());
  if (now.last_disturbance_id().to_string() != last_id || answered < count) return std::nullopt;
  DisturbanceVerdict verdict;
  verdict.status = now;
  if (now.disturbances_rejected() > before.disturbances_rejected()) {
    verdict.outcome = DisturbanceVerdict::Outcome::kRejected;
    verdict.reason = now.last_rejection().to_string();
  } else {
    verdict.outcome = DisturbanceVerdict::Outcome::kAccepted;
  }
  return verdict;
}

bool DisturbancePublisher::AwaitTwin(std::chrono::steady_clock::time_point deadline) {
  return statuses_.Await(deadline, [&](const msg::ServiceStatus&) {
    return statuses_.last_writer() && writer_.MatchedWithParticipantOf(*statuses_.last_writer());
  });
}

DisturbanceVerdict DisturbancePublisher::Publish(const std::vector<msg::Disturbance>& messages,
                                                 std::chrono::steady_clock::time_point deadline) {
  DisturbanceVerdict verdict;
  if (messages.empty()) {
    verdict.outcome = DisturbanceVerdict::Outcome::kAccepted;
    return verdict;
  }
  statuses_.Drain();
  const std::optional<msg::ServiceStatus> before = statuses_.last();
  for (const msg::Disturbance& m : messages) writer_.Write(m);
  if (!before) {
    verdict.reason = "the twin never answered";
    return verdict;
  }
  const std::string last_id = messages.back().disturbance_id().to_string();
  std::optional<DisturbanceVerdict> heard;
  statuses_.Await(deadline, [&](const msg::ServiceStatus& s) {
    heard = VerdictOf(*before, s, last_id, messages.size());
    return heard.has_value();
  });
  if (heard) return *heard;
  verdict.reason = "the twin did not acknowledge '" + last_id + "'";
  verdict.status = statuses_.last();
  return verdict;
}

}  // namespace armtwin::services
