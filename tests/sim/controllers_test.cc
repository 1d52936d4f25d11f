#include "sim/controllers.h"

#include <cmath>

#include <gtest/gtest.h>

#include "sim/arm_dynamics.h"
#include "sim/ode_twin.h"
#include "test_util.h"

namespace armtwin::sim {
namespace {

// Tracks `name` with `controller` on an ODE twin of `twin_model` from the
// reference's first point; returns the tip's RMSE over points 1..N−1, m.
double TrackingRmse(Controller& controller, const ArmModel& twin_model, const std::string& name) {
  const Trajectory traj = MakeTrajectory(ArmModel{}, name, TrajectoryOptions{});
  OdeTwin twin(twin_model);
  twin.Reset(traj.points()[0].q, traj.points()[0].qd);
  double sum_sq = 0.0;
  for (std::size_t k = 0; k + 1 < traj.size(); ++k) {
    TwinInput input;
    input.torque = controller.Torque(traj.points()[k], twin.state());
    const TwinState& s = twin.Step(input);
    sum_sq += (traj.points()[k + 1].p_WE - s.p_WE).squaredNorm();
  }
  return std::sqrt(sum_sq / static_cast<double>(traj.size() - 1));
}

TEST(ControllersTest, AtZeroErrorTheyAreTheModelsFeedForward) {
  const ArmModel model;
  const ControllerGains gains;
  TrajectoryPoint ref;
  ref.q = Vector3(0.3, 0.9, -1.4);
  ref.qd = Vector3(0.2, -0.4, 0.5);
  ref.qdd = Vector3(1.0, -2.0, 3.0);
  TwinState s;
  s.q = ref.q;
  s.qd = ref.qd;
  testing::CompareMatrices(MakeController("pd", model, gains)->Torque(ref, s), GravityTorque(model, s.q), 1e-15);
  testing::CompareMatrices(MakeController("ctc", model, gains)->Torque(ref, s),
                           InverseDynamics(model, s.q, s.qd, ref.qdd), 1e-15);
  // An error on joint 2 adds Kp·e there (PD), or M(q)·Kp·e (CTC).
  s.q(1) -= 0.01;
  const Vector3 pd = MakeController("pd", model, gains)->Torque(ref, s);
  EXPECT_NEAR(pd(1) - GravityTorque(model, s.q)(1), gains.pd.kp(1) * 0.01, 1e-12);
  const Vector3 ctc = MakeController("ctc", model, gains)->Torque(ref, s);
  const Vector3 push = MassMatrix(model, s.q) * Vector3(0.0, gains.ctc.kp(1) * 0.01, 0.0);
  testing::CompareMatrices(ctc - InverseDynamics(model, s.q, s.qd, ref.qdd), push, 1e-12);
}

// The baselines with the nominal model on the nominal twin: the tolerances
// the README states (measured: see the comment of each bound).
TEST(ControllersTest, BothTrackTheHelixWithTheNominalModel) {
  const ArmModel model;
  const ControllerGains gains;
  const double pd = TrackingRmse(*MakeController("pd", model, gains), model, "helix3d");
  const double ctc = TrackingRmse(*MakeController("ctc", model, gains), model, "helix3d");
  std::printf("helix3d RMSE: PD+g %.4f mm, CTC %.4f mm\n", pd * 1e3, ctc * 1e3);
  EXPECT_LT(pd, 0.2e-3);   // measured 0.071 mm
  EXPECT_LT(ctc, 0.1e-3);  // measured 0.026 mm
  EXPECT_LT(ctc, pd);      // the model's feed-forward is worth having
}

// A twin that has drifted (links 20 % heavier) while the controllers keep
// Table I: both lose accuracy, CTC's inverse dynamics being wrong in M as
// well as in G.
TEST(ControllersTest, ModelMismatchCostsThemAccuracy) {
  const ArmModel nominal;
  ArmModel heavy;
  heavy.mass_scale = Vector3::Constant(1.2);
  const ControllerGains gains;
  const double pd = TrackingRmse(*MakeController("pd", nominal, gains), heavy, "helix3d");
  const double ctc = TrackingRmse(*MakeController("ctc", nominal, gains), heavy, "helix3d");
  std::printf("helix3d RMSE, links x1.2: PD+g %.4f mm, CTC %.4f mm\n", pd * 1e3, ctc * 1e3);
  EXPECT_GT(pd, 3.0 * TrackingRmse(*MakeController("pd", nominal, gains), nominal, "helix3d"));
  EXPECT_GT(ctc, 3.0 * TrackingRmse(*MakeController("ctc", nominal, gains), nominal, "helix3d"));
}

TEST(ControllersTest, GainsParseAndBadOnesNameTheKey) {
  const ControllerGains g = ParseControllerGains("controller:\n  pd: {kp: [1, 2, 3]}\n  ctc: {kd: [4, 5, 6]}\n");
  testing::CompareMatrices(g.pd.kp, Vector3(1, 2, 3), 0.0);
  testing::CompareMatrices(g.pd.kd, PdGains{}.kd, 0.0);
  testing::CompareMatrices(g.ctc.kd, Vector3(4, 5, 6), 0.0);
  testing::CompareMatrices(ParseControllerGains("").ctc.kp, CtcGains{}.kp, 0.0);
  EXPECT_TRUE(testing::Contains(
      testing::InvalidArgumentMessage([] { ParseControllerGains("controller:\n  pd: {kp: [1, -2, 3]}\n"); }),
      "controller.pd.kp[1]"));
  EXPECT_TRUE(testing::Contains(
      testing::InvalidArgumentMessage([] { ParseControllerGains("controller:\n  lqr: {}\n"); }), "lqr"));
  EXPECT_TRUE(testing::Contains(
      testing::InvalidArgumentMessage([] { MakeController("pid", ArmModel{}, ControllerGains{}); }), "pd, ctc"));
}

}  // namespace
}  // namespace armtwin::sim
