#pragma once

/// @file
/// An in-process twin for tests that records every reset it was given.

#include <algorithm>
#include <string>
#include <vector>

#include "agent/task/environment.h"

namespace armtwin::testing {

/// An in-process twin that records the starts it was reset with, in order,
/// the ids it held at each, and the largest disturbance torque each
/// episode felt.
class RecordingEnvironment final : public agent::Environment {
 public:
  explicit RecordingEnvironment(const sim::ArmModel& model) : inner_(model, sim::TwinConfig{}) {}
  sim::TwinState Reset(const agent::EpisodeStart& start) override {
    starts.push_back(start);
    std::vector<std::string> ids;
    for (const agent::HeldLoad& load : inner_.LoadsHeld(false)) ids.push_back(load.id);
    held_at_reset.push_back(ids);
    largest_disturbance.push_back(0.0);
    return inner_.Reset(start);
  }
  void Send(const sim::Vector3& torque) override { inner_.Send(torque); }
  sim::TwinState Receive() override {
    sim::TwinState state = inner_.Receive();
    largest_disturbance.back() = std::max(largest_disturbance.back(), state.disturbance_torque.cwiseAbs().maxCoeff());
    return state;
  }
  double control_period() const override { return inner_.control_period(); }
  std::string Describe() const override { return "recording twin"; }
  void HoldDisturbances(const std::vector<sim::NamedDisturbance>& s) override { inner_.HoldDisturbances(s); }
  void ReleaseDisturbances(const std::vector<sim::NamedDisturbance>& s) override { inner_.ReleaseDisturbances(s); }
  void AwaitHeldDisturbances(std::size_t count, bool at_least, const std::string& why) override {
    inner_.AwaitHeldDisturbances(count, at_least, why);
  }
  std::size_t held_disturbances() override { return inner_.held_disturbances(); }
  std::vector<agent::HeldLoad> LoadsHeld(bool this_episode) override { return inner_.LoadsHeld(this_episode); }

  std::vector<agent::EpisodeStart> starts;
  /// Per reset: the ids the twin held, and the largest |disturbance torque|
  /// of any joint over the episode that followed, N·m.
  std::vector<std::vector<std::string>> held_at_reset;
  std::vector<double> largest_disturbance;

 private:
  agent::InProcessEnvironment inner_;
};

}  // namespace armtwin::testing
