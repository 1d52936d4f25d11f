// The CSV files armtwin reads (sim/csv.h): a torque file (arm_sim --torques,
// twinctl replay --torques: ReadTorqueCsv) and a trajectory file
// (agent_service evaluate --trajectory-file: LoadTrajectoryCsv, which adds
// the time step check and the inverse kinematics of every row). Both read
// from a path; the input is written to a scratch file first. A refusal is a
// CsvError naming the line, or UnreachableError for a point the arm cannot
// reach; anything else escaping is a finding.

#include <cstdint>
#include <stdexcept>

#include "fuzz/fuzz_util.h"
#include "sim/arm_kinematics.h"
#include "sim/csv.h"
#include "sim/replay.h"
#include "sim/trajectory.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace armtwin;
  using namespace armtwin::fuzz;
  static ScratchFile scratch("input.csv");
  const std::string& path = scratch.Write(data, size);
  Accepts<sim::CsvError>("ReadTorqueCsv", [&] { sim::ReadTorqueCsv(path); });
  Accepts<sim::UnreachableError>("LoadTrajectoryCsv", [&] {
    try {
      sim::LoadTrajectoryCsv(sim::ArmModel{}, path);
    } catch (const sim::CsvError&) {
      // A malformed file: refused, naming the line.
    }
  });
  return 0;
}
