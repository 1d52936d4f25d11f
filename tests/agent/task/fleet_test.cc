// Vectorised training: several in-process twins in lockstep (Trainer's
// rounds), the updates due per env step, fleet files, and a whole run over
// a fleet with its resume. Over DDS: tests/services/fleet_service_test.cc.

#include <atomic>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "agent/experiments/evaluation.h"
#include "agent/task/fleet.h"
#include "agent/train/trainer.h"
#include "agent/train/training_config.h"
#include "agent/train/training_run.h"
#include "agent/task/recording_environment.h"
#include "test_util.h"
#include "util/file.h"

namespace armtwin::agent {
namespace {

namespace fs = std::filesystem;

// A small run (as trainer_test's): short trajectories, small buffers.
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
  c.stage1 = StageConfig::Of("circle2d", 1e-9, 7, 200);
  c.stage2 = StageConfig::Of("helix3d", 1e-9, 2, 200);
  return c;
}

// Limits out of reach: every episode runs its whole trajectory.
sim::ArmModel LooseModel() {
  sim::ArmModel loose;
  loose.velocity_limit = sim::Vector3::Constant(1e4);
  loose.position_min = sim::Vector3::Constant(-1e4);
  loose.position_max = sim::Vector3::Constant(1e4);
  return loose;
}

std::vector<FleetTwin> Fleet(std::vector<std::unique_ptr<InProcessEnvironment>>* envs, int n,
                             const sim::ArmModel& model) {
  std::vector<FleetTwin> fleet;
  for (int k = 0; k < n; ++k) {
    envs->push_back(std::make_unique<InProcessEnvironment>(model, sim::TwinConfig{}));
    fleet.push_back({envs->back().get(), std::nullopt});
  }
  return fleet;
}

TEST(UpdatesDueTest, CountsTheUpdatesOfTheEnvStepsMade) {
  EXPECT_EQ(UpdatesDue(1.0, 0, 1), 1);
  EXPECT_EQ(UpdatesDue(1.0, 10, 14), 4);  // four twins in lockstep
  EXPECT_EQ(UpdatesDue(2.0, 5, 6), 2);
  EXPECT_EQ(UpdatesDue(0.0, 0, 100), 0);
  // A fraction spreads evenly and never drifts: 0.5 is every other step.
  EXPECT_EQ(UpdatesDue(0.5, 0, 1), 0);
  EXPECT_EQ(UpdatesDue(0.5, 1, 2), 1);
  EXPECT_EQ(UpdatesDue(0.25, 0, 8), 2);
  int sum = 0;
  for (int k = 0; k < 30; ++k) sum += UpdatesDue(0.1, k, k + 1);
  EXPECT_EQ(sum, 3);
}

TEST(VectorisedTrainerTest, ARoundRunsAnEpisodeOnEveryTwinInLockstep) {
  const sim::ArmModel loose = LooseModel();
  std::vector<std::unique_ptr<InProcessEnvironment>> envs;
  Trainer trainer(SmallConfig(), loose, Fleet(&envs, 3, loose));
  EXPECT_EQ(trainer.twins(), 3);
  std::vector<EpisodeReport> all;
  while (trainer.stage() == 1) {
    for (const EpisodeReport& r : trainer.TrainRound()) all.push_back(r);
  }
  // Stage 1's 7 episodes: rounds of 3, 3 and 1 (never past the limit).
  ASSERT_EQ(all.size(), 7u);
  for (std::size_t i = 0; i < all.size(); ++i) {
    EXPECT_EQ(all[i].episode, static_cast<int>(i) + 1);
    EXPECT_EQ(all[i].stage_episode, static_cast<int>(i) + 1);
    EXPECT_EQ(all[i].twin, static_cast<int>(i % 3));
    EXPECT_EQ(all[i].steps, 199);
    EXPECT_EQ(all[i].total_steps, 199 * static_cast<std::int64_t>(i + 1));
  }
  EXPECT_EQ(trainer.times().lockstep_steps, 3 * 199);
  EXPECT_EQ(trainer.times().env_steps, 7 * 199);
  EXPECT_EQ(trainer.total_steps(), 7 * 199);
  // Each twin runs its own episode: different ids, noise and so errors.
  EXPECT_NE(all[0].position_rmse, all[1].position_rmse);
  EXPECT_NE(all[1].position_rmse, all[2].position_rmse);
  EXPECT_THROW(trainer.TrainEpisode(), std::logic_error);
}

TEST(VectorisedTrainerTest, SameSeedSameTrainingAndNotTheOneTwinTraining) {
  const sim::ArmModel model = LooseModel();
  auto run = [&](int twins) {
    std::vector<std::unique_ptr<InProcessEnvironment>> envs;
    Trainer trainer(SmallConfig(), model, Fleet(&envs, twins, model));
    std::vector<double> rmse;
    while (!trainer.finished()) {
      for (const EpisodeReport& r : trainer.TrainRound()) rmse.push_back(r.position_rmse);
    }
    return std::make_pair(rmse, trainer.pair1().actor().params());
  };
  const auto a = run(2), b = run(2), one = run(1);
  EXPECT_EQ(a.first, b.first);
  EXPECT_EQ(a.second, b.second);
  EXPECT_EQ(a.first.size(), one.first.size());
  EXPECT_NE(a.first, one.first);
  EXPECT_NE(a.second, one.second);
}

TEST(VectorisedTrainerTest, UpdatesPerStepCountsEveryTwinsSteps) {
  const sim::ArmModel loose = LooseModel();
  for (const double ratio : {1.0, 0.5}) {
    TrainingConfig config = SmallConfig();
    config.pair1.updates_per_step = ratio;
    config.stage1.max_episodes = 4;
    std::vector<std::unique_ptr<InProcessEnvironment>> envs;
    Trainer trainer(config, loose, Fleet(&envs, 2, loose));
    while (trainer.stage() == 1) trainer.TrainRound();
    // No update before the buffer holds warmup_steps transitions; from
    // then on `ratio` per env step (2 a lockstep step at 1.0).
    const double steps = static_cast<double>(trainer.total_steps());
    const double warm = config.pair1.warmup_steps;
    EXPECT_LE(trainer.pair1().updates(), static_cast<std::int64_t>(ratio * (steps - warm)) + 2) << ratio;
    EXPECT_GE(trainer.pair1().updates(), static_cast<std::int64_t>(ratio * (steps - warm)) - 2) << ratio;
    EXPECT_EQ(trainer.pair2().updates(), 0);  // pair 2 learns in stage 2
  }
}

TEST(VectorisedTrainerTest, AChecksFiguresGoToTheLastEpisodeItFellDueAt) {
  const sim::ArmModel loose = LooseModel();
  TrainingConfig config = SmallConfig();
  config.stage1.max_episodes = 6;
  config.stage1.evaluate_every = 2;
  std::vector<std::unique_ptr<InProcessEnvironment>> envs;
  Trainer trainer(config, loose, Fleet(&envs, 3, loose));
  const std::vector<EpisodeReport> first = trainer.TrainRound();   // episodes 1-3: due at 2
  const std::vector<EpisodeReport> second = trainer.TrainRound();  // episodes 4-6: due at 4 and 6
  const std::vector<double> checks{first[0].evaluation_rmse, first[1].evaluation_rmse, first[2].evaluation_rmse,
                                   second[0].evaluation_rmse, second[1].evaluation_rmse, second[2].evaluation_rmse};
  EXPECT_EQ(checks[0], -1.0);
  EXPECT_GT(checks[1], 0.0);
  EXPECT_EQ(checks[2], -1.0);
  EXPECT_EQ(checks[3], -1.0);
  EXPECT_EQ(checks[4], -1.0);
  EXPECT_GT(checks[5], 0.0);
  EXPECT_EQ(second[2].evaluation_steps, 199);
  ASSERT_EQ(trainer.stage(), 2);
  EXPECT_EQ(trainer.stage_endings()[0], StageEnding::kEpisodeLimit);
}

TEST(VectorisedTrainerTest, EachTwinAsksForItsOwnModelOptions) {
  const sim::ArmModel model;
  testing::RecordingEnvironment plain(model), heavy(model);
  sim::ModelOptions options;
  options.mass_scale = sim::Vector3(1.5, 1.5, 1.5);
  TrainingConfig config = SmallConfig();
  config.stage1.max_episodes = 4;
  config.stage1.evaluate_every = 4;
  Trainer trainer(config, model, {{&plain, std::nullopt}, {&heavy, options}});
  trainer.TrainRound();
  trainer.TrainRound();  // and the check, on the first twin
  ASSERT_EQ(plain.starts.size(), 3u);
  ASSERT_EQ(heavy.starts.size(), 2u);
  EXPECT_EQ(plain.starts[0].episode, 1u);
  EXPECT_EQ(heavy.starts[0].episode, 2u);
  EXPECT_EQ(plain.starts[1].episode, 3u);
  EXPECT_EQ(heavy.starts[1].episode, 4u);
  EXPECT_EQ(plain.starts[2].episode, trainer.EvaluationEpisodeId());
  for (const EpisodeStart& s : plain.starts) EXPECT_FALSE(s.model_options.has_value());
  for (const EpisodeStart& s : heavy.starts) {
    ASSERT_TRUE(s.model_options.has_value());
    EXPECT_EQ(s.model_options->mass_scale, options.mass_scale);
  }
}

class FleetFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = ::testing::TempDir() + "/fleet_test_" + ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::remove_all(dir_);
    fs::create_directories(dir_ + "/scenarios");
    std::ofstream(dir_ + "/scenarios/push.yaml")
        << "disturbances:\n  - {id: push, kind: joint_torque, shape: constant, values: [0, 0.1, 0]}\n";
  }
  std::string Write(const std::string& text) {
    std::ofstream(dir_ + "/fleet.yaml") << text;
    return dir_ + "/fleet.yaml";
  }
  std::string dir_;
};

