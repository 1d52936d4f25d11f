#pragma once

/// @file
/// An in-process twin for tests that records every reset it was given.

#include <string>
#include <vector>

#include "agent/task/environment.h"

namespace armtwin::testing {

/// An in-process twin that records the starts it was reset with, in order.
class RecordingEnvironment final : public agent::Environment {
 public:
  explicit RecordingEnvironment(const sim::ArmModel& model) : inner_(model, sim::TwinConfig{}) {}
  sim::TwinState Reset(const agent::EpisodeStart& start) override {
    starts.push_back(start);
    return inner_.Reset(start);
  }
  void Send(const sim::Vector3& torque) override { inner_.Send(torque); }
  sim::TwinState Receive() override { return inner_.Receive(); }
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

 private:
  agent::InProcessEnvironment inner_;
};

}  // namespace armtwin::testing
