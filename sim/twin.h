#pragma once

/// @file
/// The twin of the arm: a simulator that advances one control period at a
/// time under a held (zero-order-hold) input. ArmTwin owns what every twin
/// shares (input validation, torque saturation, the state record, the
/// protection against a diverging integrator); OdeTwin and AnalyticTwin
/// supply the integration.

#include <cmath>
#include <cstdint>
#include <optional>
#include <string>

#include "sim/arm_model.h"
#include "sim/types.h"
#include "util/realtime.h"
#include "util/schema.h"

namespace armtwin::sim {

/// The arm hanging straight down at rest, q = (0, −π/2, 0) rad: where a
/// twin starts, and the tools' default initial state.
inline Vector3 HangingPose() { return Vector3(0.0, -M_PI / 2.0, 0.0); }

/// How a twin integrates. One per twin; loaded from the `twin:` section.
/// How a twin_service process runs on the clock (the `twin.realtime:` keys):
/// the process request (util/realtime.h) and the loop's timing.
/// The scheduler, memory and CPU settings are asked of Linux when the
/// process starts (util/realtime.h), each granted or refused with a log
/// line; the timing ones shape the realtime loop. The simulation itself
/// never reads them.
struct RealtimeSettings : util::RealtimeRequest {
  /// How long before each deadline the loop stops sleeping and spins, s:
  /// waking from a sleep takes tens to hundreds of microseconds on a shared
  /// machine, so the last stretch is spun, at that much CPU a period.
  double wake_ahead = 150e-6;
  /// When in a period the twin takes the command for it, as a fraction of
  /// the period after the state that began it was written: the command
  /// answering that state must have arrived by then, else the period holds
  /// the previous command (a stale period).
  double command_deadline = 0.5;

  template <typename Archive>
  void Serialize(Archive* a) {
    RealtimeRequest::Serialize(a);
    a->Visit("wake_ahead", &wake_ahead, util::Range::ClosedOpen(0.0, 0.1, "s"));
    a->Visit("command_deadline", &command_deadline, util::Range::Open(0.0, 1.0, "of the period"));
  }
};

/// The control periods a twin takes, s (TwinConfig::control_period, and a
/// reset's period).
inline constexpr double kMinControlPeriod = 1e-4;
inline constexpr double kMaxControlPeriod = 1.0;

struct TwinConfig {
  /// Control period in s: the twin advances this much per Step().
  double control_period = 0.01;
  /// Integration step inside a control period in s; must divide the
  /// control period. ODE's stepper is first order, so the error against the
  /// exact model is proportional to the step: over 2 s of open-loop motion
  /// of 0.5–1 rad per joint, 0.5 ms gave up to 0.44 mm at the tip, beyond
  /// the 0.4 mm bound docs/architecture.md sets; 0.25 ms halves that (tests/sim/ode_twin_test).
  double ode_step = 0.00025;
  /// How late a command starts to act, s: from 0 (at once, the default) to
  /// two control periods, a multiple of ode_step. In lockstep the command
  /// answering state k acts from command_delay after state k, and the one
  /// before it acts until then (after a reset: the torque holding the
  /// start, start_held). A delay of one
  /// period is an agent one period late, as a real arm behind a network or
  /// a slow computer is; the realtime deployment measures the real one.
  double command_delay = 0.0;
  /// The arm starts held: at rest at the reset's pose against gravity and
  /// the loads acting at step 0, by the torque that balances them (within
  /// ±τmax), as a real arm is held by its brake or its previous controller
  /// when a new one takes over. That torque is the reset state's
  /// applied_torque, and it acts until the first command does: for
  /// command_delay in lockstep, and in realtime until a command arrives. A
  /// load acting at step 0 is one the arm already carries; one that starts
  /// later arrives as a step. false: no torque before the first command
  /// (applied_torque zero at a reset), the arm falling for the delay.
  bool start_held = true;
  /// The realtime loop's settings (realtime mode; twin_service only).
  RealtimeSettings realtime;

