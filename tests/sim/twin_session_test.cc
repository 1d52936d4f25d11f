#include "sim/twin_session.h"

#include <gtest/gtest.h>

#include <limits>

#include "sim/arm_dynamics.h"
#include "sim/arm_kinematics.h"
#include "sim/ode_twin.h"
#include "test_util.h"

namespace armtwin::sim {
namespace {

using testing::CompareMatrices;
using testing::ExpectInvalid;

DisturbanceProfile JointPush(int joint, double value) {
  DisturbanceProfile p;
  p.values(joint) = value;
  return p;
}

EpisodeStart StartAt(std::uint32_t episode) {
  EpisodeStart start;
  start.episode = episode;
  start.q0 = Vector3(0.0, 0.3, -0.6);
  return start;
}

// Runs `steps` periods of a constant torque.
TwinState StepConstant(TwinSession& session, int steps) {
  TwinState s = session.state();
  for (int k = 0; k < steps; ++k) s = session.Step(Vector3(0.0, 0.3, 0.06));
  return s;
}

TEST(TwinSessionTest, StepsAsTheOdeTwinDoesUnderTheHeldSum) {
  TwinSession session(ArmModel{}, TwinConfig{});
  ASSERT_TRUE(session.Hold("a", JointPush(1, 0.02)));
  ASSERT_TRUE(session.Hold("b", JointPush(2, -0.01)));
  session.Reset(StartAt(3));
  OdeTwin twin;
  twin.Reset(Vector3(0.0, 0.3, -0.6), Vector3::Zero());
  TwinInput input;
  input.torque = Vector3(0.0, 0.3, 0.06);
  input.joint_disturbance = Vector3(0.0, 0.02, -0.01);
  for (int k = 0; k < 20; ++k) twin.Step(input);
  const TwinState s = StepConstant(session, 20);
  EXPECT_TRUE(CompareMatrices(s.q, twin.state().q, 0.0));
  EXPECT_TRUE(CompareMatrices(s.disturbance_torque, input.joint_disturbance, 0.0));
  EXPECT_EQ(session.held_disturbances(), 2u);
}

TEST(TwinSessionTest, AStateReturnedByStepDoesNotChangeWithTheNextStep) {
  TwinSession session(ArmModel{}, TwinConfig{});
  session.Reset(StartAt(1));
  const TwinState first = session.Step(Vector3(0.0, 0.5, 0.0));
  const TwinState copy = first;
  session.Step(Vector3(0.0, 0.5, 0.0));
  EXPECT_EQ(first.step, 1);
  EXPECT_TRUE(CompareMatrices(first.q, copy.q, 0.0));
  EXPECT_FALSE(session.Reset(StartAt(2)).HasLastPeriod());
  EXPECT_TRUE(session.Step(Vector3::Zero()).HasLastPeriod());
}

TEST(TwinSessionTest, NowDisturbancesBelongToTheirEpisodeAndUndisturbedEpisodesFeelNone) {
  TwinSession session(ArmModel{}, TwinConfig{});
  session.Reset(StartAt(1));
  session.Hold("held", JointPush(1, 0.05));
  session.Hold("now", JointPush(2, 0.05), /*this_episode_only=*/true);
  EXPECT_EQ(session.held_disturbances(), 2u);
  EXPECT_TRUE(CompareMatrices(session.DisturbanceAt(0).joint_torque, Vector3(0.0, 0.05, 0.05), 0.0));
  session.Reset(StartAt(2));
  EXPECT_EQ(session.held_disturbances(), 1u);
  EXPECT_TRUE(CompareMatrices(session.DisturbanceAt(0).joint_torque, Vector3(0.0, 0.05, 0.0), 0.0));
  EpisodeStart calm = StartAt(3);
  calm.undisturbed = true;
  session.Reset(calm);
  EXPECT_TRUE(CompareMatrices(session.DisturbanceAt(0).joint_torque, Vector3::Zero(), 0.0));
  EXPECT_EQ(session.held_disturbances(), 1u);  // still held for the next episode
}

// undisturbed_except: an undisturbed episode feels the disturbances with
// those ids, held before its reset or during it, and no others; the list
// is refused without undisturbed, beyond 8 ids, or with a bad id, and the
// session goes on serving.
TEST(TwinSessionTest, AnUndisturbedEpisodeFeelsOnlyTheIdsItExcepts) {
  TwinSession session(ArmModel{}, TwinConfig{});
  session.Reset(StartAt(1));
  session.Hold("scenario", JointPush(1, 0.05));
  session.Hold("mine", JointPush(2, 0.03));
  EpisodeStart calm = StartAt(2);
  calm.undisturbed = true;
  calm.undisturbed_except = {"mine", "later"};
  session.Reset(calm);
  EXPECT_TRUE(CompareMatrices(session.DisturbanceAt(0).joint_torque, Vector3(0.0, 0.0, 0.03), 0.0));
  session.Hold("later", JointPush(0, 0.02));
  session.Hold("other", JointPush(0, 0.5));
  EXPECT_TRUE(CompareMatrices(session.DisturbanceAt(0).joint_torque, Vector3(0.02, 0.0, 0.03), 0.0));
  EpisodeStart bad = StartAt(3);
  bad.undisturbed_except = {"mine"};
  EXPECT_TRUE(testing::Contains(testing::InvalidArgumentMessage([&] { session.Reset(bad); }),
                                "undisturbed_except: must be empty unless undisturbed"));
  bad.undisturbed = true;
  bad.undisturbed_except = {"no spaces"};
  EXPECT_TRUE(testing::Contains(testing::InvalidArgumentMessage([&] { session.Reset(bad); }),
                                "undisturbed_except id"));
  bad.undisturbed_except.assign(9, "a");
  EXPECT_TRUE(testing::Contains(testing::InvalidArgumentMessage([&] { session.Reset(bad); }), "at most 8"));
  // Still the calm episode 2, feeling its own.
  EXPECT_EQ(session.episode(), 2u);
  EXPECT_TRUE(CompareMatrices(session.DisturbanceAt(0).joint_torque, Vector3(0.02, 0.0, 0.03), 0.0));
  // A reset without the list feels everything again.
  session.Reset(StartAt(4));
  EXPECT_TRUE(CompareMatrices(session.DisturbanceAt(0).joint_torque, Vector3(0.52, 0.05, 0.03), 0.0));
}

TEST(TwinSessionTest, ModelOptionsGiveTheTwinOfThatModelBitForBit) {
  TwinSession session(ArmModel{}, TwinConfig{});
  EpisodeStart heavy = StartAt(1);
  heavy.model_options = ModelOptions{Vector3::Constant(1.2), Vector3(0.0, 0.001, 0.0)};
  session.Reset(heavy);
  EXPECT_EQ(session.model().mass_scale, Vector3::Constant(1.2));
  const TwinState drifted = StepConstant(session, 30);
  ArmModel model;
  model.mass_scale = Vector3::Constant(1.2);
  model.viscous_friction = Vector3(0.0, 0.001, 0.0);
  TwinSession reference(model, TwinConfig{});
  reference.Reset(StartAt(1));
  EXPECT_TRUE(CompareMatrices(StepConstant(reference, 30).q, drifted.q, 0.0));
  // The next reset without options is the configured arm again.
  session.Reset(StartAt(2));
  EXPECT_EQ(session.model().mass_scale, Vector3::Ones());
}

TEST(TwinSessionTest, BadInputIsRefusedAndChangesNothing) {
  TwinSession session(ArmModel{}, TwinConfig{});
  ExpectInvalid([&] { session.CheckTorque(Vector3::Zero()); }, "no episode yet");
  session.Reset(StartAt(4));
  StepConstant(session, 3);
  const TwinState before = session.state();
  EpisodeStart bad = StartAt(5);
  bad.q0(0) = std::numeric_limits<double>::quiet_NaN();
  ExpectInvalid([&] { session.Reset(bad); }, "not finite");
  bad = StartAt(5);
  bad.q0(2) = 3.0;
  ExpectInvalid([&] { session.Reset(bad); }, "outside the joint limits");
  bad = StartAt(5);
  bad.control_period = -1.0;
  ExpectInvalid([&] { session.Reset(bad); }, "control_period");
  // A period too short to count in (a realtime loop would spin on it) or
  // too long to be a control loop.
  for (const double period : {1e-10, 9e-5, 1.5, std::numeric_limits<double>::quiet_NaN()}) {
    bad.control_period = period;
    ExpectInvalid([&] { session.Reset(bad); }, "control_period");
  }
  bad.control_period = 0.0;
  bad = StartAt(5);
  bad.model_options = ModelOptions{Vector3(1.0, -1.0, 1.0), Vector3::Zero()};
  ExpectInvalid([&] { session.Reset(bad); }, "mass_scale");
  ExpectInvalid([&] { session.Step(Vector3(0.0, std::numeric_limits<double>::infinity(), 0.0)); }, "not finite");
  ExpectInvalid([&] { session.Step(Vector3(0.0, 21.0, 0.0)); }, "x tau_max");
  ExpectInvalid([&] { session.CheckLockstepOrder(4, 2); }, "stale");
  ExpectInvalid([&] { session.CheckLockstepOrder(4, 4); }, "skips ahead");
  ExpectInvalid([&] { session.CheckLockstepOrder(9, 3); }, "the current one is 4");
  session.CheckLockstepOrder(4, 3);
  ExpectInvalid([&] { session.Hold("bad id!", JointPush(1, 0.1)); }, "disturbance id");
  ExpectInvalid([&] { session.Hold("big", JointPush(1, 51.0)); }, "max_disturbance");
  NamedDisturbance good{"good", JointPush(1, 0.1)};
  NamedDisturbance bad_one{"bad", JointPush(1, 0.1)};
  bad_one.profile.end_step = 0;
  ExpectInvalid([&] { session.HoldScenario({good, bad_one}); }, "end_step");
  EXPECT_EQ(session.held_disturbances(), 0u);  // all or none
  EXPECT_EQ(session.episode(), 4u);
  EXPECT_EQ(session.state().step, before.step);
  EXPECT_TRUE(CompareMatrices(session.state().q, before.q, 0.0));
}

TEST(TwinSessionTest, ACancelAllWinsOverWhatWasPublishedBeforeIt) {
  TwinSession session(ArmModel{}, TwinConfig{});
  session.Hold("early", JointPush(1, 0.1), false, 100);
  session.Hold("late", JointPush(1, 0.1), false, 300);
  session.CancelAllBefore(200);
  EXPECT_EQ(session.held_disturbances(), 1u);
  // Published before the cancel, arrived after it: refused.
  EXPECT_FALSE(session.Hold("straggler", JointPush(1, 0.1), false, 150));
  EXPECT_TRUE(session.Hold("fresh", JointPush(1, 0.1), false, 250));
  EXPECT_TRUE(session.Cancel("late"));
  EXPECT_FALSE(session.Cancel("late"));
  EXPECT_EQ(session.held_disturbances(), 1u);
}

}  // namespace
}  // namespace armtwin::sim

