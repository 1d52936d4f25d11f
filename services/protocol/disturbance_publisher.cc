#include "services/protocol/disturbance_publisher.h"

#include <algorithm>

#include "util/text.h"

namespace armtwin::services {

std::optional<DisturbanceVerdict> VerdictOf(const msg::ServiceStatus& before, const msg::ServiceStatus& now,
                                            const std::string& id) {
  return VerdictOf(before, now, std::vector<std::string>{id});
}

std::optional<DisturbanceVerdict> VerdictOf(const msg::ServiceStatus& before, const msg::ServiceStatus& now,
                                            const std::vector<std::string>& ids) {
  // Counters that went down belong to a restarted twin: not an answer.
  if (now.disturbances_accepted() < before.disturbances_accepted() ||
      now.disturbances_rejected() < before.disturbances_rejected()) {
    return std::nullopt;
  }
  const std::uint64_t answered = (now.disturbances_accepted() - before.disturbances_accepted()) +
                                 (now.disturbances_rejected() - before.disturbances_rejected());
  const std::string last = now.last_disturbance_id().to_string();
  if (answered < ids.size() || std::find(ids.begin(), ids.end(), last) == ids.end()) return std::nullopt;
  DisturbanceVerdict verdict;
  verdict.status = now;
  if (now.disturbances_rejected() > before.disturbances_rejected()) {
    verdict.outcome = DisturbanceVerdict::Outcome::kRejected;
    verdict.reason = util::Printable(now.last_rejection().to_string(), 500);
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
  std::vector<std::string> ids;
  std::string named;
  for (const msg::Disturbance& m : messages) {
    ids.push_back(m.disturbance_id().to_string());
    named += (named.empty() ? "'" : ", '") + ids.back() + "'";
  }
  std::optional<DisturbanceVerdict> heard;
  statuses_.Await(deadline, [&](const msg::ServiceStatus& s) {
    heard = VerdictOf(*before, s, ids);
    return heard.has_value();
  });
  if (heard) return *heard;
  verdict.reason = "the twin did not acknowledge " + named;
  verdict.status = statuses_.last();
  return verdict;
}

}  // namespace armtwin::services
