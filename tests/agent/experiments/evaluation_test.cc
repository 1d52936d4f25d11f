// One evaluation of a baseline: what a law that diverges gives.

#include "agent/experiments/evaluation.h"

#include <gtest/gtest.h>

#include "sim/controllers.h"
#include "sim/trajectory.h"

namespace armtwin::agent {
namespace {

// PID+g one period late diverges and asks for more than ten times the
// actuators' torque, which the twin refuses as absurd. Its evaluation must
// still be a result (a large RMSE), with every torque within the actuators'
// limits, as a real drive holds it; on time nothing changes.
TEST(EvaluationTest, ADivergingBaselineIsAResultWithinTheActuatorsLimits) {
  const sim::ArmModel model;
  const sim::Trajectory helix = sim::MakeTrajectory(model, "helix3d");
  const auto run = [&](double delay, double* peak) {
    InProcessEnvironment env(model, sim::TwinConfig{});
    const std::unique_ptr<sim::Controller> pid = sim::MakeController("pid", model, sim::ControllerGains{}, 0.01);
    EpisodeStart start;
    start.command_delay = delay;
    *peak = 0.0;
    return EvaluateController(env, model, helix, *pid, start, [&](const TraceRow& row) {
      *peak = std::max(*peak, row.torque.cwiseAbs().maxCoeff());
    });
  };
  double peak_late = 0.0;
  const EpisodeReport late = run(0.01, &peak_late);
  EXPECT_EQ(late.steps, static_cast<std::int64_t>(helix.points().size()) - 1);
  EXPECT_GT(late.position_rmse, 5e-3);
  EXPECT_LE(peak_late, model.torque_limit.maxCoeff());
  EXPECT_GT(peak_late, 0.99 * model.torque_limit.maxCoeff());  // it did saturate
  double peak = 0.0;
  const EpisodeReport on_time = run(0.0, &peak);
  EXPECT_LT(on_time.position_rmse, 0.1e-3);
  EXPECT_LT(peak, model.torque_limit.maxCoeff());
}

}  // namespace
}  // namespace armtwin::agent
