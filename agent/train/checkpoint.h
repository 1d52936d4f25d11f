#pragma once

/// @file
/// Checkpoints of a training run: both pairs' actors, critics and targets,
/// their Adam states, replay buffers and exploration noise, the run's
/// generator and progress, and the config text it was started with. A
/// versioned binary format with a checksum, written through util::AtomicFile
/// (a synced temporary renamed over the file), so that killing the process
/// at any moment leaves either the old checkpoint or the new one, never a
/// torn file; and a file torn or corrupted some other way is refused on
/// load, never half read.
///
/// Layout (little-endian): "ARMTWIN\0CKPT" magic (12 bytes), format version
/// (u32), payload length (u64), FNV-1a-64 checksum of the payload (u64),
/// payload. A policy file is the same format with the replay buffers left
/// empty (kind "policy"), enough for `agent_service evaluate`.

#include <cstdint>
#include <string>

#include "agent/train/trainer.h"

namespace armtwin::agent {

/// The format version this build writes and reads.
inline constexpr std::uint32_t kCheckpointVersion = 1;

/// A checkpoint that cannot be used: empty, not a checkpoint, another
/// version, truncated or longer than its header says (the payload length),
/// corrupt (the checksum), or for another network shape. The message names
/// the file and what is wrong.
class CheckpointError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// What kind of file to write.
enum class CheckpointKind {
  /// Everything, to resume training exactly.
  kFull,
  /// The networks, optimisers and progress, without the replay buffers.
  kPolicy,
};

/// Writes `trainer`'s state and `config_text` (the YAML it was built from)
/// to `path` atomically. @throws std::runtime_error on I/O failure.
void SaveCheckpoint(const std::string& path, Trainer& trainer, const std::string& config_text,
                    CheckpointKind kind);

/// Reads the config text stored in a checkpoint (to build the Trainer that
/// LoadCheckpoint then fills). @throws CheckpointError.
std::string ReadCheckpointConfig(const std::string& path);

/// Restores a checkpoint into `trainer`, which must have been built from
/// the same config. A policy file restores everything but the buffers.
/// @throws CheckpointError naming the path and what is wrong.
void LoadCheckpoint(const std::string& path, Trainer& trainer);

/// The trainer's state but its replay buffers, in memory (a policy
/// checkpoint's payload): with ReplayBuffer::Mark, what a learner keeps to
/// undo a round of episodes, as when a twin was lost in it.
std::string SaveTrainerState(Trainer& trainer);
/// Restores SaveTrainerState's result into the trainer it came from (the
/// replay buffers are left as they are). @throws CheckpointError.
void RestoreTrainerState(const std::string& state, Trainer& trainer);

}  // namespace armtwin::agent