TEST_F(FleetFileTest, ReadsEachTwinsOwnSettings) {
  const std::vector<FleetMember> fleet = LoadFleet(Write(
      "twins:\n"
      "  - id: arm0\n"
      "  - id: arm1\n    scenario: scenarios/push.yaml\n    mass_scale: [1.2, 1.1, 1.0]\n"
      "  - id: arm2\n    viscous_friction: [0.02, 0.02, 0.02]\n"));
  ASSERT_EQ(fleet.size(), 3u);
  EXPECT_EQ(fleet[0].id, "arm0");
  EXPECT_FALSE(HasOwnSettings({fleet[0]}));
  EXPECT_EQ(fs::path(fleet[1].scenario), fs::weakly_canonical(dir_ + "/scenarios/push.yaml"));
  EXPECT_EQ(*fleet[1].mass_scale, sim::Vector3(1.2, 1.1, 1.0));
  sim::ArmModel model;
  model.viscous_friction = sim::Vector3::Constant(0.01);
  EXPECT_FALSE(fleet[0].ModelOptionsFor(model).has_value());
  // The unset option is the arm's.
  EXPECT_EQ(fleet[1].ModelOptionsFor(model)->viscous_friction, model.viscous_friction);
  EXPECT_EQ(fleet[2].ModelOptionsFor(model)->mass_scale, model.mass_scale);
  EXPECT_EQ(fleet[2].ModelOptionsFor(model)->viscous_friction, sim::Vector3::Constant(0.02));

  // A run keeps it, the scenario copied beside it, and reads it back.
  const std::string run = dir_ + "/run";
  fs::create_directories(run);
  const std::vector<FleetMember> kept = KeepFleet(run, fleet);
  EXPECT_EQ(util::ReadTextFile(run + "/fleet/twin-1.yaml"), util::ReadTextFile(dir_ + "/scenarios/push.yaml"));
  const std::vector<FleetMember> again = LoadFleet(run + "/fleet.yaml");
  ASSERT_EQ(again.size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(again[k].id, fleet[k].id);
    EXPECT_EQ(again[k].scenario, kept[k].scenario);
    EXPECT_EQ(again[k].mass_scale, fleet[k].mass_scale);
    EXPECT_EQ(again[k].viscous_friction, fleet[k].viscous_friction);
  }
  EXPECT_EQ(fs::path(again[1].scenario), fs::weakly_canonical(run + "/fleet/twin-1.yaml"));
}

