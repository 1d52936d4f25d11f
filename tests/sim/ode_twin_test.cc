#include "sim/ode_twin.h"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include <gtest/gtest.h>
#include <ode/ode.h>

#include "sim/analytic_twin.h"
#include "sim/arm_dynamics.h"
#include "sim/arm_kinematics.h"
#include "sim/disturbance.h"
#include "test_util.h"

namespace armtwin::sim {
namespace {

using armtwin::testing::CompareMatrices;

const Vector3 kHanging(0.0, -M_PI / 2, 0.0);

// A smooth open-loop torque profile τ(t) = A ∘ sin(ω t + φ).
struct SineProfile {
  Vector3 amplitude, omega, phase;
  Vector3 At(double t) const {
    return amplitude.cwiseProduct((omega * t + phase).array().sin().matrix());
  }
};

// Three profiles that swing each joint by roughly half a radian to a
// radian about the hanging pose over 2 s.
const SineProfile kProfiles[] = {
    {{3e-4, 0.14, 0.02}, {2, 3, 5}, {0, 0, 0}},
    {{2.5e-4, 0.12, 0.022}, {1.5, 4, 2.5}, {0.5, 1, 2}},
    {{8e-4, 0.14, 0.022}, {3, 2, 6}, {1, 0.3, 0.7}},
};

struct Comparison {
  double max_tip_error = 0.0;        // m
  Vector3 span = Vector3::Zero();    // max |q − q0| seen, rad
};

// Runs `twin` and an analytic reference (RK4 at 10 µs) side by side for
// 2 s under `profile` and returns the largest end-effector distance.
Comparison CompareWithReference(ArmTwin& twin, const SineProfile& profile) {
  TwinConfig fine;
  fine.ode_step = 1e-5;
  AnalyticTwin reference(twin.model(), fine);
  twin.Reset(kHanging, Vector3::Zero());
  reference.Reset(kHanging, Vector3::Zero());
  Comparison c;
  for (int k = 0; k < 200; ++k) {
    TwinInput input;
    input.torque = profile.At(k * twin.config().control_period);
    const TwinState& a = twin.Step(input);
    const TwinState& b = reference.Step(input);
    c.max_tip_error = std::max(c.max_tip_error, (a.p_WE - b.p_WE).norm());
    c.span = c.span.cwiseMax((b.q - kHanging).cwiseAbs());
  }
  return c;
}

double TotalEnergy(const ArmModel& model, const TwinState& s) {
  return KineticEnergy(model, s.q, s.qd) + PotentialEnergy(model, s.q);
}

TEST(OdeTwinTest, ResetReadsBackTheStateAndTheTip) {
  OdeTwin twin;
  const Vector3 q(0.4, 0.3, -0.9), qd(0.5, -0.2, 0.1);
  twin.Reset(q, qd);
  EXPECT_EQ(twin.state().step, 0);
  EXPECT_TRUE(CompareMatrices(twin.state().q, q, 0.0));
  EXPECT_TRUE(CompareMatrices(twin.state().qd, qd, 0.0));
  EXPECT_TRUE(CompareMatrices(twin.state().p_WE, ForwardKinematics(twin.model(), q), 1e-15));
  // One short step later (the shortest period a twin takes) the hinges
  // report the angles and rates the analytic model predicts to first order.
  TwinConfig short_period;
  short_period.control_period = short_period.ode_step = 1e-4;
  OdeTwin probe(ArmModel{}, short_period);
  probe.Reset(q, qd);
  const TwinState& s = probe.Step({});
  const Vector3 qdd = ForwardDynamics(probe.model(), q, qd, Vector3::Zero());
  EXPECT_TRUE(CompareMatrices(s.q, q + 1e-4 * qd, 1e-6));
  EXPECT_TRUE(CompareMatrices(s.qd, qd + 1e-4 * qdd, 2e-4));
  EXPECT_FALSE(CompareMatrices(s.qd, qd, 2e-4));  // it did move
}

TEST(OdeTwinTest, FrameConventionsMatchTheAnalyticModel) {
  // While the arm moves, FK of the hinge angles is the ODE tip position,
  // and a positive torque turns each joint positively.
  OdeTwin twin;
  twin.Reset(Vector3(0.2, 0.1, -0.5), Vector3::Zero());
  double worst = 0.0;
  for (int k = 0; k < 100; ++k) {
    TwinInput input;
    input.torque = GravityTorque(twin.model(), twin.state().q) + kProfiles[0].At(0.01 * k);
    const TwinState& s = twin.Step(input);
    worst = std::max(worst, (ForwardKinematics(twin.model(), s.q) - s.p_WE).norm());
  }
  // Equal up to the hinges' constraint error.
  std::printf("FK(q) vs ODE tip: %.3g m\n", worst);
  EXPECT_LT(worst, 1e-5);
  for (int j = 0; j < 3; ++j) {
    const Vector3 q0(0.2, 0.1, -0.5);
    twin.Reset(q0, Vector3::Zero());
    TwinInput input;
    input.torque = GravityTorque(twin.model(), q0) + 0.01 * Vector3::Unit(j);
    const TwinState& s = twin.Step(input);
    EXPECT_GT(s.q(j) - q0(j), 1e-5) << "joint " << j + 1;
  }
}

TEST(OdeTwinTest, GravityCompensationHoldsAPose) {
  OdeTwin twin;
  const Vector3 q0(0.5, 0.4, -1.1);
  twin.Reset(q0, Vector3::Zero());
  TwinInput input;
  input.torque = GravityTorque(twin.model(), q0);
  for (int k = 0; k < 100; ++k) twin.Step(input);
  // Only the constraint stabilisation (ERP) moves it; observed ≈ 1e-9 rad.
  EXPECT_TRUE(CompareMatrices(twin.state().q, q0, 1e-7));
}

TEST(OdeTwinTest, MatchesTheAnalyticModelWithinTheFidelityBound) {
  // docs/architecture.md: within 0.4 mm of the exact model over 2 s of motion of about
  // a radian per joint, at the default ODE step (0.25 ms). Observed
  // 0.09–0.22 mm; at 0.5 ms the second profile reaches 0.44 mm.
  TwinConfig twice;
  twice.ode_step = 2.0 * TwinConfig{}.ode_step;
  for (const SineProfile& profile : kProfiles) {
    OdeTwin twin;
    const Comparison c = CompareWithReference(twin, profile);
    OdeTwin coarse(ArmModel{}, twice);
    std::printf("ODE vs exact model: %.4f mm at %g s (%.4f mm at %g s), joint span %.2f %.2f %.2f rad\n",
                c.max_tip_error * 1e3, twin.config().ode_step,
                CompareWithReference(coarse, profile).max_tip_error * 1e3, twice.ode_step, c.span(0),
                c.span(1), c.span(2));
    EXPECT_LT(c.max_tip_error, 0.4e-3) << "profile amplitude " << profile.amplitude.transpose();
    EXPECT_GT(c.span.minCoeff(), 0.3) << "the profile must move every joint: " << c.span.transpose();
  }
}

TEST(OdeTwinTest, ErrorShrinksLinearlyWithTheStep) {
  // ODE's stepper is first order: halving the step halves the error.
  TwinConfig coarse;
  coarse.ode_step = 2.0 * TwinConfig{}.ode_step;
  OdeTwin twin_coarse(ArmModel{}, coarse);
  OdeTwin twin_default;
  const double e_coarse = CompareWithReference(twin_coarse, kProfiles[1]).max_tip_error;
  const double e_default = CompareWithReference(twin_default, kProfiles[1]).max_tip_error;
  EXPECT_GT(e_coarse / e_default, 1.6);
  EXPECT_LT(e_coarse / e_default, 2.4);
}

TEST(OdeTwinTest, DriftedTwinMatchesTheDriftedModel) {
  // Friction and mass scaling enter the ODE twin exactly as they enter the
  // analytic model.
  ArmModel model;
  model.mass_scale = Vector3(1.0, 1.2, 1.2);
  model.viscous_friction = Vector3(1e-4, 2e-3, 1e-3);
  OdeTwin twin(model);
  EXPECT_LT(CompareWithReference(twin, kProfiles[0]).max_tip_error, 0.4e-3);
}

TEST(OdeTwinTest, EnergyIsNearlyConservedWithoutTorque) {
  // ODE's semi-implicit Euler dissipates a little energy: observed 0.6 % of
  // the swing's energy over 2 s at 0.5 ms, 0.3 % at 0.25 ms (the default).
  const ArmModel model;
  const Vector3 q0(0.0, -1.2, 0.5), qd0(1.0, 0.0, 0.0);
  const double swing =
      KineticEnergy(model, q0, qd0) + PotentialEnergy(model, q0) - PotentialEnergy(model, kHanging);
  std::vector<double> drift;
  for (double h : {5e-4, 2.5e-4, 1.25e-4}) {
    TwinConfig config;
    config.ode_step = h;
    OdeTwin twin(model, config);
    twin.Reset(q0, qd0);
    const double e0 = TotalEnergy(model, twin.state());
    double worst = 0.0;
    for (int k = 0; k < 200; ++k) worst = std::max(worst, std::abs(TotalEnergy(model, twin.Step({})) - e0));
    drift.push_back(worst / swing);
  }
  std::printf("energy drift over 2 s: %.3g %%, %.3g %%, %.3g %% of the swing at 0.5, 0.25, 0.125 ms\n",
              100 * drift[0], 100 * drift[1], 100 * drift[2]);
  EXPECT_LT(drift[1], 0.005);
  EXPECT_GT(drift[0] / drift[1], 1.6);
  EXPECT_GT(drift[1] / drift[2], 1.6);
}

TEST(OdeTwinTest, WrenchEqualsJacobianTransposeInJointSpace) {
  // Holding the arm with G(q) − Jᵀw against a tip wrench w keeps it still:
  // the wrench acts in joint space as exactly Jᵀw.
  OdeTwin twin;
  const Vector3 q0(0.3, 0.5, -1.0);
  Vector6 w;
  w << 0.3, -0.2, 0.5, 0.02, -0.04, 0.03;
  twin.Reset(q0, Vector3::Zero());
  TwinInput input;
  input.wrench_WE = w;
  input.torque = GravityTorque(twin.model(), q0) - EndEffectorJacobian(twin.model(), q0).transpose() * w;
  for (int k = 0; k < 100; ++k) twin.Step(input);
  EXPECT_TRUE(CompareMatrices(twin.state().q, q0, 1e-7));
  EXPECT_TRUE(CompareMatrices(twin.state().disturbance_torque,
                              EndEffectorJacobian(twin.model(), q0).transpose() * w, 1e-6));
  // And in motion, the ODE twin under a wrench follows the analytic model
  // under Jᵀ(q)w.
  TwinConfig fine;
  fine.ode_step = 1e-5;
  AnalyticTwin reference(twin.model(), fine);
  twin.Reset(kHanging, Vector3::Zero());
  reference.Reset(kHanging, Vector3::Zero());
  TwinInput pushed;
  pushed.wrench_WE << 0.1, 0.05, 0.0, 0.0, 0.0, 0.004;
  double worst = 0.0;
  for (int k = 0; k < 200; ++k) {
    worst = std::max(worst, (twin.Step(pushed).p_WE - reference.Step(pushed).p_WE).norm());
  }
  std::printf("under a wrench, ODE vs exact model: %.4f mm\n", worst * 1e3);
  EXPECT_LT(worst, 0.4e-3);
  EXPECT_GT((twin.state().q - kHanging).norm(), 0.1);
}

TEST(OdeTwinTest, JointDisturbanceAddsToTheCommand) {
  OdeTwin a, b;
  TwinInput split, whole;
  split.torque = Vector3(0.0, 0.05, 0.01);
  split.joint_disturbance = Vector3(1e-4, 0.02, -0.005);
  whole.torque = split.torque + split.joint_disturbance;
  for (int k = 0; k < 50; ++k) {
    a.Step(split);
    b.Step(whole);
  }
  EXPECT_TRUE(CompareMatrices(a.state().q, b.state().q, 0.0));
  EXPECT_TRUE(CompareMatrices(a.state().disturbance_torque, split.joint_disturbance, 0.0));
  EXPECT_TRUE(CompareMatrices(a.state().applied_torque, split.torque, 0.0));
}

TEST(OdeTwinTest, ProfileDisturbanceActsExactlyInItsWindow) {
  // The paper's impulse, scaled to this test: an end-effector torque during
  // steps [5, 10). The state after step k is the k-th Step(); it differs
  // from an undisturbed run from state 6 on (period 5 → 6 is the first one
  // disturbed) and the disturbance is reported exactly there.
  DisturbanceProfile impulse;
  impulse.target = DisturbanceTarget::kEndEffectorWrench;
  impulse.shape = DisturbanceShape::kImpulse;
  impulse.values(4) = -0.05;
  impulse.start_step = 5;
  impulse.end_step = 10;
  OdeTwin disturbed, clean;
  disturbed.Reset(Vector3(0.0, 0.3, -0.8), Vector3::Zero());
  clean.Reset(Vector3(0.0, 0.3, -0.8), Vector3::Zero());
  for (std::int64_t k = 0; k < 15; ++k) {
    const DisturbanceSum d = SumDisturbances({impulse}, k, disturbed.config().control_period);
    TwinInput input;
    input.torque = GravityTorque(clean.model(), clean.state().q);
    TwinInput with = input;
    with.joint_disturbance = d.joint_torque;
    with.wrench_WE = d.wrench_WE;
    const TwinState& a = disturbed.Step(with);
    const TwinState& b = clean.Step(input);
    const bool in_window = k >= 5 && k < 10;
    EXPECT_EQ(a.disturbance_torque.norm() > 0.0, in_window) << "step " << k;
    if (k < 5) {
      EXPECT_TRUE(CompareMatrices(a.q, b.q, 0.0)) << "state " << k + 1;
    } else {
      EXPECT_GT((a.q - b.q).norm(), 0.0) << "state " << k + 1;
    }
  }
}

TEST(OdeTwinTest, TorqueSaturatesAtTheLimit) {
  OdeTwin a, b;
  TwinInput huge, limit;
  huge.torque = Vector3(100.0, -100.0, 3.0);
  limit.torque = Vector3(2.0, -2.0, 2.0);
  a.Step(huge);
  b.Step(limit);
  EXPECT_TRUE(CompareMatrices(a.state().applied_torque, limit.torque, 0.0));
  EXPECT_TRUE(CompareMatrices(a.state().q, b.state().q, 0.0));
  EXPECT_TRUE(CompareMatrices(a.state().qd, b.state().qd, 0.0));
}

TEST(OdeTwinTest, IsDeterministicBitForBit) {
  auto run = [](OdeTwin& twin) {
    twin.Reset(Vector3(0.1, 0.2, -0.7), Vector3(0.3, 0.0, -0.2));
    std::vector<TwinState> states;
    for (int k = 0; k < 150; ++k) {
      TwinInput input;
      input.torque = kProfiles[2].At(0.01 * k) + Vector3(0.0, 0.3, 0.05);
      input.wrench_WE(5) = 0.01 * std::sin(0.1 * k);
      states.push_back(twin.Step(input));
    }
    return states;
  };
  OdeTwin first, second;
  const auto a = run(first);
  const auto b = run(second);
  const auto c = run(first);  // the same twin again, after a reset
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    for (const auto* other : {&b, &c}) {
      EXPECT_EQ(std::memcmp(a[k].q.data(), (*other)[k].q.data(), sizeof(double) * 3), 0) << k;
      EXPECT_EQ(std::memcmp(a[k].qd.data(), (*other)[k].qd.data(), sizeof(double) * 3), 0) << k;
      EXPECT_EQ(std::memcmp(a[k].p_WE.data(), (*other)[k].p_WE.data(), sizeof(double) * 3), 0) << k;
    }
  }
}

TEST(OdeTwinTest, YawIsContinuousOverSeveralTurns) {
  OdeTwin twin;
  twin.Reset(Vector3(3.0, 0.0, -0.5), Vector3(6.0, 0.0, 0.0));
  double previous = twin.state().q(0);
  for (int k = 0; k < 300; ++k) {
    TwinInput input;
    input.torque = GravityTorque(twin.model(), twin.state().q);
    const double q1 = twin.Step(input).q(0);
    EXPECT_LT(std::abs(q1 - previous), 0.1) << "jump at step " << k;
    previous = q1;
  }
  EXPECT_GT(previous, 3.0 + 2 * M_PI);  // more than a full turn past π
}

TEST(OdeTwinTest, AccelerationReadoutMatchesTheModel) {
  OdeTwin twin;
  const Vector3 q0(0.1, 0.3, -0.6);
  twin.Reset(q0, Vector3::Zero());
  TwinInput input;
  input.torque = Vector3(1e-4, 0.2, 0.05);
  const TwinState& s = twin.Step(input);
  const Vector3 expected = ForwardDynamics(twin.model(), s.q, s.qd, input.torque);
  // The readout is the last substep's mean acceleration: O(h) off.
  EXPECT_TRUE(CompareMatrices(s.qdd, expected, 2e-2 * expected.norm()));
}

TEST(OdeTwinTest, NonFiniteInputIsRejectedAndTheTwinKeepsServing) {
  OdeTwin twin;
  twin.Step({});
  const TwinState before = twin.state();
  TwinInput bad;
  bad.torque(1) = NAN;
  EXPECT_THROW(twin.Step(bad), std::invalid_argument);
  TwinInput bad_wrench;
  bad_wrench.wrench_WE(4) = INFINITY;
  EXPECT_THROW(twin.Step(bad_wrench), std::invalid_argument);
  TwinInput bad_disturbance;
  bad_disturbance.joint_disturbance(0) = -INFINITY;
  EXPECT_THROW(twin.Step(bad_disturbance), std::invalid_argument);
  EXPECT_THROW(twin.Reset(Vector3(NAN, 0, 0), Vector3::Zero()), std::invalid_argument);
  EXPECT_EQ(twin.state().step, before.step);
  EXPECT_TRUE(CompareMatrices(twin.state().q, before.q, 0.0));
  // A valid step right after continues from where it was.
  OdeTwin clean;
  clean.Step({});
  EXPECT_TRUE(CompareMatrices(twin.Step({}).q, clean.Step({}).q, 0.0));
}

TEST(OdeTwinTest, DivergenceIsReportedAndTheStateRestored) {
  // An absurd disturbance is refused outright...
  OdeTwin guarded;
  TwinInput absurd;
  absurd.joint_disturbance = Vector3(0.0, 1e300, -1e300);
  EXPECT_THROW(guarded.Step(absurd), std::invalid_argument);
  absurd.joint_disturbance = Vector3::Zero();
  absurd.wrench_WE(2) = 51.0;
  EXPECT_THROW(guarded.Step(absurd), std::invalid_argument);
  // ...and if the limit is lifted, it blows the integrator up: the twin
  // says so and is back at the state before the step.
  ArmModel unguarded;
  unguarded.max_disturbance = 1e308;
  OdeTwin twin(unguarded);
  twin.Step({});
  const TwinState before = twin.state();
  absurd.wrench_WE.setZero();
  absurd.joint_disturbance = Vector3(0.0, 1e300, -1e300);
  EXPECT_THROW(twin.Step(absurd), std::runtime_error);
  EXPECT_EQ(twin.state().step, before.step);
  EXPECT_TRUE(CompareMatrices(twin.state().q, before.q, 0.0));
  EXPECT_TRUE(AllFinite(twin.Step({}).q));
}

TEST(OdeTwinTest, RawWorldIsTheTwinsWorld) {
  OdeTwin twin;
  ASSERT_NE(twin.world(), nullptr);
  dVector3 gravity;
  dWorldGetGravity(twin.world(), gravity);
  EXPECT_DOUBLE_EQ(gravity[2], -9.8);
}

}  // namespace
}  // namespace armtwin::sim

