/// @file
/// How well can any controller hold the Fig. 8 constant load one control
/// period late, from the episode's start? The late suite's `constant` case:
/// helix3d, a constant 0.5 N·m tip torque about y from step 0, the arm at
/// the path's first point with no torque, every command acting one period
/// after the state it answers. This runs an omniscient controller on the
/// analytic twin: computed torque on the exact model with the exact load
/// in it, on the state it predicts for when its command will act (a Smith
/// predictor with a perfect model), saturated at the actuators' 2 N·m. No
/// controller that acts on measurements knows as much; what it reaches is
/// what the case allows at best, to within the gains tried.
///
/// Two starts: `knows the load` commands it from its first command on
/// (acting in period 1; period 0 has no command before it); `answers
/// state 1` commands zero first, as a controller that must see the load
/// move the arm before it can answer it (the learned policy's case: its
/// first command answers a state at rest).
///
/// Prints, per start and loop frequency, the whole episode's RMSE, the
/// share of it the first 20 points make, and the RMSE from step 20 on.

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "sim/analytic_twin.h"
#include "sim/arm_dynamics.h"
#include "sim/arm_kinematics.h"
#include "sim/arm_model.h"
#include "sim/trajectory.h"
#include "sim/twin.h"

namespace {

using armtwin::sim::AnalyticTwin;
using armtwin::sim::ArmModel;
using armtwin::sim::Matrix3;
using armtwin::sim::TwinConfig;
using armtwin::sim::TwinInput;
using armtwin::sim::TwinState;
using armtwin::sim::Vector3;
using armtwin::sim::Vector6;

struct Figures {
  double rmse = 0.0, first20 = 0.0, after20 = 0.0;
};

// The load as the twin applies it: the tip wrench in the world frame.
Vector6 Load() {
  Vector6 w = Vector6::Zero();
  w(4) = 0.5;
  return w;
}

// Computed torque for the state (q, qd) toward reference point `k`, with
// the exact model and the load's joint torque taken away, saturated.
Vector3 Omniscient(const ArmModel& model, const armtwin::sim::Trajectory& path, std::size_t k, const Vector3& q,
                   const Vector3& qd, double omega) {
  const auto& ref = path.points()[std::min(k, path.size() - 1)];
  const double kp = omega * omega, kd = 2.0 * omega;
  const Vector3 a = ref.qdd + kd * (ref.qd - qd) + kp * (ref.q - q);
  const Matrix3 m = armtwin::sim::MassMatrix(model, q);
  const armtwin::sim::Matrix63 j = armtwin::sim::EndEffectorJacobian(model, q);
  const Vector3 load = j.transpose() * Load();
  Vector3 tau = m * a + armtwin::sim::CoriolisTorque(model, q, qd) + armtwin::sim::GravityTorque(model, q) - load;
  return model.Saturated(tau);
}

Figures Run(const ArmModel& model, const armtwin::sim::Trajectory& path, double omega, bool knows_from_start) {
  TwinConfig config;
  config.control_period = path.control_period();
  // The delay is exactly one period: the torque acting in period k is the
  // command answering state k − 1, fed here to a twin without a delay.
  AnalyticTwin twin(model, config);
  AnalyticTwin predictor(model, config);
  twin.Reset(path.points().front().q, path.points().front().qd);
  Vector3 acting = Vector3::Zero();  // period 0: no command before it
  double sum = 0.0, first = 0.0, after = 0.0;
  int n = 0, n_after = 0;
  TwinState state = twin.state();
  for (std::size_t k = 0; k + 1 < path.size(); ++k) {
    // The state the command for state k will act from: state k + 1,
    // predicted with the torque already on its way.
    predictor.Reset(state.q, state.qd);
    TwinInput ahead;
    ahead.torque = acting;
    ahead.wrench_WE = Load();
    const TwinState next = predictor.Step(ahead);
    Vector3 command = Omniscient(model, path, k + 1, next.q, next.qd, omega);
    if (k == 0 && !knows_from_start) command.setZero();
    TwinInput input;
    input.torque = acting;
    input.wrench_WE = Load();
    state = twin.Step(input);
    acting = command;
    const double e = (path.points()[k + 1].p_WE - state.p_WE).norm();
    sum += e * e;
    ++n;
    if (k < 20) {
      first += e * e;
    } else {
      after += e * e;
      ++n_after;
    }
  }
  return {std::sqrt(sum / n), std::sqrt(first / n), std::sqrt(after / n_after)};
}

}  // namespace

int main() {
  const ArmModel model;
  armtwin::sim::TrajectoryOptions options;
  const armtwin::sim::Trajectory path = armtwin::sim::MakeTrajectory(model, "helix3d", options);
  std::printf("helix3d, constant 0.5 N*m tip torque about y from step 0, one period late, %zu points\n",
              path.size());
  std::printf("%-18s %8s %10s %14s %14s\n", "start", "omega", "rmse_mm", "first20_mm", "after20_mm");
  for (const bool knows : {true, false}) {
    for (const double omega : {25.0, 35.0, 50.0, 70.0, 100.0}) {
      const Figures f = Run(model, path, omega, knows);
      std::printf("%-18s %8.0f %10.3f %14.3f %14.3f\n", knows ? "knows the load" : "answers state 1", omega,
                  f.rmse * 1e3, f.first20 * 1e3, f.after20 * 1e3);
    }
  }
  return 0;
}
