#pragma once

/// @file
/// The analytic model (arm_dynamics.h) as a twin: classical fourth-order
/// Runge–Kutta at TwinConfig::ode_step. The reference the ODE twin is
/// checked against, and a fast twin for tests.

#include "sim/twin.h"

namespace armtwin::sim {

/// The analytic twin; the tip wrench enters as Jᵀ(q) w at every stage.
class AnalyticTwin final : public ArmTwin {
 public:
  /// Starts hanging at rest, q = (0, −π/2, 0).
  explicit AnalyticTwin(const ArmModel& model = {}, const TwinConfig& config = {});

 private:
  void DoReset(const Vector3& q, const Vector3& qd, TwinState* state) override;
  void DoAdvance(const Vector3& tau_first, int first_substeps, const Vector3& tau, const Vector6& wrench_WE,
                 TwinState* next) override;

  Vector3 q_ = Vector3::Zero();
  Vector3 qd_ = Vector3::Zero();
};

}  // namespace armtwin::sim
