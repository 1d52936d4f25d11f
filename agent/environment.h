#pragma once

/// @file
/// The learner's window on the world: reset the arm, apply a torque for one
/// control period, read the state. Two implementations: the in-process
/// twin (here) and the DDS twin client (services/dds/dds_environment.h).
/// The same seed and inputs give the same states through either, bit for
/// bit, because both end in the same OdeTwin code.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "sim/arm_model.h"
#include "sim/ode_twin.h"
#include "sim/scenario.h"
#include "sim/twin.h"
#include "sim/types.h"

namespace armtwin::agent {

/// What an episode starts with.
struct EpisodeStart {
  /// Episode number (the DDS twin checks commands against it).
  std::uint32_t episode = 0;
  /// Initial joint angles (rad) and rates (rad/s). (dim 3)
  sim::Vector3 q0 = sim::Vector3::Zero();
  sim::Vector3 qd0 = sim::Vector3::Zero();
  /// No disturbance acts in this episode (the environment keeps its
  /// scenario for the next ones).
  bool undisturbed = false;
};

/// An arm to act on, one control period at a time.
class Environment {
 public:
  virtual ~Environment() = default;
  /// Starts an episode; returns the state at step 0.
  virtual sim::TwinState Reset(const EpisodeStart& start) = 0;
  /// Applies `torque` (N·m, saturated by the twin) for one control period
  /// and returns the state after it: Send then Receive.
  sim::TwinState Step(const sim::Vector3& torque) {
    Send(torque);
    return Receive();
  }

  /// The two halves of Step, so that a learner can do work that does not
  /// need the new state (its gradient updates) while the twin integrates and
  /// the state travels: over DDS this hides the round trip behind the update.
  /// Exactly one Receive follows each Send.
  virtual void Send(const sim::Vector3& torque) = 0;
  virtual sim::TwinState Receive() = 0;
  /// Seconds per Step().
  virtual double control_period() const = 0;
  /// One line for logs ("in-process ODE twin", "DDS twin 'arm0' on domain 0").
  virtual std::string Describe() const = 0;
};

/// The ODE twin in this process, with the disturbances of a scenario.
class InProcessEnvironment final : public Environment {
 public:
  /// Disturbances are applied in id order (as twin_service does), so sums
  /// round the same way in both.
  InProcessEnvironment(const sim::ArmModel& model, const sim::TwinConfig& config,
                       std::vector<sim::NamedDisturbance> disturbances = {});

  sim::TwinState Reset(const EpisodeStart& start) override;
  /// Integrates the period at once; Receive returns its state.
  void Send(const sim::Vector3& torque) override;
  sim::TwinState Receive() override { return twin_.state(); }
  double control_period() const override { return twin_.config().control_period; }
  std::string Describe() const override { return "in-process ODE twin"; }

 private:
  sim::OdeTwin twin_;
  std::vector<sim::DisturbanceProfile> disturbances_;
  std::uint32_t episode_ = 0;  // for random_hold disturbances, as the DDS twin has it
  bool undisturbed_ = false;
};

}  // namespace armtwin::agent