TEST_F(FleetFileTest, RejectsWhatIsWrongByEntryAndKey) {
  const auto error = [&](const std::string& text) {
    const std::string path = Write(text);
    return testing::InvalidArgumentMessage([&] { LoadFleet(path); });
  };
  EXPECT_TRUE(testing::Contains(error("twins: []\n"), "non-empty list"));
  EXPECT_TRUE(testing::Contains(error("twin: [{id: a}]\n"), "twin"));
  EXPECT_TRUE(testing::Contains(error("twins:\n  - {id: a, mass: [1, 1, 1]}\n"), "mass"));
  EXPECT_TRUE(testing::Contains(error("twins:\n  - {id: a}\n  - {id: b, mass_scale: [1, 0, 1]}\n"), "twins[1]"));
  EXPECT_TRUE(testing::Contains(error("twins:\n  - {id: a, mass_scale: [1, -1, 1]}\n"), "mass_scale[1]: must be in [0.1, 10], got -1"));
  EXPECT_TRUE(testing::Contains(error("twins:\n  - {id: a, viscous_friction: [0, -1, 0]}\n"), "viscous_friction"));
  EXPECT_TRUE(testing::Contains(error("twins:\n  - {id: a}\n  - {id: a}\n"), "'a' is used twice"));
  EXPECT_TRUE(testing::Contains(error("twins:\n  - {id: 'a b'}\n"), "id"));
  EXPECT_TRUE(testing::Contains(error("twins:\n  - {id: a, scenario: nowhere.yaml}\n"), "nowhere.yaml"));
  EXPECT_TRUE(testing::Contains(
      testing::InvalidArgumentMessage([&] { LoadFleet(dir_ + "/absent.yaml"); }), "absent.yaml"));
}

