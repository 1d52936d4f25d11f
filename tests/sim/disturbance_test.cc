#include "sim/disturbance.h"

#include <cmath>
#include <cstdint>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "test_util.h"

namespace armtwin::sim {
namespace {

using armtwin::testing::CompareMatrices;

constexpr double kDt = 0.01;

Vector6 Values(double a, double b, double c, double d = 0.0, double e = 0.0, double f = 0.0) {
  Vector6 v;
  v << a, b, c, d, e, f;
  return v;
}

// Expects Validate(profile) to throw std::invalid_argument whose message
// contains `field`.
void ExpectRejected(const DisturbanceProfile& profile, const std::string& field) {
  try {
    Validate(profile);
    ADD_FAILURE() << "Validate accepted a profile with a bad " << field;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos)
        << "message '" << e.what() << "' does not name " << field;
  }
}

TEST(DisturbanceTest, WindowIsHalfOpen) {
  DisturbanceProfile d;
  d.start_step = 10;
  d.end_step = 20;
  EXPECT_FALSE(d.ActiveAt(9));
  EXPECT_TRUE(d.ActiveAt(10));
  EXPECT_TRUE(d.ActiveAt(19));
  EXPECT_FALSE(d.ActiveAt(20));
  EXPECT_FALSE(d.ActiveAt(-1));
}

TEST(DisturbanceTest, OpenEndedWindowLastsForever) {
  DisturbanceProfile d;
  d.start_step = 3;
  d.end_step = kOpenEnded;
  EXPECT_FALSE(d.ActiveAt(2));
  EXPECT_TRUE(d.ActiveAt(3));
  EXPECT_TRUE(d.ActiveAt(std::int64_t{1} << 40));
}

TEST(DisturbanceTest, ConstantIsExactInsideAndZeroOutside) {
  DisturbanceProfile d;
  d.values = Values(0.1, -0.2, 0.3);
  d.start_step = 5;
  d.end_step = 8;
  EXPECT_NO_THROW(Validate(d));
  EXPECT_TRUE(CompareMatrices(d.ValueAt(4, kDt), Vector6::Zero(), 0.0));
  for (std::int64_t k = 5; k < 8; ++k) {
    EXPECT_TRUE(CompareMatrices(d.ValueAt(k, kDt), d.values, 0.0)) << "step " << k;
  }
  EXPECT_TRUE(CompareMatrices(d.ValueAt(8, kDt), Vector6::Zero(), 0.0));
}

TEST(DisturbanceTest, ImpulseIsExactInsideItsWindow) {
  DisturbanceProfile d;
  d.target = DisturbanceTarget::kEndEffectorWrench;
  d.shape = DisturbanceShape::kImpulse;
  d.values = Values(1.0, 2.0, 3.0, 0.4, 0.5, 0.6);
  d.start_step = 100;
  d.end_step = 101;
  EXPECT_NO_THROW(Validate(d));
  EXPECT_TRUE(CompareMatrices(d.ValueAt(99, kDt), Vector6::Zero(), 0.0));
  EXPECT_TRUE(CompareMatrices(d.ValueAt(100, kDt), d.values, 0.0));
  EXPECT_TRUE(CompareMatrices(d.ValueAt(101, kDt), Vector6::Zero(), 0.0));
}

TEST(DisturbanceTest, SineUsesAbsoluteTime) {
  DisturbanceProfile d;
  d.shape = DisturbanceShape::kSine;
  d.values = Values(0.5, -1.0, 2.0);
  d.frequency = 1.5;
  d.phase = 0.3;
  d.start_step = 50;
  EXPECT_NO_THROW(Validate(d));
  EXPECT_TRUE(CompareMatrices(d.ValueAt(49, kDt), Vector6::Zero(), 0.0));
  for (std::int64_t k : {50, 51, 77, 1234}) {
    const double t = static_cast<double>(k) * kDt;
    const Vector6 expected = d.values * std::sin(2.0 * M_PI * 1.5 * t + 0.3);
    EXPECT_TRUE(CompareMatrices(d.ValueAt(k, kDt), expected, 0.0)) << "step " << k;
  }
}

DisturbanceProfile RandomProfile(std::uint64_t seed) {
  DisturbanceProfile d;
  d.target = DisturbanceTarget::kEndEffectorWrench;
  d.shape = DisturbanceShape::kRandom;
  d.values = Values(1.0, 0.5, 0.0, 2.0, 0.25, 3.0);
  d.seed = seed;
  return d;
}

TEST(DisturbanceTest, RandomIsBoundedAndMeanNearZero) {
  const DisturbanceProfile d = RandomProfile(42);
  EXPECT_NO_THROW(Validate(d));
  constexpr int kSteps = 100000;
  Vector6 sum = Vector6::Zero();
  Vector6 max_abs = Vector6::Zero();
  for (int k = 0; k < kSteps; ++k) {
    const Vector6 v = d.ValueAt(k, kDt);
    for (int i = 0; i < 6; ++i) {
      ASSERT_LE(std::abs(v(i)), d.values(i)) << "step " << k << " component " << i;
    }
    sum += v;
    max_abs = max_abs.cwiseMax(v.cwiseAbs());
  }
  const Vector6 mean = sum / kSteps;
  // Uniform on [−b, b]: standard deviation b/√3, so the mean of 1e5 draws
  // has standard deviation b/√3/√1e5 ≈ 0.0018 b; allow 5 of those.
  for (int i = 0; i < 6; ++i) {
    const double b = d.values(i);
    EXPECT_LE(std::abs(mean(i)), 5.0 * b / std::sqrt(3.0 * kSteps)) << "component " << i;
    // The draws fill the interval: the largest |value| is close to b.
    EXPECT_GE(max_abs(i), 0.999 * b) << "component " << i;
  }
  std::cout << "random mean over " << kSteps << " steps: " << mean.transpose() << "\n";
}

TEST(DisturbanceTest, RandomIsUniform) {
  const DisturbanceProfile d = RandomProfile(99);
  constexpr int kSteps = 100000, kBins = 10;
  std::vector<int> bins(kBins, 0);
  for (int k = 0; k < kSteps; ++k) {
    const double u = d.ValueAt(k, kDt)(0) / d.values(0);  // in [−1, 1)
    ++bins[static_cast<std::size_t>((u + 1.0) / 2.0 * kBins)];
  }
  // Each bin holds 1e4 ± √(1e4 · 0.9) ≈ ±95 draws; allow 5 standard deviations.
  const double expected = static_cast<double>(kSteps) / kBins;
  for (int b = 0; b < kBins; ++b) {
    EXPECT_NEAR(bins[static_cast<std::size_t>(b)], expected, 5.0 * std::sqrt(expected * 0.9))
        << "bin " << b;
  }
}

TEST(DisturbanceTest, RandomIsDeterministicInAnyOrder) {
  const DisturbanceProfile a = RandomProfile(7);
  const DisturbanceProfile b = RandomProfile(7);
  std::vector<Vector6> forward;
  for (int k = 0; k < 200; ++k) forward.push_back(a.ValueAt(k, kDt));
  for (int k = 199; k >= 0; --k) {
    EXPECT_TRUE(CompareMatrices(b.ValueAt(k, kDt), forward[static_cast<std::size_t>(k)], 0.0))
        << "step " << k;
  }
  // A step evaluated twice, between others, gives the same value.
  EXPECT_TRUE(CompareMatrices(a.ValueAt(123, kDt), forward[123], 0.0));
  // The control period does not enter the random shape.
  EXPECT_TRUE(CompareMatrices(a.ValueAt(123, 0.002), forward[123], 0.0));
}

TEST(DisturbanceTest, RandomSeedsAndStepsDiffer) {
  const DisturbanceProfile a = RandomProfile(1);
  const DisturbanceProfile b = RandomProfile(2);
  int equal_seeds = 0, equal_steps = 0;
  for (int k = 0; k < 1000; ++k) {
    const Vector6 va = a.ValueAt(k, kDt);
    if (va(0) == b.ValueAt(k, kDt)(0)) ++equal_seeds;
    if (va(0) == a.ValueAt(k + 1, kDt)(0)) ++equal_steps;
  }
  EXPECT_EQ(equal_seeds, 0);
  EXPECT_EQ(equal_steps, 0);
  // Components are not copies of each other.
  const Vector6 v = a.ValueAt(10, kDt);
  EXPECT_NE(v(0) / a.values(0), v(1) / a.values(1));
}

TEST(DisturbanceTest, RandomIsZeroOutsideItsWindow) {
  DisturbanceProfile d = RandomProfile(3);
  d.start_step = 10;
  d.end_step = 20;
  EXPECT_TRUE(CompareMatrices(d.ValueAt(9, kDt), Vector6::Zero(), 0.0));
  EXPECT_TRUE(CompareMatrices(d.ValueAt(20, kDt), Vector6::Zero(), 0.0));
  EXPECT_GT(d.ValueAt(15, kDt).cwiseAbs().maxCoeff(), 0.0);
}

TEST(DisturbanceTest, ValidateAcceptsDefaults) { EXPECT_NO_THROW(Validate(DisturbanceProfile{})); }

TEST(DisturbanceTest, ValidateRejectsEachBadField) {
  {
    DisturbanceProfile d;
    d.values(1) = std::nan("");
    ExpectRejected(d, "values[1]: must be finite, got nan");
  }
  {
    DisturbanceProfile d;
    d.target = DisturbanceTarget::kEndEffectorWrench;
    d.values(5) = HUGE_VAL;
    ExpectRejected(d, "values[5]: must be");
  }
  {
    DisturbanceProfile d;
    d.values(3) = 1.0;  // a joint torque has only three components
    ExpectRejected(d, "values[3]: must be");
  }
  {
    DisturbanceProfile d;
    d.start_step = -1;
    ExpectRejected(d, "start_step: must be");
  }
  {
    DisturbanceProfile d;
    d.start_step = 10;
    d.end_step = 5;
    ExpectRejected(d, "end_step: must be -1 (open-ended) or in (start_step = 10, 1e+09], got 5");
  }
  {
    DisturbanceProfile d;
    d.start_step = 10;
    d.end_step = 10;  // an empty window
    ExpectRejected(d, "end_step: must be");
  }
  {
    DisturbanceProfile d;
    d.end_step = -5;  // negative, but not the kOpenEnded sentinel
    ExpectRejected(d, "end_step: must be");
  }
  {
    DisturbanceProfile d;
    d.shape = DisturbanceShape::kImpulse;
    ExpectRejected(d, "end_step: must be");
  }
  {
    DisturbanceProfile d;
    d.shape = DisturbanceShape::kSine;
    d.frequency = 0.0;
    ExpectRejected(d, "frequency: must be");
  }
  {
    DisturbanceProfile d;
    d.shape = DisturbanceShape::kSine;
    d.frequency = -2.0;
    ExpectRejected(d, "frequency: must be");
  }
  {
    DisturbanceProfile d;
    d.frequency = std::nan("");
    ExpectRejected(d, "frequency: must be");
  }
  {
    DisturbanceProfile d;
    d.shape = DisturbanceShape::kSine;
    d.frequency = 1.0;
    d.phase = -HUGE_VAL;
    ExpectRejected(d, "phase: must be");
  }
  {
    DisturbanceProfile d;
    d.shape = DisturbanceShape::kRandom;
    d.values(2) = -0.1;
    ExpectRejected(d, "values[2]: must be");
  }
  {
    DisturbanceProfile d;
    d.shape = static_cast<DisturbanceShape>(17);
    ExpectRejected(d, "shape: must be");
  }
  {
    DisturbanceProfile d;
    d.target = static_cast<DisturbanceTarget>(9);
    ExpectRejected(d, "kind: must be joint_torque or ee_wrench, got 9");
  }
}

TEST(DisturbanceTest, RandomHoldIsPiecewiseConstantAndFreshEachEpisode) {
  DisturbanceProfile d;
  d.target = DisturbanceTarget::kEndEffectorWrench;
  d.shape = DisturbanceShape::kRandomHold;
  d.values = Values(0.0, 0.0, 0.0, 0.8, 0.5, 0.0);
  d.start_step = 10;
  d.hold_steps = 25;
  d.seed = 3;
  ASSERT_NO_THROW(Validate(d));
  EXPECT_TRUE(CompareMatrices(d.ValueAt(9, kDt, 4), Vector6::Zero(), 0.0)) << "before the window";
  int changes = 0;
  for (std::uint64_t episode : {0u, 1u, 2u}) {
    for (std::int64_t k = 10; k < 510; ++k) {
      const Vector6 v = d.ValueAt(k, kDt, episode);
      for (int i = 0; i < 6; ++i) ASSERT_LE(std::abs(v(i)), d.values(i)) << "step " << k << " component " << i;
      EXPECT_EQ(v(0), 0.0);
      if (k > 10 && (k - 10) % 25 != 0) {
        // Held within a block.
        ASSERT_TRUE(CompareMatrices(v, d.ValueAt(k - 1, kDt, episode), 0.0)) << "step " << k;
      } else if (k > 10 && !CompareMatrices(v, d.ValueAt(k - 1, kDt, episode), 0.0)) {
        ++changes;
      }
    }
  }
  // 19 block boundaries per episode, and every one draws afresh.
  EXPECT_EQ(changes, 3 * 19);
  // Each episode has its own sequence; the same episode, the same one.
  EXPECT_NE(d.ValueAt(10, kDt, 0)(3), d.ValueAt(10, kDt, 1)(3));
  EXPECT_TRUE(CompareMatrices(d.ValueAt(123, kDt, 7), d.ValueAt(123, kDt, 7), 0.0));
  DisturbanceProfile other = d;
  other.seed = 4;
  EXPECT_NE(d.ValueAt(10, kDt, 0)(3), other.ValueAt(10, kDt, 0)(3));
}

TEST(DisturbanceTest, RandomHoldNeedsItsBlockLength) {
  DisturbanceProfile d;
  d.shape = DisturbanceShape::kRandomHold;
  ExpectRejected(d, "hold_steps: must be");
  d.hold_steps = -2;
  ExpectRejected(d, "hold_steps: must be");
  DisturbanceProfile constant;
  constant.hold_steps = 5;
  ExpectRejected(constant, "hold_steps: must be");
}

TEST(DisturbanceTest, ValidateAcceptsGoodProfiles) {
  DisturbanceProfile sine;
  sine.shape = DisturbanceShape::kSine;
  sine.frequency = 2.0;
  sine.values = Values(-0.3, 0.3, 0.0);  // a negative amplitude is a phase flip
  EXPECT_NO_THROW(Validate(sine));
  DisturbanceProfile impulse;
  impulse.shape = DisturbanceShape::kImpulse;
  impulse.start_step = 4;
  impulse.end_step = 5;
  EXPECT_NO_THROW(Validate(impulse));
}

TEST(DisturbanceTest, NamesRoundTrip) {
  for (DisturbanceShape shape : {DisturbanceShape::kConstant, DisturbanceShape::kImpulse,
                                 DisturbanceShape::kSine, DisturbanceShape::kRandom,
                                 DisturbanceShape::kRandomHold}) {
    EXPECT_EQ(util::ValueOf<DisturbanceShape>(util::NameOf(shape)), shape) << util::NameOf(shape);
  }
  for (DisturbanceTarget target :
       {DisturbanceTarget::kJointTorque, DisturbanceTarget::kEndEffectorWrench}) {
    EXPECT_EQ(util::ValueOf<DisturbanceTarget>(util::NameOf(target)), target) << util::NameOf(target);
  }
  EXPECT_STREQ(util::NameOf(DisturbanceShape::kSine), "sine");
  EXPECT_STREQ(util::NameOf(DisturbanceTarget::kJointTorque), "joint_torque");
  EXPECT_STREQ(util::NameOf(DisturbanceTarget::kEndEffectorWrench), "ee_wrench");
  EXPECT_FALSE(util::ValueOf<DisturbanceShape>("Sine"));
  EXPECT_FALSE(util::ValueOf<DisturbanceShape>(""));
  EXPECT_FALSE(util::ValueOf<DisturbanceTarget>("kJointTorque"));
  EXPECT_EQ(util::Alternatives<DisturbanceShape>(), "constant, impulse, sine, random or random_hold");
}

// A request that asks for a joint torque in a window, valid as it is.
DisturbanceRequest Push() {
  DisturbanceRequest r;
  r.id = "push";
  r.values = {0.0, 0.2, 0.0};
  r.start_step = 10;
  r.end_step = 20;
  return r;
}

std::string RequestError(const DisturbanceRequest& r) {
  try {
    ToProfile(r, 100, 0.01, 50.0);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "accepted";
}

TEST(DisturbanceTest, ARequestBecomesTheProfileItAsksFor) {
  DisturbanceProfile p = ToProfile(Push(), 100, 0.01, 50.0);
  EXPECT_EQ(p.shape, DisturbanceShape::kImpulse);  // a window with an end
  EXPECT_EQ(p.start_step, 10);
  EXPECT_EQ(p.end_step, 20);
  EXPECT_EQ(p.values(1), 0.2);
  DisturbanceRequest open = Push();
  open.end_step.reset();
  EXPECT_EQ(ToProfile(open, 100, 0.01, 50.0).shape, DisturbanceShape::kConstant);
  EXPECT_EQ(ToProfile(open, 100, 0.01, 50.0).end_step, kOpenEnded);
  // `now`: from the current step, ceil(duration / period) steps, an impulse.
  DisturbanceRequest now = Push();
  now.start_step = 0;
  now.end_step.reset();
  now.now = true;
  now.duration = 0.055;
  p = ToProfile(now, 100, 0.01, 50.0);
  EXPECT_EQ(p.start_step, 100);
  EXPECT_EQ(p.end_step, 106);
  EXPECT_EQ(p.shape, DisturbanceShape::kImpulse);
  // A profile's request asks for the profile again.
  DisturbanceProfile sine;
  sine.target = DisturbanceTarget::kEndEffectorWrench;
  sine.shape = DisturbanceShape::kSine;
  sine.values(4) = 0.3;
  sine.frequency = 1.5;
  sine.phase = 0.25;
  sine.start_step = 7;
  const DisturbanceProfile again = ToProfile(ToRequest("s", sine), 0, 0.01, 50.0);
  EXPECT_EQ(again.shape, sine.shape);
  EXPECT_EQ(again.values, sine.values);
  EXPECT_EQ(again.frequency, sine.frequency);
  EXPECT_EQ(again.end_step, kOpenEnded);
}

TEST(DisturbanceTest, EachRuleOfARequestHasOneMessageNamingItsField) {
  const auto with = [](auto change) {
    DisturbanceRequest r = Push();
    change(r);
    return RequestError(r);
  };
  EXPECT_EQ(RequestError(Push()), "accepted");
  EXPECT_TRUE(testing::Contains(with([](auto& r) { r.id = "a b"; }), "id: may only hold"));
  EXPECT_EQ(with([](auto& r) { r.values = {1, 2}; }),
            "values: must be 3 numbers for a joint_torque (or 6, the last 3 zero), got 2 numbers");
  EXPECT_EQ(with([](auto& r) {
              r.kind = DisturbanceTarget::kEndEffectorWrench;
              r.values = {1, 2, 3};
            }),
            "values: must be 6 numbers for an ee_wrench (force N, torque N*m), got 3 numbers");
  EXPECT_EQ(with([](auto& r) { r.values = {0, 0, 0, 0, 0.1, 0}; }),
            "values[4]: must be 0 for a joint_torque disturbance (only values 0-2 act), got 0.1");
  EXPECT_EQ(with([](auto& r) { r.values = {0, 60, 0}; }),
            "values[1]: must be within +-50 N*m or N (arm.max_disturbance), got 60");
  EXPECT_EQ(with([](auto& r) { r.duration = 0.5; }),
            "duration: must be 0 unless now (a window in steps has no duration), got 0.5");
  EXPECT_EQ(with([](auto& r) {
              r.now = true;
              r.duration = 1.0;
            }),
            "start_step: must be 0 for a now disturbance (its window is its duration), got 10");
  EXPECT_EQ(with([](auto& r) {
              r.now = true;
              r.start_step = 0;
            }),
            "duration: must be in (0, 1e+06] s for a now disturbance, got 0");
  EXPECT_EQ(with([](auto& r) { r.end_step = 5; }),
            "end_step: must be -1 (open-ended) or in (start_step = 10, 1e+09], got 5");
  EXPECT_EQ(with([](auto& r) { r.frequency = 2.0; }),
            "frequency: must be 0 for shape impulse (only sine uses it), got 2");
  EXPECT_EQ(with([](auto& r) { r.shape = DisturbanceShape::kRandomHold; }),
            "hold_steps: must be in [1, 1e+09] for random_hold, got 0");
}

TEST(DisturbanceTest, SumSplitsByTarget) {
  DisturbanceProfile torque_a;
  torque_a.values = Values(0.1, 0.2, 0.3);
  DisturbanceProfile torque_b;
  torque_b.values = Values(1.0, 0.0, -1.0);
  torque_b.start_step = 5;
  torque_b.end_step = 10;
  DisturbanceProfile wrench;
  wrench.target = DisturbanceTarget::kEndEffectorWrench;
  wrench.values = Values(1.0, 2.0, 3.0, 4.0, 5.0, 6.0);
  DisturbanceProfile wrench_sine = wrench;
  wrench_sine.shape = DisturbanceShape::kSine;
  wrench_sine.frequency = 1.0;
  const std::vector<DisturbanceProfile> profiles = {torque_a, torque_b, wrench, wrench_sine};

  const DisturbanceSum at0 = SumDisturbances(profiles, 0, kDt);
  EXPECT_TRUE(CompareMatrices(at0.joint_torque, Vector3(0.1, 0.2, 0.3), 0.0));
  EXPECT_TRUE(CompareMatrices(at0.wrench_WE, wrench.values, 0.0));  // sin(0) = 0

  const DisturbanceSum at7 = SumDisturbances(profiles, 7, kDt);
  EXPECT_TRUE(CompareMatrices(at7.joint_torque, Vector3(1.1, 0.2, -0.7), 1e-15));
  const Vector6 expected_wrench = wrench.values * (1.0 + std::sin(2.0 * M_PI * 0.07));
  EXPECT_TRUE(CompareMatrices(at7.wrench_WE, expected_wrench, 1e-14));

  const DisturbanceSum empty = SumDisturbances({}, 3, kDt);
  EXPECT_TRUE(CompareMatrices(empty.joint_torque, Vector3::Zero(), 0.0));
  EXPECT_TRUE(CompareMatrices(empty.wrench_WE, Vector6::Zero(), 0.0));
}

}  // namespace
}  // namespace armtwin::sim
