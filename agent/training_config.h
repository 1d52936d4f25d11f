#pragma once

/// @file
/// Training configs in YAML (configs/paper.yaml, configs/tuned.yaml):
///
///   seed: 1
///   mode: sequential            # or joint
///   checkpoint_every: 5
///   task:
///     action_scale: [2.0, 2.0, 2.0]   # N*m per joint
///     reward: {a: 100, b: 10, c: 0.01, d: 100, f: 1000, h: 100, alpha: 2, beta: 1}
///     observation: {error_scale: 1, rate_scale: 1, integral_scale: 1, integral_limit: 0, desired: false}
///   pair1: {hidden: [64, 64], gamma: 0.6, actor_lr: 1e-6, critic_lr: 1e-4, rho: 0.01, ...}   # DdpgConfig
///   pair2: {...}
///   stage1: {trajectory: circle2d, threshold: 0.01, max_episodes: 300}
///   stage2: {trajectory: helix3d, threshold: 0.001, max_episodes: 600}
///
/// Absent keys keep the defaults of the structs; unknown keys are errors;
/// every error names its key. Other top-level sections (arm:, twin:) belong
/// to the twin and are read by sim/.

#include <cstdint>
#include <string>

#include "agent/trainer.h"

namespace armtwin::agent {

/// Parses a training config document. @throws std::invalid_argument naming
/// the key.
TrainingConfig ParseTrainingConfig(const std::string& yaml_text);

/// ParseTrainingConfig on a file; errors prefixed with the path.
TrainingConfig LoadTrainingConfig(const std::string& path);

/// The same document with its top-level `seed` set to `seed` (added when
/// absent); every other scalar keeps its text. Comments are dropped.
std::string WithSeed(const std::string& yaml_text, std::uint64_t seed);

}  // namespace armtwin::agent