// A whole run on two in-process twins: metrics name the twin of each
// episode, the run keeps its fleet, and a run stopped after its first round
// and resumed ends where an uninterrupted one does, bit for bit.
TEST_F(FleetFileTest, ARunOverAFleetResumesBitForBit) {
  const std::string config = dir_ + "/config.yaml";
  std::ofstream(config) << "seed: 3\ncheckpoint_every: 2\n"
                           "arm: {velocity_limit: [1000, 1000, 1000], position_min: [-100, -100, -100], "
                           "position_max: [100, 100, 100]}\n"
                           "task: {action_scale: [0.2, 0.6, 0.12]}\n"
                           "pair1: &pair {gamma: 0.9, actor_lr: 1.0e-4, critic_lr: 1.0e-3, batch_size: 32, "
                           "buffer_size: 5000, warmup_steps: 50, n_step: 3}\n"
                           "pair2: *pair\n"
                           "stage1: {trajectory: circle2d, threshold: 0.00001, max_episodes: 4, points: 100}\n"
                           "stage2: {trajectory: helix3d, threshold: 0.00001, max_episodes: 2, points: 200}\n";
  const std::string fleet_path = Write("twins:\n  - {}\n  - {scenario: scenarios/push.yaml, mass_scale: [1.1, 1.1, 1.1]}\n");
  TrainingRunSpec spec;
  spec.config_path = config;
  spec.fleet = LoadFleet(fleet_path);
  const std::atomic<bool> never{false};
  spec.out = dir_ + "/whole";
  InProcessProvider two(2);
  ASSERT_EQ(RunTraining(spec, two, {}, never), TrainingOutcome::kFinished);
  EXPECT_TRUE(fs::exists(spec.out + "/fleet.yaml"));
  EXPECT_TRUE(fs::exists(spec.out + "/fleet/twin-1.yaml"));
  std::istringstream metrics(util::ReadTextFile(spec.out + "/metrics.csv"));
  std::string line;
  std::getline(metrics, line);
  EXPECT_EQ(line.substr(line.rfind(',') + 1), "twin");
  std::vector<std::string> twins;
  while (std::getline(metrics, line)) twins.push_back(line.substr(line.rfind(',') + 1));
  EXPECT_EQ(twins, (std::vector<std::string>{"0", "1", "0", "1", "0", "1"}));

  // Stopped after the first round (its checkpoint: checkpoint_every 2), then
  // resumed without naming the fleet again: the run's fleet.yaml has it.
  spec.out = dir_ + "/resumed";
  std::atomic<bool> stop{false};
  TrainingHooks hooks;
  hooks.episode = [&](const EpisodeReport& r, const TrainingProgress&) {
    if (r.episode == 2) stop = true;
  };
  InProcessProvider again(2);
  ASSERT_EQ(RunTraining(spec, again, hooks, stop), TrainingOutcome::kStopped);
  TrainingRunSpec resume;
  resume.out = spec.out;
  resume.resume = true;
  InProcessProvider third(2);
  ASSERT_EQ(RunTraining(resume, third, {}, never), TrainingOutcome::kFinished);
  EXPECT_EQ(util::ReadTextFile(dir_ + "/whole/policy.ckpt"), util::ReadTextFile(dir_ + "/resumed/policy.ckpt"));

  // Without the fleet's own settings the training differs: they act.
  spec.out = dir_ + "/plain";
  spec.fleet.clear();
  InProcessProvider plain(2);
  ASSERT_EQ(RunTraining(spec, plain, {}, never), TrainingOutcome::kFinished);
  EXPECT_NE(util::ReadTextFile(dir_ + "/whole/policy.ckpt"), util::ReadTextFile(dir_ + "/plain/policy.ckpt"));
  // A fleet of another size than the provider's is refused, by count.
  spec.fleet = LoadFleet(fleet_path);
  spec.out = dir_ + "/mismatch";
  InProcessProvider three(3);
  EXPECT_TRUE(testing::Contains(testing::InvalidArgumentMessage([&] { RunTraining(spec, three, {}, never); }),
                                "the fleet names 2 twins, the run has 3"));
}

}  // namespace
}  // namespace armtwin::agent
