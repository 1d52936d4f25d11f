#include "agent/task/tracking_task.h"

#include <cmath>

#include <gtest/gtest.h>

#include "agent/task/environment.h"
#include "sim/arm_kinematics.h"
#include "sim/trajectory.h"
#include "test_util.h"

namespace armtwin::agent {
namespace {

using sim::Vector3;

// A named trajectory cut to `points` points.
sim::Trajectory ShortTrajectory(const sim::ArmModel& model, const std::string& name, int points) {
  sim::TrajectoryOptions options;
  options.points = points;
  return sim::MakeTrajectory(model, name, options);
}

TEST(RewardTest, HandComputedValues) {
  RewardConfig c;  // a=100, b=10, c=0.01, d=100, f=1000, h=100, α=2, β=1
  const Vector3 e(0.001, -0.002, 0.003), ed(0.01, 0.02, -0.03), edd(1.0, -2.0, 3.0);
  const Vector3 integral(0.0001, 0.0002, -0.0003), e_p(0.0005, -0.0002, 0.0001);
  const Rewards r = ComputeRewards(c, e, ed, edd, integral, e_p);
  // E1 = −100(0.002+0.003) − 10(0.02+0.03) − 0.01(2+3) = −0.5 − 0.5 − 0.05 = −1.05
  // r1 = max(−1.05, −40) + max(−100(0.0002+0.0003), −40) = −1.05 − 0.05 = −1.1
  EXPECT_NEAR(r.r1, -1.1, 1e-12);
  // E2 = −100·0.001 − 10·0.01 − 0.01·1 = −0.21
  // r2 = −1000·0.0008 + max(−0.21, −20) + max(−100·0.0001, −20) = −0.8 − 0.21 − 0.01
  EXPECT_NEAR(r.r2, -1.02, 1e-12);
}

TEST(RewardTest, PrecisionTermIsSteepestAtZeroError) {
  RewardConfig plain, c;
  c.precision = 2.0;
  c.precision_scale = 0.001;
  const Vector3 e(0.001, -0.002, 0.003), zero = Vector3::Zero();
  const Rewards a = ComputeRewards(plain, e, zero, zero, zero, zero);
  const Rewards b = ComputeRewards(c, e, zero, zero, zero, zero);
  // Pair 1 (joints 2, 3): −2(ln 3 + ln 4); pair 2 (joint 1): −2 ln 2.
  EXPECT_NEAR(b.r1 - a.r1, -2.0 * (std::log(3.0) + std::log(4.0)), 1e-12);
  EXPECT_NEAR(b.r2 - a.r2, -2.0 * std::log(2.0), 1e-12);
  // From 0 to 0.1 mrad it pays 0.19, from 3 to 3.1 mrad 0.05.
  const auto r1 = [&c](double e3) { return ComputeRewards(c, Vector3(0, 0, e3), Vector3::Zero(), Vector3::Zero(),
                                                          Vector3::Zero(), Vector3::Zero()).r1; };
  EXPECT_GT(r1(0.0) - r1(1e-4), 3.0 * (r1(3e-3) - r1(3.1e-3)));
  // It is clipped with the error group: at most −40 with α = 2.
  const Vector3 big(5.0, 5.0, 5.0);
  EXPECT_DOUBLE_EQ(ComputeRewards(c, big, zero, zero, zero, zero).r1, -40.0);
  c.precision_scale = 0.0;
  EXPECT_TRUE(testing::Contains(testing::InvalidArgumentMessage([&] {
    TaskConfig t;
    t.reward = c;
    Validate(t);
  }), "task.reward.precision_scale"));
}

TEST(RewardTest, ClipsAtTwentyTimesTheJointCount) {
  RewardConfig c;
  const Vector3 big(5.0, 5.0, 5.0), zero = Vector3::Zero();
  const Rewards r = ComputeRewards(c, big, big, big, big, zero);
  EXPECT_DOUBLE_EQ(r.r1, -40.0 - 40.0);  // α = 2
  EXPECT_DOUBLE_EQ(r.r2, -20.0 - 20.0);  // β = 1; e_p = 0
  // The position term of (8) is not clipped.
  const Rewards far = ComputeRewards(c, zero, zero, zero, zero, Vector3(1.0, 0.0, 0.0));
  EXPECT_DOUBLE_EQ(far.r2, -1000.0);
  EXPECT_DOUBLE_EQ(far.r1, 0.0);
}

TEST(RewardTest, WorstRewardsBoundEveryReachableError) {
  RewardConfig c;
  const double reach = 0.302;
  const Rewards worst = WorstRewards(c, reach);
  EXPECT_DOUBLE_EQ(worst.r1, -80.0);
  EXPECT_NEAR(worst.r2, -1000.0 * 2.0 * std::sqrt(3.0) * reach - 20.0 - 20.0, 1e-9);
  // The farthest tip error two points within reach can have, along the
  // diagonal, with every joint term at its clip.
  const Vector3 big(5.0, 5.0, 5.0);
  const Vector3 diagonal = Vector3::Ones().normalized() * 2.0 * reach;
  const Rewards r = ComputeRewards(c, big, big, big, big, diagonal);
  EXPECT_NEAR(r.r2, worst.r2, 1e-9);
  EXPECT_GE(r.r1, worst.r1);
  // Any other error pays no less.
  const Rewards near = ComputeRewards(c, big, big, big, big, Vector3(0.3, -0.2, 0.1));
  EXPECT_GT(near.r2, worst.r2);
}

TEST(RewardTest, TorqueChangeIsChargedPerPairAndClipped) {
  RewardConfig c;
  const Vector3 zero = Vector3::Zero(), change(0.01, 0.2, -0.3);
  // g = 0: the paper's rewards, whatever the torque did.
  EXPECT_DOUBLE_EQ(ComputeRewards(c, zero, zero, zero, zero, zero, change).r1, 0.0);
  c.g = Vector3(30.0, 2.0, 4.0);
  const Rewards r = ComputeRewards(c, zero, zero, zero, zero, zero, change);
  EXPECT_NEAR(r.r1, -(2.0 * 0.2 + 4.0 * 0.3), 1e-12);  // joints 2 and 3
  EXPECT_NEAR(r.r2, -30.0 * 0.01, 1e-12);              // joint 1
  const Rewards huge = ComputeRewards(c, zero, zero, zero, zero, zero, Vector3(50, 50, 50));
  EXPECT_DOUBLE_EQ(huge.r1, -40.0);
  EXPECT_DOUBLE_EQ(huge.r2, -20.0);
  // The worst rewards still bound every step.
  const Rewards worst = WorstRewards(c, 0.302);
  const Vector3 big(5.0, 5.0, 5.0);
  EXPECT_DOUBLE_EQ(worst.r1, -120.0);
  EXPECT_GE(ComputeRewards(c, big, big, big, big, zero, Vector3(50, 50, 50)).r1, worst.r1);
}

TEST(TrackingTaskTest, TheTorqueChargeIsTheChangeOfTheAppliedTorque) {
  const sim::ArmModel model;
  const sim::Trajectory traj = ShortTrajectory(model, "circle2d", 20);
  TaskConfig config;
  TaskConfig charged = config;
  charged.reward.g = Vector3(0.0, 10.0, 10.0);
  TrackingTask plain(config, traj), task(charged, traj);
  sim::TwinState s;
  s.q = traj.points()[0].q;
  plain.Begin(s);
  task.Begin(s);
  s.applied_torque = Vector3(0.0, 0.5, 0.1);
  for (int k = 1; k <= 3; ++k) {
    s.step = k;
    s.q = traj.points()[static_cast<std::size_t>(k)].q;
    if (k == 3) s.applied_torque = Vector3(0.0, 0.4, 0.3);
    const Rewards a = plain.Advance(s), b = task.Advance(s);
    // Nothing before the first period; then the same torque again; then 0.1 + 0.2.
    const double expected = k == 3 ? -10.0 * 0.3 : 0.0;
    EXPECT_NEAR(b.r1 - a.r1, expected, 1e-12) << k;
  }
}

TEST(TrackingTaskTest, StatesErrorsAndRmse) {
  const sim::ArmModel model;
  const sim::Trajectory traj = ShortTrajectory(model, "helix3d", 400);
  TaskConfig config;
  config.observation.error_scale = 0.01;
  TrackingTask task(config, traj);
  EXPECT_EQ(task.state1_size(), 6);
  EXPECT_EQ(task.state2_size(), 3);
  sim::TwinState s;
  s.q = traj.points()[0].q;
  s.qd = traj.points()[0].qd;
  s.p_WE = traj.points()[0].p_WE;
  task.Begin(s);
  EXPECT_EQ(task.state1().norm(), 0.0f);
  // One step later, off by 0.002 rad on joint 2.
  s.step = 1;
  s.q = traj.points()[1].q + Vector3(0.0, -0.002, 0.0);
  s.qd = traj.points()[1].qd;
  s.qdd = traj.points()[1].qdd;
  s.p_WE = sim::ForwardKinematics(model, s.q);
  const Rewards r = task.Advance(s);
  EXPECT_NEAR(task.state1()(0), 0.2f, 1e-6f);            // e2 / error_scale
  EXPECT_NEAR(task.state1()(4), 0.002 * 0.01 / 1.0, 1e-9);  // ∫e2 = e·dt
  EXPECT_NEAR(task.position_rmse(), (traj.points()[1].p_WE - s.p_WE).norm(), 1e-15);
  EXPECT_LT(r.r1, 0.0);
  EXPECT_FALSE(task.done());
}

TEST(TrackingTaskTest, DesiredFeaturesDescribeTheNextPoint) {
  const sim::ArmModel model;
  const sim::Trajectory traj = ShortTrajectory(model, "circle2d", 20);
  TaskConfig config;
  config.observation.desired = true;
  TrackingTask task(config, traj);
  EXPECT_EQ(task.state1_size(), 13);
  EXPECT_EQ(task.state2_size(), 10);
  sim::TwinState s;
  s.q = traj.points()[0].q;
  task.Begin(s);
  const sim::TrajectoryPoint& next = traj.points()[1];
  EXPECT_NEAR(task.state1()(6), std::sin(next.q(1)), 1e-6);
  EXPECT_NEAR(task.state1()(9), std::cos(next.q(1) + next.q(2)), 1e-6);
  EXPECT_NEAR(task.state2()(3 + 5), next.qd(1), 1e-6);
  config.observation.desired_pair2 = false;  // s2 as the paper has it
  TrackingTask yaw_plain(config, traj);
  EXPECT_EQ(yaw_plain.state1_size(), 13);
  EXPECT_EQ(yaw_plain.state2_size(), 3);
  yaw_plain.Begin(s);
  EXPECT_EQ(yaw_plain.state2().size(), 3);
  EXPECT_EQ(yaw_plain.state1(), task.state1());
}

TEST(TrackingTaskTest, LoadFeaturesAreTheLastPeriodsTorqueAndAcceleration) {
  const sim::ArmModel model;
  const sim::Trajectory traj = ShortTrajectory(model, "circle2d", 20);
  TaskConfig config;
  config.observation.desired = true;
  config.observation.load = true;
  config.observation.torque_scale = 0.5;
  config.observation.acceleration_scale = 4.0;
  TrackingTask task(config, traj);
  EXPECT_EQ(task.state1_size(), 17);
  EXPECT_EQ(task.state2_size(), 10);  // the yaw feels no pitch load
  sim::TwinState s;
  s.q = traj.points()[0].q;
  task.Begin(s);
  for (int i = 13; i < 17; ++i) EXPECT_EQ(task.state1()(i), 0.0f) << i;  // nothing applied yet
  s.step = 1;
  s.q = traj.points()[1].q;
  s.applied_torque = Vector3(0.01, 0.3, -0.1);
  s.qdd = Vector3(5.0, -2.0, 8.0);
  task.Advance(s);
  EXPECT_FLOAT_EQ(task.state1()(13), 0.6f);
  EXPECT_FLOAT_EQ(task.state1()(14), -0.2f);
  EXPECT_FLOAT_EQ(task.state1()(15), -0.5f);
  EXPECT_FLOAT_EQ(task.state1()(16), 2.0f);
  // The reference features keep their places.
  EXPECT_NEAR(task.state1()(6), std::sin(traj.points()[2].q(1)), 1e-6);
  // Without the reference features the load ones follow the six of the paper.
  config.observation.desired = false;
  TrackingTask plain(config, traj);
  EXPECT_EQ(plain.state1_size(), 10);
  plain.Begin(s);
  EXPECT_FLOAT_EQ(plain.state1()(6), 0.6f);
  config.observation.torque_scale = 0.0;
  EXPECT_TRUE(testing::Contains(testing::InvalidArgumentMessage([&] { Validate(config); }),
                                "task.observation.torque_scale"));
}

TEST(TrackingTaskTest, DesiredAccelerationFollowsTheLoadFeaturesAndLastTorqueIsTheAppliedOne) {
  const sim::ArmModel model;
  const sim::Trajectory traj = ShortTrajectory(model, "helix3d", 400);
  TaskConfig config;
  config.observation.load = true;
  config.observation.desired_acceleration = true;
  config.observation.acceleration_scale = 0.5;
  TrackingTask task(config, traj);
  EXPECT_EQ(task.state1_size(), 12);  // 6 of the paper, 4 load, 2 reference accelerations
  EXPECT_EQ(task.state2_size(), 3);
  sim::TwinState s;
  s.q = traj.points()[0].q;
  task.Begin(s);
  EXPECT_TRUE(testing::CompareMatrices(task.last_torque(), Vector3::Zero(), 0.0));
  s.step = 4;
  s.q = traj.points()[4].q;
  s.applied_torque = Vector3(0.01, 0.3, -0.1);
  task.Advance(s);
  // What an increment adds to is what the twin says acted; the last command
  // is kept beside it.
  EXPECT_TRUE(testing::CompareMatrices(task.last_torque(), s.applied_torque, 0.0));
  task.RecordCommand(Vector3(0.02, 0.25, -0.05));
  EXPECT_TRUE(testing::CompareMatrices(task.last_torque(), s.applied_torque, 0.0));
  EXPECT_TRUE(testing::CompareMatrices(task.last_command(), Vector3(0.02, 0.25, -0.05), 0.0));
  // The period about to be commanded: point 5's accelerations, scaled.
  const sim::Vector3 qdd = traj.points()[5].qdd;
  ASSERT_GT(qdd.tail<2>().norm(), 0.0);
  EXPECT_NEAR(task.state1()(10), qdd(1) / 0.5, 1e-5);
  EXPECT_NEAR(task.state1()(11), qdd(2) / 0.5, 1e-5);
  // The actor sees every row of s1, or every row but the torques (6, 7).
  EXPECT_EQ(task.actor1_inputs(), (std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11}));
  config.observation.actor_torque = false;
  EXPECT_EQ(TrackingTask(config, traj).actor1_inputs(), (std::vector<int>{0, 1, 2, 3, 4, 5, 8, 9, 10, 11}));
  // The anchor state, over those inputs: errors, rates and integrals to 0,
  // the measured accelerations (8, 9) to the reference's (10, 11), the
  // torques kept.
  EXPECT_EQ(TrackingTask(config, traj).actor1_anchor(), (std::vector<int>{-1, -1, -1, -1, -1, -1, 8, 9, 8, 9}));
  config.observation.actor_torque = true;
  EXPECT_EQ(TrackingTask(config, traj).actor1_anchor(),
            (std::vector<int>{-1, -1, -1, -1, -1, -1, 6, 7, 10, 11, 10, 11}));
  EXPECT_EQ(TrackingTask(config, traj).actor2_anchor(), (std::vector<int>{-1, -1, -1}));
  // Without the reference's accelerations, the measured ones go to zero.
  config.observation.desired_acceleration = false;
  EXPECT_EQ(TrackingTask(config, traj).actor1_anchor(), (std::vector<int>{-1, -1, -1, -1, -1, -1, 6, 7, -1, -1}));
}

TEST(TrackingTaskTest, ClipHoldsScaledFeaturesInRange) {
  const sim::ArmModel model;
  const sim::Trajectory traj = ShortTrajectory(model, "helix3d", 400);
  TaskConfig config;
  config.observation.error_scale = 0.01;
  config.observation.clip = 5.0;
  TrackingTask task(config, traj);
  sim::TwinState s;
  s.q = traj.points()[0].q + Vector3(1.0, -0.02, 0.03);  // e = (−1, 0.02, −0.03)
  task.Begin(s);
  EXPECT_FLOAT_EQ(task.state2()(0), -5.0f);  // −100 clipped
  EXPECT_FLOAT_EQ(task.state1()(0), 2.0f);   // within the clip
  EXPECT_FLOAT_EQ(task.state1()(1), -3.0f);
  // The rewards still see the true errors.
  EXPECT_DOUBLE_EQ(task.joint_error()(0), -1.0);
  config.observation.clip = -1.0;
  EXPECT_NE(testing::InvalidArgumentMessage([&] { Validate(config); }).find("task.observation.clip"), std::string::npos);
}

TEST(TrackingTaskTest, SymlogResolvesSmallErrorsAndBoundsLargeOnes) {
  const sim::ArmModel model;
  const sim::Trajectory traj = ShortTrajectory(model, "helix3d", 400);
  TaskConfig config;
  config.observation.error_scale = 0.001;
  config.observation.transform = ObservationTransform::kSymlog;
  TrackingTask task(config, traj);
  sim::TwinState s;
  s.q = traj.points()[0].q + Vector3(1.0, -0.0001, 0.001);  // e = (−1, 1e-4, −1e-3)
  task.Begin(s);
  EXPECT_NEAR(task.state2()(0), -std::log1p(1000.0), 1e-5);  // a radian: about 6.9
  EXPECT_NEAR(task.state1()(0), std::log1p(0.1), 1e-6);      // 0.1 mrad: about 0.095
  EXPECT_NEAR(task.state1()(1), -std::log(2.0), 1e-6);       // 1 mrad: ln 2
  config.observation.transform = static_cast<ObservationTransform>(7);  // no such transform
  EXPECT_TRUE(testing::Contains(testing::InvalidArgumentMessage([&] { Validate(config); }),
                                "task.observation.transform"));
}

TEST(TrackingTaskTest, BadConfigNamesTheKey) {
  TaskConfig config;
  config.reward.f = -1.0;
  try {
    Validate(config);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("task.reward.f"), std::string::npos);
  }
  config = TaskConfig{};
  config.observation.error_scale = 0.0;
  EXPECT_THROW(Validate(config), std::invalid_argument);
}

