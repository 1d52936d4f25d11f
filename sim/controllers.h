#pragma once

/// @file
/// The classical baselines a control engineer would put beside a learned
/// tracker: PD with gravity compensation, and computed-torque control. Both
/// use the analytic model (sim/arm_dynamics.h) with the parameters they are
/// given, normally Table I's nominal ones, whatever the twin really is: a
/// twin that has drifted (link masses × 1.2) is then a model mismatch for
/// them, as it would be on a real arm.
///
/// Timing: the torque for the period that starts at state k is computed from
/// state k and reference point k (the same errors the learned policy sees)
/// and held for the period.

#include <memory>
#include <string>
#include <vector>

#include "sim/arm_model.h"
#include "sim/config_fields.h"
#include "sim/trajectory.h"
#include "sim/twin.h"
#include "sim/types.h"

namespace armtwin::sim {

/// PD + gravity: τ = Kp∘e + Kd∘ė + G(q), e = θd − θ, ė = θ̇d − θ̇.
/// Defaults: a closed loop of about 25 rad/s (critically damped) at the
/// joints' typical inertias on helix3d, M_ii ≈ 0.0045 (joint 2) and 0.0006
/// kg·m² (joint 3), Kp = M ω², Kd = 2 M ω. The yaw's inertia swings 0.0006–
/// 0.0036 kg·m² as the arm folds; its gains keep Kd·dt/M ≤ 1 at the lowest,
/// where a 10 ms zero-order hold would ring beyond 2.
struct PdGains {
  /// N·m/rad. (dim 3)
  Vector3 kp{1.0, 2.8, 0.375};
  /// N·m·s/rad. (dim 3)
  Vector3 kd{0.06, 0.225, 0.03};

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("kp", &kp, Range::AtLeast(0.0, "N*m/rad"));
    a->Visit("kd", &kd, Range::AtLeast(0.0, "N*m*s/rad"));
  }
};

/// Computed torque: τ = M(q)(θ̈d + Kd∘ė + Kp∘e) + C(q, θ̇)θ̇ + G(q), which
/// makes every joint's error a second-order system ë + Kd ė + Kp e = 0 when
/// the model is exact. Defaults: ω = 25 rad/s, ζ = 1 (Kd·dt = 0.5).
struct CtcGains {
  /// 1/s². (dim 3)
  Vector3 kp{625.0, 625.0, 625.0};
  /// 1/s. (dim 3)
  Vector3 kd{50.0, 50.0, 50.0};

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("kp", &kp, Range::AtLeast(0.0, "1/s^2"));
    a->Visit("kd", &kd, Range::AtLeast(0.0, "1/s"));
  }
};

/// Both laws' gains, from a `controller:` section:
///   controller:
///     pd: {kp: [1.0, 2.8, 0.375], kd: [0.06, 0.225, 0.03]}
///     ctc: {kp: [625, 625, 625], kd: [50, 50, 50]}
/// Absent keys keep the defaults; unknown keys and negative or non-finite
/// gains are errors that name the key.
struct ControllerGains {
  PdGains pd;
  CtcGains ctc;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Section("pd", &pd);
    a->Section("ctc", &ctc);
  }
};
ControllerGains ParseControllerGains(const std::string& yaml_text);

/// A feedback law evaluated once a control period. A law may keep state
/// between periods (an integral, an observer's estimate): Reset() clears
/// it, and every episode begins with one. A law of one's own derives from
/// this and runs through the same evaluation (agent/evaluation.h).
class Controller {
 public:
  virtual ~Controller() = default;
  /// Forgets what earlier periods left (called at each episode's start).
  /// Stateless laws have nothing to forget.
  virtual void Reset() {}
  /// Joint torque (N·m, before the twin's saturation) for the period
  /// starting at `state`, tracking `ref` (the reference point of
  /// state.step); called once a period, in order, after Reset().
  virtual Vector3 Torque(const TrajectoryPoint& ref, const TwinState& state) = 0;
  /// Its name in summaries ("pd", "ctc").
  virtual std::string name() const = 0;
};

class PdGravityController final : public Controller {
 public:
  /// @param model the controller's model of the arm (nominal, usually).
  PdGravityController(const ArmModel& model, const PdGains& gains);
  Vector3 Torque(const TrajectoryPoint& ref, const TwinState& state) override;
  std::string name() const override { return "pd"; }

 private:
  ArmModel model_;
  PdGains gains_;
};

class ComputedTorqueController final : public Controller {
 public:
  ComputedTorqueController(const ArmModel& model, const CtcGains& gains);
  Vector3 Torque(const TrajectoryPoint& ref, const TwinState& state) override;
  std::string name() const override { return "ctc"; }

 private:
  ArmModel model_;
  CtcGains gains_;
};

/// The built-in laws by name (ControllerNames()) with the given model and
/// gains; std::invalid_argument naming the known ones otherwise.
std::unique_ptr<Controller> MakeController(const std::string& name, const ArmModel& model,
                                           const ControllerGains& gains);

/// The names MakeController knows: "pd", "ctc".
std::vector<std::string> ControllerNames();

}  // namespace armtwin::sim
