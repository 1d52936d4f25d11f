#pragma once

/// @file
/// A client of one lockstep twin over DDS: find it, reset it, step it and
/// wait for each state, with timeouts and the twin's rejections surfaced as
/// errors. Used by `twinctl replay`, the integration tests, the benchmark
/// and the agent's DDS environment.

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <fastdds/dds/core/condition/WaitSet.hpp>

#include "agent/task/environment.h"
#include "idl/armtwinPubSubTypes.h"
#include "services/protocol/participant.h"
#include "services/protocol/topics.h"
#include "sim/types.h"

namespace armtwin::services {

/// No twin answered within the timeout, or the twin was restarted in the
/// middle of an episode (another twin_service answers under its id). An
/// agent::EnvironmentLost, so that
/// a learner can wait for the twin to come back (Environment::Reconnect).
class TwinUnavailable : public agent::EnvironmentLost {
 public:
  using agent::EnvironmentLost::EnvironmentLost;
};

/// The twin rejected the input; the message is the twin's reason.
class InputRejected : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The points a TrackingReference holds at most (the IDL's bound / 3).
inline constexpr std::size_t kMaxReferencePoints = 20000;

/// How long a client waits for the answer to a reset or a command before it
/// sends the very same sample again (docs/protocol.md, "Repeats"): the
/// twin answers a repeat with its state and changes nothing. It bounds what
/// a lost sample costs, which DDS reliability alone would repair only at
/// the writer's next periodic heartbeat, and it covers a reader that
/// matched the twin's state writer after the answer was sent. A lockstep
/// round trip takes well under a millisecond; a repeat that was not needed
/// costs one sample and one state.
inline constexpr std::chrono::milliseconds kRepeatAfter(20);

/// The service name twin_service puts in its status.
inline constexpr char kTwinServiceName[] = "twin_service";

/// The statuses of one twin (its twin_service's) as they arrive: what a
/// tool or a script waits on, never the twin's log.
class TwinStatuses {
 public:
  TwinStatuses(Participant& participant, std::string twin_id);

  /// Takes the twin's statuses until `done` holds for one, and returns true,
  /// or until `deadline`, and returns false. `done` is asked of each status
  /// as it arrives and, when none does, of the latest again every 20 ms (it
  /// may look at more than the status, e.g. matched readers).
  bool Await(std::chrono::steady_clock::time_point deadline,
             const std::function<bool(const msg::ServiceStatus&)>& done);
  /// Takes what has arrived, without waiting.
  void Drain();

  /// The latest status of the twin seen; none if it never answered.
  const std::optional<msg::ServiceStatus>& last() const { return last_; }
  /// The writer of that status (its publication handle): with a writer's
  /// or reader's MatchedWithParticipantOf, whether an endpoint of the
  /// twin's own participant is matched.
  const std::optional<eprosima::fastdds::dds::InstanceHandle_t>& last_writer() const { return last_writer_; }

 private:
  StatusReader reader_;
  std::string twin_id_;
  eprosima::fastdds::dds::WaitSet waitset_;
  std::optional<msg::ServiceStatus> last_;
  std::optional<eprosima::fastdds::dds::InstanceHandle_t> last_writer_;
};

/// How many periods after a realtime reset its answer may come, when its
/// step-0 state was lost (TwinClient::Reset).
inline constexpr std::int64_t kRealtimeResetWindow = 50;

/// Drives one twin in lockstep, or follows a realtime one (SetRealtime).
class TwinClient {
 public:
  /// @param timeout how long to wait for the twin, and for each state.
  TwinClient(Participant& participant, std::string twin_id,
             std::chrono::milliseconds timeout = std::chrono::seconds(5));

  /// Waits until the twin's status is seen and the command and reset
  /// readers and the state writer of the participant that sent it are
  /// matched: the twin's own, not merely some twin's of the domain (a
  /// command or reset sent before the twin's reader matches would never
  /// reach it). @throws TwinUnavailable naming the twin, the domain and
  /// what was missing.
  msg::ServiceStatus WaitForTwin();
  /// The same, waiting until `deadline` (a twin that comes back).
  msg::ServiceStatus WaitForTwin(std::chrono::steady_clock::time_point deadline);
  /// The status writer of the twin WaitForTwin found (none before): with
  /// SameParticipant, whether a sample comes from that twin.
  const std::optional<eprosima::fastdds::dds::InstanceHandle_t>& twin() const { return twin_; }

  /// Sends `reset` (twin_id filled in) and waits for its step-0 state,
  /// repeating the reset every kRepeatAfter until it comes.
  /// @throws TwinUnavailable on timeout, InputRejected when refused.
  const msg::JointState& Reset(msg::EpisodeReset reset);

  /// Commands `torque` (N·m) for the current step and waits for the next
  /// state, repeating the command every kRepeatAfter until it comes.
  /// @throws TwinUnavailable on timeout, InputRejected when the twin
  /// rejected this input (its rejection names this episode and step; other
  /// clients' rejected inputs do not end the wait).
  const msg::JointState& Step(const sim::Vector3& torque);

  /// Step in two halves: Send publishes the command for the current step,
  /// Receive waits for the state it produces (and throws as Step does).
  /// std::logic_error for a Send without its Receive, or the reverse.
  void Send(const sim::Vector3& torque);
  const msg::JointState& Receive();

  /// Realtime (docs/deploy.md): resets ask for realtime mode and are
  /// answered by their step 0 (or, if it was lost, a later state of the
  /// episode before any command); Send writes the command for the latest
  /// state at once; Receive, with or without a Send, gives the next state
  /// the twin publishes (the first of the episode after the last one
  /// received; a lost one is skipped). Nothing is repeated: the twin keeps
  /// time and holds the last command.
  void SetRealtime(bool realtime) { realtime_ = realtime; }
  bool realtime() const { return realtime_; }
  /// True when a state has arrived that Receive has not given yet.
  bool StateWaiting() const;
  /// Sends a raw command (any episode, step, values) without waiting: for
  /// tests of the twin's input checks.
  void SendRaw(const msg::JointCommand& command);
  void SendRaw(const msg::EpisodeReset& reset);

  /// Waits up to `timeout` for a status of the twin whose rejection count
  /// exceeds `rejections`; the status, or nothing on timeout.
  std::optional<msg::ServiceStatus> WaitForRejection(std::uint64_t rejections,
                                                     std::chrono::milliseconds timeout);

  /// Readers matched by this client's command writer: the command reader of
  /// every twin of the domain, its own and the others'.
  int CommandReaders() const { return commands_.MatchedReaders(); }

  /// The latest status seen from the twin (after WaitForTwin).
  const msg::ServiceStatus& last_status() const { return last_status_; }
  /// Every disturbance the twin's statuses of the current episode listed
  /// as held (since Reset: whoever brought them, one per id, the latest
  /// listing of each), or before any Reset those of its latest status.
  /// Takes the statuses that have come first.
  std::vector<msg::HeldDisturbance> HeldThisEpisode();
  /// The latest state of this client's episode.
  const msg::JointState& last_state() const { return last_state_; }
  const std::string& twin_id() const { return twin_id_; }

 private:
  // Waits for the state of (episode, step), calling `repeat` every
  // kRepeatAfter; throws as Reset/Step document. A rejection is this
  // input's when the twin's reason starts with one of `own`.
  const msg::JointState& AwaitState(std::uint32_t episode, std::int64_t step, const char* what,
                                    const std::vector<std::string>& own, const std::function<void()>& repeat);
  // Whether `state` (of the awaited episode) answers the wait for `step`:
  // that step in lockstep; in realtime that one or a later one.
  bool Answers(const msg::JointState& state, std::int64_t step) const;
  // Takes every pending status of this twin into last_status_; true if one
  // showed a new rejection. A status of another participant under the twin's
  // id (a restarted twin) is skipped, and sets *other_twin.
  bool DrainStatus(std::uint64_t* rejections_seen, bool* other_twin = nullptr);
  // The error for two twin_services under this client's twin id.
  TwinUnavailable Conflict(const char* what, std::uint32_t episode, std::int64_t step) const;

  Participant& participant_;
  std::string twin_id_;
  std::chrono::milliseconds timeout_;
  CommandWriter commands_;
  ResetWriter resets_;
  StateReader states_;
  StatusReader statuses_;
  eprosima::fastdds::dds::WaitSet waitset_;
  msg::ServiceStatus last_status_;
  // HeldThisEpisode's: by id, from the statuses of episode_ since Reset.
  std::map<std::string, msg::HeldDisturbance> held_this_episode_;
  bool reset_sent_ = false;
  std::uint64_t resets_before_ = 0;
  msg::JointState last_state_;
  std::uint32_t episode_ = 0;
  std::optional<eprosima::fastdds::dds::InstanceHandle_t> twin_;
  // The last reset and command sent, for their repeats.
  msg::EpisodeReset reset_;
  msg::JointCommand command_;
  // A command was sent and its state not yet received.
  bool awaiting_ = false;
  bool realtime_ = false;
};

}  // namespace armtwin::services
