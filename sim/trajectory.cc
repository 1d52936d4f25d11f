#include "sim/trajectory.h"

#include <array>
#include <charconv>
#include <cstdint>
#include <cmath>
#include <functional>
#include <iomanip>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <utility>

#include <Eigen/LU>

#include "sim/csv.h"

namespace armtwin::sim {
namespace {

constexpr double kTwoPi = 2.0 * M_PI;

// The planar circle of circle2d and the 3D helices, in the yawed vertical
// half-plane: r = kCircleCenterR + kCircleRadius cos φ, z = kCircleCenterZ +
// kCircleRadius sin φ. Seen from the shoulder at (0, 0, l1 = 0.04) it spans
// distances 0.111–0.231 m, well inside the reach [|l2 − l3|, l2 + l3] =
// [0.038, 0.302] m and away from the stretched-arm singularity at 0.302 m.
constexpr double kCircleCenterR = 0.16;
constexpr double kCircleCenterZ = 0.10;
constexpr double kCircleRadius = 0.06;

// circle3d: centre, radius and the plane's in-plane axes e1 = (0, 1, 0) and
// e2 = (−sin 30°, 0, cos 30°): a circle tilted 30° back from vertical, so it
// needs the yaw joint. Distances 0.12–0.24 m from the shoulder.
constexpr double kTiltedCenterX = 0.17;
constexpr double kTiltedCenterZ = 0.10;
constexpr double kTiltedRadius = 0.06;
constexpr double kTiltSin = 0.5;
constexpr double kTiltCos = 0.86602540378443864676;  // √3/2

// curve3d: p = (0.17 + 0.04 sin 2s, 0.08 sin s, 0.10 + 0.04 sin 3s).
constexpr double kLissajousCenterX = 0.17;
constexpr double kLissajousCenterZ = 0.10;
constexpr double kLissajousAmplitudeX = 0.04;
constexpr double kLissajousAmplitudeY = 0.08;
constexpr double kLissajousAmplitudeZ = 0.04;

// curve2d: p = (0.16 + 0.06 sin s, 0, 0.10 + 0.04 sin 2s), a figure-eight.
constexpr double kEightCenterX = 0.16;
constexpr double kEightCenterZ = 0.10;
constexpr double kEightAmplitudeX = 0.06;
constexpr double kEightAmplitudeZ = 0.04;

constexpr int kCircle2dPoints = 1000;
constexpr int kHelixPoints = 4000;
constexpr int kShapePoints = 2000;
constexpr int kHelixCycles = 5;
constexpr int kMaxCycles = 100;
constexpr char kCyclesPrefix[] = "cycles:";
constexpr char kRandomPrefix[] = "random:";
constexpr int kRandomPoints = 2000;

// random:N: the tip in the yawed vertical half-plane, (r, ψ, z) each a sum
// of three harmonics of a base frequency m / episode (m in 1–3), with
// amplitudes and phases drawn from N. Its ranges hold every point inside
// the box the suite's paths use (r in [0.10, 0.23] m from the yaw axis, z
// in [0.03, 0.17] m, |ψ| ≤ 0.6 rad), well inside the reach.
constexpr double kRandomRMin = 0.10, kRandomRMax = 0.23;
constexpr double kRandomZMin = 0.03, kRandomZMax = 0.17;
constexpr double kRandomMaxAmplitude = 0.06;  // m, per coordinate
constexpr double kRandomMinAmplitude = 0.02;  // m
constexpr double kRandomMaxYaw = 0.6;          // rad
constexpr int kRandomHarmonics = 3;
constexpr int kRandomMaxBaseCycles = 3;

// Below these the Jacobian is close to singular: |sin θ3| (stretched or
// folded elbow) and the tip's distance from the joint-1 axis, in m.
constexpr double kMinSinElbow = 1e-3;
constexpr double kMinAxisDistance = 1e-3;

// Tolerance on the time step between CSV rows, in s.
constexpr double kCsvTimeTolerance = 1e-6;

// A Cartesian sample of a path and its time derivatives, in m, m/s, m/s².
struct PathSample {
  Vector3 p = Vector3::Zero();
  Vector3 pd = Vector3::Zero();
  Vector3 pdd = Vector3::Zero();
};

using PathFunction = std::function<PathSample(double t)>;

// The planar circle traced `cycles` times over `period` while the base yaws
// at `yaw_rate` (rad/s): circle2d with yaw_rate 0, the helices with one turn
// an episode.
PathFunction YawedCircle(double period, int cycles, double yaw_rate) {
  const double w = kTwoPi * cycles / period;
  return [w, w_yaw = yaw_rate](double t) {
    const double phi = w * t, psi = w_yaw * t;
    const double cphi = std::cos(phi), sphi = std::sin(phi);
    const double cpsi = std::cos(psi), spsi = std::sin(psi);
    const double r = kCircleCenterR + kCircleRadius * cphi;
    const double r_d = -kCircleRadius * w * sphi;
    const double r_dd = -kCircleRadius * w * w * cphi;
    PathSample s;
    s.p = Vector3(r * cpsi, r * spsi, kCircleCenterZ + kCircleRadius * sphi);
    s.pd = Vector3(r_d * cpsi - r * w_yaw * spsi, r_d * spsi + r * w_yaw * cpsi,
                   kCircleRadius * w * cphi);
    s.pdd = Vector3(r_dd * cpsi - 2.0 * r_d * w_yaw * spsi - r * w_yaw * w_yaw * cpsi,
                    r_dd * spsi + 2.0 * r_d * w_yaw * cpsi - r * w_yaw * w_yaw * spsi,
                    -kCircleRadius * w * w * sphi);
    return s;
  };
}

// SplitMix64 (Steele, Lea and Flood, 2014): the same numbers from the same
// N on every build and standard library, unlike <random>'s distributions.
class PathDraws {
 public:
  explicit PathDraws(std::uint64_t seed) : state_(seed) {}
  // Uniform in [lo, hi).
  double Uniform(double lo, double hi) {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return lo + (hi - lo) * static_cast<double>(z >> 11) * 0x1.0p-53;
  }