TEST(PairLayoutTest, PairsOwnTheirJointsAndTheStatesSayWhereEachPartIs) {
  EXPECT_TRUE(kPair1.Owns(1) && kPair1.Owns(2) && !kPair1.Owns(0));
  EXPECT_TRUE(kPair2.Owns(0) && !kPair2.Owns(1) && !kPair2.Owns(2));
  const sim::Vector3 torque = JointTorque(Vector{{2.0f, 3.0f}}, Vector{{1.0f}});
  EXPECT_EQ(torque, sim::Vector3(1.0, 2.0, 3.0));
  EXPECT_EQ(kPair1.Scale(sim::Vector3(0.5, 1.5, 2.5)), (Vector{{1.5f, 2.5f}}));
  const StateLayout s1 = LayoutOf(kPair1.size(), true, true);
  EXPECT_EQ(s1.rate, 2);
  EXPECT_EQ(s1.integral, 4);
  EXPECT_EQ(s1.desired, 6);
  EXPECT_EQ(s1.load, 6 + kDesiredFeatures);
  EXPECT_EQ(s1.size, 6 + kDesiredFeatures + 4);
  const StateLayout s2 = LayoutOf(kPair2.size(), false, false);
  EXPECT_EQ(s2.desired, -1);
  EXPECT_EQ(s2.load, -1);
  EXPECT_EQ(s2.size, 3);
}

}  // namespace
}  // namespace armtwin::agent

