// A control law of one's own against the armtwin twin: PID + gravity with
// a clamped integral (state that every episode must start without),
// evaluated on helix3d under a constant 0.5 N·m torque at the tip (the
// paper's Fig. 8 load), beside the built-in PD + gravity. Prints both
// RMSEs; exits non-zero if an episode did not produce finite figures.

#include <cmath>
#include <cstdio>
#include <memory>

#include "agent/task/environment.h"
#include "agent/experiments/evaluation.h"
#include "sim/arm_dynamics.h"
#include "sim/controllers.h"
#include "sim/trajectory.h"
#include "sim/twin_session.h"

namespace {

using armtwin::sim::Vector3;

// τ = Kp e + Kd ė + Ki ∫e + G(q), the integral held within ±limit (anti-windup).
class PidGravity final : public armtwin::sim::Controller {
 public:
  PidGravity(const armtwin::sim::ArmModel& model, double control_period)
      : model_(model), period_(control_period) {}

  void Reset() override { integral_.setZero(); }

  Vector3 Torque(const armtwin::sim::TrajectoryPoint& ref, const armtwin::sim::TwinState& state) override {
    const Vector3 e = ref.q - state.q;
    const Vector3 ed = ref.qd - state.qd;
    integral_ = (integral_ + e * period_).cwiseMax(-kLimit).cwiseMin(kLimit);
    return kp_.cwiseProduct(e) + kd_.cwiseProduct(ed) + ki_.cwiseProduct(integral_) +
           armtwin::sim::GravityTorque(model_, state.q);
  }

  std::string name() const override { return "pid"; }

 private:
  static constexpr double kLimit = 0.05;  // rad·s
  armtwin::sim::ArmModel model_;
  double period_;
  // PD + gravity's default gains, and an integral at a fifth of the loop's speed.
  Vector3 kp_{1.0, 2.8, 0.375};
  Vector3 kd_{0.06, 0.225, 0.03};
  Vector3 ki_ = 5.0 * kp_;
  Vector3 integral_ = Vector3::Zero();
};

}  // namespace

int main() {
  namespace sim = armtwin::sim;
  namespace agent = armtwin::agent;
  const sim::ArmModel model;
  const sim::TwinConfig config;
  // A constant torque of 0.5 N·m about the world's y axis at the tip.
  sim::NamedDisturbance load;
  load.id = "tip_torque";
  load.profile.target = sim::DisturbanceTarget::kEndEffectorWrench;
  load.profile.values(4) = 0.5;
  agent::InProcessEnvironment env(model, config, {load});
  const sim::Trajectory helix = sim::MakeTrajectory(model, "helix3d", sim::TrajectoryOptions{});
  agent::EpisodeStart start;
  start.episode = sim::kEvaluationEpisodeBase;

  PidGravity pid(model, config.control_period);
  const std::unique_ptr<sim::Controller> pd = sim::MakeController("pd", model, sim::ControllerGains{});
  bool ok = true;
  for (sim::Controller* controller : {pd.get(), static_cast<sim::Controller*>(&pid)}) {
    const agent::EpisodeReport r = agent::EvaluateController(env, model, helix, *controller, start);
    std::printf("%-4s helix3d under 0.5 N*m at the tip: RMSE %.3f mm over %lld steps%s\n",
                controller->name().c_str(), r.position_rmse * 1e3, static_cast<long long>(r.steps),
                r.terminated ? (", stopped: " + r.termination).c_str() : "");
    ok = ok && std::isfinite(r.position_rmse) && r.steps > 0;
  }
  return ok ? 0 : 1;
}
