// Every YAML document armtwin reads, each input through every loader: a
// training config (agent_service --config, and the text inside a
// checkpoint), the twin's config (twin_service --config: `arm:`, `twin:`),
// a disturbance scenario (disturbance_service --scenario, --scenario of a
// training or an evaluation), a fleet file (--fleet, read from its path),
// a baseline's gains (--gains) and the load envelope. Each may refuse the
// document only with std::invalid_argument naming the key; anything else
// escaping is a finding. The seeds are the repository's own files.

#include <cstdint>
#include <stdexcept>
#include <string>

#include "agent/task/envelope.h"
#include "agent/task/fleet.h"
#include "agent/train/training_config.h"
#include "fuzz/fuzz_util.h"
#include "sim/arm_model.h"
#include "sim/controllers.h"
#include "sim/scenario.h"
#include "sim/twin.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace armtwin;
  using namespace armtwin::fuzz;
  using Refusal = std::invalid_argument;
  static ScratchFile fleet_file("fleet.yaml");
  const std::string text(reinterpret_cast<const char*>(data), size);
  Accepts<Refusal>("ParseTrainingConfig", [&] { agent::ParseTrainingConfig(text); });
  Accepts<Refusal>("ParseArmModel", [&] { sim::ParseArmModel(text); });
  Accepts<Refusal>("ParseTwinConfig", [&] { sim::ParseTwinConfig(text); });
  Accepts<Refusal>("ParseScenario", [&] { sim::ParseScenario(text); });
  Accepts<Refusal>("ParseControllerGains", [&] { sim::ParseControllerGains(text); });
  Accepts<Refusal>("ParseEnvelope", [&] { agent::ParseEnvelope(text); });
  const std::string& path = fleet_file.Write(data, size);
  Accepts<Refusal>("LoadFleet", [&] { agent::LoadFleet(path); });
  return 0;
}