namespace armtwin::agent {
namespace {

// load_pair2: the yaw's state gets its own joint's last torque and
// acceleration and the reference's acceleration, placed after the paper's
// three; the actor and the anchor treat them as pair 1's.
TEST(TrackingTaskTest, TheYawsLoadFeaturesAreItsOwnJointsWithLoadPair2) {
  const sim::ArmModel model;
  const sim::Trajectory traj = ShortTrajectory(model, "helix3d", 400);
  TaskConfig config;
  config.observation.load = true;
  config.observation.desired_acceleration = true;
  config.observation.acceleration_scale = 0.5;
  config.observation.torque_scale = 0.2;
  config.observation.load_pair2 = true;
  TrackingTask task(config, traj);
  EXPECT_EQ(task.state1_size(), 12);
  EXPECT_EQ(task.state2_size(), 6);  // 3 of the paper, torque, acceleration, reference acceleration
  sim::TwinState s;
  s.q = traj.points()[0].q;
  task.Begin(s);
  s.step = 4;
  s.q = traj.points()[4].q;
  s.applied_torque = Vector3(0.05, 0.3, -0.1);
  s.qdd = Vector3(-1.5, 2.0, 8.0);
  task.Advance(s);
  EXPECT_FLOAT_EQ(task.state2()(3), 0.25f);
  EXPECT_FLOAT_EQ(task.state2()(4), -3.0f);
  EXPECT_NEAR(task.state2()(5), traj.points()[5].qdd(0) / 0.5, 1e-5);
  // s1 is unchanged by it.
  config.observation.load_pair2 = false;
  TrackingTask without(config, traj);
  without.Begin(s);
  task.Begin(s);
  EXPECT_EQ(task.state1(), without.state1());
  EXPECT_TRUE(without.actor2_inputs().empty());
  config.observation.load_pair2 = true;
  EXPECT_EQ(TrackingTask(config, traj).actor2_inputs(), (std::vector<int>{0, 1, 2, 3, 4, 5}));
  EXPECT_EQ(TrackingTask(config, traj).actor2_anchor(), (std::vector<int>{-1, -1, -1, 3, 5, 5}));
  config.observation.actor_torque = false;
  EXPECT_EQ(TrackingTask(config, traj).actor2_inputs(), (std::vector<int>{0, 1, 2, 4, 5}));
  EXPECT_EQ(TrackingTask(config, traj).actor2_anchor(), (std::vector<int>{-1, -1, -1, 4, 4}));
}

}  // namespace
}  // namespace armtwin::agent