namespace armtwin::sim {
namespace {

DisturbanceProfile TipWrench(const Vector6& w) {
  DisturbanceProfile p;
  p.target = DisturbanceTarget::kEndEffectorWrench;
  p.values = w;
  return p;
}

// The arm starts held against gravity and what acts at step 0: the reset's
// applied torque balances them, and one period late (nothing commanded
// acts yet) the arm stays where it started.
TEST(TwinSessionTest, TheStartIsHeldAgainstGravityAndTheLoadsAtStepZero) {
  TwinConfig late;
  late.command_delay = 0.01;
  TwinSession session(ArmModel{}, late);
  Vector6 w;
  w << 0.3, -0.2, -0.5, 0.1, 0.4, -0.05;
  ASSERT_TRUE(session.Hold("tip", TipWrench(w)));
  ASSERT_TRUE(session.Hold("joint", JointPush(0, 0.06)));
  const EpisodeStart start = StartAt(4);
  const TwinState s0 = session.Reset(start);
  const Vector3 expected = GravityTorque(ArmModel{}, start.q0) - Vector3(0.06, 0.0, 0.0) -
                           EndEffectorJacobian(ArmModel{}, start.q0).transpose() * w;
  EXPECT_TRUE(CompareMatrices(s0.applied_torque, expected, 1e-12));
  const TwinState s1 = session.Step(Vector3(0.0, 1.5, -1.0));
  // The ODE arm's gravity is the model's to rounding: after a period held,
  // microradians, against 0.1 rad and more unheld (below).
  EXPECT_LT((s1.q - start.q0).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_TRUE(CompareMatrices(s1.applied_torque, expected, 1e-12));

  // A load held after the reset, before the first step, is held against
  // too; one cancelled is no longer.
  session.Reset(start);
  ASSERT_TRUE(session.Cancel("tip"));
  EXPECT_TRUE(CompareMatrices(session.state().applied_torque,
                              GravityTorque(ArmModel{}, start.q0) - Vector3(0.06, 0.0, 0.0), 1e-12));
  ASSERT_TRUE(session.Hold("tip", TipWrench(w)));
  EXPECT_TRUE(CompareMatrices(session.state().applied_torque, expected, 1e-12));
  // A load that starts later is not: it arrives as a step.
  DisturbanceProfile later = JointPush(1, 0.2);
  later.start_step = 5;
  ASSERT_TRUE(session.Hold("later", later));
  EXPECT_TRUE(CompareMatrices(session.state().applied_torque, expected, 1e-12));

  // Without it the arm falls for the delay (and the reset says no torque).
  late.start_held = false;
  TwinSession free(ArmModel{}, late);
  free.Hold("tip", TipWrench(w));
  EXPECT_TRUE(CompareMatrices(free.Reset(start).applied_torque, Vector3::Zero(), 0.0));
  EXPECT_GT((free.Step(Vector3::Zero()).q - start.q0).cwiseAbs().maxCoeff(), 1e-3);
}

}  // namespace
}  // namespace armtwin::sim
