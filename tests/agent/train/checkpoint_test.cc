#include "agent/train/checkpoint.h"

#include <sys/wait.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <vector>

#include <gtest/gtest.h>

#include "agent/task/environment.h"
#include "agent/train/training_config.h"
#include "test_util.h"
#include "util/file.h"

namespace armtwin::agent {
namespace {

namespace fs = std::filesystem;

const char kConfig[] = R"(
seed: 9
task:
  action_scale: [0.2, 0.6, 0.12]
  observation: {error_scale: 0.01, rate_scale: 0.1, integral_scale: 0.01, desired: true}
pair1: {gamma: 0.9, actor_lr: 1.0e-4, critic_lr: 1.0e-3, batch_size: 32, buffer_size: 5000, warmup_steps: 50, td3: true}
pair2: {gamma: 0.9, actor_lr: 1.0e-4, critic_lr: 1.0e-3, batch_size: 32, buffer_size: 5000, warmup_steps: 50, n_step: 3}
stage1: {trajectory: circle2d, threshold: 0.0001, max_episodes: 2, points: 120}
stage2: {trajectory: helix3d, threshold: 0.0001, max_episodes: 3, points: 480}
arm: {velocity_limit: [1000, 1000, 1000], position_min: [-100, -100, -100], position_max: [100, 100, 100]}
)";

sim::ArmModel Loose() { return sim::ParseArmModel(kConfig); }

std::string Dir() {
  const std::string dir = ::testing::TempDir() + "/checkpoint_test_" +
                          ::testing::UnitTest::GetInstance()->current_test_info()->name();
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string Bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// What RestoreTrainerState says when it refuses `state` ("accepted" when it
// takes it).
std::string Refusal(const std::string& state, Trainer& trainer) {
  try {
    RestoreTrainerState(state, trainer);
  } catch (const CheckpointError& e) {
    return e.what();
  }
  return "accepted";
}

TEST(CheckpointTest, RoundTripIsBitExact) {
  const std::string dir = Dir();
  const TrainingConfig config = ParseTrainingConfig(kConfig);
  InProcessEnvironment env(Loose(), sim::TwinConfig{});
  Trainer a(config, Loose(), env);
  for (int i = 0; i < 3; ++i) a.TrainEpisode();  // into stage 2: both buffers filled
  SaveCheckpoint(dir + "/a.ckpt", a, kConfig, CheckpointKind::kFull);
  EXPECT_EQ(ReadCheckpointConfig(dir + "/a.ckpt"), kConfig);
  Trainer b(config, Loose(), env);
  LoadCheckpoint(dir + "/a.ckpt", b);
  SaveCheckpoint(dir + "/b.ckpt", b, kConfig, CheckpointKind::kFull);
  EXPECT_EQ(Bytes(dir + "/a.ckpt"), Bytes(dir + "/b.ckpt"));
  EXPECT_EQ(b.stage(), a.stage());
  EXPECT_EQ(b.episodes(), 3);
  EXPECT_EQ(b.pair2().buffer().size(), a.pair2().buffer().size());
  EXPECT_TRUE(b.rng() == a.rng());
}

TEST(CheckpointTest, ResumeContinuesExactlyAsAnUninterruptedRun) {
  const std::string dir = Dir();
  const TrainingConfig config = ParseTrainingConfig(kConfig);
  InProcessEnvironment env(Loose(), sim::TwinConfig{});
  Trainer straight(config, Loose(), env);
  std::vector<double> rmse_straight;
  while (!straight.finished()) rmse_straight.push_back(straight.TrainEpisode().position_rmse);

  Trainer first(config, Loose(), env);
  std::vector<double> rmse_resumed;
  for (int i = 0; i < 3; ++i) rmse_resumed.push_back(first.TrainEpisode().position_rmse);
  SaveCheckpoint(dir + "/mid.ckpt", first, kConfig, CheckpointKind::kFull);
  Trainer second(config, Loose(), env);
  LoadCheckpoint(dir + "/mid.ckpt", second);
  while (!second.finished()) rmse_resumed.push_back(second.TrainEpisode().position_rmse);
  EXPECT_EQ(rmse_resumed, rmse_straight);
  EXPECT_EQ(second.pair1().actor().params(), straight.pair1().actor().params());
  EXPECT_EQ(second.pair2().critic(0).params(), straight.pair2().critic(0).params());
}

TEST(CheckpointTest, CorruptTruncatedAndForeignFilesAreRefused) {
  const std::string dir = Dir();
  const TrainingConfig config = ParseTrainingConfig(kConfig);
  InProcessEnvironment env(Loose(), sim::TwinConfig{});
  Trainer t(config, Loose(), env);
  t.TrainEpisode();
  SaveCheckpoint(dir + "/good.ckpt", t, kConfig, CheckpointKind::kFull);
  const std::string good = Bytes(dir + "/good.ckpt");
  auto expect_refused = [&](const std::string& bytes, const std::string& needle) {
    std::ofstream(dir + "/bad.ckpt", std::ios::binary) << bytes;
    Trainer target(config, Loose(), env);
    try {
      LoadCheckpoint(dir + "/bad.ckpt", target);
      FAIL() << "accepted: " << needle;
    } catch (const CheckpointError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("bad.ckpt"), std::string::npos) << e.what();
    }
  };
  std::string flipped = good;
  flipped[flipped.size() / 2] = static_cast<char>(flipped[flipped.size() / 2] ^ 0x40);
  expect_refused(flipped, "checksum");
  expect_refused(good.substr(0, good.size() - 10), "truncated");
  expect_refused("hello, I am a YAML file\n", "not an armtwin checkpoint");
  std::string other_version = good;
  other_version[12] = 7;
  expect_refused(other_version, "format version 7");
  // Another network shape: a config with wider layers.
  std::string wide_config = kConfig;
  wide_config.replace(wide_config.find("pair1: {"), 8, "pair1: {hidden: [32, 32], ");
  Trainer wide(ParseTrainingConfig(wide_config), Loose(), env);
  EXPECT_THROW(LoadCheckpoint(dir + "/good.ckpt", wide), CheckpointError);
}

// What a crash can leave: a file cut short at any point, or one byte changed
// anywhere (the header's fields included). Each is refused on load, with an
// error naming the file and what is wrong; none is half read.
TEST(CheckpointTest, TruncatedOrFlippedFilesAreRefusedNamingTheFault) {
  const std::string dir = Dir();
  const TrainingConfig config = ParseTrainingConfig(kConfig);
  InProcessEnvironment env(Loose(), sim::TwinConfig{});
  Trainer t(config, Loose(), env);
  t.TrainEpisode();
  const std::string path = dir + "/run.ckpt";
  SaveCheckpoint(path, t, kConfig, CheckpointKind::kFull);
  const std::string good = Bytes(path);
  const std::size_t header = 12 + 4 + 8 + 8;
  ASSERT_GT(good.size(), header + 1000);
  // The message for `bytes` written to `path`, or "" when it was accepted.
  auto refusal = [&](const std::string& bytes) -> std::string {
    std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
    Trainer target(config, Loose(), env);
    try {
      LoadCheckpoint(path, target);
      return "";
    } catch (const CheckpointError& e) {
      return e.what();
    }
  };
  auto contains = [](const std::string& text, const std::string& needle) {
    return text.find(needle) != std::string::npos;
  };
  std::vector<std::size_t> cuts = {0, 5, 12, 20, header - 1, header, header + 1, good.size() / 2, good.size() - 1};
  for (std::size_t cut : cuts) {
    const std::string why = refusal(good.substr(0, cut));
    EXPECT_TRUE(contains(why, "'" + path + "'")) << "cut at " << cut << ": " << why;
    EXPECT_TRUE(cut < 12 ? contains(why, "empty") || contains(why, "not an armtwin checkpoint")
                         : contains(why, "truncated"))
        << "cut at " << cut << ": " << why;
  }
  // Every byte of the header after the magic, and bytes spread over the
  // payload, each with one bit flipped.
  std::vector<std::size_t> flips;
  for (std::size_t i = 12; i < header; ++i) flips.push_back(i);
  for (std::size_t i = header; i < good.size(); i += good.size() / 97) flips.push_back(i);
  flips.push_back(good.size() - 1);
  for (std::size_t i : flips) {
    std::string bytes = good;
    bytes[i] = static_cast<char>(bytes[i] ^ 0x01);
    const std::string why = refusal(bytes);
    const char* expected = i < 16 ? "format version" : i < 24 ? "payload of" : "checksum mismatch";
    EXPECT_TRUE(contains(why, expected)) << "byte " << i << " flipped: '" << why << "', expected '" << expected << "'";
    EXPECT_TRUE(contains(why, "'" + path + "'")) << why;
  }
  // The same bytes, whole again, load.
  EXPECT_EQ(refusal(good), "");
}

// A SaveCheckpoint killed while writing leaves its temporary beside the
// checkpoint: loading reads the checkpoint alone, the next save replaces it,
// and a new run's start removes the temporary once its writer is gone.
TEST(CheckpointTest, ALeftoverTemporaryDoesNotConfuseLoading) {
  const std::string dir = Dir();
  const TrainingConfig config = ParseTrainingConfig(kConfig);
  InProcessEnvironment env(Loose(), sim::TwinConfig{});
  Trainer t(config, Loose(), env);
  t.TrainEpisode();
  const std::string path = dir + "/checkpoint.ckpt";
  SaveCheckpoint(path, t, kConfig, CheckpointKind::kFull);
  const std::string good = Bytes(path);
  // A process that is gone: a child that has exited and been reaped.
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) ::_exit(0);
  ASSERT_EQ(::waitpid(child, nullptr, 0), child);
  const std::string dead = path + ".tmp." + std::to_string(child);
  const std::string live = path + ".tmp." + std::to_string(::getpid());
  std::ofstream(dead, std::ios::binary) << good.substr(0, good.size() / 3);
  std::ofstream(live, std::ios::binary) << "half";