  /// Integration steps per control period (control_period / ode_step).
  int Substeps() const;
  /// Integration steps of command_delay (command_delay / ode_step).
  int DelaySubsteps() const;

  /// The `twin:` keys, units and checks (util/schema.h); Validate adds
  /// that the step divides the period.
  template <typename Archive>
  void Serialize(Archive* a) {
    // 0.1 ms to 1 s: a realtime twin's clock counts in periods, and
    // nothing faster or slower is a control loop.
    a->Visit("control_period", &control_period, util::Range::Closed(kMinControlPeriod, kMaxControlPeriod, "s"));
    const std::string period = util::ShowValue(control_period);
    a->Visit("ode_step", &ode_step,
             util::Range::OpenClosed(0.0, control_period, "s").Says("in (0, control_period = " + period + "]"));
    const std::string two = util::ShowValue(2.0 * control_period);
    a->Visit("command_delay", &command_delay,
             util::Range::Closed(0.0, 2.0 * control_period, "s").Says("in [0, 2 control periods = " + two + "]"));
    a->Visit("start_held", &start_held);
    a->Section("realtime", &realtime);
  }
};

/// Throws std::invalid_argument naming the key ("twin.ode_step") when the
/// config is invalid: a non-positive or non-finite period or step, a step
/// that does not divide the period, more than 100000 steps a period, or a
/// command delay beyond two periods or not a multiple of the step.
void Validate(const TwinConfig& config);

/// Reads the `twin:` mapping of a YAML document (absent keys keep their
/// defaults, unknown keys are rejected); throws std::invalid_argument
/// naming the key.
TwinConfig ParseTwinConfig(const std::string& yaml_text);

/// Same as ParseTwinConfig on the contents of `path`.
TwinConfig LoadTwinConfig(const std::string& path);

/// What acts on the arm during one control period (held constant).
struct TwinInput {
  /// Commanded joint torques in N·m, saturated to ±τmax by the twin. (dim 3)
  Vector3 torque = Vector3::Zero();
  /// External joint-space disturbance τ_d in N·m (not saturated). (dim 3)
  Vector3 joint_disturbance = Vector3::Zero();
  /// External wrench at the end effector in the world frame: force (N) then
  /// torque (N·m). (dim 6)
  Vector6 wrench_WE = Vector6::Zero();
};

/// The twin's state after a Step() (or a Reset()).
///
/// What is measured: step, t, q, qd and p_WE always. qdd, applied_torque
/// and disturbance_torque describe the last control period, so right after
/// a reset (step 0) there is none: qdd and disturbance_torque are zero,
/// applied_torque is the torque holding the start (TwinConfig::start_held;
/// zero without it), and HasLastPeriod() is false. A controller or
/// observer that uses them must check it.
/// What a twin on DDS says of the command a period applied (JointState's
/// command_* fields, docs/deploy.md); a twin in-process leaves the defaults.
struct CommandTiming {
  /// The state the command answered (its `step`); -1: none.
  std::int64_t step = -1;
  /// State written -> command received, s, on the twin's clock; -1: unknown.
  double latency = -1.0;
  /// Realtime: the command answering the period's first state missed the
  /// deadline and an older one was held.
  bool stale = false;
};

struct TwinState {
  /// Control steps since the last reset.
  std::int64_t step = 0;
  /// Simulated time since the last reset in s.
  double t = 0.0;
  /// Joint angles in rad (θ1 continuous, not wrapped). (dim 3)
  Vector3 q = Vector3::Zero();
  /// Joint rates in rad/s. (dim 3)
  Vector3 qd = Vector3::Zero();
  /// Joint accelerations in rad/s²: the mean over the last integration step
  /// (zero after a reset). (dim 3)
  Vector3 qdd = Vector3::Zero();
  /// End-effector position in the world frame in m. (dim 3)
  Vector3 p_WE = Vector3::Zero();
  /// Actuator torque applied during the last period, after saturation, in
  /// N·m: the commanded one, or with a command delay the mean over the
  /// period of the ones that acted in it; at step 0 the torque holding the
  /// start (TwinConfig::start_held). (dim 3)
  Vector3 applied_torque = Vector3::Zero();
  /// The last period's external disturbance expressed as joint torque,
  /// τ_d + Jᵀ(q) w at the period's start, in N·m. (dim 3)
  Vector3 disturbance_torque = Vector3::Zero();
  /// The last period's command, as a twin on DDS reports it.
  CommandTiming command;

