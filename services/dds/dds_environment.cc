#include "services/dds/dds_environment.h"

#include "services/dds/convert.h"

namespace armtwin::services {

DdsEnvironment::DdsEnvironment(Participant& participant, const std::string& twin_id,
                               std::chrono::milliseconds timeout, double control_period)
    : client_(participant, twin_id, timeout),
      requested_period_(control_period),
      period_(control_period > 0.0 ? control_period : sim::TwinConfig{}.control_period),
      domain_(participant.domain()) {
  client_.WaitForTwin();
}

sim::TwinState DdsEnvironment::Reset(const agent::EpisodeStart& start) {
  msg::EpisodeReset reset;
  reset.episode(start.episode);
  reset.q0(ToArray(start.q0));
  reset.qd0(ToArray(start.qd0));
  reset.mode(msg::TWIN_MODE_LOCKSTEP);
  reset.control_period(requested_period_);
  reset.undisturbed(start.undisturbed);
  if (drift_) {
    reset.use_model_options(true);
    reset.mass_scale(ToArray(drift_->first));
    reset.viscous_friction(ToArray(drift_->second));
  }
  const msg::JointState& s = client_.Reset(reset);
  return FromStateMessage(s);
}

void DdsEnvironment::Send(const sim::Vector3& torque) { client_.Send(torque); }

sim::TwinState DdsEnvironment::Receive() { return FromStateMessage(client_.Receive()); }

std::string DdsEnvironment::Describe() const {
  return "DDS twin '" + client_.twin_id() + "' on domain " + std::to_string(domain_);
}

}  // namespace armtwin::services