  Trainer loaded(config, Loose(), env);
  LoadCheckpoint(path, loaded);
  EXPECT_EQ(loaded.episodes(), 1);
  EXPECT_THROW(LoadCheckpoint(dead, loaded), CheckpointError);
  // The next save writes a temporary of its own (a fresh name, never one
  // found in place) and renames it.
  t.TrainEpisode();
  SaveCheckpoint(path, t, kConfig, CheckpointKind::kFull);
  EXPECT_EQ(Bytes(live), "half");
  Trainer later(config, Loose(), env);
  LoadCheckpoint(path, later);
  EXPECT_EQ(later.episodes(), 2);
  // Only the dead writer's temporary is stale.
  EXPECT_EQ(util::RemoveStaleTemporaries(dir), 1);
  EXPECT_FALSE(fs::exists(dead));
  EXPECT_TRUE(fs::exists(live));
  EXPECT_TRUE(fs::exists(path));
}

TEST(CheckpointTest, PolicyFilesHoldNoReplay) {
  const std::string dir = Dir();
  const TrainingConfig config = ParseTrainingConfig(kConfig);
  InProcessEnvironment env(Loose(), sim::TwinConfig{});
  Trainer t(config, Loose(), env);
  t.TrainEpisode();
  SaveCheckpoint(dir + "/full.ckpt", t, kConfig, CheckpointKind::kFull);
  SaveCheckpoint(dir + "/policy.ckpt", t, kConfig, CheckpointKind::kPolicy);
  EXPECT_LT(fs::file_size(dir + "/policy.ckpt"), fs::file_size(dir + "/full.ckpt"));
  Trainer e(config, Loose(), env);
  LoadCheckpoint(dir + "/policy.ckpt", e);
  EXPECT_EQ(e.pair1().actor().params(), t.pair1().actor().params());
  EXPECT_EQ(e.pair1().buffer().size(), 0);
  // No temporary files left beside them.
  for (const auto& entry : fs::directory_iterator(dir)) {
    EXPECT_EQ(entry.path().string().find(".tmp"), std::string::npos);
  }
}

