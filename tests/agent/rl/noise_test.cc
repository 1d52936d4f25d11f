#include "agent/rl/noise.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "agent/rl/rng.h"
#include "test_util.h"

namespace armtwin::agent {
namespace {

using armtwin::testing::CompareMatrices;

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// Statistical checks below use a fixed seed, so each statistic is one fixed
// number; the tolerance is kZ standard errors of that statistic, computed
// from the theory, so a correct implementation passes with any seed with
// probability ≈ 1 − 6·10⁻⁵ per check and a wrong one by more than that fails.
constexpr double kZ = 4.0;

using armtwin::testing::ExpectInvalid;

// Running sums over many scalar samples (double precision).
struct Moments {
  double n = 0.0, sum = 0.0, sum_sq = 0.0;
  void Add(double x) {
    n += 1.0;
    sum += x;
    sum_sq += x * x;
  }
  double Mean() const { return sum / n; }
  double Variance() const { return (sum_sq - sum * sum / n) / (n - 1.0); }
};

// ---------------------------------------------------------------------------
// Ornstein–Uhlenbeck

TEST(OrnsteinUhlenbeckNoiseTest, ConstructorRejectsBadParametersNamingThem) {
  using N = OrnsteinUhlenbeckNoise;
  ExpectInvalid([] { N(0, 0.15, 0.2, 0.01); }, "size (0) must be >= 1");
  ExpectInvalid([] { N(-3, 0.15, 0.2, 0.01); }, "size (-3)");
  ExpectInvalid([] { N(2, -0.1, 0.2, 0.01); }, "theta (-0.1) must be finite and >= 0");
  ExpectInvalid([] { N(2, kNan, 0.2, 0.01); }, "theta (nan)");
  ExpectInvalid([] { N(2, kInf, 0.2, 0.01); }, "theta (inf)");
  ExpectInvalid([] { N(2, 0.15, -0.2, 0.01); }, "sigma (-0.2) must be finite and >= 0");
  ExpectInvalid([] { N(2, 0.15, kInf, 0.01); }, "sigma (inf)");
  ExpectInvalid([] { N(2, 0.15, 0.2, 0.0); }, "dt (0) must be finite and > 0");
  ExpectInvalid([] { N(2, 0.15, 0.2, -0.01); }, "dt (-0.01)");
  ExpectInvalid([] { N(2, 0.15, 0.2, kNan); }, "dt (nan)");
  ExpectInvalid([] { N(2, 0.15, 0.2, 0.01, kNan); }, "mu (nan) must be finite");
  ExpectInvalid([] { N(2, 0.15, 0.2, 0.01, -kInf); }, "mu (-inf)");
  ExpectInvalid([] { N(2, 200.0, 0.2, 0.01); }, "theta * dt (200 * 0.01) must be < 2");
  // The edges of the ranges are accepted.
  EXPECT_NO_THROW(N(1, 0.0, 0.0, 1e-6, -3.0));
  EXPECT_NO_THROW(N(1, 199.0, 0.2, 0.01));
}

TEST(OrnsteinUhlenbeckNoiseTest, StartsAtMuAndReportsItsParameters) {
  const OrnsteinUhlenbeckNoise noise(4, 0.15, 0.2, 0.01, 0.5);
  EXPECT_EQ(noise.size(), 4);
  EXPECT_EQ(noise.theta(), 0.15);
  EXPECT_EQ(noise.sigma(), 0.2);
  EXPECT_EQ(noise.dt(), 0.01);
  EXPECT_EQ(noise.mu(), 0.5);
  EXPECT_TRUE(CompareMatrices(noise.state(), Vector::Constant(4, 0.5f), 0.0));
}

TEST(OrnsteinUhlenbeckNoiseTest, SampleIsOneEulerMaruyamaStepWithOneNormalPerDimensionInOrder) {
  const double theta = 0.7, sigma = 0.3, dt = 0.05, mu = -0.2;
  OrnsteinUhlenbeckNoise noise(3, theta, sigma, dt, mu);
  Rng rng(1);
  Rng twin(1);
  Eigen::VectorXd x = Eigen::VectorXd::Constant(3, mu);
  for (int step = 0; step < 50; ++step) {
    for (int i = 0; i < 3; ++i) {
      x(i) += theta * (mu - x(i)) * dt + sigma * std::sqrt(dt) * twin.Normal();
    }
    const Vector& sample = noise.Sample(rng);
    EXPECT_TRUE(&sample == &noise.state());
    // float state against a double reference: a few float roundings.
    ASSERT_TRUE(CompareMatrices(sample, x.cast<float>(), 1e-6)) << "step " << step;
  }
  EXPECT_TRUE(rng == twin) << "Sample drew more or fewer than one normal per dimension";
}

TEST(OrnsteinUhlenbeckNoiseTest, SameSeedGivesTheSameSequenceAndDifferentSeedsDiffer) {
  OrnsteinUhlenbeckNoise a(3, 0.15, 0.2, 0.01), b(3, 0.15, 0.2, 0.01), c(3, 0.15, 0.2, 0.01);
  Rng rng_a(7), rng_b(7), rng_c(8);
  for (int step = 0; step < 100; ++step) {
    const Vector xa = a.Sample(rng_a);
    ASSERT_TRUE(CompareMatrices(b.Sample(rng_b), xa, 0.0)) << "step " << step;
    EXPECT_FALSE(c.Sample(rng_c) == xa) << "step " << step;
  }
}

TEST(OrnsteinUhlenbeckNoiseTest, ResetReturnsToMuWithoutDrawing) {
  OrnsteinUhlenbeckNoise noise(3, 0.15, 0.2, 0.01, 0.25);
  Rng rng(9);
  for (int step = 0; step < 20; ++step) noise.Sample(rng);
  EXPECT_FALSE(noise.state() == Vector::Constant(3, 0.25f));
  const Rng before = rng;
  noise.Reset();
  EXPECT_TRUE(CompareMatrices(noise.state(), Vector::Constant(3, 0.25f), 0.0));
  EXPECT_TRUE(rng == before);
  // After a reset the process continues as a fresh one on the same stream.
  OrnsteinUhlenbeckNoise fresh(3, 0.15, 0.2, 0.01, 0.25);
  Rng fresh_rng = rng;
  EXPECT_TRUE(CompareMatrices(noise.Sample(rng), fresh.Sample(fresh_rng), 0.0));
}

TEST(OrnsteinUhlenbeckNoiseTest, WithoutDiffusionItRelaxesGeometricallyToMu) {
  // σ = 0: x_k − μ = (1 − θdt)^k (x_0 − μ), the Euler drift alone.
  const double theta = 2.0, dt = 0.01, mu = 0.5;
  OrnsteinUhlenbeckNoise noise(2, theta, 0.0, dt, mu);
  Vector x0(2);
  x0 << 1.5f, -0.5f;
  noise.set_state(x0);
  Rng rng(10);
  for (int k = 1; k <= 500; ++k) {
    noise.Sample(rng);
    const double decay = std::pow(1.0 - theta * dt, k);
    for (int i = 0; i < 2; ++i) {
      const double expected = mu + decay * (x0(i) - mu);
      ASSERT_NEAR(noise.state()(i), expected, 1e-6) << "step " << k << ", dim " << i;
    }
  }
}

// Mean, variance and lag-1 autocorrelation along one long path per
// dimension. The discrete process is AR(1) with ρ = 1 − θdt and stationary
// variance v = σ²dt/(1 − ρ²) = σ²/(θ(2 − θdt)), which is σ²/(2θ) up to a
// relative O(θdt/2) (0.25% here). Standard errors for N correlated samples:
// mean √(v(1+ρ)/(N(1−ρ))), variance v√(2(1+ρ²)/(N(1−ρ²))), lag-1
// correlation √((1−ρ²)/N); the D dimensions are independent paths, pooled.
TEST(OrnsteinUhlenbeckNoiseTest, LongRunMeanIsMuAndVarianceIsSigmaSquaredOverTwoTheta) {
  constexpr int kDims = 8;
  constexpr int kBurnIn = 2000;  // 10 time constants 1/θ
  constexpr int kSteps = 1'000'000;
  const double theta = 0.5, sigma = 0.3, dt = 0.01, mu = 0.2;
  OrnsteinUhlenbeckNoise noise(kDims, theta, sigma, dt, mu);
  Rng rng(20);
  for (int k = 0; k < kBurnIn; ++k) noise.Sample(rng);

  Moments moments;
  double lag_sum = 0.0;     // Σ (x_k − μ)(x_{k+1} − μ)
  double square_sum = 0.0;  // Σ (x_k − μ)²
  Eigen::VectorXd previous = noise.state().cast<double>();
  for (int k = 0; k < kSteps; ++k) {
    const Vector& x = noise.Sample(rng);
    for (int i = 0; i < kDims; ++i) {
      moments.Add(x(i));
      lag_sum += (previous(i) - mu) * (x(i) - mu);
      square_sum += (previous(i) - mu) * (previous(i) - mu);
      previous(i) = x(i);
    }
  }

  const double n = moments.n;
  const double rho = 1.0 - theta * dt;
  const double v_continuous = sigma * sigma / (2.0 * theta);
  const double v_discrete = sigma * sigma / (theta * (2.0 - theta * dt));
  const double se_mean = std::sqrt(v_discrete * (1.0 + rho) / (n * (1.0 - rho)));
  const double se_var = v_discrete * std::sqrt(2.0 * (1.0 + rho * rho) / (n * (1.0 - rho * rho)));
  const double se_rho = std::sqrt((1.0 - rho * rho) / n);
  const double variance = moments.Variance();
  const double lag1 = lag_sum / square_sum;

  EXPECT_NEAR(moments.Mean(), mu, kZ * se_mean);
  EXPECT_NEAR(variance, v_discrete, kZ * se_var);
  // The continuous-time value, allowing for the known discretisation bias.
  EXPECT_NEAR(variance, v_continuous, kZ * se_var + (v_discrete - v_continuous));
  EXPECT_NEAR(lag1, rho, kZ * se_rho);
}

// θ = 0: x_k − μ = σ√dt Σ n_j, so across independent paths the variance at
// t = k·dt is exactly σ²t (and the mean μ). Paths are the dimensions of one
// process, restarted by Reset(); the sample variance of M Gaussian values
// has standard error v√(2/(M − 1)).
TEST(OrnsteinUhlenbeckNoiseTest, WithoutReversionItIsARandomWalkOfVarianceSigmaSquaredT) {
  constexpr int kDims = 2000;
  constexpr int kRepeats = 10;
  const double sigma = 0.5, dt = 0.01, mu = -0.3;
  const std::vector<int> checkpoints = {25, 100, 400};  // t = 0.25, 1, 4 s
  OrnsteinUhlenbeckNoise noise(kDims, 0.0, sigma, dt, mu);
  Rng rng(30);
  std::vector<Moments> at(checkpoints.size());
  for (int repeat = 0; repeat < kRepeats; ++repeat) {
    noise.Reset();
    std::size_t next = 0;
    for (int k = 1; k <= checkpoints.back(); ++k) {
      const Vector& x = noise.Sample(rng);
      if (k == checkpoints[next]) {
        for (int i = 0; i < kDims; ++i) at[next].Add(x(i));
        ++next;
      }
    }
  }
  for (std::size_t c = 0; c < checkpoints.size(); ++c) {
    const double t = checkpoints[c] * dt;
    const double v = sigma * sigma * t;
    const double m = at[c].n;
    SCOPED_TRACE("t = " + std::to_string(t));
    EXPECT_NEAR(at[c].Mean(), mu, kZ * std::sqrt(v / m));
    EXPECT_NEAR(at[c].Variance(), v, kZ * v * std::sqrt(2.0 / (m - 1.0)));
  }
}

TEST(OrnsteinUhlenbeckNoiseTest, SetStateRestoresACheckpointExactly) {
  OrnsteinUhlenbeckNoise noise(3, 0.15, 0.2, 0.01);
  Rng rng(40);
  for (int step = 0; step < 30; ++step) noise.Sample(rng);
  const Vector saved_state = noise.state();
  const Rng saved_rng = rng;

  OrnsteinUhlenbeckNoise restored(3, 0.15, 0.2, 0.01);
  restored.set_state(saved_state);
  Rng restored_rng = saved_rng;
  EXPECT_TRUE(CompareMatrices(restored.state(), noise.state(), 0.0));
  for (int step = 0; step < 30; ++step) {
    ASSERT_TRUE(CompareMatrices(restored.Sample(restored_rng), noise.Sample(rng), 0.0));
  }
}

TEST(OrnsteinUhlenbeckNoiseTest, SetStateRejectsWrongSizesAndNonFiniteValues) {
  OrnsteinUhlenbeckNoise noise(3, 0.15, 0.2, 0.01, 0.1);
  ExpectInvalid([&] { noise.set_state(Vector::Zero(2)); }, "x has size 2; expected size = 3");
  Vector bad = Vector::Zero(3);
  bad(1) = std::numeric_limits<float>::quiet_NaN();
  ExpectInvalid([&] { noise.set_state(bad); }, "x has a non-finite entry");
  EXPECT_TRUE(CompareMatrices(noise.state(), Vector::Constant(3, 0.1f), 0.0));
}

// ---------------------------------------------------------------------------
// Gaussian

TEST(GaussianNoiseTest, ConstructorRejectsBadParametersNamingThem) {
  ExpectInvalid([] { GaussianNoise(0, 0.1); }, "size (0) must be >= 1");
  ExpectInvalid([] { GaussianNoise(2, -0.1); }, "sigma (-0.1) must be finite and >= 0");
  ExpectInvalid([] { GaussianNoise(2, kNan); }, "sigma (nan)");
  ExpectInvalid([] { GaussianNoise(2, kInf); }, "sigma (inf)");
  const GaussianNoise noise(5, 0.0);
  EXPECT_EQ(noise.size(), 5);
  EXPECT_EQ(noise.sigma(), 0.0);
}

TEST(GaussianNoiseTest, SampleIsSigmaTimesOneNormalPerDimensionInOrder) {
  GaussianNoise noise(4, 0.3);
  Rng rng(50);
  Rng twin(50);
  for (int step = 0; step < 50; ++step) {
    Vector expected(4);
    for (int i = 0; i < 4; ++i) expected(i) = static_cast<float>(0.3 * twin.Normal());
    ASSERT_TRUE(CompareMatrices(noise.Sample(rng), expected, 0.0)) << "step " << step;
  }
  EXPECT_TRUE(rng == twin);
}

TEST(GaussianNoiseTest, SameSeedGivesTheSameSequenceAndDifferentSeedsDiffer) {
  GaussianNoise a(3, 0.2), b(3, 0.2), c(3, 0.2);
  Rng rng_a(60), rng_b(60), rng_c(61);
  for (int step = 0; step < 100; ++step) {
    const Vector xa = a.Sample(rng_a);
    ASSERT_TRUE(CompareMatrices(b.Sample(rng_b), xa, 0.0)) << "step " << step;
    EXPECT_FALSE(c.Sample(rng_c) == xa) << "step " << step;
  }
}

TEST(GaussianNoiseTest, ResetDrawsNothingAndZeroSigmaGivesZero) {
  GaussianNoise noise(3, 0.0);
  Rng rng(70);
  const Rng before = rng;
  noise.Reset();
  EXPECT_TRUE(rng == before);
  EXPECT_TRUE(CompareMatrices(noise.Sample(rng), Vector::Zero(3), 0.0));
}

// N independent N(0, σ²) values: the mean has standard error σ/√N, the
// sample standard deviation σ/√(2N), and a correlation coefficient between
// independent streams 1/√N (lag-1 in time, and neighbouring dimensions).
TEST(GaussianNoiseTest, EmpiricalMeanAndStandardDeviationMatchAndSamplesAreUncorrelated) {
  constexpr int kDims = 10;
  constexpr int kSteps = 100'000;
  const double sigma = 0.35;
  GaussianNoise noise(kDims, sigma);
  Rng rng(80);
  Moments moments;
  double lag_sum = 0.0, cross_sum = 0.0, pairs = 0.0, cross_pairs = 0.0;
  Eigen::VectorXd previous = noise.Sample(rng).cast<double>();
  for (int k = 0; k < kSteps; ++k) {
    const Vector& x = noise.Sample(rng);
    for (int i = 0; i < kDims; ++i) {
      moments.Add(x(i));
      lag_sum += previous(i) * x(i);
      pairs += 1.0;
      if (i + 1 < kDims) {
        cross_sum += static_cast<double>(x(i)) * x(i + 1);
        cross_pairs += 1.0;
      }
      previous(i) = x(i);
    }
  }
  const double n = moments.n;
  const double v = sigma * sigma;
  EXPECT_NEAR(moments.Mean(), 0.0, kZ * sigma / std::sqrt(n));
  EXPECT_NEAR(std::sqrt(moments.Variance()), sigma, kZ * sigma / std::sqrt(2.0 * n));
  EXPECT_NEAR(lag_sum / pairs / v, 0.0, kZ / std::sqrt(pairs));
  EXPECT_NEAR(cross_sum / cross_pairs / v, 0.0, kZ / std::sqrt(cross_pairs));
}

}  // namespace
}  // namespace armtwin::agent
