#include "sim/analytic_twin.h"

#include "sim/arm_dynamics.h"
#include "sim/arm_kinematics.h"

namespace armtwin::sim {

AnalyticTwin::AnalyticTwin(const ArmModel& model, const TwinConfig& config)
    : ArmTwin(model, config) {
  Reset(state().q, state().qd);
}

void AnalyticTwin::DoReset(const Vector3& q, const Vector3& qd, TwinState* state) {
  q_ = q;
  qd_ = qd;
  state->p_WE = ForwardKinematics(model(), q);
}

void AnalyticTwin::DoAdvance(const Vector3& tau_first, int first_substeps, const Vector3& tau,
                             const Vector6& wrench_WE, TwinState* next) {
  const ArmModel& m = model();
  const bool has_wrench = (wrench_WE.array() != 0.0).any();
  const Vector3* acting = &tau;
  auto accel = [&](const Vector3& q, const Vector3& qd) {
    Vector3 total = *acting;
    if (has_wrench) total += EndEffectorJacobian(m, q).transpose() * wrench_WE;
    return ForwardDynamics(m, q, qd, total);
  };
  const int substeps = config().Substeps();
  const double h = config().ode_step;
  Vector3 qd_before_last = qd_;
  for (int s = 0; s < substeps; ++s) {
    if (s == substeps - 1) qd_before_last = qd_;
    acting = s < first_substeps ? &tau_first : &tau;
    const Vector3 k1q = qd_, k1v = accel(q_, qd_);
    const Vector3 k2q = qd_ + 0.5 * h * k1v, k2v = accel(q_ + 0.5 * h * k1q, k2q);
    const Vector3 k3q = qd_ + 0.5 * h * k2v, k3v = accel(q_ + 0.5 * h * k2q, k3q);
    const Vector3 k4q = qd_ + h * k3v, k4v = accel(q_ + h * k3q, k4q);
    q_ += (h / 6.0) * (k1q + 2.0 * k2q + 2.0 * k3q + k4q);
    qd_ += (h / 6.0) * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
  }
  next->q = q_;
  next->qd = qd_;
  next->qdd = (qd_ - qd_before_last) / h;
  next->p_WE = ForwardKinematics(m, q_);
}

}  // namespace armtwin::sim
