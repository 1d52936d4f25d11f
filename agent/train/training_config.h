#pragma once

/// @file
/// Training configs in YAML (configs/paper.yaml, configs/tuned.yaml):
///
///   seed: 1
///   mode: sequential            # or joint
///   checkpoint_every: 5
///   task:
///     action_scale: [2.0, 2.0, 2.0]   # N*m per joint
///     action_linear_fraction: [1, 1, 1]   # < 1: cubic torque map (agent/task/action_map.h)
///     reward: {a: 100, b: 10, c: 0.01, d: 100, f: 1000, h: 100, alpha: 2, beta: 1}
///     observation: {error_scale: 1, rate_scale: 1, integral_scale: 1, integral_limit: 0, desired: false}
///   pair1: {hidden: [64, 64], gamma: 0.6, actor_lr: 1e-6, critic_lr: 1e-4, rho: 0.01, ...}   # DdpgConfig
///   pair2: {...}
///   stage1: {trajectory: circle2d, threshold: 0.01, max_episodes: 300}
///   stage2: {trajectory: helix3d, threshold: 0.001, max_episodes: 600}
///
/// Absent keys keep the defaults of the structs; unknown keys are errors;
/// every error names its key. Each key, with its unit and its check, is
/// declared once, in the Serialize of its struct (TrainingConfig and
/// StageConfig in agent/train/trainer.h, DdpgConfig in agent/rl/ddpg.h, TaskConfig in
/// agent/task/tracking_task.h; util/schema.h): reading and Validate follow
/// from it. Words that name a choice (mode, noise, transform) become enums
/// here. Other top-level sections (arm:, twin:) belong to the twin and are
/// read by sim/.

#include <cstdint>
#include <string>

#include "agent/train/trainer.h"

namespace armtwin::agent {

/// Parses a training config document. @throws std::invalid_argument naming
/// the key.
TrainingConfig ParseTrainingConfig(const std::string& yaml_text);

/// ParseTrainingConfig on a file; errors prefixed with the path.
TrainingConfig LoadTrainingConfig(const std::string& path);

/// The same document with its top-level `seed` set to `seed` (added when
/// absent); every other scalar keeps its text. Comments are dropped.
std::string WithSeed(const std::string& yaml_text, sim::Seed seed);

/// The same document with one value set: `assignment` is KEY=VALUE, KEY a
/// dotted path (stage1.max_episodes, pair1.actor_lr; missing mappings are
/// made), VALUE any YAML (50, 3.0e-5, [0.02, 1.5, 1.5]). Whether the key is
/// a real one is for ParseTrainingConfig to say. Comments are dropped.
/// @throws std::invalid_argument without '=' or with a value that is not YAML.
std::string WithValue(const std::string& yaml_text, const std::string& assignment);

}  // namespace armtwin::agent
