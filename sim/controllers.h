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

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "sim/arm_model.h"
#include "sim/trajectory.h"
#include "sim/twin.h"
#include "sim/types.h"
#include "util/schema.h"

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
    a->Visit("kp", &kp, util::Range::AtLeast(0.0, "N*m/rad"));
    a->Visit("kd", &kd, util::Range::AtLeast(0.0, "N*m*s/rad"));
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
    a->Visit("kp", &kp, util::Range::AtLeast(0.0, "1/s^2"));
    a->Visit("kd", &kd, util::Range::AtLeast(0.0, "1/s"));
  }
};

/// PID + gravity: τ = Kp∘e + Kd∘ė + Ki∘z + G(q), z = ∫e dt, with the
/// integral term held within ±integral_limit per joint (anti-windup by
/// clamping: z stops growing once Ki∘z is at its bound). Defaults: the
/// pitch joints' loop at 50 rad/s, twice PD + gravity's (Kp = M ω², Kd = 2 M
/// ω at M ≈ 0.0045 and 0.0006 kg·m², so Kd·dt/M ≤ 1 with the 10 ms hold);
/// the yaw keeps PD + gravity's gains, as its inertia falls to 0.0006
/// kg·m². Ki = 20·Kp per second: an integral corner 2.5 times below the
/// loop, fast enough to take up a constant load within a few tenths of a
/// second without ringing (tried on helix3d: 0.002 mm calm, 1.4 mm under a
/// constant 0.5 N·m at the tip, where PD + gravity sits at 127 mm). The
/// bound, half of τmax, leaves the other terms the rest.
struct PidGains {
  /// N·m/rad. (dim 3)
  Vector3 kp{1.0, 11.2, 1.5};
  /// N·m·s/rad. (dim 3)
  Vector3 kd{0.06, 0.45, 0.06};
  /// N·m/(rad·s). (dim 3)
  Vector3 ki{20.0, 224.0, 30.0};
  /// Bound of |Ki∘z| per joint, N·m. (dim 3)
  Vector3 integral_limit{1.0, 1.0, 1.0};

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("kp", &kp, util::Range::AtLeast(0.0, "N*m/rad"));
    a->Visit("kd", &kd, util::Range::AtLeast(0.0, "N*m*s/rad"));
    a->Visit("ki", &ki, util::Range::AtLeast(0.0, "N*m/(rad*s)"));
    a->Visit("integral_limit", &integral_limit, util::Range::AtLeast(0.0, "N*m"));
  }
};

/// Computed torque with a disturbance observer: the computed-torque law,
/// minus an estimate of the external joint torque τ̂_d, itself a first-order
/// low-pass of what the last period's measured motion says acted beyond the
/// applied torque: M(q)q̈ + C(q, q̇)q̇ + G(q) − τ_applied, on the controller's
/// (nominal) model. A load step is then cancelled from the second period
/// on, whatever its size, at the cost of passing the model's error into the
/// estimate. Defaults: the loop at 50 rad/s, critically damped (Kd·dt = 1,
/// still stable with the 10 ms zero-order hold), and a filter of 10 ms (one
/// period: it halves the measurement's step-to-step noise each period).
struct CtcDobGains {
  /// 1/s². (dim 3)
  Vector3 kp{2500.0, 2500.0, 2500.0};
  /// 1/s. (dim 3)
  Vector3 kd{100.0, 100.0, 100.0};
  /// Time constant of the estimate's low-pass filter, s (0: unfiltered).
  double filter_time_constant = 0.01;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("kp", &kp, util::Range::AtLeast(0.0, "1/s^2"));
    a->Visit("kd", &kd, util::Range::AtLeast(0.0, "1/s"));
    a->Visit("filter_time_constant", &filter_time_constant, util::Range::AtLeast(0.0, "s"));
  }
};

