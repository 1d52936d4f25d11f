#include "sim/controllers.h"

#include <cmath>
#include <memory>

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
      testing::InvalidArgumentMessage([] { MakeController("lqr", ArmModel{}, ControllerGains{}); }),
      "pd, pid, ctc or ctc-dob"));
  const ControllerGains more = ParseControllerGains(
      "controller:\n  pid: {ki: [1, 2, 3]}\n  ctc_dob: {filter_time_constant: 0.02}\n");
  testing::CompareMatrices(more.pid.ki, Vector3(1, 2, 3), 0.0);
  EXPECT_EQ(more.ctc_dob.filter_time_constant, 0.02);
  EXPECT_TRUE(testing::Contains(testing::InvalidArgumentMessage([] {
                                  ParseControllerGains("controller:\n  ctc_dob: {filter_time_constant: -1}\n");
                                }),
                                "controller.ctc_dob.filter_time_constant"));
}

// Tracks helix3d under a constant joint torque `load` (N·m) from step 0;
// returns the RMSE over the second half, once any transient is over, m.
double LoadedRmse(Controller& controller, const Vector3& load) {
  const Trajectory traj = MakeTrajectory(ArmModel{}, "helix3d", TrajectoryOptions{});
  OdeTwin twin;
  twin.Reset(traj.points()[0].q, traj.points()[0].qd);
  controller.Reset();
  double sum_sq = 0.0;
  int counted = 0;
  for (std::size_t k = 0; k + 1 < traj.size(); ++k) {
    TwinInput input;
    input.torque = controller.Torque(traj.points()[k], twin.state());
    input.joint_disturbance = load;
    const TwinState s = twin.Step(input);
    if (2 * k >= traj.size()) {
      sum_sq += (traj.points()[k + 1].p_WE - s.p_WE).squaredNorm();
      ++counted;
    }
  }
  return std::sqrt(sum_sq / counted);
}

TEST(ControllersTest, IntegralActionAndTheObserverTakeUpAConstantLoadThatPdAndCtcCannot) {
  const ArmModel model;
  const ControllerGains gains;
  const Vector3 load(0.0, 0.3, 0.2);
  const double pd = LoadedRmse(*MakeController("pd", model, gains), load);
  const double ctc = LoadedRmse(*MakeController("ctc", model, gains), load);
  const double pid = LoadedRmse(*MakeController("pid", model, gains), load);
  const double dob = LoadedRmse(*MakeController("ctc-dob", model, gains), load);
  EXPECT_GT(pd, 10e-3);   // a standing offset of centimetres
  EXPECT_GT(ctc, 1e-3);
  EXPECT_LT(pid, 0.1 * pd);
  EXPECT_LT(dob, 0.1 * ctc);
  EXPECT_LT(dob, 0.1e-3);
}

TEST(ControllersTest, ResetForgetsTheIntegralAndTheEstimate) {
  const ControllerGains gains;
  for (const char* name : {"pid", "ctc-dob"}) {
    const std::unique_ptr<Controller> c = MakeController(name, ArmModel{}, gains);
    const double first = LoadedRmse(*c, Vector3(0.0, 0.3, 0.2));
    EXPECT_EQ(LoadedRmse(*c, Vector3(0.0, 0.3, 0.2)), first) << name;  // bit for bit: nothing carried over
  }
  // The observer's estimate converges to the load it feels.
  ComputedTorqueDobController dob(ArmModel{}, gains.ctc_dob, 0.01);
  LoadedRmse(dob, Vector3(0.0, 0.3, 0.2));
  EXPECT_TRUE(testing::CompareMatrices(dob.estimate(), Vector3(0.0, 0.3, 0.2), 1e-3));
  dob.Reset();
  EXPECT_EQ(dob.estimate(), Vector3::Zero());
}

TEST(ControllersTest, EachBaselineIsMadeByItsOneNameAndAnUnknownOneIsNamed) {
  const ArmModel model;
  for (const auto& n : Names(Baseline{})) {
    EXPECT_EQ(MakeController(n.name, model, ControllerGains{})->name(), n.name);
  }
  EXPECT_EQ(ControllerNames(), (std::vector<std::string>{"pd", "pid", "ctc", "ctc-dob"}));
  EXPECT_STREQ(Label(Baseline::kCtcDob), "CTC+DOB");
  try {
    MakeController("lqr", model, ControllerGains{});
    ADD_FAILURE() << "made an unknown controller";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "unknown controller 'lqr' (known: pd, pid, ctc or ctc-dob)");
  }
}

}  // namespace
}  // namespace armtwin::sim