namespace armtwin::sim {
namespace {

// A command delay is a hold of the previous command for the delay's
// integration steps. Checked against a twin without delay whose periods
// are a fifth as long, fed by hand the command that acts in each fifth: the
// states at the delayed twin's period ends are the same (the rates bit for
// bit; the angles, unwrapped once a period, to rounding).
TEST(OdeTwinTest, ACommandDelayHoldsThePreviousCommandForTheDelay) {
  TwinConfig fine;
  fine.control_period = 0.002;  // a fifth of 0.01
  const std::vector<Vector3> commands = {Vector3(0.01, 0.30, 0.05), Vector3(-0.02, 0.45, 0.02),
                                         Vector3(0.03, 0.20, -0.04), Vector3(0.0, 0.40, 0.06)};
  // (delay, fifths of a period each command holds late): 0.004 s is two
  // fifths of the period it answers; 0.01 one whole period; 0.016 a period
  // and three fifths (then the command two periods back acts first).
  for (const double delay : {0.004, 0.01, 0.016}) {
    TwinConfig late;
    late.command_delay = delay;
    OdeTwin delayed(ArmModel{}, late);
    OdeTwin by_hand(ArmModel{}, fine);
    const int lag = static_cast<int>(std::lround(delay / fine.control_period));  // in fifths
    // The command acting in fifth j (of all the fifths since the reset):
    // the one of period floor((j - lag) / 5), or none before the first.
    const auto acting = [&](int j) {
      const int period = j - lag < 0 ? -1 : (j - lag) / 5;
      return period < 0 ? Vector3::Zero().eval() : commands[static_cast<std::size_t>(period)];
    };
    for (std::size_t k = 0; k < commands.size(); ++k) {
      TwinInput input;
      input.torque = commands[k];
      const TwinState after = delayed.Step(input);
      Vector3 mean = Vector3::Zero();
      for (int f = 0; f < 5; ++f) {
        TwinInput fifth;
        fifth.torque = acting(static_cast<int>(k) * 5 + f);
        mean += fifth.torque / 5.0;
        by_hand.Step(fifth);
      }
      EXPECT_TRUE(CompareMatrices(after.q, by_hand.state().q, 1e-15)) << "delay " << delay << ", period " << k;
      EXPECT_TRUE(CompareMatrices(after.qd, by_hand.state().qd, 0.0)) << "delay " << delay << ", period " << k;
      // What it says acted: the mean over the period of the torques that did.
      EXPECT_TRUE(CompareMatrices(after.applied_torque, mean, 1e-15)) << "delay " << delay << ", period " << k;
    }
  }
  // A reset forgets the commands: the first period after it holds none.
  TwinConfig late;
  late.command_delay = 0.01;
  OdeTwin twin(ArmModel{}, late), calm;
  TwinInput push;
  push.torque = Vector3(0.0, 0.5, 0.1);
  twin.Step(push);
  twin.Reset(HangingPose(), Vector3::Zero());
  twin.Step(push);
  calm.Step(TwinInput{});
  EXPECT_TRUE(CompareMatrices(twin.state().q, calm.state().q, 0.0));
}

TEST(OdeTwinTest, ACommandDelayIsCheckedWithItsKeyNamed) {
  const auto error = [](const std::string& yaml) {
    return testing::InvalidArgumentMessage([&] { ParseTwinConfig(yaml); });
  };
  EXPECT_TRUE(testing::Contains(error("twin: {command_delay: 0.03}"), "twin.command_delay"));
  EXPECT_TRUE(testing::Contains(error("twin: {command_delay: -0.001}"), "twin.command_delay"));
  EXPECT_TRUE(testing::Contains(error("twin: {command_delay: .nan}"), "twin.command_delay"));
  EXPECT_TRUE(testing::Contains(error("twin: {command_delay: 0.0001}"), "a multiple of twin.ode_step"));
  EXPECT_DOUBLE_EQ(ParseTwinConfig("twin: {command_delay: 0.02}").command_delay, 0.02);
  EXPECT_EQ(ParseTwinConfig("twin: {command_delay: 0.005}").DelaySubsteps(), 20);
}

}  // namespace
}  // namespace armtwin::sim