// A crafted state (its checksum would be right) that claims more replay
// entries than the buffer's capacity is refused before a byte of it is
// stored, naming the part.
TEST(CheckpointTest, AReplayPartLargerThanTheBuffersCapacityIsRefused) {
  const TrainingConfig config = ParseTrainingConfig(kConfig);
  InProcessEnvironment env(Loose(), sim::TwinConfig{});
  Trainer trainer(config, Loose(), env);
  const std::string state = SaveTrainerState(trainer);  // its buffers empty
  // The last 14 fields of 8 bytes are pair 2's empty buffer: head, size; the
  // states' rows, columns and count; the actions' likewise; the rewards' and
  // the terminals' counts; the next states' rows, columns and count; the
  // discounts' count.
  const std::size_t tail = state.size() - 14 * 8;
  const auto field = [&](std::size_t k) {
    std::int64_t v = 0;
    std::memcpy(&v, state.data() + tail + 8 * k, 8);
    return v;
  };
  ASSERT_EQ(field(1), 0);  // size
  const std::int64_t capacity = trainer.pair2().buffer().capacity();
  const std::int64_t claimed = 400 * capacity;
  std::string crafted = state.substr(0, tail);
  const auto put = [&](std::int64_t v) { crafted.append(reinterpret_cast<const char*>(&v), 8); };
  put(0);
  put(claimed);
  for (std::size_t k : {2, 3, 4, 5, 6, 7}) put(k == 3 || k == 6 ? 0 : field(k));  // states, actions: no columns
  put(claimed);  // rewards
  crafted.append(static_cast<std::size_t>(claimed) * sizeof(float), '\0');
  const std::string message = Refusal(crafted, trainer);
  // Refused at the first part that disagrees with the size it claims.
  EXPECT_TRUE(testing::Contains(message, "replay buffer states size differs")) << message;
  EXPECT_EQ(trainer.pair2().buffer().size(), 0);
}

