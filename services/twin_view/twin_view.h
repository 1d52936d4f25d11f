#pragma once

/// @file
/// twin_view's DDS side: every twin of a domain as a browser page needs it
/// (docs/twin_view.md). It reads the statuses, states, metrics and
/// disturbances of every twin, keeps the latest of each, and publishes the
/// disturbances the page's form sends, validated like the twin validates
/// them, and hears the twin's verdict. Thread-safe: one thread runs Run(), the HTTP threads read.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "services/protocol/participant.h"
#include "services/protocol/disturbance_publisher.h"
#include "services/protocol/twin_client.h"
#include "sim/arm_model.h"

namespace armtwin::services {

struct TwinViewOptions {
  int domain = 0;
  /// The arm the twins run (for the joint positions drawn, and the
  /// disturbance bound the form is checked against).
  sim::ArmModel model;
  /// Episodes of metrics kept per twin, and tip positions of the trace.
  std::size_t max_metrics = 2000;
};

class TwinView {
 public:
  /// Joins `options.domain`, secured as ProcessSecurity() says (the viewer
  /// role: one identity that reads what the page shows and sends the
  /// form's disturbances).
  explicit TwinView(const TwinViewOptions& options);

  /// Takes the DDS samples as they come, until `stop`.
  void Run(const std::atomic<bool>& stop);

  /// Every twin that published a status, as the page's list wants it.
  nlohmann::json Twins() const;
  /// The latest state of `twin` if it is newer than `*seq` (updated), as the
  /// page draws it: joint positions, tip, torques, the reference and the
  /// error when the agent publishes one.
  std::optional<nlohmann::json> StateAfter(const std::string& twin, std::uint64_t* seq) const;
  /// The disturbances published for `twin` and not cancelled.
  nlohmann::json Disturbances(const std::string& twin) const;
  /// Its training episodes from armtwin/metrics.
  nlohmann::json Metrics(const std::string& twin) const;
  /// The path its agent announced (armtwin/reference) if newer than
  /// `*seq` (updated).
  std::optional<nlohmann::json> ReferenceAfter(const std::string& twin, std::uint64_t* seq) const;

  /// What became of a disturbance (or cancel) the page sent.
  struct Sent {
    std::string id;
    /// The twin's verdict (DisturbancePublisher's rule); none when the
    /// twin has not been heard from yet (it takes the durable sample when
    /// it starts).
    std::optional<DisturbanceVerdict> verdict;
  };
  /// Publishes the disturbance (or cancel) `body` describes, the page's
  /// JSON, and waits up to `timeout` for the twin's verdict, read from its
  /// status (VerdictOf). Throws std::invalid_argument naming the field when
  /// it is not one the twin would take (the twin's rules: nothing is sent).
  Sent Disturb(const nlohmann::json& body, std::chrono::milliseconds timeout);
  Sent Cancel(const nlohmann::json& body, std::chrono::milliseconds timeout);

  /// The message Disturb() (or Cancel()) publishes for `body`, checked by
  /// the twin's rules for `model`'s arm; throws std::invalid_argument
  /// naming the field otherwise. Pure: no DDS (the fuzz target's entry).
  static msg::Disturbance ParseDisturb(const nlohmann::json& body, const sim::ArmModel& model);
  static msg::Disturbance ParseCancel(const nlohmann::json& body);

  /// The joint positions of the arm at `q`: base, shoulder (joint 2),
  /// elbow (joint 3), tip; world frame, m.
  static nlohmann::json JointPositions(const sim::ArmModel& model, const sim::Vector3& q);

 private:
  struct Held {
    msg::Disturbance message;
    double received_t = 0.0;  // the twin's time (state t) when it came
  };
  struct Twin {
    std::optional<msg::ServiceStatus> status;
    std::chrono::steady_clock::time_point status_time;
    std::optional<msg::JointState> state;
    std::uint64_t state_seq = 0;
    std::map<std::string, Held> disturbances;
    std::deque<msg::EpisodeMetrics> metrics;
    std::optional<msg::TrackingReference> reference;
    std::uint64_t reference_seq = 0;
  };

  void Take();
  // Publishes `message` for `twin` and waits for the verdict.
  Sent Publish(const std::string& twin, const msg::Disturbance& message, std::chrono::milliseconds timeout);

  TwinViewOptions options_;
  Participant observer_;
  StatusReader statuses_;
  StateReader states_;
  MetricsReader metrics_;
  DisturbanceReader disturbances_;
  ReferenceReader references_;
  DisturbanceWriter writer_;
  mutable std::mutex mutex_;
  std::condition_variable status_arrived_;
  std::map<std::string, Twin> twins_;
  std::uint64_t dropped_ = 0;  // samples whose twin id was not valid (Take's thread)
};

}  // namespace armtwin::services