namespace armtwin::sim {
namespace {

// What held the start acts, late by a period, as a command would have: the
// first delayed period under HoldStart(tau) is a period of tau on time.
TEST(OdeTwinTest, AHeldStartActsUntilTheFirstCommandDoes) {
  TwinConfig late;
  late.command_delay = 0.01;
  OdeTwin delayed(ArmModel{}, late), on_time;
  const Vector3 q0(0.2, 0.3, -0.6);
  delayed.Reset(q0, Vector3::Zero());
  on_time.Reset(q0, Vector3::Zero());
  const Vector3 hold(0.01, 0.35, 0.07);
  delayed.HoldStart(hold);
  EXPECT_TRUE(CompareMatrices(delayed.state().applied_torque, hold, 0.0));
  EXPECT_FALSE(delayed.state().HasLastPeriod());
  TwinInput command;
  command.torque = Vector3(0.0, 0.9, -0.2);
  TwinInput held;
  held.torque = hold;
  delayed.Step(command);
  on_time.Step(held);
  EXPECT_TRUE(CompareMatrices(delayed.state().q, on_time.state().q, 0.0));
  EXPECT_TRUE(CompareMatrices(delayed.state().applied_torque, hold, 0.0));
  // Then the first command acts.
  delayed.Step(held);
  on_time.Step(command);
  EXPECT_TRUE(CompareMatrices(delayed.state().qd, on_time.state().qd, 0.0));
  // Saturated as a command is; only a reset's state can be held.
  OdeTwin strong;
  strong.HoldStart(Vector3(0.0, 50.0, -50.0));
  EXPECT_TRUE(CompareMatrices(strong.state().applied_torque,
                              Vector3(0.0, strong.model().torque_limit(1), -strong.model().torque_limit(2)), 0.0));
  EXPECT_THROW(delayed.HoldStart(hold), std::logic_error);
  EXPECT_THROW(strong.HoldStart(Vector3(0.0, std::nan(""), 0.0)), std::invalid_argument);
}

}  // namespace
}  // namespace armtwin::sim
