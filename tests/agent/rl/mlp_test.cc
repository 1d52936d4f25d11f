#include "agent/rl/mlp.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "agent/rl/rng.h"
#include "test_util.h"

namespace armtwin::agent {
namespace {

using armtwin::testing::CompareMatrices;

Matrix RandomMatrix(Eigen::Index rows, Eigen::Index cols, Rng& rng) {
  Matrix out(rows, cols);
  for (Eigen::Index i = 0; i < out.size(); ++i) out(i) = static_cast<float>(rng.Normal());
  return out;
}

// Parameters of a "trained" size rather than the DDPG initialisation: the
// last layer's ±3e-3 would keep tanh in its linear range and make every
// hidden-layer gradient tiny, so that a wrong backward formula there could
// hide below the tolerance.
void RandomizeParams(Mlp* mlp, Rng& rng, double half_width = 0.6) {
  for (Eigen::Index i = 0; i < mlp->num_params(); ++i) {
    mlp->params()(i) = static_cast<float>(rng.Uniform(-half_width, half_width));
  }
}

using armtwin::testing::Contains;
using armtwin::testing::InvalidArgumentMessage;

// An independent double-precision evaluation of the network, sample by
// sample and entry by entry, reading W_l and b_l from `params` by the
// documented layout of Mlp::params().
Eigen::MatrixXd ReferenceForward(const Mlp& mlp, const Eigen::VectorXd& params, const Eigen::MatrixXd& X) {
  const std::vector<int>& n = mlp.sizes();
  const std::size_t num_layers = n.size() - 1;
  Eigen::MatrixXd Y(mlp.output_size(), X.cols());
  for (Eigen::Index s = 0; s < X.cols(); ++s) {
    std::vector<double> a(X.col(s).data(), X.col(s).data() + X.rows());
    Eigen::Index offset = 0;
    for (std::size_t l = 0; l < num_layers; ++l) {
      const int rows = n[l + 1], cols = n[l];
      std::vector<double> z(rows, 0.0);
      for (int i = 0; i < rows; ++i) {
        double sum = params(offset + Eigen::Index{rows} * cols + i);  // b_l(i)
        for (int j = 0; j < cols; ++j) sum += params(offset + Eigen::Index{j} * rows + i) * a[j];  // W_l(i, j)
        z[i] = sum;
      }
      offset += Eigen::Index{rows} * (cols + 1);
      if (l + 1 < num_layers) {
        for (double& v : z) v = std::max(v, 0.0);
      } else if (mlp.output_activation() == OutputActivation::kTanh) {
        for (int i = 0; i < rows; ++i) z[i] = mlp.output_scale()(i) * std::tanh(z[i]);
      }
      a = z;
    }
    for (int i = 0; i < mlp.output_size(); ++i) Y(i, s) = a[i];
  }
  return Y;
}

// ---------------------------------------------------------------------------
// Construction

TEST(MlpTest, RejectsBadSizes) {
  Rng rng(1);
  EXPECT_TRUE(Contains(InvalidArgumentMessage([&] { Mlp({}, OutputActivation::kLinear, Vector(), rng); }),
                       "at least 2 entries"));
  EXPECT_TRUE(Contains(InvalidArgumentMessage([&] { Mlp({4}, OutputActivation::kLinear, Vector(), rng); }),
                       "at least 2 entries"));
  EXPECT_TRUE(Contains(InvalidArgumentMessage([&] { Mlp({4, 0, 2}, OutputActivation::kLinear, Vector(), rng); }),
                       "sizes[1] = 0"));
  EXPECT_TRUE(Contains(InvalidArgumentMessage([&] { Mlp({4, 8, -3}, OutputActivation::kLinear, Vector(), rng); }),
                       "sizes[2] = -3"));
  EXPECT_TRUE(Contains(InvalidArgumentMessage([&] { Mlp({4, 8, 2}, OutputActivation::kTanh, Vector::Ones(3), rng); }),
                       "output_scale has 3 entries"));
  EXPECT_TRUE(Contains(InvalidArgumentMessage([&] { Mlp({4, 8, 2}, OutputActivation::kTanh, Vector(), rng); }),
                       "output_scale has 0 entries"));
}

TEST(MlpTest, AccessorsAndParameterCount) {
  Rng rng(1);
  const Vector scale = (Vector(3) << 2.0f, 0.5f, 1.5f).finished();
  const Mlp mlp({5, 16, 16, 3}, OutputActivation::kTanh, scale, rng);
  EXPECT_EQ(mlp.sizes(), (std::vector<int>{5, 16, 16, 3}));
  EXPECT_EQ(mlp.input_size(), 5);
  EXPECT_EQ(mlp.output_size(), 3);
  EXPECT_EQ(mlp.num_layers(), 3);
  EXPECT_EQ(mlp.output_activation(), OutputActivation::kTanh);
  EXPECT_EQ(mlp.output_scale(), scale);
  // (5 + 1)·16 + (16 + 1)·16 + (16 + 1)·3.
  EXPECT_EQ(mlp.num_params(), 96 + 272 + 51);
  EXPECT_EQ(mlp.params().size(), mlp.num_params());
}

TEST(MlpTest, LinearOutputIgnoresTheScale) {
  Rng rng(1);
  const Mlp mlp({3, 4, 2}, OutputActivation::kLinear, Vector::Constant(7, 5.0f), rng);
  EXPECT_EQ(mlp.output_scale(), Vector::Ones(2));
}

TEST(MlpTest, ConstructionIsDeterministic) {
  Rng rng_a(42), rng_b(42), rng_c(43);
  const Mlp a({5, 16, 16, 3}, OutputActivation::kLinear, Vector(), rng_a);
  const Mlp b({5, 16, 16, 3}, OutputActivation::kLinear, Vector(), rng_b);
  const Mlp c({5, 16, 16, 3}, OutputActivation::kLinear, Vector(), rng_c);
  EXPECT_TRUE((a.params().array() == b.params().array()).all());
  EXPECT_EQ(rng_a, rng_b);
  // A different seed changes (nearly) every parameter, not just a few.
  EXPECT_GT((a.params().array() != c.params().array()).count(), a.num_params() * 9 / 10);
}

// The documented draw order: one Rng::Uniform(−r, r) per parameter, in the
// order of params(), and nothing else drawn from the generator.
TEST(MlpTest, InitialisationFollowsTheDdpgPaperInDrawOrder) {
  const std::vector<int> sizes = {5, 16, 16, 3};
  Rng rng(7), replay(7);
  const Mlp mlp(sizes, OutputActivation::kTanh, Vector::Ones(3), rng);
  Eigen::Index i = 0;
  for (std::size_t l = 0; l + 1 < sizes.size(); ++l) {
    const double r = l + 2 < sizes.size() ? 1.0 / std::sqrt(static_cast<double>(sizes[l])) : 3e-3;
    const Eigen::Index count = Eigen::Index{sizes[l + 1]} * (sizes[l] + 1);
    const Eigen::ArrayXf layer = mlp.params().segment(i, count).array();
    EXPECT_LE(layer.abs().maxCoeff(), static_cast<float>(r)) << "layer " << l;
    // The draws span the range (count ≥ 51 uniform draws: the largest is
    // below 0.8 r with probability 0.8^51 ≈ 1e-5; deterministic here).
    EXPECT_GT(layer.abs().maxCoeff(), 0.8f * static_cast<float>(r)) << "layer " << l;
    for (Eigen::Index k = 0; k < count; ++k, ++i) {
      ASSERT_EQ(mlp.params()(i), static_cast<float>(replay.Uniform(-r, r))) << "parameter " << i;
    }
  }
  EXPECT_EQ(i, mlp.num_params());
  EXPECT_EQ(rng, replay);
}

TEST(MlpTest, SingleLayerNetworkUsesTheFinalLayerRange) {
  Rng rng(3);
  const Mlp mlp({4, 2}, OutputActivation::kLinear, Vector(), rng);
  EXPECT_EQ(mlp.num_params(), 10);
  EXPECT_LE(mlp.params().cwiseAbs().maxCoeff(), 3e-3f);
}

// ---------------------------------------------------------------------------
// Forward

TEST(MlpTest, ForwardMatchesADoublePrecisionReference) {
  for (const OutputActivation output : {OutputActivation::kLinear, OutputActivation::kTanh}) {
    Rng rng(11);
    Mlp mlp({5, 16, 16, 3}, output, (Vector(3) << 2.0f, 0.5f, 1.5f).finished(), rng);
    RandomizeParams(&mlp, rng);
    const Matrix X = RandomMatrix(5, 9, rng);
    MlpWorkspace ws;
    const Matrix& Y = mlp.Forward(X, &ws);
    const Eigen::MatrixXd Y_ref = ReferenceForward(mlp, mlp.params().cast<double>(), X.cast<double>());
    // Float rounding only: observed max |difference| 1.8e-7 (3.0e-7 without
    // -march=native).
    EXPECT_TRUE(CompareMatrices(Y.cast<double>(), Y_ref, 1.5e-6));
    EXPECT_EQ(&Y, &ws.activations.back());
  }
}

TEST(MlpTest, BatchedForwardEqualsPerSampleForward) {
  for (const OutputActivation output : {OutputActivation::kLinear, OutputActivation::kTanh}) {
    Rng rng(5);
    Mlp mlp({8, 64, 64, 2}, output, (Vector(2) << 1.5f, 0.7f).finished(), rng);
    RandomizeParams(&mlp, rng, 0.3);
    const Matrix X = RandomMatrix(8, 13, rng);
    MlpWorkspace ws;
    const Matrix Y = mlp.Forward(X, &ws);
    for (Eigen::Index s = 0; s < X.cols(); ++s) {
      // The matrix-matrix and matrix-vector kernels sum in different orders:
      // observed max |difference| 1.8e-7.
      EXPECT_TRUE(CompareMatrices(mlp.Forward(Vector(X.col(s))), Y.col(s), 1e-6)) << "sample " << s;
    }
  }
}

TEST(MlpTest, TanhOutputIsBoundedByTheScale) {
  Rng rng(9);
  const Vector scale = (Vector(2) << 2.0f, 0.25f).finished();
  Mlp mlp({3, 8, 2}, OutputActivation::kTanh, scale, rng);
  RandomizeParams(&mlp, rng, 5.0);  // saturating
  MlpWorkspace ws;
  const Matrix& Y = mlp.Forward(10.0f * RandomMatrix(3, 50, rng), &ws);
  for (Eigen::Index i = 0; i < 2; ++i) {
    EXPECT_LE(Y.row(i).cwiseAbs().maxCoeff(), scale(i));
    EXPECT_GT(Y.row(i).cwiseAbs().maxCoeff(), 0.99f * scale(i));  // saturation reached
  }
}

TEST(MlpTest, WorkspaceIsReusedWithoutReallocation) {
  Rng rng(2);
  Mlp mlp({5, 16, 16, 3}, OutputActivation::kTanh, Vector::Ones(3), rng);
  RandomizeParams(&mlp, rng);
  const Matrix X1 = RandomMatrix(5, 7, rng), X2 = RandomMatrix(5, 7, rng), dY = RandomMatrix(3, 7, rng);
  MlpWorkspace ws;
  Vector grad;
  Matrix dX;
  mlp.Forward(X1, &ws);
  mlp.Backward(ws, dY, &grad, &dX);
  std::vector<const float*> buffers;
  for (const Matrix& m : ws.activations) buffers.push_back(m.data());
  for (const Matrix& m : ws.deltas) buffers.push_back(m.data());
  buffers.push_back(ws.tanh_output.data());
  buffers.push_back(grad.data());
  buffers.push_back(dX.data());

  mlp.Forward(X2, &ws);
  mlp.Backward(ws, dY, &grad, &dX);
  std::vector<const float*> again;
  for (const Matrix& m : ws.activations) again.push_back(m.data());
  for (const Matrix& m : ws.deltas) again.push_back(m.data());
  again.push_back(ws.tanh_output.data());
  again.push_back(grad.data());
  again.push_back(dX.data());
  EXPECT_EQ(again, buffers);

  // A different batch size resizes, and the results stay right.
  const Matrix X3 = RandomMatrix(5, 20, rng);
  const Matrix& Y3 = mlp.Forward(X3, &ws);
  ASSERT_EQ(Y3.cols(), 20);
  EXPECT_TRUE(CompareMatrices(Y3.col(19), mlp.Forward(Vector(X3.col(19))), 1e-6));
}

TEST(MlpTest, ForwardRejectsBadInputs) {
  Rng rng(2);
  const Mlp mlp({5, 16, 3}, OutputActivation::kLinear, Vector(), rng);
  MlpWorkspace ws;
  EXPECT_TRUE(Contains(InvalidArgumentMessage([&] { mlp.Forward(Matrix::Zero(4, 7), &ws); }), "X is 4x7"));
  EXPECT_TRUE(Contains(InvalidArgumentMessage([&] { mlp.Forward(Matrix::Zero(5, 0), &ws); }), "X is 5x0"));
  EXPECT_TRUE(Contains(InvalidArgumentMessage([&] { mlp.Forward(Matrix::Zero(5, 7), nullptr); }), "ws is null"));
  EXPECT_TRUE(Contains(InvalidArgumentMessage([&] { mlp.Forward(Vector::Zero(6)); }), "x has 6 entries"));
}

TEST(MlpTest, ResizedParamsAreRejected) {
  Rng rng(2);
  Mlp mlp({5, 16, 3}, OutputActivation::kLinear, Vector(), rng);
  mlp.params().resize(3);
  MlpWorkspace ws;
  EXPECT_THROW(mlp.Forward(Matrix::Zero(5, 7), &ws), std::logic_error);
  EXPECT_THROW(mlp.Forward(Vector::Zero(5)), std::logic_error);
}

// ---------------------------------------------------------------------------
// Backward

struct GradientCase {
  std::vector<int> sizes;
  OutputActivation output;
};

// Names the case in gtest's messages, e.g. "{5, 16, 16, 3} tanh".
void PrintTo(const GradientCase& c, std::ostream* os) {
  *os << "{";
  for (std::size_t i = 0; i < c.sizes.size(); ++i) *os << (i > 0 ? ", " : "") << c.sizes[i];
  *os << "} " << (c.output == OutputActivation::kTanh ? "tanh" : "linear");
}

class MlpGradientTest : public ::testing::TestWithParam<GradientCase> {};

// The loss L = Σ G∘Y for a random G, so ∂L/∂Y = G. Its gradient by central
// differences of the double-precision reference (h = 1e-6, truncation
// ~h² and rounding ~1e-16/h: both far below float rounding) is compared
// with the float backward pass per entry, relative to the entry with a
// floor at 1e-2 of the largest entry (float rounding of a sum of large
// terms is relative to the terms, not to a small result). A wrong formula is off by O(1) in
// relative terms: the test checks below that the point exercises every
// branch (some ReLUs off and some on, tanh away from its linear range, a
// non-unit output scale), so a missing ReLU mask, tanh derivative or scale
// shows.
TEST_P(MlpGradientTest, MatchesFiniteDifferences) {
  const GradientCase& c = GetParam();
  Rng rng(2024);
  const int num_out = c.sizes.back();
  Vector scale(num_out);
  for (int i = 0; i < num_out; ++i) scale(i) = 0.5f + 0.75f * static_cast<float>(i);  // 0.5, 1.25, 2, …
  Mlp mlp(c.sizes, c.output, scale, rng);
  RandomizeParams(&mlp, rng, 1.0);
  const int batch = 7;
  const Matrix X = RandomMatrix(mlp.input_size(), batch, rng);
  const Matrix G = RandomMatrix(num_out, batch, rng);

  MlpWorkspace ws;
  mlp.Forward(X, &ws);
  Vector grad;
  Matrix dX;
  mlp.Backward(ws, G, &grad, &dX);
  ASSERT_EQ(grad.size(), mlp.num_params());
  ASSERT_EQ(dX.rows(), mlp.input_size());
  ASSERT_EQ(dX.cols(), batch);

  // The point exercises every branch (observed 45–52 % of the ReLUs off).
  for (std::size_t l = 1; l + 1 < c.sizes.size(); ++l) {
    const double off = static_cast<double>((ws.activations[l].array() == 0.0f).count()) /
                       static_cast<double>(ws.activations[l].size());
    EXPECT_GT(off, 0.1) << "hidden layer " << l;
    EXPECT_LT(off, 0.9) << "hidden layer " << l;
  }
  if (c.output == OutputActivation::kTanh) {
    EXPECT_GT(ws.tanh_output.cwiseAbs().maxCoeff(), 0.5f);  // observed 0.80 and 1 (saturated)
  }

  const Eigen::MatrixXd Gd = G.cast<double>();
  const Eigen::VectorXd theta = mlp.params().cast<double>();
  const Eigen::MatrixXd Xd = X.cast<double>();
  const auto loss = [&](const Eigen::VectorXd& p, const Eigen::MatrixXd& x) {
    return Gd.cwiseProduct(ReferenceForward(mlp, p, x)).sum();
  };
  const double h = 1e-6;
  Eigen::VectorXd grad_fd(theta.size());
  for (Eigen::Index i = 0; i < theta.size(); ++i) {
    Eigen::VectorXd plus = theta, minus = theta;
    plus(i) += h;
    minus(i) -= h;
    grad_fd(i) = (loss(plus, Xd) - loss(minus, Xd)) / (2 * h);
  }
  Eigen::MatrixXd dX_fd(Xd.rows(), Xd.cols());
  for (Eigen::Index i = 0; i < Xd.size(); ++i) {
    Eigen::MatrixXd plus = Xd, minus = Xd;
    plus(i) += h;
    minus(i) -= h;
    dX_fd(i) = (loss(theta, plus) - loss(theta, minus)) / (2 * h);
  }

  // Largest |analytic − fd| / max(|fd|, 1e-2·max|fd|) over the entries.
  const auto worst_relative_error = [](const Eigen::MatrixXd& analytic, const Eigen::MatrixXd& fd) {
    const double floor = 1e-2 * fd.cwiseAbs().maxCoeff();
    return ((analytic - fd).array().abs() / fd.array().abs().max(floor)).maxCoeff();
  };
  // A tanh output near saturation is worse conditioned in float: its
  // derivative 1 − t² carries t's relative rounding amplified by
  // 2t²/(1 − t²), and {6, 64, 48, 2}'s outputs reach |t| = 0.998, 0.9967 and
  // 0.999999 short of float's 1 (observed). Hence a wider bound for tanh,
  // still far below the O(1) of a wrong formula. Observed worst relative errors: linear outputs
  // 2.2e-6 (parameters) and 1.9e-6 (inputs); tanh 9.8e-5 / 6.9e-5 with
  // -march=native and 7.7e-4 / 1.3e-4 in the portable build
  // (ARMTWIN_NATIVE=OFF, as in the container images), both in
  // {6, 64, 48, 2}.
  const double bound = c.output == OutputActivation::kTanh ? 3e-3 : 1e-4;
  EXPECT_LT(worst_relative_error(grad.cast<double>(), grad_fd), bound);
  EXPECT_LT(worst_relative_error(dX.cast<double>(), dX_fd), bound);
}

INSTANTIATE_TEST_SUITE_P(
    Shapes, MlpGradientTest,
    ::testing::Values(GradientCase{{5, 16, 16, 3}, OutputActivation::kLinear},
                      GradientCase{{5, 16, 16, 3}, OutputActivation::kTanh},
                      GradientCase{{3, 8, 1}, OutputActivation::kLinear},
                      GradientCase{{3, 8, 1}, OutputActivation::kTanh},
                      // Wide input and output: the products that Mlp runs row by
                      // row for results of at most 6 rows take the matrix-matrix
                      // path here.
                      GradientCase{{8, 12, 7}, OutputActivation::kLinear},
                      GradientCase{{8, 12, 7}, OutputActivation::kTanh},
                      // The DDPG widths: 64 rows fill the tiled product's
                      // register tile (4 AVX-512 packets), 48 leave a partial
                      // one, and the thin product takes the 2-row output.
                      GradientCase{{6, 64, 48, 2}, OutputActivation::kTanh}),
    [](const ::testing::TestParamInfo<GradientCase>& param_info) {
      std::string name;
      for (const int n : param_info.param.sizes) name += std::to_string(n) + "_";
      return name + (param_info.param.output == OutputActivation::kTanh ? "tanh" : "linear");
    });

TEST(MlpTest, BackwardWithoutGradGivesTheSameInputGradient) {
  for (const OutputActivation output : {OutputActivation::kLinear, OutputActivation::kTanh}) {
    Rng rng(8);
    Mlp mlp({6, 32, 32, 2}, output, Vector::Constant(2, 1.5f), rng);
    RandomizeParams(&mlp, rng, 0.3);
    const Matrix X = RandomMatrix(6, 10, rng), dY = RandomMatrix(2, 10, rng);
    MlpWorkspace ws;
    mlp.Forward(X, &ws);
    Vector grad;
    Matrix dX_with, dX_without;
    mlp.Backward(ws, dY, &grad, &dX_with);
    mlp.Backward(ws, dY, nullptr, &dX_without);
    EXPECT_TRUE(CompareMatrices(dX_without, dX_with, 0.0));  // the same products in the same order
  }
}

TEST(MlpTest, BackwardGivesTheRequestedRowsOfTheInputGradient) {
  Rng rng(8);
  // The critic's shape: the full dX (8 rows) and its action rows (2) take
  // different product kernels.
  Mlp critic({8, 64, 64, 1}, OutputActivation::kLinear, Vector(), rng);
  RandomizeParams(&critic, rng, 0.3);
  const Matrix X = RandomMatrix(8, 10, rng), dY = RandomMatrix(1, 10, rng);
  MlpWorkspace ws;
  critic.Forward(X, &ws);
  Matrix dX_all, dX_action;
  critic.Backward(ws, dY, nullptr, &dX_all);
  critic.Backward(ws, dY, nullptr, &dX_action, 6);
  ASSERT_EQ(dX_action.rows(), 2);
  ASSERT_EQ(dX_action.cols(), 10);
  // Sums of 64 terms in different orders.
  EXPECT_TRUE(CompareMatrices(dX_action, dX_all.bottomRows(2), 1e-6));
  EXPECT_TRUE(Contains(InvalidArgumentMessage([&] { critic.Backward(ws, dY, nullptr, &dX_action, 8); }),
                       "dx_first_row = 8"));
  EXPECT_TRUE(Contains(InvalidArgumentMessage([&] { critic.Backward(ws, dY, nullptr, &dX_action, -1); }),
                       "dx_first_row = -1"));
}

TEST(MlpTest, BackwardOverwritesTheGradient) {
  Rng rng(8);
  Mlp mlp({5, 16, 3}, OutputActivation::kLinear, Vector(), rng);
  RandomizeParams(&mlp, rng);
  const Matrix X = RandomMatrix(5, 4, rng), dY = RandomMatrix(3, 4, rng);
  MlpWorkspace ws;
  mlp.Forward(X, &ws);
  Vector fresh;
  mlp.Backward(ws, dY, &fresh, nullptr);
  Vector reused = Vector::Constant(3, 1e3f);  // wrong size and stale values
  mlp.Backward(ws, dY, &reused, nullptr);
  mlp.Backward(ws, dY, &reused, nullptr);
  EXPECT_TRUE(CompareMatrices(reused, fresh, 0.0));
}

TEST(MlpTest, BackwardRejectsAMismatchedWorkspaceOrGradient) {
  Rng rng(8);
  const Mlp critic({8, 16, 1}, OutputActivation::kLinear, Vector(), rng);
  const Mlp actor({6, 16, 2}, OutputActivation::kTanh, Vector::Ones(2), rng);
  const Mlp linear_actor({6, 16, 2}, OutputActivation::kLinear, Vector(), rng);
  MlpWorkspace empty, critic_ws, linear_ws;
  Vector grad;
  EXPECT_TRUE(Contains(InvalidArgumentMessage([&] { critic.Backward(empty, Matrix::Zero(1, 4), &grad, nullptr); }),
                       "call Forward"));
  critic.Forward(Matrix::Zero(8, 4), &critic_ws);
  EXPECT_TRUE(Contains(InvalidArgumentMessage([&] { critic.Backward(critic_ws, Matrix::Zero(1, 5), &grad, nullptr); }),
                       "dY is 1x5"));
  EXPECT_TRUE(Contains(InvalidArgumentMessage([&] { actor.Backward(critic_ws, Matrix::Zero(2, 4), &grad, nullptr); }),
                       "workspace activation 0 is 8x4"));
  linear_actor.Forward(Matrix::Zero(6, 4), &linear_ws);
  EXPECT_TRUE(Contains(InvalidArgumentMessage([&] { actor.Backward(linear_ws, Matrix::Zero(2, 4), &grad, nullptr); }),
                       "no tanh output"));
}

// ---------------------------------------------------------------------------
// Target updates

TEST(MlpTest, SoftUpdateIsPolyakAveraging) {
  Rng rng(4);
  const Mlp source({5, 16, 3}, OutputActivation::kTanh, Vector::Ones(3), rng);
  Mlp target({5, 16, 3}, OutputActivation::kTanh, Vector::Ones(3), rng);
  const Vector before = target.params();

  target.SoftUpdateFrom(source, 0.0f);
  EXPECT_TRUE(CompareMatrices(target.params(), before, 0.0));

  target.SoftUpdateFrom(source, 0.25f);
  const Vector expected = 0.25f * source.params() + 0.75f * before;
  EXPECT_TRUE(CompareMatrices(target.params(), expected, 1e-8));  // observed 0 (the same float operations)

  // n updates with ρ leave (1 − ρ)ⁿ of the initial difference.
  Mlp slow({5, 16, 3}, OutputActivation::kTanh, Vector::Ones(3), rng);
  const double initial = (slow.params() - source.params()).norm();
  for (int k = 0; k < 50; ++k) slow.SoftUpdateFrom(source, 0.1f);
  const double remaining = (slow.params() - source.params()).norm();
  // Observed relative difference 1.9e-5 (float rounding of 0.9 and of the sums).
  EXPECT_NEAR(remaining / initial, std::pow(0.9, 50), 2e-4 * std::pow(0.9, 50));

  target.SoftUpdateFrom(source, 1.0f);
  EXPECT_TRUE(CompareMatrices(target.params(), source.params(), 0.0));
}

TEST(MlpTest, SoftUpdateRejectsOtherShapesAndRho) {
  Rng rng(4);
  const Mlp source({5, 16, 3}, OutputActivation::kLinear, Vector(), rng);
  Mlp other({5, 17, 3}, OutputActivation::kLinear, Vector(), rng);
  Mlp target({5, 16, 3}, OutputActivation::kLinear, Vector(), rng);
  EXPECT_TRUE(Contains(InvalidArgumentMessage([&] { other.SoftUpdateFrom(source, 0.5f); }),
                       "source sizes {5, 16, 3} differ from {5, 17, 3}"));
  EXPECT_TRUE(Contains(InvalidArgumentMessage([&] { target.SoftUpdateFrom(source, 1.5f); }), "rho = 1.5"));
  EXPECT_TRUE(Contains(InvalidArgumentMessage([&] { target.SoftUpdateFrom(source, -0.1f); }), "rho = -0.1"));
  EXPECT_TRUE(Contains(InvalidArgumentMessage([&] { target.SoftUpdateFrom(source, std::nanf("")); }), "rho"));
}

TEST(MlpTest, CopyIsAnIndependentTargetNetwork) {
  Rng rng(4);
  Mlp online({5, 16, 3}, OutputActivation::kLinear, Vector(), rng);
  const Mlp target = online;
  const Vector snapshot = target.params();
  online.params().array() += 1.0f;
  EXPECT_TRUE(CompareMatrices(target.params(), snapshot, 0.0));
}

}  // namespace
}  // namespace armtwin::agent