 private:
  std::uint64_t state_;
};

// x(t) = centre + Σ_k a_k sin(k w t + φ_k), its rate and acceleration.
struct Harmonics {
  double centre = 0.0;
  double w = 0.0;
  std::array<double, kRandomHarmonics> a{}, phase{};

  // Draws amplitudes summing to `total` and uniform phases.
  static Harmonics Draw(PathDraws& d, double centre, double total, double w) {
    Harmonics h;
    h.centre = centre;
    h.w = w;
    double sum = 0.0;
    for (int k = 0; k < kRandomHarmonics; ++k) sum += (h.a[k] = d.Uniform(0.05, 1.0));
    for (int k = 0; k < kRandomHarmonics; ++k) {
      h.a[k] *= total / sum;
      h.phase[k] = d.Uniform(0.0, kTwoPi);
    }
    return h;
  }
  void At(double t, double* x, double* xd, double* xdd) const {
    *x = centre;
    *xd = *xdd = 0.0;
    for (int k = 0; k < kRandomHarmonics; ++k) {
      const double wk = (k + 1) * w, arg = wk * t + phase[k];
      *x += a[k] * std::sin(arg);
      *xd += a[k] * wk * std::cos(arg);
      *xdd -= a[k] * wk * wk * std::sin(arg);
    }
  }
};

// One coordinate's centre and amplitude within [lo, hi].
Harmonics DrawCoordinate(PathDraws& d, double lo, double hi, double w) {
  const double amplitude = d.Uniform(kRandomMinAmplitude, kRandomMaxAmplitude);
  const double centre = d.Uniform(lo + amplitude, hi - amplitude);
  return Harmonics::Draw(d, centre, amplitude, w);
}

PathFunction RandomPath(double period, std::uint64_t seed) {
  PathDraws d(seed);
  const int base_cycles = 1 + static_cast<int>(d.Uniform(0.0, kRandomMaxBaseCycles));
  const double w = kTwoPi * base_cycles / period;
  const Harmonics r = DrawCoordinate(d, kRandomRMin, kRandomRMax, w);
  const Harmonics z = DrawCoordinate(d, kRandomZMin, kRandomZMax, w);
  const Harmonics yaw = Harmonics::Draw(d, 0.0, d.Uniform(0.0, kRandomMaxYaw), w);
  return [r, z, yaw](double t) {
    double rr, rd, rdd, zz, zd, zdd, psi, psid, psidd;
    r.At(t, &rr, &rd, &rdd);
    z.At(t, &zz, &zd, &zdd);
    yaw.At(t, &psi, &psid, &psidd);
    const double c = std::cos(psi), s = std::sin(psi);
    PathSample out;
    out.p = Vector3(rr * c, rr * s, zz);
    out.pd = Vector3(rd * c - rr * psid * s, rd * s + rr * psid * c, zd);
    out.pdd = Vector3(rdd * c - 2.0 * rd * psid * s - rr * psidd * s - rr * psid * psid * c,
                      rdd * s + 2.0 * rd * psid * c + rr * psidd * c - rr * psid * psid * s, zdd);
    return out;
  };
}

PathFunction TiltedCircle(double period) {
  const double w = kTwoPi / period;
  return [w](double t) {
    const double c = std::cos(w * t), s = std::sin(w * t);
    const Vector3 center(kTiltedCenterX, 0.0, kTiltedCenterZ);
    const Vector3 e1(0.0, 1.0, 0.0), e2(-kTiltSin, 0.0, kTiltCos);
    PathSample out;
    out.p = center + kTiltedRadius * (c * e1 + s * e2);
    out.pd = kTiltedRadius * w * (-s * e1 + c * e2);
    out.pdd = -kTiltedRadius * w * w * (c * e1 + s * e2);
    return out;
  };
}

PathFunction Lissajous(double period) {
  const double w = kTwoPi / period;
  return [w](double t) {
    const double s = w * t;
    const double ax = kLissajousAmplitudeX, ay = kLissajousAmplitudeY, az = kLissajousAmplitudeZ;
    PathSample out;
    out.p = Vector3(kLissajousCenterX + ax * std::sin(2.0 * s), ay * std::sin(s),
                    kLissajousCenterZ + az * std::sin(3.0 * s));
    out.pd = w * Vector3(2.0 * ax * std::cos(2.0 * s), ay * std::cos(s),
                         3.0 * az * std::cos(3.0 * s));
    out.pdd = -w * w * Vector3(4.0 * ax * std::sin(2.0 * s), ay * std::sin(s),
                               9.0 * az * std::sin(3.0 * s));
    return out;
  };
}

PathFunction FigureEight(double period) {
  const double w = kTwoPi / period;
  return [w](double t) {
    const double s = w * t;
    const double ax = kEightAmplitudeX, az = kEightAmplitudeZ;
    PathSample out;
    out.p = Vector3(kEightCenterX + ax * std::sin(s), 0.0, kEightCenterZ + az * std::sin(2.0 * s));
    out.pd = w * Vector3(ax * std::cos(s), 0.0, 2.0 * az * std::cos(2.0 * s));
    out.pdd = -w * w * Vector3(ax * std::sin(s), 0.0, 4.0 * az * std::sin(2.0 * s));
    return out;
  };
}

// Names a point in error messages: "trajectory 'helix3d' point 17 at
// p = (…) m" or "trajectory 'path.csv' line 19 at p = (…) m".
struct PointLabel {
  const std::string& trajectory;
  const char* kind;  // "point" or "line"
  std::size_t number;
};

std::string Describe(const PointLabel& label, const Vector3& p) {
  std::ostringstream out;
  out << "trajectory '" << label.trajectory << "' " << label.kind << " " << label.number
      << " at p = (" << p.x() << ", " << p.y() << ", " << p.z() << ") m";
  return out.str();
}

// Inverse kinematics of one point with the workspace checks, rethrowing
// with the point's label.
Vector3 SolvePoint(const ArmModel& model, const Vector3& p, ElbowBranch elbow,
                   double q1_reference, const PointLabel& label) {
  Vector3 q;
  try {
    q = InverseKinematics(model, p, elbow, q1_reference);
  } catch (const UnreachableError& e) {
    throw UnreachableError(Describe(label, p) + ": " + e.what());
  }
  const double axis_distance = std::hypot(p.x(), p.y());
  if (axis_distance < kMinAxisDistance) {
    std::ostringstream msg;
    msg << Describe(label, p) << ": it is " << axis_distance
        << " m from the joint-1 axis, closer than " << kMinAxisDistance
        << " m (singular Jacobian)";
    throw UnreachableError(msg.str());
  }
  if (std::abs(std::sin(q(2))) < kMinSinElbow) {
    std::ostringstream msg;
    msg << Describe(label, p) << ": the elbow angle θ3 = " << q(2)
        << " rad is within |sin θ3| < " << kMinSinElbow
        << " of the stretched or folded singularity";
    throw UnreachableError(msg.str());
  }
  for (int i = 0; i < kNumJoints; ++i) {
    if (q(i) < model.position_min(i) || q(i) > model.position_max(i)) {
      std::ostringstream msg;
      msg << Describe(label, p) << ": joint " << i + 1 << " angle " << q(i)
          << " rad is outside the limits [" << model.position_min(i) << ", "
          << model.position_max(i) << "] rad";
      throw UnreachableError(msg.str());
    }
  }
  return q;
}

void CheckRates(const ArmModel& model, const Vector3& p, const Vector3& qd,
                const PointLabel& label) {
  for (int i = 0; i < kNumJoints; ++i) {
    if (!std::isfinite(qd(i)) || std::abs(qd(i)) > model.velocity_limit(i)) {
      std::ostringstream msg;
      msg << Describe(label, p) << ": joint " << i + 1 << " rate " << qd(i)
          << " rad/s exceeds the limit " << model.velocity_limit(i) << " rad/s";
      throw UnreachableError(msg.str());
    }
  }
}

void CheckControlPeriod(double control_period) {
  if (!std::isfinite(control_period) || control_period <= 0.0) {
    std::ostringstream msg;
    msg << "trajectory control_period (" << control_period << " s) must be finite and > 0";
    throw std::invalid_argument(msg.str());
  }
}

std::string KnownNames() {
  std::string out;
  for (const std::string& n : TrajectoryNames()) out += (out.empty() ? "" : ", ") + n;
  return out;
}

// Reads `digits` as a whole integer (digits only: no sign, space or
// suffix) into *value; false if they are not one or it does not fit.
template <typename T>
bool ParseWholeNumber(const std::string& digits, T* value) {
  const char* first = digits.data();
  const char* last = first + digits.size();
  const auto [end, ec] = std::from_chars(first, last, *value);
  return !digits.empty() && ec == std::errc() && end == last;
}

// Parses the N of "cycles:N": digits only, 1 ≤ N ≤ kMaxCycles.
int ParseCycles(const std::string& name) {
  int cycles = 0;
  if (!ParseWholeNumber(name.substr(sizeof(kCyclesPrefix) - 1), &cycles) || cycles < 1 || cycles > kMaxCycles) {
    std::ostringstream msg;
    msg << "trajectory '" << name << "': cycles:N needs an integer N in [1, " << kMaxCycles
        << "]";
    throw std::invalid_argument(msg.str());
  }
  return cycles;
}

// Parses the digits of "random:N" (or of one end of "random:A..B") as N.
std::uint64_t ParseRandomSeed(const std::string& name, const std::string& digits) {
  std::uint64_t seed = 0;
  if (!ParseWholeNumber(digits, &seed)) {
    throw std::invalid_argument("trajectory '" + name +
                                "': random:N needs a non-negative integer N (random:A..B in a trajectory_mix)");
  }
  return seed;
}

// Samples `path` at t_k = k·dt and maps every sample to joint space with the
// exact rates q̇ = J⁻¹ṗ and accelerations q̈ = J⁻¹(p̈ − J̇q̇).
Trajectory SamplePath(const ArmModel& model, const std::string& name, const PathFunction& path,
                      int count, const TrajectoryOptions& options) {
  const double dt = options.control_period;
  std::vector<TrajectoryPoint> points(static_cast<std::size_t>(count));
  double q1_reference = 0.0;
  for (std::size_t k = 0; k < points.size(); ++k) {
    TrajectoryPoint& pt = points[k];
    pt.t = static_cast<double>(k) * dt;
    const PathSample s = path(pt.t);
    const PointLabel label{name, "point", k};
    pt.p_WE = s.p;
    pt.q = SolvePoint(model, s.p, options.elbow, q1_reference, label);
    q1_reference = pt.q(0);
    const Eigen::PartialPivLU<Matrix3> lu(PositionJacobian(model, pt.q));
    pt.qd = lu.solve(s.pd);
    CheckRates(model, s.p, pt.qd, label);
    pt.qdd = lu.solve(s.pdd - EndEffectorBiasAcceleration(model, pt.q, pt.qd));
  }
  return Trajectory(name, dt, std::move(points));
}

}  // namespace

Trajectory::Trajectory(std::string name, double control_period,
                       std::vector<TrajectoryPoint> points)
    : name_(std::move(name)), control_period_(control_period), points_(std::move(points)) {
  if (points_.empty()) {
    throw std::invalid_argument("trajectory '" + name_ + "' has no points");
  }
  CheckControlPeriod(control_period_);
}

const TrajectoryPoint& Trajectory::at(std::size_t k) const {
  if (k >= points_.size()) {
    std::ostringstream msg;
    msg << "trajectory '" << name_ << "': point " << k << " out of range (size " << points_.size()
        << ")";
    throw std::out_of_range(msg.str());
  }
  return points_[k];
}

std::vector<std::string> TrajectoryNames() {
  return {"circle2d", "helix3d", "circle3d", "curve3d", "curve2d", "cycles:N", "random:N"};
}

std::vector<std::string> ExpandTrajectoryName(const std::string& name) {
  const std::size_t dots = name.find("..");
  if (name.rfind(kRandomPrefix, 0) != 0 || dots == std::string::npos) return {name};
  const std::size_t start = sizeof(kRandomPrefix) - 1;
  const std::uint64_t a = ParseRandomSeed(name, name.substr(start, dots - start));
  const std::uint64_t b = ParseRandomSeed(name, name.substr(dots + 2));
  if (b < a || b - a >= kMaxRandomRange) {
    throw std::invalid_argument("trajectory '" + name + "': random:A..B needs A <= B and at most " +
                                std::to_string(kMaxRandomRange) + " paths");
  }
  std::vector<std::string> names;
  for (std::uint64_t n = a; n <= b; ++n) names.push_back(kRandomPrefix + std::to_string(n));
  return names;
}

Trajectory MakeTrajectory(const ArmModel& model, const std::string& name,
                          const TrajectoryOptions& options) {
  CheckControlPeriod(options.control_period);
  if (options.points < 0 || options.points > kMaxTrajectoryPoints) {
    throw std::invalid_argument("trajectory points (" + std::to_string(options.points) + ") must be in [0, " +
                                std::to_string(kMaxTrajectoryPoints) + "] (0 takes the default)");
  }
  const auto count = [&](int default_points) {
    return options.points > 0 ? options.points : default_points;
  };
  const auto period = [&](int n) { return n * options.control_period; };

  if (name == "circle2d") {
    const int n = count(kCircle2dPoints);
    return SamplePath(model, name, YawedCircle(period(n), 1, 0.0), n, options);
  }
  const bool is_cycles = name.rfind(kCyclesPrefix, 0) == 0;
  if (name == "helix3d" || is_cycles) {
    const int cycles = is_cycles ? ParseCycles(name) : kHelixCycles;
    const int n = count(kHelixPoints);
    const double episode = period(n);
    return SamplePath(model, name, YawedCircle(episode, cycles, kTwoPi / episode), n, options);
  }
  if (name.rfind(kRandomPrefix, 0) == 0) {
    const std::uint64_t seed = ParseRandomSeed(name, name.substr(sizeof(kRandomPrefix) - 1));
    const int n = count(kRandomPoints);
    return SamplePath(model, name, RandomPath(period(n), seed), n, options);
  }
  if (name == "circle3d") {
    const int n = count(kShapePoints);
    return SamplePath(model, name, TiltedCircle(period(n)), n, options);
  }
  if (name == "curve3d") {
    const int n = count(kShapePoints);
    return SamplePath(model, name, Lissajous(period(n)), n, options);
  }
  if (name == "curve2d") {
    const int n = count(kShapePoints);
    return SamplePath(model, name, FigureEight(period(n)), n, options);
  }
  throw std::invalid_argument("unknown trajectory '" + name + "' (known: " + KnownNames() + ")");
}

Trajectory LoadTrajectoryCsv(const ArmModel& model, const std::string& path,
                             const TrajectoryOptions& options) {
  CheckControlPeriod(options.control_period);
  const double dt = options.control_period;
  std::vector<int> lines;
  const Eigen::MatrixXd rows = ReadCsvColumns(path, {"t", "x", "y", "z"}, &lines);
  const auto n = static_cast<std::size_t>(rows.rows());
  // The file line of data row i (blank lines are skipped by the reader).
  const auto line_of = [&lines](std::size_t i) { return static_cast<std::size_t>(lines[i]); };
  if (n < 3) {
    std::ostringstream msg;
    msg << path << ":" << (n > 0 ? line_of(n - 1) : 1) << ": a trajectory needs at least 3 data rows, got " << n;
    throw CsvError(msg.str());
  }
  for (std::size_t i = 1; i < n; ++i) {
    const auto r = static_cast<Eigen::Index>(i);
    const double step = rows(r, 0) - rows(r - 1, 0);
    if (!(std::abs(step - dt) <= kCsvTimeTolerance)) {
      std::ostringstream msg;
      msg << std::setprecision(10) << path << ":" << line_of(i) << ": t advances by " << step
          << " s from line " << line_of(i - 1) << " to line " << line_of(i) << ", expected the "
          << "control period " << dt << " s within " << kCsvTimeTolerance << " s";
      throw CsvError(msg.str());
    }
  }

  std::vector<TrajectoryPoint> points(n);
  double q1_reference = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const auto r = static_cast<Eigen::Index>(i);
    TrajectoryPoint& pt = points[i];
    pt.t = static_cast<double>(i) * dt;
    pt.p_WE = Vector3(rows(r, 1), rows(r, 2), rows(r, 3));
    pt.q = SolvePoint(model, pt.p_WE, options.elbow, q1_reference, {path, "line", line_of(i)});
    q1_reference = pt.q(0);
  }

