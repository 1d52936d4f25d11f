#include "agent/train/trainer.h"

#include <gtest/gtest.h>

#include <set>
#include <string>

#include "agent/task/environment.h"
#include "agent/train/training_config.h"
#include "agent/task/recording_environment.h"
#include "test_util.h"

namespace armtwin::agent {
namespace {

// A small run: short trajectories, small buffers, a learning rate that
// moves within a few episodes.
TrainingConfig SmallConfig() {
  TrainingConfig c;
  c.seed = 11;
  c.action.scale = sim::Vector3(0.5, 1.0, 0.5);
  c.task.observation.error_scale = 0.01;
  c.task.observation.rate_scale = 0.1;
  c.task.observation.integral_scale = 0.01;
  c.task.observation.desired = true;
  for (DdpgConfig* p : {&c.pair1, &c.pair2}) {
    p->gamma = 0.9;
    p->actor_lr = 1e-3;
    p->critic_lr = 1e-3;
    p->buffer_size = 20000;
    p->warmup_steps = 200;
    p->noise = NoiseKind::kGaussian;
    p->noise_sigma = 0.02;
  }
  c.stage1 = StageConfig::Of("circle2d", 0.002, 12, 200);
  c.stage2 = StageConfig::Of("helix3d", 0.001, 2, 200);
  return c;
}

// An arm whose position and rate limits are out of reach: an untrained
// policy's episodes run the whole trajectory.
sim::ArmModel LooseModel() {
  sim::ArmModel loose;
  loose.velocity_limit = sim::Vector3::Constant(1e4);
  loose.position_min = sim::Vector3::Constant(-1e4);
  loose.position_max = sim::Vector3::Constant(1e4);
  return loose;
}

TEST(TrainerTest, EpisodesRunTheWholeTrajectoryUnlessALimitEndsThem) {
  TrainingConfig config = SmallConfig();
  config.stage1.max_episodes = 3;
  // Limits out of reach: every episode runs all 199 steps of a 200-point
  // trajectory; with the default limits an untrained arm falls out of them.
  const sim::ArmModel loose = LooseModel();
  InProcessEnvironment env(loose, sim::TwinConfig{});
  Trainer trainer(config, loose, env);
  for (int i = 0; i < 3; ++i) {
    const EpisodeReport r = trainer.TrainEpisode();
    EXPECT_EQ(r.steps, 199);
    EXPECT_FALSE(r.terminated);
    EXPECT_EQ(r.total_steps, 199 * (i + 1));
  }
  InProcessEnvironment strict_env(sim::ArmModel{}, sim::TwinConfig{});
  Trainer strict(config, sim::ArmModel{}, strict_env);
  const EpisodeReport r = strict.TrainEpisode();
  EXPECT_TRUE(r.terminated);
  EXPECT_LT(r.steps, 199);
}

// The pair whose joint left its limits gets the terminal transition and
// the penalty r_min γ/(1 − γ); the other pair's episode is only cut short.
TEST(TrainerTest, ALimitIsTheTerminalStateOfThePairThatOwnsTheJoint) {
  TrainingConfig config = SmallConfig();
  config.mode = TrainerMode::kJoint;
  InProcessEnvironment env(sim::ArmModel{}, sim::TwinConfig{});
  Trainer trainer(config, sim::ArmModel{}, env);
  const EpisodeReport r = trainer.TrainEpisode();
  ASSERT_TRUE(r.terminated);  // the untrained arm falls out of a joint 2 or 3 limit
  ASSERT_TRUE(testing::Contains(r.termination, "joint 2") || testing::Contains(r.termination, "joint 3"))
      << r.termination;
  const auto last = [](DdpgAgent& pair) {
    const ReplayBuffer::Storage& st = pair.buffer().storage();
    return std::make_pair(st.terminals(st.size - 1), st.rewards(st.size - 1));
  };
  const auto [terminal1, reward1] = last(trainer.pair1());
  const auto [terminal2, reward2] = last(trainer.pair2());
  EXPECT_EQ(terminal1, 1.0f);
  const double gamma = config.pair1.gamma;
  EXPECT_LE(reward1, -80.0 * gamma / (1.0 - gamma));
  EXPECT_EQ(terminal2, 0.0f);
  EXPECT_GT(reward2, -1000.0);  // no penalty: the step's own reward
}

// With evaluate_every, the threshold judges the policy alone, every N-th
// episode, and the check's steps are counted apart from training's.
TEST(TrainerTest, EvaluateEveryJudgesTheThresholdOnTheDeterministicPolicy) {
  TrainingConfig config = SmallConfig();
  const sim::ArmModel loose = LooseModel();
  config.stage1.threshold = 1.0;  // any complete episode is under 1 m
  config.stage1.evaluate_every = 2;
  InProcessEnvironment env(loose, sim::TwinConfig{});
  Trainer trainer(config, loose, env);
  const EpisodeReport first = trainer.TrainEpisode();
  EXPECT_EQ(first.evaluation_rmse, -1.0);
  EXPECT_EQ(first.evaluation_steps, 0);
  EXPECT_EQ(trainer.stage(), 1);  // under the threshold, but not judged
  const EpisodeReport second = trainer.TrainEpisode();
  EXPECT_GE(second.evaluation_rmse, 0.0);
  EXPECT_EQ(second.evaluation_steps, 199);
  EXPECT_EQ(second.total_steps, 2 * 199);  // training steps only
  EXPECT_EQ(trainer.stage(), 2);
  EXPECT_EQ(trainer.stage_endings()[0], StageEnding::kThreshold);
  // Deterministic: the same run again gives the same check.
  InProcessEnvironment env2(loose, sim::TwinConfig{});
  Trainer again(config, loose, env2);
  again.TrainEpisode();
  EXPECT_EQ(again.TrainEpisode().evaluation_rmse, second.evaluation_rmse);
}

TEST(TrainerTest, ChecksJudgeTheirWorstPath) {
  const sim::ArmModel loose = LooseModel();
  auto check_of = [&](std::vector<std::string> extra) {
    TrainingConfig config = SmallConfig();
    config.stage1.threshold = 1.0;
    config.stage1.evaluate_every = 1;
    config.stage1.check_trajectories = std::move(extra);
    InProcessEnvironment env(loose, sim::TwinConfig{});
    Trainer trainer(config, loose, env);
    return trainer.TrainEpisode();
  };
  const EpisodeReport alone = check_of({});
  const EpisodeReport curve = check_of({"curve2d"});
  const EpisodeReport both = check_of({"curve2d", "random:3..4"});
  // The same training episode; the check adds each path's steps (199 each,
  // the stage's points) and keeps the largest RMSE.
  EXPECT_EQ(curve.total_steps, alone.total_steps);
  EXPECT_EQ(alone.evaluation_steps, 199);
  EXPECT_EQ(curve.evaluation_steps, 2 * 199);
  EXPECT_EQ(both.evaluation_steps, 4 * 199);
  EXPECT_GE(curve.evaluation_rmse, alone.evaluation_rmse);
  EXPECT_GE(both.evaluation_rmse, curve.evaluation_rmse);
  EXPECT_GT(both.evaluation_rmse, alone.evaluation_rmse);
  // Bad names fail when the trainer is made; too many paths at validation.
  TrainingConfig config = SmallConfig();
  config.stage2.check_trajectories = {"spiral9"};
  InProcessEnvironment env(loose, sim::TwinConfig{});
  EXPECT_TRUE(testing::Contains(testing::InvalidArgumentMessage([&] { Trainer bad(config, loose, env); }), "spiral9"));
  config.stage2.check_trajectories = {"random:0..100"};
  EXPECT_TRUE(testing::Contains(testing::InvalidArgumentMessage([&] { Validate(config); }),
                                "stage2.check_trajectories"));
}

TEST(TrainerTest, MinEpisodesHoldTheThresholdOff) {
  TrainingConfig config = SmallConfig();
  const sim::ArmModel loose = LooseModel();
  config.stage1.threshold = 1.0;  // every complete episode is under 1 m
  config.stage1.min_episodes = 3;
  InProcessEnvironment env(loose, sim::TwinConfig{});
  Trainer trainer(config, loose, env);
  trainer.TrainEpisode();
  trainer.TrainEpisode();
  EXPECT_EQ(trainer.stage(), 1);  // under the threshold twice, too early
  trainer.TrainEpisode();
  EXPECT_EQ(trainer.stage(), 2);
  EXPECT_EQ(trainer.stage_endings()[0], StageEnding::kThreshold);
}

TEST(TrainerTest, TrainingEpisodesDrawTheirPathFromTheMix) {
  TrainingConfig config = SmallConfig();
  const sim::ArmModel loose = LooseModel();
  config.stage1.max_episodes = 30;
  config.stage1.threshold = 1e-9;
  config.stage1.points = 300;
  config.stage1.trajectory_mix = {"circle2d", "curve2d"};
  InProcessEnvironment env(loose, sim::TwinConfig{});
  Trainer trainer(config, loose, env);
  std::set<std::string> seen;
  for (int i = 0; i < 12; ++i) seen.insert(trainer.TrainingTrajectory(1).name());
  EXPECT_EQ(seen, (std::set<std::string>{"circle2d", "curve2d"}));
  EXPECT_EQ(trainer.StageTrajectory(1).name(), "circle2d");  // the checks' path
  EXPECT_EQ(trainer.TrainingTrajectory(2).name(), "helix3d");  // no mix: the stage's path
  // An unknown name fails when the trainer is made, naming it.
  config.stage2.trajectory_mix = {"helix3d", "spiral9"};
  EXPECT_TRUE(testing::Contains(testing::InvalidArgumentMessage([&] { Trainer bad(config, loose, env); }),
                                "spiral9"));
}

TEST(TrainerTest, StagesEndOnThresholdOrLimitAndSayWhich) {
  TrainingConfig config = SmallConfig();
  config.stage1.max_episodes = 2;
  config.stage1.threshold = 1e-9;  // unreachable: ends on its limit
  InProcessEnvironment env(sim::ArmModel{}, sim::TwinConfig{});
  Trainer trainer(config, sim::ArmModel{}, env);
  while (!trainer.finished()) trainer.TrainEpisode();
  EXPECT_EQ(trainer.episodes(), 4);
  ASSERT_EQ(trainer.stage_endings().size(), 2u);
  EXPECT_EQ(trainer.stage_endings()[0], StageEnding::kEpisodeLimit);
  config.mode = TrainerMode::kJoint;
  Trainer joint(config, sim::ArmModel{}, env);
  EXPECT_EQ(joint.stage(), 2);
  const EpisodeReport r = joint.TrainEpisode();
  EXPECT_EQ(r.stage, 2);
}

TEST(TrainerTest, SameSeedSameTrainingBitForBit) {
  auto run = [] {
    TrainingConfig config = SmallConfig();
    config.stage1.max_episodes = 2;
    InProcessEnvironment env(sim::ArmModel{}, sim::TwinConfig{});
    Trainer trainer(config, sim::ArmModel{}, env);
    std::vector<double> rmse;
    for (int i = 0; i < 3; ++i) rmse.push_back(trainer.TrainEpisode().position_rmse);
    return std::make_pair(rmse, trainer.pair1().actor().params());
  };
  const auto a = run(), b = run();
  EXPECT_EQ(a.first, b.first);
  EXPECT_EQ(a.second, b.second);
}

TEST(TrainerTest, AnchoredPairsCommandNothingWithoutAnError) {
  TrainingConfig config = SmallConfig();
  config.pair1.anchor = config.pair2.anchor = true;
  EXPECT_TRUE(ParseTrainingConfig("pair1: {anchor: true}\n").pair1.anchor);
  InProcessEnvironment env(sim::ArmModel{}, sim::TwinConfig{});
  Trainer trainer(config, sim::ArmModel{}, env);
  trainer.TrainEpisode();
  Rng rng(1);
  // s1 = [e, ė, ∫e (6 rows), the reference's 7 features]: on the reference
  // pair 1 commands exactly nothing, whatever the pose; off it, something.
  Vector s1 = Vector::Zero(13);
  s1.tail(7) << 0.3f, 0.95f, -0.2f, 0.98f, 0.5f, -0.4f, 0.1f;
  EXPECT_EQ(trainer.pair1().Act(s1, false, rng), Vector::Zero(2));
  s1(1) = 0.5f;
  EXPECT_NE(trainer.pair1().Act(s1, false, rng), Vector::Zero(2));
  // s2 = [e1, ė1, ∫e1, the same 7 reference features].
  Vector s2 = Vector::Zero(10);
  s2.tail(7) = s1.tail(7);
  EXPECT_EQ(trainer.pair2().Act(s2, false, rng), Vector::Zero(1));
}

// The momentum reaches the twin: two trainers of one seed, one with the
// yaw's increment carried on by 0.8, act alike on the first command (no
// change before it) and differ on the second by 0.8 times the first
// change, the actor's outputs being the same on the same first state.
TEST(TrainerTest, TheMomentumAddsTheLastChangeToTheNextCommand) {
  TrainingConfig plain = SmallConfig();
  plain.action.increment = sim::Vector3(0.2, 0.0, 0.0);
  plain.task.observation.load = true;
  plain.task.observation.load_pair2 = true;
  plain.task.observation.load_trend = true;
  plain.task.observation.load_trend_pair1 = false;
  TrainingConfig carried = plain;
  carried.action.increment_momentum = sim::Vector3(0.8, 0.0, 0.0);
  sim::TrajectoryOptions options;
  options.points = 400;
  const sim::Trajectory traj = sim::MakeTrajectory(sim::ArmModel{}, "helix3d", options);
  std::vector<sim::Vector3> torques[2];
  int k = 0;
  for (const TrainingConfig* config : {&plain, &carried}) {
    InProcessEnvironment env(sim::ArmModel{}, sim::TwinConfig{});
    Trainer trainer(*config, sim::ArmModel{}, env);
    trainer.Evaluate(traj, [&](const TraceRow& row) { torques[k].push_back(row.torque); });
    ++k;
  }
  ASSERT_GE(torques[0].size(), 3u);
  ASSERT_GE(torques[1].size(), 3u);
  EXPECT_EQ(torques[0][0], torques[1][0]);
  // The yaw starts at zero torque (the held start has no gravity about z).
  const double first_change = torques[0][0](0);
  ASSERT_NE(first_change, 0.0);
  EXPECT_NEAR(torques[1][1](0) - torques[0][1](0), 0.8 * first_change, 1e-12);
  EXPECT_EQ(torques[1][1](1), torques[0][1](1));  // joints 2-3: the paper's actor, no momentum
}

TEST(TrainerTest, EvaluationIsDeterministicAndTraced) {
  TrainingConfig config = SmallConfig();
  InProcessEnvironment env(sim::ArmModel{}, sim::TwinConfig{});
  Trainer trainer(config, sim::ArmModel{}, env);
  trainer.TrainEpisode();
  sim::TrajectoryOptions options;
  options.points = 100;
  const sim::Trajectory traj = sim::MakeTrajectory(sim::ArmModel{}, "circle3d", options);
  int rows = 0;
  const EpisodeReport a = trainer.Evaluate(traj, [&](const TraceRow& row) {
    ++rows;
    EXPECT_EQ(row.step, rows);
  });
  const EpisodeReport b = trainer.Evaluate(traj);
  EXPECT_EQ(rows, a.steps);
  EXPECT_GT(rows, 0);
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_EQ(a.position_rmse, b.position_rmse);
  EXPECT_EQ(a.stage, 0);
}

// The learning signal on the real task: configs/tuned.yaml's stage 1 (seed
// 1, the in-process ODE twin) takes the untrained arm, which falls within
// 20 steps, to the 10 mm threshold on circle2d. Seeds 1–3 took 314–381
// episodes (README, "Training cost"); the budget here is 600.
TEST(TrainerTest, TunedConfigLearnsStageOneOnTheTwin) {
  TrainingConfig config = LoadTrainingConfig(std::string(ARMTWIN_SOURCE_DIR) + "/configs/tuned.yaml");
  config.stage1.max_episodes = 600;
  InProcessEnvironment env(sim::ArmModel{}, sim::TwinConfig{});
  Trainer trainer(config, sim::ArmModel{}, env);
  const EpisodeReport first = trainer.TrainEpisode();
  EXPECT_TRUE(first.terminated);
  EXPECT_GT(first.position_rmse, 0.02);
  EpisodeReport last = first;
  while (trainer.stage() == 1) last = trainer.TrainEpisode();
  ASSERT_EQ(trainer.stage_endings()[0], StageEnding::kThreshold) << "after " << last.stage_episode << " episodes";
  EXPECT_FALSE(last.terminated);
  EXPECT_LT(last.position_rmse, 0.01);
  EXPECT_EQ(last.steps, 999);  // the whole circle
}

TEST(TrainerTest, AnUndisturbedEpisodeFeelsNoneOfTheScenario) {
  const sim::ArmModel model;
  sim::NamedDisturbance push;
  push.id = "push";
  push.profile.values(1) = 0.05;  // joint 2, the whole episode
  InProcessEnvironment calm(model, sim::TwinConfig{});
  InProcessEnvironment pushed(model, sim::TwinConfig{}, {push});
  EpisodeStart start;
  start.q0 = sim::Vector3(0.0, 0.3, -0.6);
  auto run = [&](Environment& env, bool undisturbed) {
    start.undisturbed = undisturbed;
    env.Reset(start);
    sim::TwinState s;
    for (int k = 0; k < 20; ++k) s = env.Step(sim::Vector3(0.0, 0.3, 0.06));
    return s;
  };
  const sim::TwinState reference = run(calm, false);
  EXPECT_TRUE(testing::CompareMatrices(run(pushed, true).q, reference.q, 0.0));
  // The scenario is still there for the next episode.
  EXPECT_GT((run(pushed, false).q - reference.q).norm(), 1e-3);
  // The trainer's checks ask for it with stage N's evaluate_undisturbed
  // (agent_service_test checks it over DDS).
  EXPECT_TRUE(ParseTrainingConfig("stage2: {evaluate_undisturbed: true}\n").stage2.evaluate_undisturbed);
}

TEST(TrainerTest, IncrementalActionsNeedTheLoadBlockAndNotTheYaw) {
  TrainingConfig c;
  c.action.scale = sim::Vector3(0.02, 1.5, 1.2);
  c.action.increment = sim::Vector3(0.0, 0.3, 0.2);
  c.task.observation.load = true;
  Validate(c);
  // Bad combinations name the key.
  TrainingConfig blind = c;
  blind.task.observation.load = false;
  EXPECT_TRUE(testing::Contains(testing::InvalidArgumentMessage([&] { Validate(blind); }), "task.observation.load"));
  TrainingConfig hidden = blind;
  hidden.action.increment.setZero();
  hidden.task.observation.actor_torque = false;
  EXPECT_TRUE(testing::Contains(testing::InvalidArgumentMessage([&] { Validate(hidden); }),
                                "task.observation.actor_torque"));
  TrainingConfig yaw = c;
  yaw.action.increment(0) = 0.01;
  EXPECT_TRUE(testing::Contains(testing::InvalidArgumentMessage([&] { Validate(yaw); }), "task.action_increment[0]"));
  // The yaw in increments needs its own load features.
  yaw.task.observation.load_pair2 = true;
  Validate(yaw);
  TrainingConfig yaw_blind = yaw;
  yaw_blind.task.observation.load = false;
  yaw_blind.action.increment = sim::Vector3::Zero();
  EXPECT_TRUE(testing::Contains(testing::InvalidArgumentMessage([&] { Validate(yaw_blind); }),
                                "task.observation.load_pair2"));
  EXPECT_TRUE(testing::Contains(
      testing::InvalidArgumentMessage([] { ParseTrainingConfig("task: {action_increment: [0, -0.1, 0]}\n"); }),
      "task.action_increment"));
}

TEST(TrainerTest, ALateIncrementNeedsTheIncrementAndTheLatenessItFollows) {
  TrainingConfig c;
  c.action.scale = sim::Vector3(0.02, 1.5, 1.2);
  c.action.increment = sim::Vector3(0.0, 0.3, 0.2);
  c.action.increment_late = sim::Vector3(0.0, 0.0, 0.1);
  c.task.observation.load = true;
  c.task.observation.command_lateness = true;
  Validate(c);
  TrainingConfig blind = c;
  blind.task.observation.command_lateness = false;
  EXPECT_TRUE(testing::Contains(testing::InvalidArgumentMessage([&] { Validate(blind); }),
                                "task.observation.command_lateness"));
  TrainingConfig absolute = c;
  absolute.action.increment_late(0) = 0.01;
  EXPECT_TRUE(testing::Contains(testing::InvalidArgumentMessage([&] { Validate(absolute); }),
                                "task.action_increment_late[0]"));
  EXPECT_TRUE(testing::Contains(
      testing::InvalidArgumentMessage([] { ParseTrainingConfig("task: {action_increment_late: [0, -0.1, 0]}\n"); }),
      "task.action_increment_late"));
}

TEST(TrainerTest, MomentumNeedsTheIncrementItCarriesOn) {
  TrainingConfig c;
  c.action.scale = sim::Vector3(1.0, 1.5, 1.2);
  c.action.increment = sim::Vector3(0.5, 1.2, 0.0);
  c.action.increment_momentum = sim::Vector3(0.8, 0.0, 0.0);
  c.task.observation.load = true;
  c.task.observation.load_pair2 = true;
  Validate(c);
  TrainingConfig absolute = c;
  absolute.action.increment_momentum(2) = 0.5;
  EXPECT_TRUE(testing::Contains(testing::InvalidArgumentMessage([&] { Validate(absolute); }),
                                "task.action_increment_momentum[2]"));
  for (const char* bad : {"[0, 0, 1]", "[-0.1, 0, 0]"}) {
    EXPECT_TRUE(testing::Contains(testing::InvalidArgumentMessage([&] {
                                    ParseTrainingConfig(std::string("task: {action_increment_momentum: ") + bad + "}\n");
                                  }),
                                  "task.action_increment_momentum"))
        << bad;
  }
}

TEST(TrainingConfigTest, WithSeedChangesTheSeedAndNothingElse) {
  const std::string text = "# a comment\nseed: 5\npair1: &p {actor_lr: 3.0e-5, gamma: 0.9}\npair2: *p\n";
  const TrainingConfig before = ParseTrainingConfig(text);
  const TrainingConfig after = ParseTrainingConfig(WithSeed(text, 12));
  EXPECT_EQ(before.seed, 5u);
  EXPECT_EQ(after.seed, 12u);
  EXPECT_EQ(after.pair1.actor_lr, 3.0e-5);
  EXPECT_EQ(after.pair2.gamma, 0.9);
  EXPECT_EQ(ParseTrainingConfig(WithSeed("mode: joint\n", 3)).seed, 3u);
}

TEST(TrainingConfigTest, WithValueSetsADottedKey) {
  const std::string text = "seed: 5\nstage1: {trajectory: circle2d, max_episodes: 2000}\n";
  std::string changed = WithValue(text, "stage1.max_episodes=40");
  changed = WithValue(changed, "stage2.max_episodes=3");
  changed = WithValue(changed, "task.action_scale=[0.02, 1.5, 1.5]");
  const TrainingConfig c = ParseTrainingConfig(changed);
  EXPECT_EQ(c.stage1.max_episodes, 40);
  EXPECT_EQ(c.stage1.trajectory, "circle2d");
  EXPECT_EQ(c.stage2.max_episodes, 3);
  EXPECT_EQ(c.action.scale(1), 1.5);
  EXPECT_EQ(c.seed, 5u);
  for (const std::string bad : {"stage1.max_episodes", "=4", "stage1..x=3", "seed.x=1", "a=[1,"}) {
    EXPECT_THROW(WithValue(text, bad), std::invalid_argument) << bad;
  }
  // An unknown key passes here and is named by the parser.
  try {
    ParseTrainingConfig(WithValue(text, "stage1.max_episode=4"));
    ADD_FAILURE() << "accepted stage1.max_episode";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("stage1.max_episode"), std::string::npos) << e.what();
  }
}

TEST(TrainingConfigTest, ParsesAndRejectsWithTheKeyNamed) {
  const TrainingConfig c = ParseTrainingConfig(R"(
seed: 5
mode: joint
task:
  action_scale: [0.5, 1.0, 0.5]
  observation: {error_scale: 0.01, desired: true}
  reward: {f: 2000}
pair1: {hidden: [32, 32], gamma: 0.95, td3: true, n_step: 3}
stage2: {trajectory: cycles:7, threshold: 0.002, max_episodes: 9, points: 500}
arm: {mass_scale: [1, 1, 1]}
)");
  EXPECT_EQ(c.seed, 5u);
  EXPECT_EQ(c.mode, TrainerMode::kJoint);
  EXPECT_EQ(c.pair1.hidden, (std::vector<int>{32, 32}));
  EXPECT_TRUE(c.pair1.td3);
  EXPECT_EQ(c.pair1.n_step, 3);
  EXPECT_EQ(c.pair2.gamma, 0.6);
  EXPECT_EQ(c.task.reward.f, 2000.0);
  EXPECT_TRUE(c.task.observation.desired);
  EXPECT_EQ(c.stage2.trajectory, "cycles:7");
  EXPECT_EQ(c.stage2.points, 500);
  auto expect_key = [](const std::string& yaml, const std::string& key) {
    try {
      ParseTrainingConfig(yaml);
      FAIL() << yaml;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  expect_key("pair1: {gamma: 1.0}\n", "pair1.gamma");
  expect_key("pair2: {actor_lr: -1}\n", "pair2.actor_lr");
  expect_key("pair1: {hidden: [64, 0]}\n", "pair1.hidden");
  expect_key("pair1: {hiden: [64]}\n", "pair1.hiden");
  expect_key("task: {reward: {a: -1}}\n", "task.reward.a");
  expect_key("task: {observation: {desired: maybe}}\n", "task.observation.desired");
  expect_key("task: {action_scale: [1, 0, 1]}\n", "task.action_scale[1]");
  expect_key("task: {action_linear_fraction: [1, 1, 0]}\n", "task.action_linear_fraction[2]");
  expect_key("task: {action_linear_fraction: [1.5, 1, 1]}\n", "task.action_linear_fraction[0]");
  expect_key("stage1: {threshold: 0}\n", "stage1.threshold");
  expect_key("mode: parallel\n", "mode");
  expect_key("seeds: 3\n", "config.seeds");
}

TEST(TrainingConfigTest, SeedsAreUnsigned64AndChoicesAreWords) {
  EXPECT_EQ(ParseTrainingConfig("seed: 18446744073709551615\n").seed, 18446744073709551615u);
  for (const std::string bad : {"seed: -1\n", "seed: 1.5\n", "seed: x\n"}) {
    EXPECT_TRUE(testing::Contains(testing::InvalidArgumentMessage([&] { ParseTrainingConfig(bad); }), "config.seed"))
        << bad;
  }
  const TrainingConfig c = ParseTrainingConfig("pair2: {noise: gaussian}\ntask: {observation: {transform: symlog}}\n");
  EXPECT_EQ(c.pair2.noise, NoiseKind::kGaussian);
  EXPECT_EQ(c.task.observation.transform, ObservationTransform::kSymlog);
  EXPECT_TRUE(testing::Contains(testing::InvalidArgumentMessage([] { ParseTrainingConfig("pair1: {noise: pink}\n"); }),
                                "pair1.noise: must be ou or gaussian, got 'pink'"));
  for (StageEnding e : {StageEnding::kThreshold, StageEnding::kEpisodeLimit, StageEnding::kSkippedJointMode}) {
    EXPECT_EQ(util::ValueOf<StageEnding>(util::NameOf(e)), e);
  }
  EXPECT_STREQ(util::NameOf(StageEnding::kEpisodeLimit), "episode limit");
}

}  // namespace
}  // namespace armtwin::agent

namespace armtwin::agent {
namespace {

// stage1.both_pairs: pair 2 acts and learns from the first stage on (an
// idle yaw spins under a load about the base axis); without it stage 1
// leaves pair 2 untouched. Each stage's command_delays reach every
// episode's reset, a list drawn from per episode.
TEST(TrainerTest, BothPairsLearnInStageOneWhenAskedAndDelaysReachTheResets) {
  TrainingConfig c = SmallConfig();
  c.stage1.max_episodes = 3;
  c.stage1.threshold = 1e-9;
  InProcessEnvironment env(LooseModel(), sim::TwinConfig{});
  Trainer idle(c, LooseModel(), env);
  for (int i = 0; i < 3; ++i) idle.TrainEpisode();
  EXPECT_EQ(idle.pair2().updates(), 0);
  c.stage1.both_pairs = true;
  InProcessEnvironment env2(LooseModel(), sim::TwinConfig{});
  Trainer both(c, LooseModel(), env2);
  for (int i = 0; i < 3; ++i) both.TrainEpisode();
  EXPECT_GT(both.pair2().updates(), 0);
  EXPECT_EQ(both.stage(), 2);

  // A stage's delays: one for all, or drawn from several.
  StageConfig one = c.stage2;
  one.command_delays = {0.01};
  EXPECT_EQ(*both.TrainingDelay(one), 0.01);
  StageConfig none = c.stage2;
  EXPECT_FALSE(both.TrainingDelay(none));
  StageConfig several = c.stage2;
  several.command_delays = {0.0, 0.005, 0.01};
  std::set<double> drawn;
  for (int i = 0; i < 60; ++i) drawn.insert(*both.TrainingDelay(several));
  EXPECT_EQ(drawn, (std::set<double>{0.0, 0.005, 0.01}));
  // A ramp: the draw reaches the largest delay only after its episodes.
  StageConfig ramp = several;
  ramp.command_delay_ramp = 2 * both.stage_episodes() + 4;
  const auto draws = [&] {
    std::set<double> got;
    for (int i = 0; i < 60; ++i) got.insert(*both.TrainingDelay(ramp));
    return got;
  };
  const double reach = 0.01 * both.stage_episodes() / ramp.command_delay_ramp;
  std::set<double> expected;
  for (double d : several.command_delays) {
    if (d <= std::max(reach, 0.0)) expected.insert(d);
  }
  EXPECT_EQ(draws(), expected);
  EXPECT_LT(expected.size(), 3u);
  ramp.command_delay_ramp = both.stage_episodes();  // over: the whole list
  EXPECT_EQ(draws(), (std::set<double>{0.0, 0.005, 0.01}));
  c.stage2.command_delays = {-0.01};
  EXPECT_TRUE(testing::Contains(testing::InvalidArgumentMessage([&] { Validate(c); }), "stage2.command_delays"));
}

// SmallConfig with a stage 1 of `episodes` short episodes that draw their
// delays from `delays`, checked every `check_every`, never at its threshold.
TrainingConfig DelayedStageOne(int episodes, int check_every, std::vector<double> delays) {
  TrainingConfig c = SmallConfig();
  c.stage1.max_episodes = episodes;
  c.stage1.threshold = 1e-9;
  c.stage1.points = 20;
  c.stage1.evaluate_every = check_every;
  c.stage1.command_delays = std::move(delays);
  return c;
}

// stageN.late_calm_fraction: a training episode that draws a delay runs
// without the scenario's loads (1: every such episode; a share of them
// below 1); an episode on time keeps them, and so do the checks, which
// follow evaluate_undisturbed alone.
TEST(TrainerTest, LateEpisodesRunCalmInTheShareAskedFor) {
  TrainingConfig c = DelayedStageOne(40, 10, {0.0, 0.005, 0.01});
  const auto late_and_calm = [&](double fraction) {
    c.stage1.late_calm_fraction = fraction;
    testing::RecordingEnvironment env(LooseModel());
    Trainer trainer(c, LooseModel(), env);
    for (int i = 0; i < 40; ++i) trainer.TrainEpisode();
    int late = 0, calm = 0, calm_on_time = 0, checks_calm = 0;
    for (const EpisodeStart& s : env.starts) {
      const bool check = s.episode >= sim::kEvaluationEpisodeBase;
      if (check) {
        checks_calm += s.undisturbed;
        continue;
      }
      late += s.command_delay.value_or(0.0) > 0.0;
      calm += s.undisturbed;
      calm_on_time += s.undisturbed && s.command_delay.value_or(0.0) == 0.0;
    }
    EXPECT_EQ(calm_on_time, 0);
    EXPECT_EQ(checks_calm, 0);
    EXPECT_GT(late, 10);
    return std::pair<int, int>{late, calm};
  };
  const auto [late0, calm0] = late_and_calm(0.0);
  EXPECT_EQ(calm0, 0);
  const auto [late1, calm1] = late_and_calm(1.0);
  EXPECT_EQ(calm1, late1);
  const auto [late_half, calm_half] = late_and_calm(0.5);
  EXPECT_GT(calm_half, 0);
  EXPECT_LT(calm_half, late_half);
  EXPECT_TRUE(testing::Contains(
      testing::InvalidArgumentMessage([] { ParseTrainingConfig("stage1: {late_calm_fraction: 1.5}\n"); }),
      "stage1.late_calm_fraction"));
}

// stageN.envelope_fraction: that share of the training episodes holds a
// fresh draw from the run's envelope for its own episode only (released
// before the next reset), and feels it; calm episodes and checks hold none.
TEST(TrainerTest, EnvelopeEpisodesHoldAFreshDrawOfTheirOwn) {
  TrainingConfig c = DelayedStageOne(40, 10, {0.0, 0.01});
  c.stage1.late_calm_fraction = 1.0;
  // Sines only (from step 0), so that every draw acts from the first step.
  c.envelope.shapes = {LoadShape::kSine};
  c.envelope.min_fraction = 0.5;
  const auto run = [&](double fraction) {
    c.stage1.envelope_fraction = fraction;
    auto env = std::make_unique<testing::RecordingEnvironment>(LooseModel());
    Trainer trainer(c, LooseModel(), *env);
    std::vector<EpisodeReport> reports;
    for (int i = 0; i < 40; ++i) reports.push_back(trainer.TrainEpisode());
    EXPECT_EQ(env->held_disturbances(), 0u);  // the last draw released too
    return std::pair{std::move(env), std::move(reports)};
  };
  {
    const auto [env, reports] = run(0.0);
    for (const auto& held : env->held_at_reset) EXPECT_TRUE(held.empty());
    for (const EpisodeReport& r : reports) EXPECT_EQ(r.loads, "");
  }
  const auto [env, reports] = run(0.5);
  int drawn = 0, training = 0;
  std::set<std::string> described;
  for (std::size_t i = 0, t = 0; i < env->starts.size(); ++i) {
    const EpisodeStart& s = env->starts[i];
    const std::vector<std::string>& held = env->held_at_reset[i];
    if (s.episode >= sim::kEvaluationEpisodeBase || s.undisturbed) {
      EXPECT_TRUE(held.empty()) << "episode " << s.episode;
      if (s.episode < sim::kEvaluationEpisodeBase) ++t;
      continue;
    }
    ++training;
    const EpisodeReport& r = reports[t++];
    EXPECT_EQ(r.loads.empty(), held.empty()) << "episode " << s.episode;
    if (held.empty()) {
      EXPECT_EQ(env->largest_disturbance[i], 0.0);
      continue;
    }
    ++drawn;
    described.insert(r.loads);
    EXPECT_EQ(held.front(), "training_load1");
    EXPECT_GT(env->largest_disturbance[i], 0.0) << r.loads;
  }
  EXPECT_GT(drawn, 3);
  EXPECT_LT(drawn, training);
  EXPECT_EQ(described.size(), static_cast<std::size_t>(drawn));  // a fresh draw each
  EXPECT_TRUE(testing::Contains(
      testing::InvalidArgumentMessage([] { ParseTrainingConfig("stage1: {envelope_fraction: -0.1}\n"); }),
      "stage1.envelope_fraction"));
  EXPECT_TRUE(testing::Contains(
      testing::InvalidArgumentMessage([] { ParseTrainingConfig("envelope: {tip_force: -1}\n"); }),
      "envelope.tip_force"));
}

// stageN.late_envelope_fraction: a calm late episode holds a draw from the
// late envelope and is calm but for it (undisturbed_except names its ids):
// it feels the draw and not the scenario's load; on-time episodes keep the
// scenario and draw nothing (envelope_fraction 0).
TEST(TrainerTest, CalmLateEpisodesCanHoldALoadOfTheirOwn) {
  TrainingConfig c = DelayedStageOne(30, 10, {0.0, 0.01});
  c.stage1.late_calm_fraction = 1.0;
  c.stage1.late_envelope_fraction = 1.0;
  c.late_envelope.shapes = {LoadShape::kSine};
  c.late_envelope.channels = {LoadChannel::kJointTorque};
  c.late_envelope.joint_torque = 0.01;  // below the scenario's 0.3 N*m at joint 2
  c.late_envelope.pair_fraction = 0.0;
  testing::RecordingEnvironment env(LooseModel());
  sim::DisturbanceProfile push;
  push.target = sim::DisturbanceTarget::kJointTorque;
  push.values(1) = 0.3;
  env.HoldDisturbances({{"scenario", push}});
  Trainer trainer(c, LooseModel(), env);
  for (int i = 0; i < 30; ++i) trainer.TrainEpisode();
  int late = 0, on_time = 0;
  for (std::size_t i = 0; i < env.starts.size(); ++i) {
    const EpisodeStart& s = env.starts[i];
    if (s.episode >= sim::kEvaluationEpisodeBase) continue;
    if (s.undisturbed) {
      ++late;
      EXPECT_EQ(s.undisturbed_except, (std::vector<std::string>{"training_load1"}));
      EXPECT_GT(env.largest_disturbance[i], 0.0);
      EXPECT_LE(env.largest_disturbance[i], 0.01 + 1e-12);  // the draw's, not the scenario's
    } else {
      ++on_time;
      EXPECT_TRUE(s.undisturbed_except.empty());
      EXPECT_EQ(env.held_at_reset[i], (std::vector<std::string>{"scenario"}));
      EXPECT_DOUBLE_EQ(env.largest_disturbance[i], 0.3);
    }
  }
  EXPECT_GT(late, 3);
  EXPECT_GT(on_time, 3);
  EXPECT_EQ(env.held_disturbances(), 1u);  // the scenario's, the draws released
}

// stageN.check_command_delays: every check runs its paths at each delay,
// each run its own episode id; without it, at the largest training delay.
TEST(TrainerTest, ChecksRunAtEveryCheckDelay) {
  TrainingConfig c = DelayedStageOne(10, 5, {0.0, 0.005});
  const auto check_delays = [&](std::vector<double> delays) {
    c.stage1.check_command_delays = std::move(delays);
    testing::RecordingEnvironment env(LooseModel());
    Trainer trainer(c, LooseModel(), env);
    for (int i = 0; i < 10; ++i) trainer.TrainEpisode();
    std::vector<double> seen;
    std::set<std::uint32_t> ids;
    for (const EpisodeStart& s : env.starts) {
      if (s.episode < sim::kEvaluationEpisodeBase) continue;
      seen.push_back(s.command_delay.value_or(-1.0));
      EXPECT_TRUE(ids.insert(s.episode).second) << s.episode;
    }
    return seen;
  };
  EXPECT_EQ(check_delays({}), (std::vector<double>{0.005, 0.005}));
  EXPECT_EQ(check_delays({0.0, 0.01}), (std::vector<double>{0.0, 0.01, 0.0, 0.01}));
  c.stage1.check_command_delays = {0, 0.01, 0.02, 0.01, 0};
  EXPECT_TRUE(testing::Contains(testing::InvalidArgumentMessage([&] { Validate(c); }), "stage1.check_command_delays"));
  c.stage1.check_command_delays = {-0.01};
  EXPECT_TRUE(testing::Contains(testing::InvalidArgumentMessage([&] { Validate(c); }), "stage1.check_command_delays"));
}

}  // namespace
}  // namespace armtwin::agent
