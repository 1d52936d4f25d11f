#include "agent/rl/adam.h"

#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "agent/rl/rng.h"
#include "test_util.h"

namespace armtwin::agent {
namespace {

using armtwin::testing::CompareMatrices;

Vector RandomVector(Eigen::Index size, Rng& rng) {
  Vector out(size);
  for (Eigen::Index i = 0; i < size; ++i) out(i) = static_cast<float>(rng.Normal());
  return out;
}

using armtwin::testing::Contains;
using armtwin::testing::InvalidArgumentMessage;

TEST(AdamTest, RejectsBadHyperparameters) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  EXPECT_TRUE(Contains(InvalidArgumentMessage([] { Adam(0, 1e-3f); }), "size = 0"));
  EXPECT_TRUE(Contains(InvalidArgumentMessage([] { Adam(-2, 1e-3f); }), "size = -2"));
  EXPECT_TRUE(Contains(InvalidArgumentMessage([] { Adam(4, -1e-3f); }), "learning_rate = -0.001"));
  EXPECT_TRUE(Contains(InvalidArgumentMessage([&] { Adam(4, nan); }), "learning_rate"));
  EXPECT_TRUE(Contains(InvalidArgumentMessage([] { Adam(4, 1e-3f, 1.0f); }), "beta1 = 1"));
  EXPECT_TRUE(Contains(InvalidArgumentMessage([] { Adam(4, 1e-3f, -0.1f); }), "beta1 = -0.1"));
  EXPECT_TRUE(Contains(InvalidArgumentMessage([] { Adam(4, 1e-3f, 0.9f, 1.0f); }), "beta2 = 1"));
  EXPECT_TRUE(Contains(InvalidArgumentMessage([&] { Adam(4, 1e-3f, 0.9f, nan); }), "beta2"));
  EXPECT_TRUE(Contains(InvalidArgumentMessage([] { Adam(4, 1e-3f, 0.9f, 0.999f, 0.0f); }), "epsilon = 0"));
  EXPECT_NO_THROW(Adam(4, 0.0f, 0.0f, 0.0f, 1e-8f));  // α = 0 freezes; β₁ = β₂ = 0 is sign descent
}

TEST(AdamTest, StartsAtZeroState) {
  const Adam adam(5, 1e-3f);
  EXPECT_EQ(adam.size(), 5);
  EXPECT_EQ(adam.t(), 0);
  EXPECT_EQ(adam.m(), Vector::Zero(5));
  EXPECT_EQ(adam.v(), Vector::Zero(5));
  EXPECT_EQ(adam.learning_rate(), 1e-3f);
  EXPECT_EQ(adam.beta1(), 0.9f);
  EXPECT_EQ(adam.beta2(), 0.999f);
  EXPECT_EQ(adam.epsilon(), 1e-8f);
}

// With bias correction, m̂ = g and v̂ = g² at t = 1: every parameter moves
// by α·g/(|g| + ε) ≈ α·sign(g), whatever the gradient's scale.
TEST(AdamTest, FirstStepMovesEachParameterByTheLearningRate) {
  Rng rng(1);
  const float lr = 1e-3f;
  Adam adam(6, lr);
  Vector params = RandomVector(6, rng);
  const Vector before = params;
  const Vector grad = (Vector(6) << 3.0f, -1e-2f, 250.0f, -7.0f, 0.0f, 1e-3f).finished();
  adam.Step(&params, grad);
  const Vector expected_step = -lr * grad.array().sign().matrix();
  // Observed max |difference| 1.3e-8 (float rounding of params ~1 and the
  // ε/|g| ≤ 1e-5 relative term).
  EXPECT_TRUE(CompareMatrices(params - before, expected_step, 1.5e-7));
  EXPECT_EQ(params(4), before(4));  // a zero gradient does not move
  EXPECT_EQ(adam.t(), 1);
  // m = (1 − β₁) g and v = (1 − β₂) g∘g with the float values of β;
  // observed max |difference| 2.4e-7 for both (m up to 25, v up to 62.5).
  const Eigen::VectorXd g = grad.cast<double>();
  const double one_minus_beta1 = 1.0 - static_cast<double>(0.9f), one_minus_beta2 = 1.0 - static_cast<double>(0.999f);
  EXPECT_TRUE(CompareMatrices(adam.m().cast<double>(), one_minus_beta1 * g, 2.5e-6));
  EXPECT_TRUE(CompareMatrices(adam.v().cast<double>(), one_minus_beta2 * g.cwiseAbs2(), 2.5e-6));
}

// Algorithm 1 of Kingma & Ba in double, step by step.
TEST(AdamTest, MatchesTheReferenceAlgorithmOverManySteps) {
  Rng rng(2);
  const int n = 9;
  const double lr = 0.01, b1 = 0.8, b2 = 0.99, eps = 1e-6;
  Adam adam(n, static_cast<float>(lr), static_cast<float>(b1), static_cast<float>(b2), static_cast<float>(eps));
  Vector params = RandomVector(n, rng);
  Eigen::VectorXd theta = params.cast<double>(), m = Eigen::VectorXd::Zero(n), v = Eigen::VectorXd::Zero(n);
  for (int t = 1; t <= 30; ++t) {
    const Vector grad = RandomVector(n, rng) + Vector::Constant(n, 0.3f);
    adam.Step(&params, grad);
    const Eigen::VectorXd g = grad.cast<double>();
    m = b1 * m + (1 - b1) * g;
    v = b2 * v + (1 - b2) * g.cwiseAbs2();
    const Eigen::ArrayXd m_hat = m.array() / (1 - std::pow(b1, t)), v_hat = v.array() / (1 - std::pow(b2, t));
    theta.array() -= lr * m_hat / (v_hat.sqrt() + eps);
  }
  EXPECT_EQ(adam.t(), 30);
  // Observed max |difference| 2.0e-7 (params), 6.1e-8 (m), 3.0e-7 (v).
  EXPECT_TRUE(CompareMatrices(params.cast<double>(), theta, 2e-6));
  EXPECT_TRUE(CompareMatrices(adam.m().cast<double>(), m, 6e-7));
  EXPECT_TRUE(CompareMatrices(adam.v().cast<double>(), v, 3e-6));
}

// f(x) = ½ Σ a_i (x_i − c_i)², an ill-conditioned quadratic (a from 0.01 to
// 100): Adam's per-coordinate scaling reaches the minimum in every
// coordinate.
TEST(AdamTest, MinimisesAQuadratic) {
  const Vector a = (Vector(5) << 0.01f, 0.1f, 1.0f, 10.0f, 100.0f).finished();
  const Vector c = (Vector(5) << 1.0f, -2.0f, 0.5f, 3.0f, -1.0f).finished();
  Vector x = Vector::Zero(5);
  Adam adam(5, 0.05f);
  const auto f = [&](const Vector& p) { return 0.5f * a.dot((p - c).cwiseAbs2()); };
  const float f0 = f(x);
  for (int k = 0; k < 3000; ++k) adam.Step(&x, a.cwiseProduct(x - c));
  // Converged to float precision: observed max |x − c| 2.4e-7 and
  // f(x)/f(0) 3e-15.
  EXPECT_TRUE(CompareMatrices(x, c, 2.5e-6));
  EXPECT_LT(f(x), 3e-14f * f0);
}

TEST(AdamTest, SetStateResumesBitForBit) {
  Rng rng(3);
  Adam original(7, 1e-2f);
  Vector params = RandomVector(7, rng);
  for (int k = 0; k < 5; ++k) original.Step(&params, RandomVector(7, rng));

  Adam resumed(7, 1e-2f);
  resumed.SetState(original.m(), original.v(), original.t());
  EXPECT_EQ(resumed.t(), 5);
  Vector params_resumed = params;
  for (int k = 0; k < 5; ++k) {
    const Vector grad = RandomVector(7, rng);
    original.Step(&params, grad);
    resumed.Step(&params_resumed, grad);
  }
  EXPECT_TRUE(CompareMatrices(params_resumed, params, 0.0));
  EXPECT_TRUE(CompareMatrices(resumed.m(), original.m(), 0.0));
  EXPECT_TRUE(CompareMatrices(resumed.v(), original.v(), 0.0));
  EXPECT_EQ(resumed.t(), original.t());
}

TEST(AdamTest, SetStateRejectsBadState) {
  Adam adam(3, 1e-3f);
  const Vector ok = Vector::Ones(3);
  EXPECT_TRUE(Contains(InvalidArgumentMessage([&] { adam.SetState(Vector::Ones(2), ok, 1); }), "m has 2 entries"));
  EXPECT_TRUE(Contains(InvalidArgumentMessage([&] { adam.SetState(ok, Vector::Ones(4), 1); }), "v 4"));
  EXPECT_TRUE(Contains(InvalidArgumentMessage([&] { adam.SetState(ok, -ok, 1); }), "v must be finite and >= 0"));
  EXPECT_TRUE(Contains(InvalidArgumentMessage([&] { adam.SetState(ok, ok, -1); }), "t = -1"));
  EXPECT_EQ(adam.t(), 0);  // unchanged by the failed calls
}

TEST(AdamTest, StepRejectsMismatchedSizes) {
  Adam adam(3, 1e-3f);
  Vector params = Vector::Zero(3);
  EXPECT_TRUE(Contains(InvalidArgumentMessage([&] { adam.Step(&params, Vector::Zero(2)); }), "grad 2"));
  Vector longer = Vector::Zero(4);
  EXPECT_TRUE(Contains(InvalidArgumentMessage([&] { adam.Step(&longer, Vector::Zero(3)); }), "params has 4"));
  EXPECT_TRUE(Contains(InvalidArgumentMessage([&] { adam.Step(nullptr, Vector::Zero(3)); }), "params is null"));
  EXPECT_EQ(adam.t(), 0);
}

TEST(AdamTest, LearningRateCanBeChanged) {
  Adam adam(2, 1e-3f);
  adam.set_learning_rate(0.5f);
  EXPECT_EQ(adam.learning_rate(), 0.5f);
  Vector params = Vector::Zero(2);
  adam.Step(&params, (Vector(2) << 1.0f, -1.0f).finished());
  EXPECT_TRUE(CompareMatrices(params, (Vector(2) << -0.5f, 0.5f).finished(), 1e-6));  // observed exact
  EXPECT_TRUE(Contains(InvalidArgumentMessage([&] { adam.set_learning_rate(-1.0f); }), "learning_rate = -1"));
  EXPECT_EQ(adam.learning_rate(), 0.5f);
}

TEST(ClipGradNormTest, ScalesDownToTheMaximumNorm) {
  Vector grad = (Vector(2) << 3.0f, 4.0f).finished();
  EXPECT_EQ(ClipGradNorm(&grad, 1.0f), 5.0f);
  EXPECT_TRUE(CompareMatrices(grad, (Vector(2) << 0.6f, 0.8f).finished(), 1e-7));  // observed exact
  EXPECT_NEAR(grad.norm(), 1.0f, 1e-6f);
}

TEST(ClipGradNormTest, LeavesSmallGradientsAndDisabledClippingAlone) {
  const Vector original = (Vector(3) << 3.0f, -4.0f, 12.0f).finished();  // norm 13
  for (const float max_norm : {13.0f, 20.0f, 0.0f, -1.0f}) {
    Vector grad = original;
    EXPECT_EQ(ClipGradNorm(&grad, max_norm), 13.0f) << "max_norm " << max_norm;
    EXPECT_TRUE(CompareMatrices(grad, original, 0.0)) << "max_norm " << max_norm;
  }
}

TEST(ClipGradNormTest, ReportsANonFiniteNormWithoutScaling) {
  Vector grad = (Vector(2) << std::numeric_limits<float>::infinity(), 1.0f).finished();
  EXPECT_TRUE(std::isinf(ClipGradNorm(&grad, 1.0f)));
  EXPECT_EQ(grad(1), 1.0f);
  EXPECT_TRUE(Contains(InvalidArgumentMessage([] { ClipGradNorm(nullptr, 1.0f); }), "grad is null"));
}

}  // namespace
}  // namespace armtwin::agent