  /// True when qdd, applied_torque and disturbance_torque describe a period
  /// (every state but the one a reset gives).
  bool HasLastPeriod() const { return step > 0; }
};

/// The first joint limit a state violates.
struct LimitViolation {
  /// Joint index, 0-based (0 is joint 1, the yaw).
  int joint = 0;
  /// "joint 2 angle 3.2 rad outside [-3.14159, 3.14159]".
  std::string message;
};

/// The first joint limit `state` violates (position or speed), or nothing
/// when it is within the model's limits.
std::optional<LimitViolation> FindJointLimitViolation(const ArmModel& model, const TwinState& state);

/// FindJointLimitViolation's message alone.
std::optional<std::string> JointLimitViolation(const ArmModel& model, const TwinState& state);

/// Common base of the twins. Not copyable (a twin owns an integrator).
class ArmTwin {
 public:
  virtual ~ArmTwin();
  ArmTwin(const ArmTwin&) = delete;
  ArmTwin& operator=(const ArmTwin&) = delete;

  /// Puts the arm at joint angles `q` (rad) and rates `qd` (rad/s), step 0.
  /// @throws std::invalid_argument on a non-finite value; the twin is
  ///   unchanged then.
  void Reset(const Vector3& q, const Vector3& qd);

  /// At step 0 only (after Reset, before any Step): `torque` (saturated to
  /// ±τmax) has held the arm so far, and acts until the first command does
  /// (TwinConfig::start_held). It becomes the state's applied_torque.
  /// @throws std::logic_error after a step; std::invalid_argument on a
  ///   non-finite value.
  void HoldStart(const Vector3& torque);

  /// Advances one control period under `input`, the commanded torque
  /// saturated to ±τmax (and, with a command delay, acting from
  /// command_delay into the period on; TwinConfig::command_delay).
  /// @throws std::invalid_argument on a non-finite input or a disturbance
  ///   component beyond ArmModel::max_disturbance (the integrator is not
  ///   touched); std::runtime_error if the integration produced a
  ///   non-finite state, after restoring the state before the call.
  /// @return the new state, a copy (state() is the twin's own).
  TwinState Step(const TwinInput& input);

  /// The current state.
  const TwinState& state() const { return state_; }
  /// The arm being simulated.
  const ArmModel& model() const { return model_; }
  /// The integration settings.
  const TwinConfig& config() const { return config_; }

 protected:
  /// Validates both, and starts at q = (0, −π/2, 0) (hanging) at rest;
  /// derived constructors must call Reset() once their integrator exists.
  ArmTwin(const ArmModel& model, const TwinConfig& config);

  /// Sets the integrator to (q, q̇) and fills `state->p_WE`.
  virtual void DoReset(const Vector3& q, const Vector3& qd, TwinState* state) = 0;
  /// Integrates one control period with the joint torque `tau_first` (N·m)
  /// for its first `first_substeps` integration steps and `tau` for the
  /// rest, and the world-frame tip wrench `wrench_WE`, and fills q, q̇, q̈
  /// and p_WE of `next` (the rest is filled by the caller).
  virtual void DoAdvance(const Vector3& tau_first, int first_substeps, const Vector3& tau,
                         const Vector6& wrench_WE, TwinState* next) = 0;

 private:
  ArmModel model_;
  TwinConfig config_;
  TwinState state_;
  // The saturated commands of the last two periods (most recent first),
  // for a command delay; after a reset, the torque holding the start.
  Vector3 previous_[2] = {Vector3::Zero(), Vector3::Zero()};
};

}  // namespace armtwin::sim
