#include "agent/task/episode.h"

#include <gtest/gtest.h>

#include <memory>

#include "agent/task/environment.h"
#include "sim/controllers.h"
#include "sim/trajectory.h"

namespace armtwin::agent {
namespace {

// A short helix and an actor that spins the base past its 20 rad/s limit.
struct Spinning : ::testing::Test {
  sim::ArmModel model;
  InProcessEnvironment env{model, sim::TwinConfig{}};
  sim::Trajectory trajectory = [this] {
    sim::TrajectoryOptions options;
    options.points = 300;
    return sim::MakeTrajectory(model, "helix3d", options);
  }();
  Actor spin = [](const TrackingTask&, const sim::TwinState&) { return sim::Vector3(2.0, 0.0, 0.0); };
};

TEST_F(Spinning, AnEvaluationRunsTheWholeTrajectoryAndCountsTheStepsOutsideTheLimits) {
  const EpisodeReport r = RunEvaluation(env, model, TaskConfig{}, trajectory, EpisodeStart{}, spin);
  EXPECT_FALSE(r.terminated);
  EXPECT_EQ(r.steps, static_cast<std::int64_t>(trajectory.size()) - 1);
  ASSERT_GT(r.first_limit_violation_step, 0);
  EXPECT_GT(r.limit_violation_steps, 0);
  EXPECT_LE(r.limit_violation_steps, r.steps - r.first_limit_violation_step + 1);
  EXPECT_NE(r.first_limit_violation.find("joint 1 rate"), std::string::npos) << r.first_limit_violation;
  EXPECT_GT(r.max_joint_rate(0), model.velocity_limit(0));
}

TEST_F(Spinning, ATrainingCheckEndsOnTheFirstStepOutsideThem) {
  const EpisodeReport all = RunEvaluation(env, model, TaskConfig{}, trajectory, EpisodeStart{}, spin);
  const EpisodeReport check =
      RunEvaluation(env, model, TaskConfig{}, trajectory, EpisodeStart{}, spin, nullptr, AtLimits::kEnd);
  EXPECT_TRUE(check.terminated);
  EXPECT_EQ(check.steps, all.first_limit_violation_step);
  EXPECT_EQ(check.first_limit_violation_step, all.first_limit_violation_step);
  EXPECT_EQ(check.limit_violation_steps, 1);
  EXPECT_EQ(check.termination, all.first_limit_violation);
}

TEST_F(Spinning, ATrackedEpisodeReportsNoViolation) {
  const std::unique_ptr<sim::Controller> pd = sim::MakeController("pd", model, sim::ControllerGains{});
  const Actor track = [&](const TrackingTask& task, const sim::TwinState& state) {
    return pd->Torque(trajectory.points()[static_cast<std::size_t>(task.step())], state);
  };
  const EpisodeReport r = RunEvaluation(env, model, TaskConfig{}, trajectory, EpisodeStart{}, track);
  EXPECT_EQ(r.limit_violation_steps, 0);
  EXPECT_EQ(r.first_limit_violation_step, -1);
  EXPECT_TRUE(r.first_limit_violation.empty());
}

}  // namespace
}  // namespace armtwin::agent
