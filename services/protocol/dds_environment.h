#pragma once

/// @file
/// The learner's Environment over DDS: a lockstep twin_service driven
/// through TwinClient. A state that does not come within the timeout is an
/// error (TwinUnavailable): the learner never trains on a stale state.

#include <chrono>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "agent/task/environment.h"
#include "services/protocol/participant.h"
#include "services/protocol/twin_client.h"

namespace armtwin::services {

/// A lockstep twin on DDS as an agent::Environment.
class DdsEnvironment final : public agent::Environment {
 public:
  /// Waits for the twin (TwinUnavailable after `timeout`, which also bounds
  /// every later wait for a state or an acknowledgement).
  /// @param control_period the twin's period, s (0: ask for none in resets,
  ///   the twin keeps its own; then `control_period()` reports 0.01).
  DdsEnvironment(Participant& participant, const std::string& twin_id,
                 std::chrono::milliseconds timeout, double control_period = 0.0);

  /// The reset carries the start's model options (EpisodeReset's
  /// use_model_options) and its period, else this environment's.
  sim::TwinState Reset(const agent::EpisodeStart& start) override;
  /// Publishes the command; Receive waits for its state.
  void Send(const sim::Vector3& torque) override;
  sim::TwinState Receive() override;
  double control_period() const override { return period_; }
  std::string Describe() const override;
  /// Publishes each disturbance (armtwin/disturbance) and waits until the
  /// twin has accepted them all.
  void HoldDisturbances(const std::vector<sim::NamedDisturbance>& scenario) override;
  /// Publishes a cancel for each, and waits until the twin holds as many as
  /// it did before they were held, or, when others were held meanwhile (by
  /// hand, `twinctl disturb --now`), as many less these.
  void ReleaseDisturbances(const std::vector<sim::NamedDisturbance>& scenario) override;
  /// Waits on the twin's status (TwinUnavailable at the timeout).
  void AwaitHeldDisturbances(std::size_t count, bool at_least, const std::string& why) override;
  std::size_t held_disturbances() override;
  std::vector<agent::HeldLoad> LoadsHeld(bool this_episode) override;
  /// Waits for the twin's status, its endpoints matched (a restarted
  /// twin_service is a new participant), and for it to hold as many
  /// disturbances as the lost one did: the durable ones reach it as it
  /// matches their writers. @throws TwinUnavailable at `deadline`.
  void Reconnect(std::chrono::steady_clock::time_point deadline) override;
  bool can_be_lost() const override { return true; }
  /// Publishes the path on armtwin/reference (its first kMaxReferencePoints
  /// points).
  void AnnouncePath(std::uint32_t episode, const sim::Trajectory& trajectory) override;

  /// Deploys against a realtime twin instead (docs/deploy.md): resets ask
  /// for realtime mode, each command is sent at once for the latest state,
  /// and Behind() says when a newer state already waits. `agent_delay`
  /// (testing) holds each command that long before it is sent, as a slower
  /// agent would.
  void SetRealtime(std::chrono::microseconds agent_delay = std::chrono::microseconds(0)) {
    client_.SetRealtime(true);
    agent_delay_ = agent_delay;
  }
  bool Behind() override { return client_.realtime() && client_.StateWaiting(); }

  /// Creates the disturbance and reference writers now (else on first use):
  /// for an environment used from another thread than its participant's,
  /// which must not create entities concurrently.
  void PrepareDisturbances() {
    disturbance_writer();
    reference_writer();
  }

  TwinClient& client() { return client_; }

 private:
  DisturbanceWriter& disturbance_writer();
  // Null when DDS Security refuses the topic to this participant.
  ReferenceWriter* reference_writer();

  Participant& participant_;
  TwinClient client_;
  TwinStatuses statuses_;
  std::chrono::milliseconds timeout_;
  double requested_period_;
  double period_;
  // Created on first use: an agent that never disturbs publishes nothing.
  std::unique_ptr<DisturbanceWriter> disturbances_;
  std::unique_ptr<ReferenceWriter> references_;
  bool references_refused_ = false;
  std::chrono::microseconds agent_delay_{0};
  // What the twin held before each scenario still held, by its ids: holds
  // nest (a training's scenario for the run, a draw per episode inside it),
  // and each release waits for the count its own hold found.
  std::map<std::vector<std::string>, std::size_t> held_before_;
};

}  // namespace armtwin::services
