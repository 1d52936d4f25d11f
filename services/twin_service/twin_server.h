#pragma once

/// @file
/// twin_service's core: one ODE twin on DDS, in lockstep or realtime mode,
/// with every input checked before it touches the integrator.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "idl/armtwinPubSubTypes.h"
#include "services/dds/dds.h"
#include "services/dds/twin_client.h"
#include "sim/arm_model.h"
#include "sim/disturbance.h"
#include "sim/ode_twin.h"
#include "sim/twin.h"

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
};

/// The twin on DDS. Construct, then Run() until `stop` is set.
class TwinServer {
 public:
  explicit TwinServer(const TwinServerOptions& options);

  /// Serves until `stop` becomes true (checked at least every 100 ms).
  void Run(const std::atomic<bool>& stop);

 private:
  struct HeldDisturbance {
    sim::DisturbanceProfile profile;
    // A `now` disturbance belongs to the episode it arrived in.
    std::optional<std::uint32_t> episode;
    std::int64_t source_time_ns = 0;
  };

  void ServeLockstepOnce();
  void ServeRealtimeTick();
  void DrainDisturbances();
  // Returns true when a reset was applied.
  bool DrainResets();
  void DrainLockstepCommands();
  void DrainRealtimeCommands();
  void ApplyReset(const msg::EpisodeReset& reset);
  std::optional<std::string> CheckCommand(const msg::JointCommand& command, bool check_step) const;
  // Integrates one period under `torque` and the held disturbances; false
  // (and a rejection on the status) when the twin refused.
  bool Step(const sim::Vector3& torque);
  // Realtime: takes the latest command and integrates the next period.
  bool AdvanceRealtime();
  void PublishState();
  void Reject(const std::string& what, const std::string& why, std::uint64_t* counter);
  void PublishStatus();
  void MaybePublishStatus();

  TwinServerOptions options_;
  Participant participant_;
  CommandReader commands_;
  ResetReader resets_;
  DisturbanceReader disturbances_;
  StateWriter states_;
  StatusWriter statuses_;
  eprosima::fastdds::dds::WaitSet waitset_;

  std::unique_ptr<sim::OdeTwin> twin_;
  sim::ArmModel episode_model_;
  sim::TwinConfig episode_config_;
  msg::TwinMode mode_;
  bool has_episode_ = false;
  std::uint32_t episode_ = 0;
  bool undisturbed_ = false;  // this episode ignores the held disturbances
  sim::Vector3 held_torque_ = sim::Vector3::Zero();
  std::map<std::string, HeldDisturbance> held_;
  std::int64_t cancel_all_before_ns_ = 0;

  msg::ServiceStatus status_;
  std::chrono::steady_clock::time_point last_status_time_;
  std::chrono::steady_clock::time_point last_rejection_time_;
  std::chrono::steady_clock::time_point next_tick_;
  bool tick_started_ = false;
  // Realtime: the twin holds a state not yet published (due at next_tick_).
  bool state_ready_ = false;
};

}  // namespace armtwin::services
