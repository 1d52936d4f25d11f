#include "services/protocol/twin_client.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <thread>

#include "services/protocol/convert.h"
#include "sim/id.h"
#include "util/text.h"

namespace armtwin::services {
namespace {

namespace dds = eprosima::fastdds::dds;
using Clock = std::chrono::steady_clock;

// After a rejection, how long a state may still take to arrive (the
// rejection may have been someone else's).
constexpr std::chrono::milliseconds kRejectionGrace(100);

// A wait as every tool states it: in seconds ("10 s", "2.5 s").
std::string Seconds(std::chrono::nanoseconds wait) {
  char text[32];
  std::snprintf(text, sizeof(text), "%g s",
                std::round(std::chrono::duration<double>(wait).count() * 1000.0) / 1000.0);
  return text;
}

}  // namespace

TwinClient::TwinClient(Participant& participant, std::string twin_id, std::chrono::milliseconds timeout)
    : participant_(participant),
      twin_id_(std::move(twin_id)),
      timeout_(timeout),
      commands_(participant),
      resets_(participant),
      // Only this twin's states and statuses: in a domain of many twins the
      // others' never reach this client (docs/protocol.md, "Filtering").
      states_(participant, twin_id_),
      statuses_(participant, twin_id_) {
  sim::CheckId(twin_id_, "twin id");
  waitset_.attach_condition(states_.condition());
  waitset_.attach_condition(statuses_.condition());
}

bool TwinClient::DrainStatus(std::uint64_t* rejections_seen, bool* other_twin) {
  bool rejected = false;
  msg::ServiceStatus status;
  dds::SampleInfo info;
  while (statuses_.Take(&status, &info)) {
    if (status.twin_id().to_string() != twin_id_ || status.service().to_string() != kTwinServiceName) {
      continue;
    }
    if (twin_ && !SameParticipant(info.publication_handle, *twin_)) {
      // Another twin_service under this id: the one found was restarted.
      if (other_twin != nullptr) *other_twin = true;
      continue;
    }
    if (rejections_seen != nullptr && status.rejections() > *rejections_seen) {
      *rejections_seen = status.rejections();
      rejected = true;
    }
    if (reset_sent_ && status.episode() == episode_ && status.resets_accepted() > resets_before_) {
      for (const msg::HeldDisturbance& h : status.held_disturbances()) {
        held_this_episode_[h.profile().disturbance_id().to_string()] = h;
      }
    }
    last_status_ = status;
  }
  return rejected;
}

msg::ServiceStatus TwinClient::WaitForTwin() { return WaitForTwin(Clock::now() + timeout_); }

msg::ServiceStatus TwinClient::WaitForTwin(Clock::time_point deadline) {
  const auto start = Clock::now();
  // The participant of the twin's latest status: its endpoints are the
  // ones to be matched with. A restarted twin is a new participant.
  std::optional<dds::InstanceHandle_t> twin;
  bool commands = false;
  bool resets = false;
  bool states = false;
  while (Clock::now() < deadline) {
    msg::ServiceStatus status;
    dds::SampleInfo info;
    while (statuses_.Take(&status, &info)) {
      if (status.twin_id().to_string() == twin_id_ && status.service().to_string() == kTwinServiceName) {
        last_status_ = status;
        twin = info.publication_handle;
      }
    }
    if (twin) {
      commands = commands_.MatchedWithParticipantOf(*twin);
      resets = resets_.MatchedWithParticipantOf(*twin);
      states = states_.MatchedWithParticipantOf(*twin);
      if (commands && resets && states) {
        twin_ = twin;
        return last_status_;
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  const std::string head = "no twin '" + twin_id_ + "' answered on DDS domain " +
                           std::to_string(participant_.domain()) + " within " + Seconds(deadline - start) + ": ";
  if (!twin) {
    throw TwinUnavailable(head + "no status of it was heard (is twin_service running with --twin " + twin_id_ +
                          " --domain " + std::to_string(participant_.domain()) + "?)" + participant_.Silence());
  }
  std::string missing;
  const auto add = [&](bool matched, const char* what) {
    if (!matched) missing += (missing.empty() ? "" : ", ") + std::string(what);
  };
  add(commands, "its command reader");
  add(resets, "its reset reader");
  add(states, "its state writer");
  throw TwinUnavailable(head + "its status was heard but these did not match: " + missing);
}

const msg::JointState& TwinClient::AwaitState(std::uint32_t episode, std::int64_t step, const char* what,
                                              const std::vector<std::string>& own,
                                              const std::function<void()>& repeat) {
  const auto deadline = Clock::now() + timeout_;
  auto next_repeat = Clock::now() + kRepeatAfter;
  std::uint64_t rejections = last_status_.rejections();
  std::optional<Clock::time_point> rejected_at;
  const auto is_own = [&own](const std::string& reason) {
    return std::any_of(own.begin(), own.end(),
                       [&reason](const std::string& prefix) { return reason.rfind(prefix, 0) == 0; });
  };
  // A twin_service that is not the one found answers under its id: the
  // twin was restarted, and with it went the episode in progress (a new
  // twin may even accept a repeated reset before it holds the
  // disturbances the old one held).
  // Unless the one found is still there: then two twins answer under one
  // id, and no client can tell which it drives.
  const auto restarted = [&] {
    if (twin_ && statuses_.MatchedWithParticipantOf(*twin_)) return Conflict(what, episode, step);
    return TwinUnavailable("twin '" + twin_id_ + "' was restarted: a new twin_service answers under its id, so the " +
                           what + " (episode " + std::to_string(episode) + ", step " + std::to_string(step) +
                           ") and the episode it belongs to are lost");
  };
  const auto refused = [&](const std::string& why) {
    return TwinUnavailable("twin '" + twin_id_ + "': the state answering the " + what + " (episode " +
                           std::to_string(episode) + ", step " + std::to_string(step) + ") " + why +
                           "; nothing was taken from it, and the twin is treated as lost");
  };
  dds::ConditionSeq active;
  while (true) {
    msg::JointState state;
    dds::SampleInfo info;
    while (states_.Take(&state, &info)) {
      if (state.twin_id().to_string() == twin_id_ && state.episode() == episode && Answers(state, step)) {
        if (twin_ && !SameParticipant(info.publication_handle, *twin_)) {
          // Another twin_service's status under this id says restarted;
          // without one, a foreign writer speaks for the twin.
          bool other_twin = false;
          DrainStatus(&rejections, &other_twin);
          if (other_twin) throw restarted();
          throw refused("came from a participant that is not the twin_service this client found (a restart "
                        "not yet announced, or a foreign writer under its id)");
        }
        // A twin never publishes a non-finite state (twin_server.cc); one
        // that says it is not a twin to learn from.
        if (!AllFinite(state)) throw refused("holds a non-finite value");
        // A status of another twin_service under this id, drained here, is
        // not dropped: the state may be the found twin's, but from now on
        // two answer, and no client can tell which it drives.
        bool other_twin = false;
        DrainStatus(&rejections, &other_twin);
        if (other_twin) throw restarted();
        last_state_ = state;
        return last_state_;
      }
    }
    bool other_twin = false;
    if (DrainStatus(&rejections, &other_twin) && !rejected_at && is_own(last_status_.last_rejection().to_string())) {
      rejected_at = Clock::now();
    }
    if (other_twin) throw restarted();
    // The twin itself heard another under its id (twin_server.cc).
    if (last_status_.health() == msg::HEALTH_ERROR &&
        last_status_.last_rejection().to_string().find("publishes as twin") != std::string::npos) {
      throw Conflict(what, episode, step);
    }
    const auto now = Clock::now();
    if (rejected_at && now - *rejected_at > kRejectionGrace) {
      throw InputRejected(std::string(what) + " rejected by twin '" + twin_id_ +
                          "': " + util::Printable(last_status_.last_rejection().to_string(), 500));
    }
    if (now >= deadline) {
      std::string message = "twin '" + twin_id_ + "' did not answer the " + what + " (episode " +
                            std::to_string(episode) + ", step " + std::to_string(step) + ") within " +
                            Seconds(timeout_);
      const std::string last_rejection = util::Printable(last_status_.last_rejection().to_string(), 500);
      if (!last_rejection.empty()) message += "; its last rejection: " + last_rejection;
      throw TwinUnavailable(message);
    }
    if (now >= next_repeat) {
      repeat();
      next_repeat = now + kRepeatAfter;
    }
    // Until the next repeat is due (the wait ends at once when data comes).
    const auto until_repeat = std::chrono::ceil<std::chrono::milliseconds>(next_repeat - Clock::now());
    waitset_.wait(active, ToDuration(std::clamp(until_repeat, std::chrono::milliseconds(1), kRepeatAfter)));
  }
}

bool TwinClient::Answers(const msg::JointState& state, std::int64_t step) const {
  if (!realtime_) return state.step() == step;
  if (step > 0) return state.step() >= step;
  // A reset's answer: its step 0, or, when that one was lost, one of the
  // next states before any command of the episode. A state of an earlier
  // episode under the same id (a deploy run twice) has had commands.
  return state.step() == 0 || (state.command_step() < 0 && state.step() < kRealtimeResetWindow);
}

bool TwinClient::StateWaiting() const { return states_.get()->get_unread_count() > 0; }

const msg::JointState& TwinClient::Reset(msg::EpisodeReset reset) {
  reset.twin_id(twin_id_);
  if (realtime_) reset.mode(msg::TWIN_MODE_REALTIME);
  // What the twin holds in this episode is what its statuses list once it
  // has accepted this reset: a later count of resets (an older status of
  // an episode with the same id, say the last evaluation's, lists its loads).
  DrainStatus(nullptr);
  resets_before_ = last_status_.resets_accepted();
  reset_sent_ = true;
  held_this_episode_.clear();
  reset_ = reset;
  resets_.Write(reset_);
  episode_ = reset.episode();
  awaiting_ = false;
  return AwaitState(episode_, 0, "reset", {"reset for episode " + std::to_string(episode_) + ":"},
                    [this] { resets_.Write(reset_); });
}

TwinUnavailable TwinClient::Conflict(const char* what, std::uint32_t episode, std::int64_t step) const {
  return TwinUnavailable("two twin_services answer as twin '" + twin_id_ + "' on DDS domain " +
                         std::to_string(participant_.domain()) + ": no client can tell which one it drives, so the " +
                         what + " (episode " + std::to_string(episode) + ", step " + std::to_string(step) +
                         ") and its episode are lost; stop one of them, or give it another --twin");
}

std::vector<msg::HeldDisturbance> TwinClient::HeldThisEpisode() {
  DrainStatus(nullptr);
  if (!reset_sent_) return last_status_.held_disturbances();
  std::vector<msg::HeldDisturbance> held;
  for (const auto& [id, h] : held_this_episode_) held.push_back(h);
  return held;
}

const msg::JointState& TwinClient::Step(const sim::Vector3& torque) {
  Send(torque);
  return Receive();
}

void TwinClient::Send(const sim::Vector3& torque) {
  if (awaiting_ && !realtime_) throw std::logic_error("TwinClient::Send: the previous command's state was not received");
  msg::JointCommand command;
  command.twin_id(twin_id_);
  command.episode(episode_);
  command.step(last_state_.step());
  command.torque(ToArray(torque));
  command_ = command;
  commands_.Write(command_);
  awaiting_ = true;
}

const msg::JointState& TwinClient::Receive() {
  if (realtime_) {
    // The twin publishes every period, commanded or not, and never answers a
    // repeat: the next state that comes.
    awaiting_ = false;
    const std::int64_t step = last_state_.step();
    return AwaitState(episode_, step + 1, "period (no realtime state came)", {}, [] {});
  }
  if (!awaiting_) throw std::logic_error("TwinClient::Receive: no command was sent");
  awaiting_ = false;
  const std::int64_t step = last_state_.step();
  // The twin names the input it rejects: the command, or the step it failed
  // to integrate (twin_server.cc, Reject).
  return AwaitState(episode_, step + 1, "command",
                    {"command (episode " + std::to_string(episode_) + ", step " + std::to_string(step) + ")",
                     "step " + std::to_string(step) + ":"},
                    [this] { commands_.Write(command_); });
}

void TwinClient::SendRaw(const msg::JointCommand& command) { commands_.Write(command); }
void TwinClient::SendRaw(const msg::EpisodeReset& reset) { resets_.Write(reset); }

std::optional<msg::ServiceStatus> TwinClient::WaitForRejection(std::uint64_t rejections,
                                                               std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  dds::ConditionSeq active;
  std::uint64_t seen = rejections;
  while (Clock::now() < deadline) {
    if (DrainStatus(&seen)) return last_status_;
    // States are not awaited here; drop them so the condition clears.
    msg::JointState state;
    while (states_.Take(&state)) {
    }
    waitset_.wait(active, ToDuration(std::chrono::milliseconds(20)));
  }
  return std::nullopt;
}

TwinStatuses::TwinStatuses(Participant& participant, std::string twin_id)
    : reader_(participant, twin_id), twin_id_(std::move(twin_id)) {
  waitset_.attach_condition(reader_.condition());
}

void TwinStatuses::Drain() {
  Await(Clock::now(), [](const msg::ServiceStatus&) { return false; });
}

bool TwinStatuses::Await(Clock::time_point deadline, const std::function<bool(const msg::ServiceStatus&)>& done) {
  dds::ConditionSeq active;
  while (true) {
    msg::ServiceStatus s;
    dds::SampleInfo info;
    bool arrived = false;
    while (reader_.Take(&s, &info)) {
      if (s.twin_id().to_string() != twin_id_ || s.service().to_string() != kTwinServiceName) continue;
      last_ = s;
      last_writer_ = info.publication_handle;
      arrived = true;
      if (done(s)) return true;
    }
    if (!arrived && last_ && done(*last_)) return true;
    const auto now = Clock::now();
    if (now >= deadline) return false;
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - now);
    waitset_.wait(active, ToDuration(std::min(left + std::chrono::milliseconds(1), std::chrono::milliseconds(20))));
  }
}

}  // namespace armtwin::services
