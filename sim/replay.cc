#include "sim/replay.h"

#include "sim/csv.h"
#include "util/file.h"
#include "util/format.h"

namespace armtwin::sim {

std::vector<Vector3> ReadTorqueCsv(const std::string& path) {
  const Eigen::MatrixXd table = ReadCsvColumns(
      path, std::vector<std::string>(std::begin(kTorqueCsvColumns), std::end(kTorqueCsvColumns)));
  std::vector<Vector3> torques(static_cast<std::size_t>(table.rows()));
  for (Eigen::Index r = 0; r < table.rows(); ++r) {
    torques[static_cast<std::size_t>(r)] = table.row(r).transpose();
  }
  return torques;
}

std::vector<TwinState> ReplayOpenLoop(ArmTwin& twin, const std::vector<Vector3>& torques,
                                      const Vector3& q0, const Vector3& qd0) {
  std::vector<TwinState> states;
  states.reserve(torques.size() + 1);
  twin.Reset(q0, qd0);
  states.push_back(twin.state());
  TwinInput input;
  for (const Vector3& tau : torques) {
    input.torque = tau;
    states.push_back(twin.Step(input));
  }
  return states;
}

void WriteStateCsv(const std::string& path, const std::vector<TwinState>& states) {
  util::AtomicFile file(path);
  std::ostream& out = file.stream();
  out << kStateCsvHeader << '\n';
  for (const TwinState& s : states) {
    out << s.step << ',' << util::FormatDouble(s.t);
    for (const Vector3* v : {&s.q, &s.qd, &s.p_WE}) {
      for (int i = 0; i < 3; ++i) out << ',' << util::FormatDouble((*v)(i));
    }
    out << '\n';
  }
  file.Commit();
}

}  // namespace armtwin::sim
