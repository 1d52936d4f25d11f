#include "agent/environment.h"

#include <algorithm>

namespace armtwin::agent {

InProcessEnvironment::InProcessEnvironment(const sim::ArmModel& model, const sim::TwinConfig& config,
                                           std::vector<sim::NamedDisturbance> disturbances)
    : twin_(model, config) {
  std::sort(disturbances.begin(), disturbances.end(),
            [](const sim::NamedDisturbance& a, const sim::NamedDisturbance& b) { return a.id < b.id; });
  for (const auto& d : disturbances) disturbances_.push_back(d.profile);
}

sim::TwinState InProcessEnvironment::Reset(const EpisodeStart& start) {
  twin_.Reset(start.q0, start.qd0);
  episode_ = start.episode;
  undisturbed_ = start.undisturbed;
  return twin_.state();
}

void InProcessEnvironment::Send(const sim::Vector3& torque) {
  static const std::vector<sim::DisturbanceProfile> kNone;
  const sim::DisturbanceSum d = sim::SumDisturbances(undisturbed_ ? kNone : disturbances_, twin_.state().step,
                                                     twin_.config().control_period, episode_);
  sim::TwinInput input;
  input.torque = torque;
  input.joint_disturbance = d.joint_torque;
  input.wrench_WE = d.wrench_WE;
  twin_.Step(input);
}

}  // namespace armtwin::agent