namespace armtwin::agent {
namespace {

// pending_command: the part of the last command that has not acted yet,
// after the other features of each state that has the load block; zero
// when the twin applied what was commanded.
TEST(TrackingTaskTest, ThePendingCommandIsWhatWasCommandedLessWhatActed) {
  const sim::ArmModel model;
  const sim::Trajectory traj = ShortTrajectory(model, "helix3d", 400);
  TaskConfig config;
  config.observation.load = true;
  config.observation.load_pair2 = true;
  config.observation.torque_scale = 0.1;
  config.observation.pending_command = true;
  TrackingTask task(config, traj);
  EXPECT_EQ(task.state1_size(), 12);  // 6 of the paper, 4 load, 2 pending
  EXPECT_EQ(task.state2_size(), 6);   // 3 of the paper, 2 load, 1 pending
  sim::TwinState s;
  s.q = traj.points()[0].q;
  task.Begin(s);
  task.RecordCommand(Vector3(0.03, 0.4, -0.2));
  s.step = 1;
  s.q = traj.points()[1].q;
  s.applied_torque = Vector3(0.01, 0.3, -0.1);  // an older command acted
  task.Advance(s);
  EXPECT_NEAR(task.state1()(10), 1.0, 1e-6);
  EXPECT_NEAR(task.state1()(11), -1.0, 1e-6);
  EXPECT_NEAR(task.state2()(5), 0.2, 1e-6);
  // What was commanded acted: nothing pending.
  task.RecordCommand(Vector3(0.02, 0.5, 0.1));
  s.step = 2;
  s.applied_torque = Vector3(0.02, 0.5, 0.1);
  task.Advance(s);
  EXPECT_EQ(task.state1()(10), 0.0f);
  EXPECT_EQ(task.state2()(5), 0.0f);
  // The actor sees it even when the torques are hidden from it.
  config.observation.actor_torque = false;
  EXPECT_EQ(TrackingTask(config, traj).actor1_inputs(), (std::vector<int>{0, 1, 2, 3, 4, 5, 8, 9, 10, 11}));
}

// A held start (sim::TwinConfig::start_held): what held the arm is the
// last torque and the last command, so the first increment adds to it and
// nothing is pending.
TEST(TrackingTaskTest, AHeldStartIsTheLastTorqueAndTheLastCommand) {
  const sim::ArmModel model;
  const sim::Trajectory traj = ShortTrajectory(model, "helix3d", 400);
  TaskConfig config;
  config.observation.load = true;
  config.observation.load_pair2 = true;
  config.observation.torque_scale = 0.1;
  config.observation.pending_command = true;
  TrackingTask task(config, traj);
  sim::TwinState s;
  s.q = traj.points()[0].q;
  s.applied_torque = Vector3(0.02, 0.37, 0.06);
  task.Begin(s);
  EXPECT_TRUE(testing::CompareMatrices(task.last_torque(), s.applied_torque, 0.0));
  EXPECT_TRUE(testing::CompareMatrices(task.last_command(), s.applied_torque, 0.0));
  EXPECT_EQ(task.state1()(10), 0.0f);
  EXPECT_EQ(task.state1()(11), 0.0f);
  EXPECT_EQ(task.state2()(5), 0.0f);
  EXPECT_EQ(task.lateness(), 0.0);
  // The torque block shows it (0.37 / 0.1 at joint 2).
  EXPECT_NEAR(task.state1()(6), 3.7, 1e-5);
}

// load_trend: the load block one period further back, the last change of
// the torque that acted and the acceleration before the last; the actor
// sees both (a change is not a torque), and its anchor puts the earlier
// acceleration at the reference's, like the last one.
TEST(TrackingTaskTest, TheLoadTrendIsTheLastTorqueChangeAndTheAccelerationBefore) {
  const sim::ArmModel model;
  const sim::Trajectory traj = ShortTrajectory(model, "helix3d", 400);
  TaskConfig config;
  config.observation.load = true;
  config.observation.load_pair2 = true;
  config.observation.torque_scale = 0.1;
  config.observation.acceleration_scale = 10.0;
  config.observation.desired_acceleration = true;
  config.observation.load_trend = true;
  TrackingTask task(config, traj);
  EXPECT_EQ(task.state1_size(), 16);  // 6 of the paper, 4 load, 2 reference accelerations, 4 trend
  EXPECT_EQ(task.state2_size(), 8);   // 3, 2, 1, 2
  sim::TwinState s;
  s.q = traj.points()[0].q;
  task.Begin(s);
  for (int i = 12; i < 16; ++i) EXPECT_EQ(task.state1()(i), 0.0f) << i;
  s.step = 1;
  s.q = traj.points()[1].q;
  s.applied_torque = Vector3(0.01, 0.3, -0.1);
  s.qdd = Vector3(5.0, -2.0, 8.0);
  task.Advance(s);
  // The first period's torque is a change from none; nothing moved before it.
  EXPECT_NEAR(task.state1()(12), 3.0, 1e-6);
  EXPECT_NEAR(task.state1()(13), -1.0, 1e-6);
  EXPECT_EQ(task.state1()(14), 0.0f);
  EXPECT_NEAR(task.state2()(6), 0.1, 1e-6);
  s.step = 2;
  s.q = traj.points()[2].q;
  s.applied_torque = Vector3(0.04, 0.25, -0.1);
  s.qdd = Vector3(1.0, 1.0, 1.0);
  task.Advance(s);
  EXPECT_NEAR(task.state1()(12), -0.5, 1e-6);  // (0.25 - 0.3) / 0.1
  EXPECT_NEAR(task.state1()(13), 0.0, 1e-6);
  EXPECT_NEAR(task.state1()(14), -0.2, 1e-6);  // the acceleration before: -2 / 10
  EXPECT_NEAR(task.state1()(15), 0.8, 1e-6);
  EXPECT_NEAR(task.state2()(6), 0.3, 1e-6);
  EXPECT_NEAR(task.state2()(7), 0.5, 1e-6);
  // The actor sees the trend though not the torques; its anchor maps the
  // earlier acceleration to the reference's, and keeps the change.
  config.observation.actor_torque = false;
  const TrackingTask hidden(config, traj);
  const std::vector<int> inputs = hidden.actor1_inputs();
  EXPECT_EQ(inputs, (std::vector<int>{0, 1, 2, 3, 4, 5, 8, 9, 10, 11, 12, 13, 14, 15}));
  const std::vector<int> anchor = hidden.actor1_anchor();
  ASSERT_EQ(anchor.size(), inputs.size());
  EXPECT_EQ(anchor[10], 10);  // the torque change: itself
  EXPECT_EQ(anchor[12], 8);   // joint 2's acceleration before: the reference's (row 10, input 8)
  EXPECT_EQ(anchor[13], 9);
  EXPECT_EQ(anchor[6], 8);    // as the last acceleration
}

// load_trend_pair1 off: the yaw's trend alone (s2), none in s1; and the
// command before the last and its errors, for the momentum's change.
TEST(TrackingTaskTest, TheYawsTrendAloneAndTheCommandBeforeTheLast) {
  const sim::ArmModel model;
  const sim::Trajectory traj = ShortTrajectory(model, "helix3d", 400);
  TaskConfig config;
  config.observation.load = true;
  config.observation.load_pair2 = true;
  config.observation.desired_acceleration = true;
  config.observation.load_trend = true;
  config.observation.load_trend_pair1 = false;
  TrackingTask task(config, traj);
  EXPECT_EQ(task.state1_size(), 12);  // no trend block
  EXPECT_EQ(task.state2_size(), 8);   // its own
  sim::TwinState s;
  s.q = traj.points()[0].q;
  s.applied_torque = Vector3(0.02, 0.37, 0.06);
  task.Begin(s);
  // Before the first command, the hold is the last command and the one before.
  EXPECT_TRUE(testing::CompareMatrices(task.command_before_last(), s.applied_torque, 0.0));
  const Vector3 c1(0.05, 0.3, 0.0), c2(0.07, 0.2, 0.1);
  task.RecordCommand(c1);
  s.step = 1;
  s.q = traj.points()[1].q + Vector3(0.01, 0.0, 0.0);
  s.applied_torque = c1;
  task.Advance(s);
  const Vector3 e1 = task.joint_error();
  EXPECT_TRUE(testing::CompareMatrices(task.command_before_last(), Vector3(0.02, 0.37, 0.06), 0.0));
  EXPECT_TRUE(testing::CompareMatrices(task.commanded_joint_error_before(), Vector3::Zero(), 0.0));
  task.RecordCommand(c2);
  s.step = 2;
  s.q = traj.points()[2].q;
  s.applied_torque = c2;
  task.Advance(s);
  EXPECT_TRUE(testing::CompareMatrices(task.last_command(), c2, 0.0));
  EXPECT_TRUE(testing::CompareMatrices(task.command_before_last(), c1, 0.0));
  EXPECT_TRUE(testing::CompareMatrices(task.commanded_joint_error(), e1, 0.0));
  EXPECT_NEAR(task.state2()(6), 0.2, 1e-6);  // the yaw's torque change (0.07 - 0.05) / 0.1
}

// command_lateness: how late the last command acted, read from the torque
// that acted on the in-process twin, for a twin on time, half a period,
// one and one and a half periods late; the last input of each state.
TEST(TrackingTaskTest, TheLatenessIsReadFromTheTorqueThatActed) {
  const sim::ArmModel model;
  const sim::Trajectory traj = ShortTrajectory(model, "helix3d", 400);
  TaskConfig config;
  config.observation.load = true;
  config.observation.load_pair2 = true;
  config.observation.pending_command = true;
  config.observation.command_lateness = true;
  sim::TwinConfig twin_config;
  for (const double delay : {0.0, 0.005, 0.01, 0.015}) {
    TrackingTask task(config, traj);
    ASSERT_EQ(task.state1_size(), 13);  // 12 as above, and the lateness
    ASSERT_EQ(task.state2_size(), 7);
    InProcessEnvironment env(model, twin_config);
    EpisodeStart start;
    start.command_delay = delay;
    task.Begin(env.Reset(start));
    for (int k = 0; k < 20; ++k) {
      const Vector3 torque(0.02 * std::sin(0.7 * k), 0.3 + 0.1 * std::cos(1.3 * k), 0.05 * std::sin(2.1 * k));
      env.Send(torque);
      task.RecordCommand(torque);
      task.Advance(env.Receive());
      if (k < 3) continue;  // the commands before the first are none
      EXPECT_NEAR(task.lateness(), delay / twin_config.control_period, 1e-9) << delay << " step " << k;
      EXPECT_NEAR(task.state1()(12), delay / twin_config.control_period, 1e-6);
      EXPECT_NEAR(task.state2()(6), delay / twin_config.control_period, 1e-6);
    }
  }
  // Without the key the states are as before.
  config.observation.command_lateness = false;
  EXPECT_EQ(TrackingTask(config, traj).state1_size(), 12);
}

}  // namespace
}  // namespace armtwin::agent
