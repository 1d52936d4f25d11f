#pragma once

/// @file
/// The JSON files of a run directory (agent/train/run_directory.h) as
/// types, each key named once in a Serialize (util/schema.h): best.json,
/// stages.json and timing.json. The run writes them; the sweep and the
/// resume read them (util/schema_json.h), docs/schema/ has their schemas.

#include <cstdint>
#include <string>
#include <vector>

#include "agent/train/trainer.h"

namespace armtwin::agent {

/// best.json: which check of the policy alone best.ckpt holds.
struct BestCheck {
  double evaluation_rmse = 0.0;  // m
  int episode = 0;
  int stage_episode = 0;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("evaluation_rmse_m", &evaluation_rmse);
    a->Visit("episode", &episode);
    a->Visit("stage_episode", &stage_episode);
  }
};

/// How one stage ended.
struct StageRecord {
  int stage = 0;
  /// "threshold", "episode limit" or "skipped (joint mode)".
  std::string ending;
  bool reached_threshold = false;
  double threshold = 0.0;  // m
  int max_episodes = 0;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("stage", &stage);
    a->Visit("ending", &ending);
    a->Visit("reached_threshold", &reached_threshold);
    a->Visit("threshold_m", &threshold);
    a->Visit("max_episodes", &max_episodes);
  }
};

/// stages.json: every stage that ended so far, in order.
struct StagesRecord {
  /// Every stage ended.
  bool finished = false;
  std::vector<StageRecord> stages;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("finished", &finished);
    a->Visit("stages", &stages);
  }
};

/// timing.json: where this process's training time went.
struct TimingRecord {
  std::size_t twins = 0;
  double wall_seconds = 0.0;
  /// The trainer's own account: seconds acting, sending, updating,
  /// receiving and observing, and the steps.
  TrainerTimes times;
  /// Gradient updates of each pair.
  std::int64_t pair1_updates = 0, pair2_updates = 0;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("twins", &twins);
    a->Visit("wall_seconds", &wall_seconds);
    a->Visit("lockstep_steps", &times.lockstep_steps);
    a->Visit("env_steps", &times.env_steps);
    a->Group("seconds", [this](auto* s) {
      s->Visit("act", &times.act);
      s->Visit("send", &times.send);
      s->Visit("update", &times.update);
      s->Visit("receive", &times.receive);
      s->Visit("observe", &times.observe);
    });
    a->Group("updates", [this](auto* u) {
      u->Visit("pair1", &pair1_updates);
      u->Visit("pair2", &pair2_updates);
    });
  }
};

}  // namespace armtwin::agent
