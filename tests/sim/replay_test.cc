#include "sim/replay.h"

#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "sim/analytic_twin.h"
#include "sim/csv.h"
#include "test_util.h"

namespace armtwin::sim {
namespace {

using armtwin::testing::CompareMatrices;

TEST(ReplayTest, StatesStartWithTheInitialOneAndHoldEachTorque) {
  AnalyticTwin replayed, stepped;
  const std::vector<Vector3> torques = {{0.0, 0.1, 0.01}, {0.0, -0.1, 0.02}, {1e-4, 0.0, 0.0}};
  const Vector3 q0(0.1, -1.0, 0.2), qd0(0.0, 0.3, 0.0);
  const auto states = ReplayOpenLoop(replayed, torques, q0, qd0);
  ASSERT_EQ(states.size(), 4u);
  EXPECT_EQ(states[0].step, 0);
  EXPECT_TRUE(CompareMatrices(states[0].q, q0, 0.0));
  stepped.Reset(q0, qd0);
  for (std::size_t k = 0; k < torques.size(); ++k) {
    TwinInput input;
    input.torque = torques[k];
    EXPECT_TRUE(CompareMatrices(states[k + 1].q, stepped.Step(input).q, 0.0));
  }
}

TEST(ReplayTest, StateCsvRoundTripsExactly) {
  AnalyticTwin twin;
  const auto states = ReplayOpenLoop(twin, {{0.0, 0.2, 0.03}, {0.0, 0.1, -0.01}},
                                     Vector3(0.3, -0.7, 0.4), Vector3::Zero());
  const std::string path = ::testing::TempDir() + "/states.csv";
  WriteStateCsv(path, states);
  std::ifstream in(path);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header, kStateCsvHeader);
  const Eigen::MatrixXd table =
      ReadCsvColumns(path, {"step", "t", "q1", "q2", "q3", "qd1", "qd2", "qd3", "x", "y", "z"});
  ASSERT_EQ(table.rows(), 3);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(table(k, 0), k);
    EXPECT_TRUE(CompareMatrices(table.row(k).segment<3>(2).transpose(), states[k].q, 0.0));
    EXPECT_TRUE(CompareMatrices(table.row(k).segment<3>(5).transpose(), states[k].qd, 0.0));
    EXPECT_TRUE(CompareMatrices(table.row(k).segment<3>(8).transpose(), states[k].p_WE, 0.0));
  }
}

TEST(ReplayTest, TorqueCsvNeedsItsColumns) {
  const std::string path = ::testing::TempDir() + "/torques.csv";
  std::ofstream(path) << "tau1,tau2\n0,0\n";
  EXPECT_THROW(ReadTorqueCsv(path), CsvError);
  std::ofstream(path) << "tau3,tau1,tau2,note\n3,1,2,7\n";
  const auto torques = ReadTorqueCsv(path);
  ASSERT_EQ(torques.size(), 1u);
  EXPECT_TRUE(CompareMatrices(torques[0], Vector3(1, 2, 3), 0.0));
}

}  // namespace
}  // namespace armtwin::sim