// A count so large that its size in bytes wraps to a few (2^62 floats are
// 2^64 bytes, 0 mod 2^64) is refused as truncated, before any allocation.
TEST(CheckpointTest, ACountWhoseSizeWrapsIsRefusedBeforeAnyAllocation) {
  const TrainingConfig config = ParseTrainingConfig(kConfig);
  InProcessEnvironment env(Loose(), sim::TwinConfig{});
  Trainer trainer(config, Loose(), env);
  const std::string state = SaveTrainerState(trainer);
  // Pair 2's discounts' count is the last field (its buffer is empty).
  std::string crafted = state.substr(0, state.size() - 8);
  const std::uint64_t wraps = std::uint64_t{1} << 62;
  crafted.append(reinterpret_cast<const char*>(&wraps), 8);
  std::string message = Refusal(crafted, trainer);
  EXPECT_TRUE(testing::Contains(message, "replay buffer discounts size differs")) << message;
  // And a vector of the networks' parameters claiming as much.
  std::string params = state;
  // The first network's layer count (4: input, 64, 64, output), then its
  // sizes, then its parameter count.
  std::string hidden(8, '\0');
  hidden[0] = 64;
  const std::size_t at = params.find(hidden + hidden);
  ASSERT_NE(at, std::string::npos);
  std::memcpy(params.data() + at + 3 * 8, &wraps, 8);
  message = Refusal(params, trainer);
  EXPECT_TRUE(testing::Contains(message, "truncated: a vector of 4611686018427387904 floats")) << message;
}

// No config, a checkpoint's included, can ask for more memory than a
// machine has: the buffer and the networks are bounded.
TEST(CheckpointTest, AConfigCannotAskForAnAbsurdBuffer) {
  std::string config = kConfig;
  const std::string small = "buffer_size: 5000, warmup_steps: 50, td3: true";
  config.replace(config.find(small), small.size(), "buffer_size: 5000000, warmup_steps: 50, td3: true");
  try {
    ParseTrainingConfig(config);
    ADD_FAILURE() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_TRUE(testing::Contains(e.what(), "pair1.buffer_size")) << e.what();
    EXPECT_TRUE(testing::Contains(e.what(), "4000000")) << e.what();
  }
  config = kConfig;
  config.replace(config.find("td3: true}"), 10, "td3: true, hidden: [100000000]}");
  EXPECT_THROW(ParseTrainingConfig(config), std::invalid_argument);
}

}  // namespace
}  // namespace armtwin::agent