  // Second-order differences: central inside, one-sided at both ends (the
  // 4-point one-sided q̈ needs 4 rows; with 3 the 3-point stencil is used).
  const auto q = [&](std::size_t i) -> const Vector3& { return points[i].q; };
  const double dt2 = dt * dt;
  const std::size_t last = n - 1;
  for (std::size_t i = 1; i < last; ++i) {
    points[i].qd = (q(i + 1) - q(i - 1)) / (2.0 * dt);
    points[i].qdd = (q(i + 1) - 2.0 * q(i) + q(i - 1)) / dt2;
  }
  points[0].qd = (-3.0 * q(0) + 4.0 * q(1) - q(2)) / (2.0 * dt);
  points[last].qd = (3.0 * q(last) - 4.0 * q(last - 1) + q(last - 2)) / (2.0 * dt);
  if (n >= 4) {
    points[0].qdd = (2.0 * q(0) - 5.0 * q(1) + 4.0 * q(2) - q(3)) / dt2;
    points[last].qdd =
        (2.0 * q(last) - 5.0 * q(last - 1) + 4.0 * q(last - 2) - q(last - 3)) / dt2;
  } else {
    points[0].qdd = (q(0) - 2.0 * q(1) + q(2)) / dt2;
    points[last].qdd = points[0].qdd;
  }
  for (std::size_t i = 0; i < n; ++i) {
    CheckRates(model, points[i].p_WE, points[i].qd, {path, "line", line_of(i)});
  }
  return Trajectory(path, dt, std::move(points));
}

}  // namespace armtwin::sim
