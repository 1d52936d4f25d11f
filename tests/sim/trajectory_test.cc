#include "sim/trajectory.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "sim/csv.h"
#include "test_util.h"
#include "util/format.h"

namespace armtwin::sim {
namespace {

using armtwin::testing::CompareMatrices;

constexpr double kTwoPi = 2.0 * M_PI;

struct NamedDefault {
  std::string name;
  std::size_t points;
};

const std::vector<NamedDefault>& NamedDefaults() {
  static const std::vector<NamedDefault> kDefaults = {
      {"circle2d", 1000}, {"helix3d", 4000}, {"circle3d", 2000},
      {"curve3d", 2000},  {"curve2d", 2000}, {"cycles:7", 4000},
      {"random:42", 2000},
  };
  return kDefaults;
}

// A fresh path under the test's temporary directory.
std::string TempPath(const std::string& file) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  return ::testing::TempDir() + "armtwin_" + info->name() + "_" + file;
}

// Writes `text` to `path` and returns the path.
std::string WriteFile(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  out.close();
  EXPECT_TRUE(out.good()) << "cannot write " << path;
  return path;
}

// Writes a t,x,y,z CSV of the given positions, one row per `dt`.
std::string WriteCsv(const std::string& path, const std::vector<Vector3>& p, double dt) {
  std::string text = "t,x,y,z\n";
  for (std::size_t k = 0; k < p.size(); ++k) {
    text += util::FormatDouble(static_cast<double>(k) * dt) + "," + util::FormatDouble(p[k].x()) + "," +
            util::FormatDouble(p[k].y()) + "," + util::FormatDouble(p[k].z()) + "\n";
  }
  return WriteFile(path, text);
}

// Expects `f` to throw E with a message containing every one of `parts`.
template <typename E>
void ExpectThrowContaining(const std::function<void()>& f, const std::vector<std::string>& parts) {
  try {
    f();
    ADD_FAILURE() << "no exception thrown";
  } catch (const E& e) {
    const std::string msg = e.what();
    for (const std::string& part : parts) {
      EXPECT_NE(msg.find(part), std::string::npos) << "'" << part << "' not in: " << msg;
    }
  } catch (const std::exception& e) {
    ADD_FAILURE() << "wrong exception type: " << e.what();
  }
}

// Largest |central difference of `f` − `df`| over the interior points.
double MaxCentralDifferenceError(const Trajectory& traj,
                                 const std::function<Vector3(const TrajectoryPoint&)>& f,
                                 const std::function<Vector3(const TrajectoryPoint&)>& df) {
  const double dt = traj.control_period();
  double worst = 0.0;
  for (std::size_t k = 1; k + 1 < traj.size(); ++k) {
    const Vector3 fd = (f(traj.at(k + 1)) - f(traj.at(k - 1))) / (2.0 * dt);
    worst = std::max(worst, (fd - df(traj.at(k))).cwiseAbs().maxCoeff());
  }
  return worst;
}

TEST(TrajectoryTest, EveryNameConstructsWithItsDefaults) {
  const ArmModel model;
  for (const auto& [name, points] : NamedDefaults()) {
    const Trajectory traj = MakeTrajectory(model, name);
    EXPECT_EQ(traj.name(), name);
    EXPECT_EQ(traj.size(), points) << name;
    EXPECT_EQ(traj.control_period(), 0.01) << name;
    ASSERT_EQ(traj.points().size(), traj.size());
    for (std::size_t k = 0; k < traj.size(); ++k) {
      EXPECT_EQ(traj.at(k).t, static_cast<double>(k) * 0.01) << name << " point " << k;
    }
  }
}

TEST(TrajectoryTest, OptionsSetCountAndPeriod) {
  const ArmModel model;
  TrajectoryOptions options;
  options.points = 321;
  options.control_period = 0.005;
  for (const auto& entry : NamedDefaults()) {
    const Trajectory traj = MakeTrajectory(model, entry.name, options);
    EXPECT_EQ(traj.size(), 321u) << entry.name;
    EXPECT_EQ(traj.control_period(), 0.005) << entry.name;
    EXPECT_DOUBLE_EQ(traj.at(320).t, 320 * 0.005) << entry.name;
  }
  // No config can ask for more points than memory holds (a billion would
  // be tens of GB): a million at most.
  options.points = kMaxTrajectoryPoints + 1;
  EXPECT_THROW(MakeTrajectory(model, "helix3d", options), std::invalid_argument);
}

TEST(TrajectoryTest, ForwardKinematicsOfDesiredAnglesIsThePath) {
  const ArmModel model;
  for (const auto& entry : NamedDefaults()) {
    const Trajectory traj = MakeTrajectory(model, entry.name);
    double worst = 0.0;
    for (const TrajectoryPoint& pt : traj.points()) {
      worst = std::max(worst, (ForwardKinematics(model, pt.q) - pt.p_WE).cwiseAbs().maxCoeff());
    }
    EXPECT_LE(worst, 1e-12) << entry.name;
  }
}

TEST(TrajectoryTest, PathsArePeriodicAndStartWhereDocumented) {
  const ArmModel model;
  // Point N would equal point 0: the last point is one step short of it.
  const Trajectory circle = MakeTrajectory(model, "circle2d");
  EXPECT_TRUE(CompareMatrices(circle.at(0).p_WE, Vector3(0.22, 0.0, 0.10), 1e-15));
  const Trajectory helix = MakeTrajectory(model, "helix3d");
  EXPECT_TRUE(CompareMatrices(helix.at(0).p_WE, Vector3(0.22, 0.0, 0.10), 1e-15));
  const Trajectory tilted = MakeTrajectory(model, "circle3d");
  EXPECT_TRUE(CompareMatrices(tilted.at(0).p_WE, Vector3(0.17, 0.06, 0.10), 1e-15));
  // A quarter turn in, the tilted circle is at c + a·e2.
  EXPECT_TRUE(CompareMatrices(tilted.at(500).p_WE,
                              Vector3(0.17 - 0.03, 0.0, 0.10 + 0.06 * std::sqrt(3.0) / 2.0),
                              1e-15));
  for (const auto& entry : NamedDefaults()) {
    const Trajectory traj = MakeTrajectory(model, entry.name);
    const double step = (traj.at(1).p_WE - traj.at(0).p_WE).norm();
    const double closing = (traj.at(0).p_WE - traj.at(traj.size() - 1).p_WE).norm();
    EXPECT_NEAR(closing, step, 0.05 * step) << entry.name;
  }
}

TEST(TrajectoryTest, HelixYawTurnsOnceContinuously) {
  const ArmModel model;
  const Trajectory traj = MakeTrajectory(model, "helix3d");
  const double expected_step = kTwoPi / static_cast<double>(traj.size());
  EXPECT_EQ(traj.at(0).q(0), 0.0);
  double worst = 0.0;
  for (std::size_t k = 1; k < traj.size(); ++k) {
    worst = std::max(worst, std::abs(traj.at(k).q(0) - traj.at(k - 1).q(0) - expected_step));
  }
  EXPECT_LE(worst, 1e-12) << "|Δθ1 − 2π/N| max";
  const double last = traj.at(traj.size() - 1).q(0);
  EXPECT_LT(last, kTwoPi);
  EXPECT_NEAR(last, kTwoPi - expected_step, 1e-12);
}

TEST(TrajectoryTest, Circle2dStaysInTheXzPlane) {
  const ArmModel model;
  const Trajectory traj = MakeTrajectory(model, "circle2d");
  for (const TrajectoryPoint& pt : traj.points()) {
    ASSERT_EQ(pt.q(0), 0.0) << "t = " << pt.t;
    ASSERT_EQ(pt.qd(0), 0.0) << "t = " << pt.t;
    ASSERT_EQ(pt.qdd(0), 0.0) << "t = " << pt.t;
    ASSERT_EQ(pt.p_WE.y(), 0.0) << "t = " << pt.t;
  }
}

struct DifferenceErrors {
  double rate;          // max |central difference of q − q̇| in rad/s
  double acceleration;  // max |central difference of q̇ − q̈| in rad/s²
};

DifferenceErrors CentralDifferenceErrors(const Trajectory& traj) {
  return {MaxCentralDifferenceError(
              traj, [](const TrajectoryPoint& p) { return p.q; },
              [](const TrajectoryPoint& p) { return p.qd; }),
          MaxCentralDifferenceError(
              traj, [](const TrajectoryPoint& p) { return p.qd; },
              [](const TrajectoryPoint& p) { return p.qdd; })};
}

TEST(TrajectoryTest, RatesAgreeWithDifferencesOfAngles) {
  // Central differences over dt = 0.01 s err by about q⃛·dt²/6 for q̇ and
  // q⁗·dt²/6 for q̈, so the tolerance depends on how fast the path is: each
  // is about 10× the residual printed (and observed when this was written).
  struct Case {
    std::string name;
    double rate_tolerance;          // rad/s
    double acceleration_tolerance;  // rad/s²
  };
  const std::vector<Case> cases = {
      {"circle2d", 1e-4, 1e-4},  // observed 7.4e-6, 1.1e-5
      {"helix3d", 2e-4, 3e-4},   // observed 1.5e-5, 2.7e-5
      {"circle3d", 5e-6, 3e-6},  // observed 4.5e-7, 2.3e-7
      {"curve3d", 5e-5, 1e-4},   // observed 5.0e-6, 8.0e-6
      {"curve2d", 3e-5, 3e-5},   // observed 2.5e-6, 2.5e-6
      {"cycles:20", 1e-2, 7e-2}, // observed 9.3e-4, 7.0e-3
      {"random:42", 1e-3, 3e-3}, // observed 7.9e-5, 3.0e-4
  };
  const ArmModel model;
  for (const Case& c : cases) {
    const DifferenceErrors e = CentralDifferenceErrors(MakeTrajectory(model, c.name));
    std::cout << c.name << ": max |FD(q) − q̇| = " << e.rate
              << " rad/s, max |FD(q̇) − q̈| = " << e.acceleration << " rad/s²\n";
    EXPECT_LE(e.rate, c.rate_tolerance) << c.name;
    EXPECT_LE(e.acceleration, c.acceleration_tolerance) << c.name;
  }
}

TEST(TrajectoryTest, DifferenceErrorsShrinkAsDtSquared) {
  // The same paths sampled twice as finely: if q̇ and q̈ are the exact
  // derivatives, the central-difference residual falls by 4.
  const ArmModel model;
  for (const std::string name : {"helix3d", "curve3d", "cycles:20", "random:42"}) {
    const Trajectory coarse = MakeTrajectory(model, name);
    TrajectoryOptions fine_options;
    fine_options.control_period = 0.005;
    fine_options.points = static_cast<int>(2 * coarse.size());
    const Trajectory fine = MakeTrajectory(model, name, fine_options);
    const DifferenceErrors a = CentralDifferenceErrors(coarse);
    const DifferenceErrors b = CentralDifferenceErrors(fine);
    std::cout << name << ": residual ratio dt/(dt/2) " << a.rate / b.rate << " (q̇), "
              << a.acceleration / b.acceleration << " (q̈)\n";
    // Observed 3.9976–3.9999.
    EXPECT_NEAR(a.rate / b.rate, 4.0, 0.03) << name;
    EXPECT_NEAR(a.acceleration / b.acceleration, 4.0, 0.03) << name;
  }
}

TEST(TrajectoryTest, RatesMapToThePathVelocity) {
  // J q̇ is the path's velocity: compare with central differences of p.
  const ArmModel model;
  const Trajectory traj = MakeTrajectory(model, "curve3d");
  const double error = MaxCentralDifferenceError(
      traj, [](const TrajectoryPoint& p) { return p.p_WE; },
      [&](const TrajectoryPoint& p) -> Vector3 { return PositionJacobian(model, p.q) * p.qd; });
  std::cout << "curve3d: max |FD(p) − J q̇| = " << error << " m/s\n";
  EXPECT_LE(error, 6e-6);  // observed 5.6e-7
}

TEST(TrajectoryTest, Cycles5IsHelix3d) {
  const ArmModel model;
  const Trajectory helix = MakeTrajectory(model, "helix3d");
  const Trajectory cycles = MakeTrajectory(model, "cycles:5");
  EXPECT_EQ(cycles.name(), "cycles:5");
  ASSERT_EQ(cycles.size(), helix.size());
  for (std::size_t k = 0; k < helix.size(); ++k) {
    const TrajectoryPoint& a = helix.at(k);
    const TrajectoryPoint& b = cycles.at(k);
    ASSERT_EQ(a.t, b.t) << k;
    ASSERT_TRUE(CompareMatrices(b.p_WE, a.p_WE, 0.0)) << k;
    ASSERT_TRUE(CompareMatrices(b.q, a.q, 0.0)) << k;
    ASSERT_TRUE(CompareMatrices(b.qd, a.qd, 0.0)) << k;
    ASSERT_TRUE(CompareMatrices(b.qdd, a.qdd, 0.0)) << k;
  }
}

TEST(TrajectoryTest, CyclesTracesThePlanarCircleNTimes) {
  const ArmModel model;
  const Trajectory traj = MakeTrajectory(model, "cycles:8");
  // 4000 points and 8 cycles: the planar point repeats every 500 points
  // (radius from the axis and height), while the yaw moves on.
  for (std::size_t k = 0; k < 500; k += 37) {
    const Vector3& a = traj.at(k).p_WE;
    const Vector3& b = traj.at(k + 500).p_WE;
    EXPECT_NEAR(std::hypot(a.x(), a.y()), std::hypot(b.x(), b.y()), 1e-15) << k;
    EXPECT_NEAR(a.z(), b.z(), 1e-15) << k;
    EXPECT_NEAR(traj.at(k + 500).q(0) - traj.at(k).q(0), kTwoPi / 8.0, 1e-12) << k;
  }
  // Every N from 1 to 100 is accepted; the fastest still respects the limits.
  EXPECT_NO_THROW(MakeTrajectory(model, "cycles:1"));
  const Trajectory fastest = MakeTrajectory(model, "cycles:100");
  double max_rate = 0.0;
  for (const TrajectoryPoint& pt : fastest.points()) {
    max_rate = std::max(max_rate, pt.qd.cwiseAbs().maxCoeff());
  }
  std::cout << "cycles:100 max |q̇| = " << max_rate << " rad/s\n";
  EXPECT_LE(max_rate, model.velocity_limit.minCoeff());
}

TEST(TrajectoryTest, ElbowBranchSetsTheSignOfTheta3) {
  const ArmModel model;
  TrajectoryOptions down;
  down.elbow = ElbowBranch::kDown;
  for (const auto& entry : NamedDefaults()) {
    const Trajectory up_traj = MakeTrajectory(model, entry.name);
    const Trajectory down_traj = MakeTrajectory(model, entry.name, down);
    for (std::size_t k = 0; k < up_traj.size(); ++k) {
      ASSERT_LE(up_traj.at(k).q(2), 0.0) << entry.name << " point " << k;
      ASSERT_GE(down_traj.at(k).q(2), 0.0) << entry.name << " point " << k;
      ASSERT_TRUE(CompareMatrices(ForwardKinematics(model, down_traj.at(k).q),
                                  up_traj.at(k).p_WE, 1e-12))
          << entry.name << " point " << k;
    }
  }
}

TEST(TrajectoryTest, RejectsBadNames) {
  const ArmModel model;
  for (const std::string name :
       {"", "circle", "Circle2d", "helix3d ", "cycles:0", "cycles:101", "cycles:abc", "cycles:",
        "cycles:5.5", "cycles:-3", "cycles: 5", "cycles:5x", "cycles:1e1", "cycles:+5",
        "cycles:99999999999"}) {
    EXPECT_THROW(MakeTrajectory(model, name), std::invalid_argument) << "'" << name << "'";
  }
  ExpectThrowContaining<std::invalid_argument>(
      [&] { MakeTrajectory(model, "square"); },
      {"square", "circle2d", "helix3d", "circle3d", "curve3d", "curve2d", "cycles:N"});
  ExpectThrowContaining<std::invalid_argument>([&] { MakeTrajectory(model, "cycles:0"); },
                                               {"cycles:0", "[1, 100]"});
}

TEST(TrajectoryTest, ListsItsNames) {
  const std::vector<std::string> expected = {"circle2d", "helix3d", "circle3d",
                                             "curve3d",  "curve2d", "cycles:N", "random:N"};
  EXPECT_EQ(TrajectoryNames(), expected);
}

TEST(TrajectoryTest, RandomPathsStayInTheirBoxAndFollowTheirNumber) {
  const ArmModel model;
  double r_lo = 1.0, r_hi = 0.0, z_lo = 1.0, z_hi = 0.0, yaw = 0.0;
  for (int n = 0; n < 200; ++n) {
    const Trajectory traj = MakeTrajectory(model, "random:" + std::to_string(n));  // every one reachable
    for (const TrajectoryPoint& pt : traj.points()) {
      const double r = std::hypot(pt.p_WE.x(), pt.p_WE.y());
      r_lo = std::min(r_lo, r);
      r_hi = std::max(r_hi, r);
      z_lo = std::min(z_lo, pt.p_WE.z());
      z_hi = std::max(z_hi, pt.p_WE.z());
      yaw = std::max(yaw, std::abs(pt.q(0)));
    }
  }
  std::cout << "random:0..199: r in [" << r_lo << ", " << r_hi << "] m, z in [" << z_lo << ", " << z_hi
            << "] m, |yaw| <= " << yaw << " rad\n";
  EXPECT_GE(r_lo, 0.10);
  EXPECT_LE(r_hi, 0.23);
  EXPECT_GE(z_lo, 0.03);
  EXPECT_LE(z_hi, 0.17);
  EXPECT_LE(yaw, 0.6);
  // They use the box: not 200 copies of one small curve.
  EXPECT_LT(r_lo, 0.12);
  EXPECT_GT(r_hi, 0.21);
  EXPECT_GT(yaw, 0.4);
  // The same number, the same path; another number, another path.
  const Trajectory a = MakeTrajectory(model, "random:7"), b = MakeTrajectory(model, "random:7");
  const Trajectory c = MakeTrajectory(model, "random:8");
  EXPECT_EQ(a.at(1234).p_WE, b.at(1234).p_WE);
  EXPECT_GT((a.at(1234).p_WE - c.at(1234).p_WE).norm(), 1e-3);
  // A range in a list stands for its paths; other names for themselves.
  EXPECT_EQ(ExpandTrajectoryName("random:3..5"), (std::vector<std::string>{"random:3", "random:4", "random:5"}));
  EXPECT_EQ(ExpandTrajectoryName("random:9..9"), std::vector<std::string>{"random:9"});
  EXPECT_EQ(ExpandTrajectoryName("cycles:4"), std::vector<std::string>{"cycles:4"});
  for (const std::string bad : {"random:", "random:-1", "random:x", "random:1.5", "random:3..", "random:..3"}) {
    EXPECT_THROW(MakeTrajectory(model, bad), std::invalid_argument) << bad;
  }
  for (const std::string bad : {"random:5..3", "random:1..1001", "random:a..3", "random:1..b"}) {
    EXPECT_THROW(ExpandTrajectoryName(bad), std::invalid_argument) << bad;
  }
}

TEST(TrajectoryTest, RejectsBadOptions) {
  const ArmModel model;
  TrajectoryOptions options;
  options.points = -1;
  EXPECT_THROW(MakeTrajectory(model, "circle2d", options), std::invalid_argument);
  for (double dt : {0.0, -0.01, std::nan(""), HUGE_VAL}) {
    TrajectoryOptions bad;
    bad.control_period = dt;
    EXPECT_THROW(MakeTrajectory(model, "circle2d", bad), std::invalid_argument) << dt;
    EXPECT_THROW(LoadTrajectoryCsv(model, "unused.csv", bad), std::invalid_argument) << dt;
  }
}

TEST(TrajectoryTest, ErrorsNameTheTrajectoryAndThePoint) {
  {
    // A shorter forearm: reach [0.12, 0.22] m, the circle spans 0.111–0.231.
    ArmModel model;
    model.link_length(2) = 0.05;
    ExpectThrowContaining<UnreachableError>([&] { MakeTrajectory(model, "circle2d"); },
                                            {"circle2d", "point 0", "unreachable"});
  }
  {
    ArmModel model;
    model.position_max(0) = 1.0;  // the helix's yaw passes 1 rad at point 637
    ExpectThrowContaining<UnreachableError>([&] { MakeTrajectory(model, "helix3d"); },
                                            {"helix3d", "point 637", "joint 1"});
  }
  {
    ArmModel model;
    model.velocity_limit = Vector3::Constant(0.1);
    ExpectThrowContaining<UnreachableError>([&] { MakeTrajectory(model, "cycles:40"); },
                                            {"cycles:40", "point 0", "rate"});
  }
}

TEST(TrajectoryTest, ConstructorAndAccessorCheckTheirArguments) {
  EXPECT_THROW(Trajectory("empty", 0.01, {}), std::invalid_argument);
  EXPECT_THROW(Trajectory("bad", 0.0, {TrajectoryPoint{}}), std::invalid_argument);
  const Trajectory one("one", 0.01, {TrajectoryPoint{}});
  EXPECT_EQ(one.size(), 1u);
  EXPECT_NO_THROW(one.at(0));
  ExpectThrowContaining<std::out_of_range>([&] { one.at(1); }, {"1", "size 1"});
}

TEST(TrajectoryTest, CsvOfCircle2dReproducesIt) {
  const ArmModel model;
  const Trajectory expected = MakeTrajectory(model, "circle2d");
  std::vector<Vector3> p;
  for (const TrajectoryPoint& pt : expected.points()) p.push_back(pt.p_WE);
  const std::string path = WriteCsv(TempPath("circle2d.csv"), p, 0.01);
  const Trajectory loaded = LoadTrajectoryCsv(model, path);
  EXPECT_EQ(loaded.name(), path);
  EXPECT_EQ(loaded.control_period(), 0.01);
  ASSERT_EQ(loaded.size(), expected.size());
  double q_error = 0.0, qd_error = 0.0, qdd_error = 0.0;
  for (std::size_t k = 0; k < loaded.size(); ++k) {
    EXPECT_EQ(loaded.at(k).t, expected.at(k).t);
    EXPECT_TRUE(CompareMatrices(loaded.at(k).p_WE, expected.at(k).p_WE, 0.0));
    q_error = std::max(q_error, (loaded.at(k).q - expected.at(k).q).cwiseAbs().maxCoeff());
    qd_error = std::max(qd_error, (loaded.at(k).qd - expected.at(k).qd).cwiseAbs().maxCoeff());
    qdd_error =
        std::max(qdd_error, (loaded.at(k).qdd - expected.at(k).qdd).cwiseAbs().maxCoeff());
  }
  std::cout << "CSV circle2d: max |Δq| = " << q_error << " rad, max |Δq̇| = " << qd_error
            << " rad/s, max |Δq̈| = " << qdd_error << " rad/s²\n";
  EXPECT_LE(q_error, 1e-9);
  // Second-order differences over dt = 0.01 s against the exact rates:
  // observed 7.4e-6 rad/s and 6.1e-6 rad/s².
  EXPECT_LE(qd_error, 1e-4);
  EXPECT_LE(qdd_error, 1e-4);
}

// Joint paths q(t) = a + b t + c t² + d t³ sampled into a CSV through the
// forward kinematics, to test the difference stencils exactly.
struct Polynomial {
  Vector3 a, b, c, d;
  Vector3 Q(double t) const { return a + t * (b + t * (c + t * d)); }
  Vector3 Qd(double t) const { return b + t * (2.0 * c + 3.0 * t * d); }
  Vector3 Qdd(double t) const { return 2.0 * c + 6.0 * t * d; }
};

Trajectory LoadPolynomial(const ArmModel& model, const Polynomial& poly, int rows,
                          const std::string& file) {
  std::vector<Vector3> p;
  for (int k = 0; k < rows; ++k) p.push_back(ForwardKinematics(model, poly.Q(0.01 * k)));
  return LoadTrajectoryCsv(model, WriteCsv(TempPath(file), p, 0.01));
}

TEST(TrajectoryTest, CsvStencilsAreExactOnPolynomials) {
  const ArmModel model;
  Polynomial quadratic{Vector3(0.2, 0.3, -1.2), Vector3(0.5, -0.4, 0.6),
                       Vector3(0.3, 0.2, -0.5), Vector3::Zero()};
  Polynomial cubic = quadratic;
  cubic.d = Vector3(1.0, -2.0, 1.5);
  // Roundoff of q (≈1e-16) grows by 1/dt in q̇ and 1/dt² in q̈.
  for (int rows : {3, 4, 10}) {
    const Trajectory traj = LoadPolynomial(model, quadratic, rows, "quadratic.csv");
    ASSERT_EQ(traj.size(), static_cast<std::size_t>(rows));
    for (std::size_t k = 0; k < traj.size(); ++k) {
      const double t = traj.at(k).t;
      EXPECT_TRUE(CompareMatrices(traj.at(k).q, quadratic.Q(t), 1e-13)) << rows << " " << k;
      EXPECT_TRUE(CompareMatrices(traj.at(k).qd, quadratic.Qd(t), 1e-11)) << rows << " " << k;
      EXPECT_TRUE(CompareMatrices(traj.at(k).qdd, quadratic.Qdd(t), 1e-9)) << rows << " " << k;
    }
  }
  // The q̈ stencils (central and 4-point one-sided) are exact on cubics.
  const Trajectory traj = LoadPolynomial(model, cubic, 10, "cubic.csv");
  for (std::size_t k = 0; k < traj.size(); ++k) {
    EXPECT_TRUE(CompareMatrices(traj.at(k).qdd, cubic.Qdd(traj.at(k).t), 1e-9)) << k;
  }
  // q̇ is second order: error d·dt² inside, 2·d·dt² at the ends.
  EXPECT_TRUE(CompareMatrices(traj.at(5).qd - cubic.Qd(0.05), cubic.d * 1e-4, 1e-11));
  EXPECT_TRUE(CompareMatrices(traj.at(0).qd - cubic.Qd(0.0), -2.0 * cubic.d * 1e-4, 1e-11));
}

TEST(TrajectoryTest, CsvAcceptsExtraColumnsInAnyOrder) {
  const ArmModel model;
  const std::string path = WriteFile(TempPath("extra.csv"),
                                     "label,z,y,x,t\n"
                                     "0,0.1,0,0.2,0\n"
                                     "1,0.1,0.001,0.2,0.01\n"
                                     "2,0.1,0.002,0.2,0.02\n");
  const Trajectory traj = LoadTrajectoryCsv(model, path);
  ASSERT_EQ(traj.size(), 3u);
  EXPECT_TRUE(CompareMatrices(traj.at(2).p_WE, Vector3(0.2, 0.002, 0.1), 0.0));
  EXPECT_TRUE(CompareMatrices(ForwardKinematics(model, traj.at(1).q), traj.at(1).p_WE, 1e-15));
}

TEST(TrajectoryTest, CsvUnreachablePointNamesTheLine) {
  const ArmModel model;
  const std::string path = WriteFile(TempPath("unreachable.csv"),
                                     "t,x,y,z\n"
                                     "0,0.2,0,0.1\n"
                                     "0.01,0.2,0,0.1\n"
                                     "0.02,1,0,0\n"
                                     "0.03,0.2,0,0.1\n");
  ExpectThrowContaining<UnreachableError>([&] { LoadTrajectoryCsv(model, path); },
                                          {path, "line 4", "unreachable"});
  // A point on the joint-1 axis (reachable, but the yaw is undefined there).
  const std::string axis = WriteFile(TempPath("axis.csv"),
                                     "t,x,y,z\n"
                                     "0,0.2,0,0.1\n"
                                     "0.01,0.0005,0,0.2\n"
                                     "0.02,0.2,0,0.1\n");
  ExpectThrowContaining<UnreachableError>([&] { LoadTrajectoryCsv(model, axis); },
                                          {"line 3", "joint-1 axis"});
}

TEST(TrajectoryTest, CsvTooFastNamesTheLine) {
  ArmModel model;
  model.velocity_limit = Vector3::Constant(1.0);
  // The yaw jumps 0.1 rad between lines 4 and 5: 5 rad/s by central
  // differences on both lines.
  std::vector<Vector3> p;
  for (double yaw : {0.0, 0.0, 0.0, 0.1, 0.1, 0.1}) {
    p.push_back(Vector3(0.2 * std::cos(yaw), 0.2 * std::sin(yaw), 0.1));
  }
  const std::string path = WriteCsv(TempPath("fast.csv"), p, 0.01);
  ExpectThrowContaining<UnreachableError>([&] { LoadTrajectoryCsv(model, path); },
                                          {path, "line 4", "joint 1 rate"});
}

TEST(TrajectoryTest, CsvRejectsWrongTimeSteps) {
  const ArmModel model;
  const std::string path = WriteFile(TempPath("spacing.csv"),
                                     "t,x,y,z\n"
                                     "0,0.2,0,0.1\n"
                                     "0.01,0.2,0,0.1\n"
                                     "0.03,0.2,0,0.1\n"
                                     "0.04,0.2,0,0.1\n");
  ExpectThrowContaining<CsvError>([&] { LoadTrajectoryCsv(model, path); },
                                  {path + ":4:", "line 4", "0.02"});
  // Within 1e-6 s is accepted; a different control period is not.
  const std::string jitter = WriteFile(TempPath("jitter.csv"),
                                       "t,x,y,z\n"
                                       "0,0.2,0,0.1\n"
                                       "0.0100005,0.2,0,0.1\n"
                                       "0.02,0.2,0,0.1\n");
  EXPECT_NO_THROW(LoadTrajectoryCsv(model, jitter));
  TrajectoryOptions options;
  options.control_period = 0.005;
  EXPECT_THROW(LoadTrajectoryCsv(model, jitter, options), CsvError);
}

TEST(TrajectoryTest, CsvRejectsFewerThanThreeRows) {
  const ArmModel model;
  const std::string path = WriteFile(TempPath("short.csv"),
                                     "t,x,y,z\n"
                                     "0,0.2,0,0.1\n"
                                     "0.01,0.2,0,0.1\n");
  ExpectThrowContaining<CsvError>([&] { LoadTrajectoryCsv(model, path); },
                                  {path, "at least 3", "got 2"});
  const std::string header_only = WriteFile(TempPath("header.csv"), "t,x,y,z\n");
  EXPECT_THROW(LoadTrajectoryCsv(model, header_only), CsvError);
}

TEST(TrajectoryTest, CsvFormatErrorsComeFromTheReader) {
  const ArmModel model;
  const std::string missing = WriteFile(TempPath("missing.csv"), "t,x,z\n0,0.2,0.1\n");
  EXPECT_THROW(LoadTrajectoryCsv(model, missing), CsvError);
  EXPECT_THROW(LoadTrajectoryCsv(model, TempPath("does_not_exist.csv")), CsvError);
}

}  // namespace
}  // namespace armtwin::sim
