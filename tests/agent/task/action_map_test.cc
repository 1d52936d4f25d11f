#include "agent/task/action_map.h"

#include <gtest/gtest.h>

#include "test_util.h"

namespace armtwin::agent {
namespace {

TEST(ActionMapTest, ShapedTorqueKeepsTheBoundsAndFinesTheSmallTorques) {
  ActionConfig c;
  c.scale = sim::Vector3(0.2, 1.5, 1.5);
  c.linear_fraction = sim::Vector3(1.0, 0.4, 0.1);
  // Linear where the fraction is 1, bit for bit.
  EXPECT_EQ(ShapedTorque(c, sim::Vector3(0.0123456789, 0, 0))(0), 0.0123456789);
  // The bounds map onto themselves, zero onto zero, odd in between.
  const sim::Vector3 top = ShapedTorque(c, c.scale);
  EXPECT_TRUE(testing::CompareMatrices(top, c.scale, 1e-12));
  EXPECT_TRUE(testing::CompareMatrices(ShapedTorque(c, -c.scale), -c.scale, 1e-12));
  EXPECT_TRUE(testing::CompareMatrices(ShapedTorque(c, sim::Vector3::Zero()), sim::Vector3::Zero(), 0.0));
  // Slope κ at zero: a small output gives κ times the torque.
  const sim::Vector3 small = ShapedTorque(c, sim::Vector3(0, 1e-4, 1e-4));
  EXPECT_NEAR(small(1), 0.4e-4, 1e-10);
  EXPECT_NEAR(small(2), 0.1e-4, 1e-10);
  // Monotone over the whole range.
  double last = -10.0;
  for (int k = -100; k <= 100; ++k) {
    const double t = ShapedTorque(c, sim::Vector3(0, 0, 1.5 * k / 100.0))(2);
    EXPECT_GT(t, last) << k;
    last = t;
  }
}

TEST(ActionMapTest, IncrementalActionsChangeTheLastTorqueWithinTheBound) {
  ActionConfig c;
  c.scale = sim::Vector3(0.02, 1.5, 1.2);
  c.increment = sim::Vector3(0.0, 0.3, 0.2);
  // The actors' bounds: the increments where set, the torque bound elsewhere.
  EXPECT_TRUE(testing::CompareMatrices(ActorScale(c), sim::Vector3(0.02, 0.3, 0.2), 0.0));
  const sim::Vector3 last(0.01, 0.4, -1.1);
  const sim::Vector3 t = CommandTorque(c, sim::Vector3(0.005, 0.25, -0.2), last);
  EXPECT_EQ(t(0), 0.005);          // the yaw's output is its torque
  EXPECT_NEAR(t(1), 0.65, 1e-12);  // 0.4 + 0.25
  EXPECT_EQ(t(2), -1.2);           // -1.1 - 0.2, held at the bound
  // Without increments, the torque is the shaped output whatever came before.
  ActionConfig absolute;
  absolute.scale = c.scale;
  EXPECT_TRUE(testing::CompareMatrices(CommandTorque(absolute, sim::Vector3(0.005, 0.25, -0.2), last),
                                       sim::Vector3(0.005, 0.25, -0.2), 0.0));
  // The cubic map shapes an increment: 0.3·(0.4u + 0.6u³) for u = output/0.3.
  ActionConfig cubic = c;
  cubic.linear_fraction = sim::Vector3(1.0, 0.4, 1.0);
  const double u = 0.15 / 0.3;
  EXPECT_NEAR(CommandTorque(cubic, sim::Vector3(0.0, 0.15, 0.0), last)(1), 0.4 + 0.3 * u * (0.4 + 0.6 * u * u), 1e-12);
  EXPECT_NEAR(CommandTorque(cubic, sim::Vector3(0.0, 0.3, 0.0), last)(1), 0.7, 1e-12);  // the whole step at the bound
}

TEST(ActionMapTest, ALateCommandGetsTheLateIncrementAndOnTimeTheUsualOne) {
  ActionConfig c;
  c.scale = sim::Vector3(1.0, 1.5, 1.2);
  c.increment = sim::Vector3(0.5, 1.2, 1.2);
  c.increment_late = sim::Vector3(0.0, 0.0, 0.4);
  // The elbow's gain goes from 1 on time to 0.4/1.2 a period late, linearly,
  // and stays there beyond; the other joints keep theirs.
  EXPECT_TRUE(testing::CompareMatrices(IncrementGain(c, 0.0), sim::Vector3::Ones(), 0.0));
  EXPECT_NEAR(IncrementGain(c, 0.5)(2), (1.0 + 1.0 / 3.0) / 2.0, 1e-12);
  EXPECT_NEAR(IncrementGain(c, 1.0)(2), 1.0 / 3.0, 1e-12);
  EXPECT_NEAR(IncrementGain(c, 1.7)(2), 1.0 / 3.0, 1e-12);
  EXPECT_EQ(IncrementGain(c, 1.0)(1), 1.0);
  const sim::Vector3 last(0.1, 0.4, -0.3), out(0.05, 0.25, 0.3);
  // On time: bit for bit the unscheduled map.
  ActionConfig unscheduled = c;
  unscheduled.increment_late.setZero();
  EXPECT_TRUE(testing::CompareMatrices(CommandTorque(c, out, last, 0.0), CommandTorque(unscheduled, out, last), 0.0));
  // A period late the elbow's change is a third; the others' are unchanged.
  const sim::Vector3 late = CommandTorque(c, out, last, 1.0);
  EXPECT_NEAR(late(2), -0.3 + 0.3 / 3.0, 1e-12);
  EXPECT_NEAR(late(1), 0.65, 1e-12);
  EXPECT_NEAR(late(0), 0.15, 1e-12);
  // Without a schedule the lateness changes nothing.
  EXPECT_TRUE(testing::CompareMatrices(CommandTorque(unscheduled, out, last, 1.0), CommandTorque(unscheduled, out, last),
                                       0.0));
  // Through ActionTorque with a feedback too: the schedule is on the actor's change only.
  c.feedback_kp = sim::Vector3(1.0, 2.8, 0.375);
  const sim::Vector3 fb(0.01, -0.02, 0.03), commanded(0.2, 0.5, -0.2), commanded_fb(0.1, 0.1, 0.1);
  const sim::Vector3 expected = CommandTorque(c, out, commanded - commanded_fb, 1.0) + fb;
  EXPECT_TRUE(testing::CompareMatrices(ActionTorque(c, out, last, commanded, commanded_fb, fb, 1.0),
                                       expected.cwiseMax(-c.scale).cwiseMin(c.scale), 1e-15));
}

// increment_momentum: the actor's last change carried on, times the entry,
// held within the bound with the rest; nothing where the entry is 0, and
// bit for bit the map without it when the last change is zero.
TEST(ActionMapTest, MomentumCarriesOnTheActorsLastChange) {
  ActionConfig c;
  c.scale = sim::Vector3(1.0, 1.5, 1.2);
  c.increment = sim::Vector3(0.5, 1.2, 1.2);
  c.increment_momentum = sim::Vector3(0.8, 0.0, 0.5);
  ActionConfig plain = c;
  plain.increment_momentum.setZero();
  const sim::Vector3 last(0.1, 0.4, -0.3), out(0.05, 0.25, 0.3), change(0.02, 0.3, -0.1);
  EXPECT_TRUE(testing::CompareMatrices(CommandTorque(c, out, last, 0.0, sim::Vector3::Zero()),
                                       CommandTorque(plain, out, last), 0.0));
  const sim::Vector3 carried = CommandTorque(c, out, last, 0.0, change);
  const sim::Vector3 without = CommandTorque(plain, out, last, 0.0, change);
  EXPECT_NEAR(carried(0), without(0) + 0.8 * 0.02, 1e-15);
  EXPECT_EQ(carried(1), without(1));  // no momentum at the shoulder
  EXPECT_NEAR(carried(2), without(2) - 0.5 * 0.1, 1e-15);
  // Held within ±scale with the rest.
  EXPECT_EQ(CommandTorque(c, sim::Vector3(0.5, 0.0, 0.0), sim::Vector3(0.9, 0.0, 0.0), 0.0,
                          sim::Vector3(0.4, 0.0, 0.0))(0),
            1.0);
  // Through ActionTorque with a feedback: the change is of the actor's own
  // part, each command less the feedback it carried.
  c.feedback_kp = sim::Vector3(1.0, 2.8, 0.375);
  plain.feedback_kp = c.feedback_kp;
  const sim::Vector3 fb(0.01, -0.02, 0.03), commanded(0.2, 0.5, -0.2), commanded_fb(0.1, 0.1, 0.1);
  const sim::Vector3 before(0.15, 0.45, -0.1), before_fb(0.08, 0.02, 0.05);
  const sim::Vector3 actor_change = (commanded - commanded_fb) - (before - before_fb);
  const sim::Vector3 expected = CommandTorque(c, out, commanded - commanded_fb, 0.0, actor_change) + fb;
  EXPECT_TRUE(testing::CompareMatrices(ActionTorque(c, out, last, commanded, commanded_fb, fb, 0.0, before, before_fb),
                                       expected.cwiseMax(-c.scale).cwiseMin(c.scale), 1e-15));
  EXPECT_NEAR(ActionTorque(c, out, last, commanded, commanded_fb, fb, 0.0, before, before_fb)(0) -
                  ActionTorque(plain, out, last, commanded, commanded_fb, fb, 0.0, before, before_fb)(0),
              0.8 * actor_change(0), 1e-15);
}

TEST(ActionMapTest, TrackingFailureNamesTheFirstJointBeyondItsBound) {
  ActionConfig c;
  // No bound: no tracking error ends an episode.
  EXPECT_FALSE(TrackingFailure(c, sim::Vector3(3.0, -3.0, 3.0)));
  c.termination_error = sim::Vector3(0.0, 0.2, 0.1);
  EXPECT_FALSE(TrackingFailure(c, sim::Vector3(5.0, 0.2, -0.1)));  // joint 1 unbounded, the others at their bounds
  const auto failure = TrackingFailure(c, sim::Vector3(5.0, -0.25, 0.5));
  ASSERT_TRUE(failure);
  EXPECT_EQ(failure->joint, 1);
  EXPECT_TRUE(testing::Contains(failure->message, "joint 2"));
  EXPECT_TRUE(testing::Contains(failure->message, "task.termination_error"));
}

TEST(ActionMapTest, TheTerminalPenaltyIsTheWorstRewardForEverAfter) {
  // r_min γ / (1 − γ): the discounted sum of r_min from the next step on.
  const double gamma = 0.9;
  double sum = 0.0, discount = gamma;
  for (int k = 0; k < 2000; ++k, discount *= gamma) sum += -2.0 * discount;
  EXPECT_NEAR(TerminalPenalty(-2.0, gamma), sum, 1e-9);
  EXPECT_EQ(TerminalPenalty(-2.0, 0.0), 0.0);
}

// The base of an increment: the torque that acted (0), the last command
// (1), or between; the default is the torque that acted, exactly.
TEST(ActionMapTest, IncrementsAddToTheBaseAsked) {
  ActionConfig c;
  c.increment = sim::Vector3(0.0, 0.3, 0.3);
  const sim::Vector3 applied(0.1, 0.2, -0.1), commanded(0.3, 0.6, 0.1);
  EXPECT_EQ(IncrementBase(c, applied, commanded), applied);
  c.increment_base = 1.0;
  EXPECT_TRUE(testing::CompareMatrices(IncrementBase(c, applied, commanded), commanded, 1e-15));
  c.increment_base = 0.5;
  EXPECT_TRUE(testing::CompareMatrices(IncrementBase(c, applied, commanded), sim::Vector3(0.2, 0.4, 0.0), 1e-15));
  EXPECT_NEAR(CommandTorque(c, sim::Vector3(0.0, 0.1, 0.0), IncrementBase(c, applied, commanded))(1), 0.5, 1e-12);
}

// A fixed feedback (task.feedback_kp, feedback_kd): none is the increment
// form bit for bit; with one, the increment adds to the actor's own last
// part (the last command less the feedback it carried), the new feedback
// is added, and the sum stays within the bound.
TEST(ActionMapTest, AFixedFeedbackAddsToTheActorsOwnPart) {
  ActionConfig c;
  c.scale = sim::Vector3(1.0, 1.5, 1.2);
  c.increment = sim::Vector3(0.5, 1.2, 1.2);
  const sim::Vector3 out(0.1, -0.2, 0.3), applied(0.1, 0.2, -0.1), commanded(0.3, 0.6, 0.1);
  const sim::Vector3 old_feedback(0.05, 0.1, -0.2), feedback(0.02, -0.3, 0.4);
  EXPECT_FALSE(c.has_feedback());
  EXPECT_EQ(ActionTorque(c, out, applied, commanded, old_feedback, feedback),
            CommandTorque(c, out, IncrementBase(c, applied, commanded)));
  c.feedback_kp = sim::Vector3(2.0, 3.0, 4.0);
  c.feedback_kd = sim::Vector3(0.1, 0.2, 0.3);
  ASSERT_TRUE(c.has_feedback());
  EXPECT_TRUE(testing::CompareMatrices(Feedback(c, sim::Vector3(0.01, -0.02, 0.03), sim::Vector3(1.0, 2.0, -1.0)),
                                       sim::Vector3(0.02 + 0.1, -0.06 + 0.4, 0.12 - 0.3), 1e-15));
  const sim::Vector3 actor_last = commanded - old_feedback;
  const sim::Vector3 expected = CommandTorque(c, out, actor_last) + feedback;
  EXPECT_TRUE(testing::CompareMatrices(ActionTorque(c, out, applied, commanded, old_feedback, feedback), expected,
                                       1e-15));
  // Held within ±scale.
  const sim::Vector3 big(0.0, 5.0, -5.0);
  const sim::Vector3 held = ActionTorque(c, out, applied, commanded, old_feedback, big);
  EXPECT_EQ(held(1), 1.5);
  EXPECT_EQ(held(2), -1.2);
}

}  // namespace
}  // namespace armtwin::agent
