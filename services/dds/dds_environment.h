#pragma once

/// @file
/// The learner's Environment over DDS: a lockstep twin_service driven
/// through TwinClient. A state that does not come within the timeout is an
/// error (TwinUnavailable): the learner never trains on a stale state.

#include <chrono>
#include <optional>
#include <string>
#include <utility>

#include "agent/environment.h"
#include "services/dds/dds.h"
#include "services/dds/twin_client.h"

namespace armtwin::services {

/// A lockstep twin on DDS as an agent::Environment.
class DdsEnvironment final : public agent::Environment {
 public:
  /// Waits for the twin (TwinUnavailable after `timeout`).
  /// @param control_period the twin's period, s (0: ask for none in resets,
  ///   the twin keeps its own; then `control_period()` reports 0.01).
  DdsEnvironment(Participant& participant, const std::string& twin_id,
                 std::chrono::milliseconds timeout, double control_period = 0.0);

  sim::TwinState Reset(const agent::EpisodeStart& start) override;
  /// Publishes the command; Receive waits for its state.
  void Send(const sim::Vector3& torque) override;
  sim::TwinState Receive() override;
  double control_period() const override { return period_; }
  std::string Describe() const override;

  TwinClient& client() { return client_; }

  /// Every later reset asks the twin to run with these link mass scales and
  /// viscous friction instead of its configured ones (a drifted twin, as
  /// EpisodeReset.use_model_options has it); nullopt: the twin's own model.
  void SetModelDrift(std::optional<std::pair<sim::Vector3, sim::Vector3>> mass_scale_and_friction) {
    drift_ = std::move(mass_scale_and_friction);
  }

 private:
  TwinClient client_;
  double requested_period_;
  double period_;
  int domain_;
  std::optional<std::pair<sim::Vector3, sim::Vector3>> drift_;
};

}  // namespace armtwin::services
