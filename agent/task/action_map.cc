#include "agent/task/action_map.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace armtwin::agent {

sim::Vector3 ActorScale(const ActionConfig& config) {
  sim::Vector3 scale = config.scale;
  for (int i = 0; i < 3; ++i) {
    if (config.increment(i) > 0.0) scale(i) = config.increment(i);
  }
  return scale;
}

sim::Vector3 ShapedTorque(const ActionConfig& config, const sim::Vector3& actor_output) {
  sim::Vector3 torque = actor_output;
  const sim::Vector3 scale = ActorScale(config);
  for (int i = 0; i < 3; ++i) {
    const double k = config.linear_fraction(i);
    if (k == 1.0) continue;  // linear: the actor's output as it is, bit for bit
    const double s = scale(i);
    const double u = torque(i) / s;
    torque(i) = s * u * (k + (1.0 - k) * u * u);
  }
  return torque;
}

sim::Vector3 IncrementGain(const ActionConfig& config, double lateness) {
  sim::Vector3 gain = sim::Vector3::Ones();
  const double late = std::clamp(lateness, 0.0, 1.0);
  for (int i = 0; i < 3; ++i) {
    const double on_time = config.increment(i), a_period_late = config.increment_late(i);
    if (on_time <= 0.0 || a_period_late <= 0.0) continue;
    gain(i) = 1.0 + (a_period_late / on_time - 1.0) * late;
  }
  return gain;
}

sim::Vector3 CommandTorque(const ActionConfig& config, const sim::Vector3& actor_output,
                           const sim::Vector3& last_torque, double lateness, const sim::Vector3& last_change) {
  sim::Vector3 torque = ShapedTorque(config, actor_output);
  // The gain is exactly 1 without a schedule, so the product is bit for bit the change.
  const sim::Vector3 gain = IncrementGain(config, lateness);
  for (int i = 0; i < 3; ++i) {
    const double step = config.increment(i);
    if (step <= 0.0) continue;
    const double bound = config.scale(i);
    const double momentum = config.increment_momentum(i);
    // Two statements, each one expression: the compiler may fuse a
    // multiply and an add (-march=native), so without momentum the sum
    // must stay the very expression it was for the policies already
    // trained, bit for bit.
    if (momentum > 0.0) {
      torque(i) = std::clamp(last_torque(i) + gain(i) * torque(i) + momentum * last_change(i), -bound, bound);
    } else {
      torque(i) = std::clamp(last_torque(i) + gain(i) * torque(i), -bound, bound);
    }
  }
  return torque;
}

sim::Vector3 ActionTorque(const ActionConfig& config, const sim::Vector3& actor_output, const sim::Vector3& applied,
                          const sim::Vector3& commanded, const sim::Vector3& commanded_feedback,
                          const sim::Vector3& feedback, double lateness, const sim::Vector3& before,
                          const sim::Vector3& before_feedback) {
  if (!config.has_feedback()) {
    return CommandTorque(config, actor_output, IncrementBase(config, applied, commanded), lateness,
                         commanded - before);
  }
  const sim::Vector3 last_actor = commanded - commanded_feedback;
  const sim::Vector3 actor =
      CommandTorque(config, actor_output, last_actor, lateness, last_actor - (before - before_feedback));
  return (actor + feedback).cwiseMax(-config.scale).cwiseMin(config.scale);
}

std::optional<sim::LimitViolation> TrackingFailure(const ActionConfig& config, const sim::Vector3& joint_error) {
  for (int i = 0; i < 3; ++i) {
    const double bound = config.termination_error(i);
    if (bound > 0.0 && std::abs(joint_error(i)) > bound) {
      return sim::LimitViolation{i, "joint " + std::to_string(i + 1) + " error " + std::to_string(joint_error(i)) +
                                        " rad beyond task.termination_error " + std::to_string(bound)};
    }
  }
  return std::nullopt;
}

}  // namespace armtwin::agent
