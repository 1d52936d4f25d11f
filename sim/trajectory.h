#pragma once

/// @file
/// Reference trajectories: Cartesian paths p_d(t) of the end effector, one
/// point a control period, with desired joint angles from the analytic
/// inverse kinematics (one elbow branch, θ1 unwrapped along the path) and
/// their exact derivatives. Names are part of the interface (docs/architecture.md).

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "sim/arm_kinematics.h"
#include "sim/arm_model.h"
#include "sim/types.h"

namespace armtwin::sim {

/// One point of a reference trajectory.
struct TrajectoryPoint {
  /// Time of the point in s (k · control period).
  double t = 0.0;
  /// Desired end-effector position in the world frame, in m. (dim 3)
  Vector3 p_WE = Vector3::Zero();
  /// Desired joint angles in rad. (dim 3)
  Vector3 q = Vector3::Zero();
  /// Desired joint rates in rad/s. (dim 3)
  Vector3 qd = Vector3::Zero();
  /// Desired joint accelerations in rad/s². (dim 3)
  Vector3 qdd = Vector3::Zero();
};

/// The most points a trajectory has (10^4 s at 100 Hz), from a name or a
/// CSV file: what an episode can hold in memory many times over.
inline constexpr int kMaxTrajectoryPoints = 1000000;

/// Options shared by every trajectory.
struct TrajectoryOptions {
  /// Time between points in s (one point a control period).
  double control_period = 0.01;
  /// Number of points; 0 takes the name's default (circle2d 1000, helix3d
  /// and cycles:N 4000, circle3d, curve3d and curve2d 2000). Ignored for
  /// CSV trajectories, whose length is the file's.
  int points = 0;
  /// Elbow branch used by the inverse kinematics.
  ElbowBranch elbow = ElbowBranch::kUp;
};

/// A sampled reference trajectory.
class Trajectory {
 public:
  /// @throws std::invalid_argument if `points` is empty or control_period is
  ///   not a positive finite number.
  Trajectory(std::string name, double control_period, std::vector<TrajectoryPoint> points);

  /// The name it was made from (`circle2d`, `cycles:7`, or the CSV path).
  const std::string& name() const { return name_; }
  /// Time between points in s.
  double control_period() const { return control_period_; }
  /// Number of points.
  std::size_t size() const { return points_.size(); }
  /// Point k; throws std::out_of_range naming k and the size when k ≥ size().
  const TrajectoryPoint& at(std::size_t k) const;
  /// All points in order.
  const std::vector<TrajectoryPoint>& points() const { return points_; }

 private:
  std::string name_;
  double control_period_;
  std::vector<TrajectoryPoint> points_;
};

/// The names MakeTrajectory accepts (`cycles:N` and `random:N` spelled as such).
std::vector<std::string> TrajectoryNames();

/// The most paths one `random:A..B` stands for.
inline constexpr std::uint64_t kMaxRandomRange = 1000;

/// The names a trajectory list entry stands for: `random:A..B` is
/// `random:A`, …, `random:B` (B − A < kMaxRandomRange); any other name is
/// itself. @throws std::invalid_argument for a malformed range.
std::vector<std::string> ExpandTrajectoryName(const std::string& name);

/// Makes a named trajectory: `circle2d`, `helix3d`, `circle3d`, `curve3d`,
/// `curve2d`, `cycles:N` (N an integer in [1, 100]) or `random:N` (N a
/// non-negative integer: a smooth random path drawn from N, the same on
/// every build; the tip's distance from the yaw axis, height and yaw are
/// each three harmonics of 1–3 cycles an episode, within the box the other
/// paths use; 2000 points by default). Desired rates and
/// accelerations are exact: q̇ = J⁻¹ṗ, q̈ = J⁻¹(p̈ − J̇q̇) from the path's
/// analytic derivatives.
/// @throws std::invalid_argument for an unknown name (listing the known
///   ones) or bad options; UnreachableError when a point is outside the
///   workspace, near a singularity, or its joint angles or rates are outside
///   the model's limits (naming the point).
Trajectory MakeTrajectory(const ArmModel& model, const std::string& name,
                          const TrajectoryOptions& options = {});

/// Reads a trajectory from a CSV file with the header `t,x,y,z` (extra
/// columns ignored), one row per control period (t advancing by
/// `options.control_period` within 1e-6 s), positions in m in the world
/// frame; at least 3 rows. The points' times are k · control period from
/// 0, whatever the file's first t. Desired rates and accelerations come
/// from second-order finite differences of the joint angles.
/// @throws CsvError naming the file and line for malformed rows;
///   UnreachableError naming the line for a point the arm cannot follow.
Trajectory LoadTrajectoryCsv(const ArmModel& model, const std::string& path,
                             const TrajectoryOptions& options = {});

}  // namespace armtwin::sim
