#pragma once

/// @file
/// twin_service's core: one sim::TwinSession on DDS, in lockstep or
/// realtime mode. The session holds the episode, the disturbances and the
/// checks; this class is the I/O around it: samples in, session calls,
/// samples and status out.

#include <array>
#include <map>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>

#include "idl/armtwinPubSubTypes.h"
#include "services/protocol/participant.h"
#include "services/protocol/twin_client.h"
#include "sim/arm_model.h"
#include "sim/twin.h"
#include "sim/twin_session.h"

namespace armtwin::services {

/// What twin_service is started with.
struct TwinServerOptions {
  /// This twin's id (the key of every sample it answers).
  std::string twin_id = "arm0";
  /// DDS domain id.
  int domain = 0;
  /// Starting mode; a reset can change it.
  msg::TwinMode mode = msg::TWIN_MODE_LOCKSTEP;
  /// The arm and the integration settings (from --config).
  sim::ArmModel model;
  sim::TwinConfig config;
  /// How often the status is published when nothing happens.
  std::chrono::milliseconds status_period{1000};
  /// Read command, reset and disturbance through a content filter on
  /// `twin_id` (docs/protocol.md, "Filtering"), so that other twins' samples
  /// are not even sent to this twin. false (--no-content-filter, for
  /// benchmarks) takes every twin's samples and drops the others' after
  /// reading them.
  bool content_filter = true;
};

/// The twin on DDS. Construct, then Run() until `stop` is set.
class TwinServer {
 public:
  explicit TwinServer(const TwinServerOptions& options);

  /// Serves until `stop` becomes true (checked at least every 100 ms).
  void Run(const std::atomic<bool>& stop);

 private:
  void ServeLockstepOnce();
  void ServeRealtimeTick();
  void DrainDisturbances();
  // Returns true when a reset was applied.
  bool DrainResets();
  // Lockstep: each accepted command advances the twin one period and
  // publishes the state. Realtime: the latest accepted command is held.
  void DrainCommands();
  void ApplyReset(const msg::EpisodeReset& reset, const eprosima::fastdds::dds::SampleInfo& info);
  // A client's repeat of the reset that started the current episode
  // (docs/protocol.md, "Repeats"): same content and participant, written
  // before that participant's first command of the episode.
  bool IsRepeatedReset(const msg::EpisodeReset& reset, const eprosima::fastdds::dds::SampleInfo& info) const;
  // Lockstep: a repeat of a command already applied in this episode (same
  // step and torque); the state it produced is published again when it was
  // the last one.
  bool IsRepeatedCommand(const msg::JointCommand& command) const;
  // Integrates one period under `torque` and the held disturbances; false
  // (and a rejection on the status) when the twin refused.
  bool Step(const sim::Vector3& torque);
  // Realtime: takes the latest command and integrates the next period.
  bool AdvanceRealtime();
  // At start, before anything is published: throws std::runtime_error when
  // another twin_service already serves this id (its status heard); waits
  // for discovery a moment, and longer for a participant announced as
  // this twin's name, which a SIGKILLed twin leaves until its lease ends.
  void RefuseASecondTwin();
  // Takes the statuses of this id; another twin_service's sets conflict_,
  // which clears once that one's status writer is gone.
  void WatchForAnotherTwin();
  // The other twin_service in a status of this id, by its participant's
  // name, when `info` says a sample came from one.
  std::optional<std::string> OtherTwin(const msg::ServiceStatus& status,
                                       const eprosima::fastdds::dds::SampleInfo& info) const;
  // Realtime: whether a client drives the episode: a command of it arrived
  // for a state at most a second of periods old. Only a driven period can
  // be stale or degrade the health by missing its deadline; an idle twin
  // is healthy.
  bool Driven() const;
  // The command's latency, s: from the first write of the state it answers
  // to its reception; -1 when that state is not among the last written.
  double LatencyOf(const msg::JointCommand& command, const eprosima::fastdds::dds::SampleInfo& info) const;
  void PublishState();
  // Counts a rejected input in `counter` and in the total, says why on the
  // status (published) and in the log.
  void Reject(const std::string& what, const std::string& why, std::uint64_t& counter);
  // Logs a rejection, at most kRejectionsLoggedPerWindow a second, then
  // how many more there were.
  void LogRejection(const std::string& text);
  void PublishStatus();
  // Publishes the status when it is due: the periodic one, or one held back
  // by the rejection rate limit.
  void MaybePublishStatus();

  TwinServerOptions options_;
  Participant participant_;
  CommandReader commands_;
  ResetReader resets_;
  DisturbanceReader disturbances_;
  StateWriter states_;
  StatusWriter statuses_;
  // Its own id's statuses: another twin_service's under it is a conflict.
  // (None when its DDS Security permissions predate it: see the constructor.)
  std::optional<StatusReader> own_statuses_;
  // The other twin_service that publishes under this id (its
  // participant's name), once heard: the health is an error from then on.
  std::optional<std::string> conflict_;
  eprosima::fastdds::dds::InstanceHandle_t conflict_writer_;
  std::chrono::steady_clock::time_point last_conflict_check_;
  eprosima::fastdds::dds::WaitSet waitset_;

  sim::TwinSession session_;
  // Who published each disturbance held, by id: its participant's name.
  std::map<std::string, std::string> publishers_;
  msg::TwinMode mode_;
  // Realtime: the torque held until the next command (zero-order hold).
  sim::Vector3 held_torque_ = sim::Vector3::Zero();
  // The held command's step and latency (realtime), and what the last
  // period applied, for the state's command_* fields.
  sim::CommandTiming held_command_;
  sim::CommandTiming last_command_;
  // When each of the episode's last states was first written (wall clock,
  // ns), by step modulo the size.
  struct WrittenState {
    std::int64_t step = -1;
    std::int64_t ns = 0;
  };
  std::array<WrittenState, 1024> written_{};

  msg::ServiceStatus status_;
  std::chrono::steady_clock::time_point last_status_time_;
  std::chrono::steady_clock::time_point last_rejection_time_;
  // Realtime: when the current state was due (the period it begins).
  std::chrono::steady_clock::time_point tick_;
  bool tick_started_ = false;
  // A rejection's status not yet published (at most one per
  // kRejectionStatusInterval, so that a flood of bad input cannot make the
  // twin flood the status topic).
  bool status_pending_ = false;
  std::chrono::steady_clock::time_point log_window_start_;
  int logged_rejections_ = 0;
  std::uint64_t unlogged_rejections_ = 0;

  // What tells a repeat from new input. The reset that started the current
  // episode and its writer; the source time of the first command of the
  // episode from that writer's participant (none yet: every identical reset
  // from it is a repeat).
  std::optional<msg::EpisodeReset> episode_reset_;
  eprosima::fastdds::dds::InstanceHandle_t episode_reset_writer_;
  std::optional<std::int64_t> first_command_ns_;
  // Lockstep: the torques applied at the episode's last steps, up to the
  // current one (the last kRepeatWindow of them).
  std::deque<sim::Vector3> applied_;
};

}  // namespace armtwin::services
