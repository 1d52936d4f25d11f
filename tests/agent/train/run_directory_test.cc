#include "agent/train/run_directory.h"

#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "agent/train/checkpoint.h"
#include "agent/task/environment.h"
#include "agent/train/training_config.h"
#include "util/file.h"

namespace armtwin::agent {
namespace {

namespace fs = std::filesystem;

const char kConfig[] = R"(
seed: 4
task:
  action_scale: [0.2, 0.6, 0.12]
  observation: {error_scale: 0.01, rate_scale: 0.1, integral_scale: 0.01, desired: true}
pair1: {gamma: 0.9, actor_lr: 1.0e-4, critic_lr: 1.0e-3, batch_size: 32, buffer_size: 5000, warmup_steps: 50}
pair2: {gamma: 0.9, actor_lr: 1.0e-4, critic_lr: 1.0e-3, batch_size: 32, buffer_size: 5000, warmup_steps: 50}
stage1: {trajectory: circle2d, threshold: 0.0001, max_episodes: 3, points: 100}
stage2: {trajectory: helix3d, threshold: 0.0001, max_episodes: 3, points: 100}
arm: {velocity_limit: [1000, 1000, 1000], position_min: [-100, -100, -100], position_max: [100, 100, 100]}
)";

sim::ArmModel Loose() { return sim::ParseArmModel(kConfig); }

std::string Dir() {
  const std::string dir = ::testing::TempDir() + "/run_directory_test_" +
                          ::testing::UnitTest::GetInstance()->current_test_info()->name();
  fs::remove_all(dir);
  return dir;
}

std::string Bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

void Append(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary | std::ios::app) << text;
}

// A process id that is no one's: a child that has exited and been reaped.
pid_t DeadPid() {
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  ::waitpid(child, nullptr, 0);
  return child;
}

// A run killed after episode 4 with its last checkpoint at episode 2: the
// files as such a process leaves them, and a trainer restored from its
// checkpoint.
class KilledRunTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = Dir();
    RunDirectory run(dir_);
    run.StartFresh(kConfig, false);
    Trainer trainer(config_, Loose(), env_);
    for (int episode = 1; episode <= 4; ++episode) {
      const EpisodeReport r = trainer.TrainEpisode();
      run.AppendMetrics(r, 0.5 * episode);
      if (episode == 2) {
        run.SaveCheckpoints(trainer, kConfig);
        metrics_at_checkpoint_ = Bytes(run.metrics());
        policy_at_checkpoint_ = Bytes(run.policy());
      }
    }
    // After the checkpoint: a newer policy (the kill fell between
    // checkpoint.ckpt and policy.ckpt of a later save), a torn row, and a
    // killed writer's temporary.
    SaveCheckpoint(run.policy(), trainer, kConfig, CheckpointKind::kPolicy);
    Append(run.metrics(), "2,5,2,10");
    stale_ = run.checkpoint() + ".tmp." + std::to_string(DeadPid());
    std::ofstream(stale_) << "half a checkpoint";
  }

  RunDirectory::Resumed Resume() {
    RunDirectory run(dir_);
    restored_ = std::make_unique<Trainer>(config_, Loose(), env_);
    LoadCheckpoint(run.checkpoint(), *restored_);
    return run.Resume(*restored_, kConfig, config_);
  }

  std::string dir_;
  TrainingConfig config_ = ParseTrainingConfig(kConfig);
  InProcessEnvironment env_{Loose(), sim::TwinConfig{}};
  std::string metrics_at_checkpoint_, policy_at_checkpoint_, stale_;
  std::unique_ptr<Trainer> restored_;
};

TEST_F(KilledRunTest, ResumeCutsTheMetricsBackToTheCheckpoint) {
  const RunDirectory::Resumed resumed = Resume();
  EXPECT_EQ(resumed.dropped_metrics_rows, 3);  // episodes 3, 4 and the torn row
  EXPECT_EQ(Bytes(dir_ + "/metrics.csv"), metrics_at_checkpoint_);
  EXPECT_EQ(Bytes(dir_ + "/policy.ckpt"), policy_at_checkpoint_);
  EXPECT_EQ(resumed.removed_temporaries, 1);
  EXPECT_FALSE(fs::exists(stale_));
  // The resumed run's next row follows the checkpoint's last.
  RunDirectory run(dir_);
  run.AppendMetrics(restored_->TrainEpisode(), 0.1);
  const std::string text = Bytes(run.metrics());
  ASSERT_EQ(text.compare(0, metrics_at_checkpoint_.size(), metrics_at_checkpoint_), 0);
  EXPECT_EQ(text.substr(metrics_at_checkpoint_.size(), 4), "1,3,");  // stage 1, episode 3
}

TEST_F(KilledRunTest, ResumingTwiceChangesNothingMore) {
  Resume();
  const RunDirectory::Resumed again = Resume();
  EXPECT_EQ(again.dropped_metrics_rows, 0);
  EXPECT_EQ(again.removed_temporaries, 0);
  EXPECT_EQ(Bytes(dir_ + "/metrics.csv"), metrics_at_checkpoint_);
}

TEST_F(KilledRunTest, ABestCheckPastTheCheckpointIsDropped) {
  RunDirectory run(dir_);
  Trainer trainer(config_, Loose(), env_);
  EpisodeReport check;
  check.evaluation_rmse = 0.01;
  check.episode = 3;
  run.SaveBest(trainer, kConfig, check);
  EXPECT_TRUE(Resume().dropped_best);
  EXPECT_FALSE(fs::exists(run.best()));
  EXPECT_FALSE(fs::exists(run.best_json()));

  check.episode = 2;  // a check the checkpoint covers stays
  run.SaveBest(trainer, kConfig, check);
  EXPECT_FALSE(Resume().dropped_best);
  EXPECT_DOUBLE_EQ(run.BestRmse(true), 0.01);

  fs::remove(run.best_json());  // killed between best.ckpt and best.json
  EXPECT_TRUE(Resume().dropped_best);
  EXPECT_FALSE(fs::exists(run.best()));
}

TEST(RunDirectoryTest, ResumeWithoutAWholeHeaderWritesOne) {
  const std::string dir = Dir();
  RunDirectory run(dir);
  std::ofstream(run.metrics()) << "stage,epi";
  const TrainingConfig config = ParseTrainingConfig(kConfig);
  InProcessEnvironment env(Loose(), sim::TwinConfig{});
  Trainer trainer(config, Loose(), env);
  run.Resume(trainer, kConfig, config);
  EXPECT_EQ(Bytes(run.metrics()), std::string(kMetricsHeader) + "\n");
}

TEST(RunDirectoryTest, AFreshStartLeavesNoOldCheckpointToResume) {
  const std::string dir = Dir();
  RunDirectory run(dir);
  const TrainingConfig config = ParseTrainingConfig(kConfig);
  InProcessEnvironment env(Loose(), sim::TwinConfig{});
  Trainer trainer(config, Loose(), env);
  run.SaveCheckpoints(trainer, kConfig);
  run.StartFresh(kConfig, false);
  EXPECT_FALSE(fs::exists(run.checkpoint()));
  EXPECT_FALSE(fs::exists(run.policy()));
  EXPECT_EQ(Bytes(run.metrics()), std::string(kMetricsHeader) + "\n");
}

}  // namespace
}  // namespace armtwin::agent