/// Every law's gains, from a `controller:` section:
///   controller:
///     pd: {kp: [1.0, 2.8, 0.375], kd: [0.06, 0.225, 0.03]}
///     pid: {kp: [1.0, 11.2, 1.5], kd: [0.06, 0.45, 0.06], ki: [20, 224, 30], integral_limit: [1, 1, 1]}
///     ctc: {kp: [625, 625, 625], kd: [50, 50, 50]}
///     ctc_dob: {kp: [2500, 2500, 2500], kd: [100, 100, 100], filter_time_constant: 0.01}
/// Absent keys keep the defaults; unknown keys and negative or non-finite
/// gains are errors that name the key.
struct ControllerGains {
  PdGains pd;
  PidGains pid;
  CtcGains ctc;
  CtcDobGains ctc_dob;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Section("pd", &pd);
    a->Section("pid", &pid);
    a->Section("ctc", &ctc);
    a->Section("ctc_dob", &ctc_dob);
  }
};
ControllerGains ParseControllerGains(const std::string& yaml_text);

/// The built-in laws: PD + gravity, PID + gravity, computed torque, and
/// computed torque with a disturbance observer, all on the nominal model.
enum class Baseline { kPd, kPid, kCtc, kCtcDob };
/// Their words everywhere (flags, summaries, suite.json): "pd", "pid",
/// "ctc", "ctc-dob".
constexpr std::array<util::EnumName<Baseline>, 4> Names(Baseline) {
  return {{{Baseline::kPd, "pd"}, {Baseline::kPid, "pid"}, {Baseline::kCtc, "ctc"}, {Baseline::kCtcDob, "ctc-dob"}}};
}
/// How tables and sentences name them: "PD+g", "PID+g", "CTC", "CTC+DOB".
const char* Label(Baseline baseline);

/// A feedback law evaluated once a control period. A law may keep state
/// between periods (an integral, an observer's estimate): Reset() clears
/// it, and every episode begins with one. A law of one's own derives from
/// this and runs through the same evaluation (agent/experiments/evaluation.h).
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
  std::string name() const override { return util::NameOf(Baseline::kPd); }

 private:
  ArmModel model_;
  PdGains gains_;
};

class ComputedTorqueController final : public Controller {
 public:
  ComputedTorqueController(const ArmModel& model, const CtcGains& gains);
  Vector3 Torque(const TrajectoryPoint& ref, const TwinState& state) override;
  std::string name() const override { return util::NameOf(Baseline::kCtc); }

 private:
  ArmModel model_;
  CtcGains gains_;
};

class PidGravityController final : public Controller {
 public:
  /// @param control_period s, the integral's time step.
  PidGravityController(const ArmModel& model, const PidGains& gains, double control_period);
  void Reset() override { integral_.setZero(); }
  Vector3 Torque(const TrajectoryPoint& ref, const TwinState& state) override;
  std::string name() const override { return util::NameOf(Baseline::kPid); }

 private:
  PidGains gains_;
  // The proportional, derivative and gravity terms.
  PdGravityController pd_;
  double period_;
  Vector3 integral_ = Vector3::Zero();
};

class ComputedTorqueDobController final : public Controller {
 public:
  /// @param control_period s, for the observer's filter.
  ComputedTorqueDobController(const ArmModel& model, const CtcDobGains& gains, double control_period);
  void Reset() override { estimate_.setZero(); }
  Vector3 Torque(const TrajectoryPoint& ref, const TwinState& state) override;
  std::string name() const override { return util::NameOf(Baseline::kCtcDob); }
  /// The current estimate of the external joint torque, N·m. (dim 3)
  const Vector3& estimate() const { return estimate_; }

 private:
  ArmModel model_;
  // The computed-torque law the estimate is taken from.
  ComputedTorqueController ctc_;
  // The filter's weight of a new measurement: dt / (T + dt).
  double weight_;
  Vector3 estimate_ = Vector3::Zero();
};


/// The built-in law `name` (a Baseline's word) with the given model and
/// gains; std::invalid_argument naming the known ones otherwise.
/// @param control_period s, for the laws with an integral or a filter.
std::unique_ptr<Controller> MakeController(const std::string& name, const ArmModel& model,
                                           const ControllerGains& gains, double control_period = 0.01);

/// The names MakeController knows, Names(Baseline)'s: "pd", "pid", "ctc",
/// "ctc-dob".
std::vector<std::string> ControllerNames();

}  // namespace armtwin::sim
