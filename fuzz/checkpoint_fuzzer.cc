// A checkpoint file as agent_service reads one (agent/train/checkpoint.h):
// ReadCheckpointConfig and its config text through ParseTrainingConfig,
// then LoadCheckpoint into a trainer of fuzz/checkpoint.yaml, the config of
// the seeds (a fuzzed config would only make the trainer's shape differ).
//
// The header's payload length and FNV-1a checksum are set to the input's
// own before the file is written, so that mutations reach the payload's
// decoder instead of all failing the checksum; the header's other checks
// (magic, version, size) still see the fuzzed bytes.

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>

#include "agent/task/environment.h"
#include "agent/train/checkpoint.h"
#include "agent/train/training_config.h"
#include "fuzz/fuzz_util.h"
#include "util/file.h"

namespace armtwin::fuzz {
namespace {

constexpr char kMagic[12] = {'A', 'R', 'M', 'T', 'W', 'I', 'N', '\0', 'C', 'K', 'P', 'T'};
constexpr std::size_t kHeader = sizeof(kMagic) + 4 + 8 + 8;

std::uint64_t Fnv1a64(const char* data, std::size_t size) {
  std::uint64_t h = 1469598103934665603ULL;
  for (std::size_t i = 0; i < size; ++i) {
    h ^= static_cast<unsigned char>(data[i]);
    h *= 1099511628211ULL;
  }
  return h;
}

}  // namespace
}  // namespace armtwin::fuzz

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace armtwin;
  using namespace armtwin::fuzz;
  static ScratchFile scratch("checkpoint.ckpt");
  static const agent::TrainingConfig config =
      agent::ParseTrainingConfig(util::ReadTextFile(ARMTWIN_FUZZ_DIR "/checkpoint.yaml"));

  std::string file(reinterpret_cast<const char*>(data), size);
  if (size >= kHeader && std::memcmp(data, kMagic, sizeof(kMagic)) == 0) {
    const std::uint64_t length = size - kHeader;
    const std::uint64_t checksum = Fnv1a64(file.data() + kHeader, length);
    std::memcpy(&file[sizeof(kMagic) + 4], &length, sizeof(length));
    std::memcpy(&file[sizeof(kMagic) + 12], &checksum, sizeof(checksum));
  }
  const std::string& path = scratch.Write(reinterpret_cast<const std::uint8_t*>(file.data()), file.size());

  std::string text;
  if (Accepts<agent::CheckpointError>("ReadCheckpointConfig", [&] { text = agent::ReadCheckpointConfig(path); })) {
    Accepts<std::invalid_argument>("ParseTrainingConfig of a checkpoint's config",
                                   [&] { agent::ParseTrainingConfig(text); });
  }
  const sim::ArmModel model;
  agent::InProcessEnvironment env(model, sim::TwinConfig{});
  agent::Trainer trainer(config, model, env);
  Accepts<agent::CheckpointError>("LoadCheckpoint", [&] { agent::LoadCheckpoint(path, trainer); });
  return 0;
}
