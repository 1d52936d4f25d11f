// arm_sim as a separate process: its outputs against the in-process twins,
// and its handling of malformed input.

#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "sim/analytic_twin.h"
#include "sim/csv.h"
#include "sim/ode_twin.h"
#include "sim/replay.h"
#include "test_util.h"
#include "util/format.h"

namespace armtwin::sim {
namespace {

namespace fs = std::filesystem;

struct Result {
  int exit_code;
  std::string stderr_text;
};

class ArmSimTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) /
           ("arm_sim_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }

  std::string Path(const std::string& name) const { return (dir_ / name).string(); }

  std::string Write(const std::string& name, const std::string& contents) const {
    std::ofstream(Path(name)) << contents;
    return Path(name);
  }

  Result Run(const std::string& args) const {
    const std::string err = Path("stderr.txt");
    const std::string cmd = armtwin::testing::BinDir() + "/arm_sim " + args + " 2> " + err + " > /dev/null";
    const int status = std::system(cmd.c_str());
    std::ifstream in(err);
    std::stringstream text;
    text << in.rdbuf();
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, text.str()};
  }

  // A smooth torque sequence of n periods, as CSV text.
  static std::string TorqueCsv(int n) {
    std::ostringstream out;
    out << "tau1,tau2,tau3\n";
    for (int k = 0; k < n; ++k) {
      const double t = 0.01 * k;
      out << util::FormatDouble(3e-4 * std::sin(2 * t)) << ',' << util::FormatDouble(0.14 * std::sin(3 * t)) << ','
          << util::FormatDouble(0.02 * std::sin(5 * t)) << '\n';
    }
    return out.str();
  }

  fs::path dir_;
};

// The OUT.csv columns after step.
const std::vector<std::string> kStateColumns = {"step", "t", "q1", "q2", "q3", "qd1", "qd2", "qd3", "x", "y", "z"};

void ExpectSameAsInProcess(const std::string& out_path, const std::vector<TwinState>& states) {
  const Eigen::MatrixXd table = ReadCsvColumns(out_path, kStateColumns);
  ASSERT_EQ(table.rows(), static_cast<Eigen::Index>(states.size()));
  for (std::size_t k = 0; k < states.size(); ++k) {
    const auto row = table.row(static_cast<Eigen::Index>(k));
    const TwinState& s = states[k];
    EXPECT_EQ(row(0), static_cast<double>(k));
    EXPECT_EQ(row(1), s.t);
    for (int i = 0; i < 3; ++i) {
      // Bit for bit: the CSV holds shortest round-trip decimals.
      EXPECT_EQ(row(2 + i), s.q(i)) << "row " << k;
      EXPECT_EQ(row(5 + i), s.qd(i)) << "row " << k;
      EXPECT_EQ(row(8 + i), s.p_WE(i)) << "row " << k;
    }
  }
}

TEST_F(ArmSimTest, OdeReplayMatchesTheInProcessTwinBitForBit) {
  const std::string in = Write("in.csv", TorqueCsv(150));
  const std::string out = Path("out.csv");
  const Result r = Run("--torques " + in + " --out " + out + " --q0 0.1,-1.2,0.3 --qd0 0,0.5,0");
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  std::ifstream header_in(out);
  std::string header;
  std::getline(header_in, header);
  EXPECT_EQ(header, kStateCsvHeader);
  OdeTwin twin;
  ExpectSameAsInProcess(out, ReplayOpenLoop(twin, ReadTorqueCsv(in), Vector3(0.1, -1.2, 0.3),
                                            Vector3(0.0, 0.5, 0.0)));
}

TEST_F(ArmSimTest, AnalyticModelAndTimingOptions) {
  const std::string in = Write("in.csv", TorqueCsv(40));
  const std::string out = Path("out.csv");
  const Result r = Run("--torques " + in + " --out " + out +
                       " --model analytic --control-period 0.02 --ode-step 0.001");
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  TwinConfig config;
  config.control_period = 0.02;
  config.ode_step = 0.001;
  AnalyticTwin twin(ArmModel{}, config);
  ExpectSameAsInProcess(out, ReplayOpenLoop(twin, ReadTorqueCsv(in), Vector3(0.0, -M_PI / 2, 0.0),
                                            Vector3::Zero()));
}

TEST_F(ArmSimTest, ConfigFileSetsTheModel) {
  const std::string in = Write("in.csv", TorqueCsv(30));
  const std::string cfg = Write("arm.yaml", "arm:\n  mass_scale: [1.0, 1.2, 1.2]\ntwin:\n  ode_step: 0.001\n");
  const std::string out = Path("out.csv");
  ASSERT_EQ(Run("--torques " + in + " --out " + out + " --config " + cfg).exit_code, 0);
  ArmModel model;
  model.mass_scale = Vector3(1.0, 1.2, 1.2);
  TwinConfig config;
  config.ode_step = 0.001;
  OdeTwin twin(model, config);
  ExpectSameAsInProcess(out, ReplayOpenLoop(twin, ReadTorqueCsv(in), Vector3(0.0, -M_PI / 2, 0.0),
                                            Vector3::Zero()));
}

TEST_F(ArmSimTest, MalformedInputNamesTheLineAndWritesNothing) {
  const std::string out = Path("out.csv");
  struct Case {
    std::string csv, needle;
  };
  const Case cases[] = {
      {"tau1,tau3\n0,0\n", "missing column 'tau2'"},
      {"tau1,tau2,tau3\n0,0,0\n0,zero,0\n", "in.csv:3: column 'tau2'"},
      {"tau1,tau2,tau3\n0,0,0\n0,0,0\n0,0,NaN\n", "in.csv:4: column 'tau3'"},
      {"tau1,tau2,tau3\n0,0\n", "in.csv:2: expected 3 fields"},
  };
  for (const Case& c : cases) {
    const std::string in = Write("in.csv", c.csv);
    const Result r = Run("--torques " + in + " --out " + out);
    EXPECT_NE(r.exit_code, 0) << c.csv;
    EXPECT_NE(r.stderr_text.find(c.needle), std::string::npos) << r.stderr_text;
    EXPECT_FALSE(fs::exists(out)) << c.csv;
  }
  for (const auto& entry : fs::directory_iterator(dir_)) {
    EXPECT_EQ(entry.path().string().find(".tmp"), std::string::npos) << entry.path();
  }
}

TEST_F(ArmSimTest, BadOptionsAreClearErrors) {
  const std::string in = Write("in.csv", TorqueCsv(5));
  const std::string out = Path("out.csv");
  Result r = Run("--torques " + in + " --out " + out + " --q0 1,2");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.stderr_text.find("--q0"), std::string::npos) << r.stderr_text;
  r = Run("--torques " + in + " --out " + out + " --qd0 0,nan,0");
  EXPECT_NE(r.stderr_text.find("--qd0"), std::string::npos) << r.stderr_text;
  r = Run("--torques " + in + " --out " + out + " --ode-step 0.003");
  EXPECT_NE(r.stderr_text.find("twin.ode_step"), std::string::npos) << r.stderr_text;
  r = Run("--torques " + in + " --out " + out + " --model mujoco");
  EXPECT_NE(r.exit_code, 0);
  r = Run("--torques " + Path("missing.csv") + " --out " + out);
  EXPECT_NE(r.stderr_text.find("missing.csv"), std::string::npos) << r.stderr_text;
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace armtwin::sim
