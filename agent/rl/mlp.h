#pragma once

/// @file
/// The multilayer perceptron behind the DDPG actor and critic: fully
/// connected layers, ReLU on the hidden layers, a linear or scaled-tanh
/// output, float32, minibatches as matrix products. All parameters live in
/// one flat vector so that Adam, Polyak target updates, gradient clipping
/// and checkpoints handle a network as a single Vector.

#include <vector>

// GCC 12 reports a false -W[maybe-]uninitialized inside its own AVX-512
// intrinsics (the deliberately undefined _mm512_undefined_ps, GCC PR 105593)
// wherever Eigen's AVX-512 kernels are inlined, i.e. with -march=native on
// an AVX-512 machine. Silence it for the intrinsics headers only, included
// here before Eigen; everything else keeps the warning.
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ >= 12 && defined(__AVX512F__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <immintrin.h>
#pragma GCC diagnostic pop
#endif

#include <Eigen/Core>

#include "agent/rl/rng.h"

namespace armtwin::agent {

/// Dense float matrix, column-major. A minibatch is one column per sample.
using Matrix = Eigen::MatrixXf;
/// Dense float column vector.
using Vector = Eigen::VectorXf;

/// The activation of an Mlp's output layer.
enum class OutputActivation {
  kLinear,  ///< y = z (the critic's Q value).
  kTanh,    ///< y = s ∘ tanh(z), s the output scale (the actor's bounded action).
};

/// Per-caller cache of the last batched Mlp::Forward: the activations of
/// every layer, which Mlp::Backward reads. Each buffer is resized on demand
/// and reused without reallocating while the batch size B is unchanged, so
/// one workspace per (network, call site) keeps the training loop free of
/// allocations. A workspace is tied to the network shape of its last
/// Forward; Backward checks that. Not safe to share between threads.
struct MlpWorkspace {
  /// activations[l] = a_l (sizes[l] × B), L + 1 entries for L layers:
  /// activations[0] is a copy of the input X, activations[1 … L−1] the ReLU
  /// outputs of the hidden layers, activations[L] the network output Y.
  std::vector<Matrix> activations;
  /// tanh(z) of the output layer (sizes[L] × B), kept for the tanh
  /// derivative; empty for OutputActivation::kLinear.
  Matrix tanh_output;
  /// Backward's scratch: deltas[l] = ∂L/∂(W_l a_l + b_l), the loss gradient
  /// at the pre-activation of layer l (sizes[l+1] × B). Mutable because Backward
  /// takes the workspace const (it only reads the forward cache) yet reuses
  /// these buffers instead of allocating.
  mutable std::vector<Matrix> deltas;
  /// Backward's scratch: W_lᵀ in column-major order for the hidden layers'
  /// products (grown to the largest layer, then reused).
  mutable Vector transposed_weight;
};

/// A fully connected network with layer sizes {n_0, n_1, …, n_L}. Layer l
/// (0 ≤ l < L) maps n_l inputs to n_{l+1} outputs with W_l (n_{l+1} × n_l)
/// and b_l (dim n_{l+1}):
///   a_0 = x,  a_{l+1} = max(0, W_l a_l + b_l) for l < L − 1,
///   z = W_{L−1} a_{L−1} + b_{L−1},  y = z (kLinear) or y = s ∘ tanh(z) (kTanh).
/// Copyable: a DDPG target network starts as a copy of its online network.
class Mlp {
 public:
  /// Builds a network and draws its initial parameters from `rng`.
  /// @param sizes {input, hidden…, output}: at least 2 entries, all > 0.
  /// @param output the output activation.
  /// @param output_scale s, one entry per output (dim sizes.back()); required
  ///   for kTanh, ignored for kLinear (then output_scale() is all ones).
  /// @param rng the generator; the parameters are drawn in the order of
  ///   params(), one Rng::Uniform(−r, r) each, with r = 1/√sizes[l] for the
  ///   hidden layers' W_l and b_l and r = 3·10⁻³ for the last layer's (the
  ///   initialisation of Lillicrap et al., "Continuous control with deep
  ///   reinforcement learning", 2016, §7).
  /// @throws std::invalid_argument naming the offending entry or size.
  Mlp(std::vector<int> sizes, OutputActivation output, Vector output_scale, Rng& rng);

  /// Layer sizes {input, hidden…, output}.
  const std::vector<int>& sizes() const { return sizes_; }
  /// Number of inputs, sizes().front().
  int input_size() const { return sizes_.front(); }
  /// Number of outputs, sizes().back().
  int output_size() const { return sizes_.back(); }
  /// Number of layers (weight matrices), sizes().size() − 1.
  int num_layers() const { return static_cast<int>(sizes_.size()) - 1; }
  /// The output activation.
  OutputActivation output_activation() const { return output_; }
  /// The output scale s (dim output_size()); all ones for kLinear.
  const Vector& output_scale() const { return output_scale_; }

  /// All parameters in one contiguous vector (dim num_params()): for each
  /// layer l in order, W_l (sizes[l+1] × sizes[l], column-major) then b_l
  /// (dim sizes[l+1]). Writable in place; must keep its size.
  Vector& params() { return params_; }
  /// All parameters (dim num_params()); layout as the mutable overload.
  const Vector& params() const { return params_; }
  /// Σ_l (sizes[l] + 1)·sizes[l+1].
  Eigen::Index num_params() const { return num_params_; }

  /// Batched forward pass, matrix products only.
  /// @param X inputs, one column per sample (input_size() × B, B ≥ 1).
  /// @param ws the workspace that caches the pass for Backward; resized on
  ///   demand, not reallocated when B is unchanged.
  /// @return Y (output_size() × B): a reference into `ws`, valid until `ws`
  ///   is next used by a Forward.
  /// @throws std::invalid_argument if X has the wrong number of rows, B = 0
  ///   or ws is null; std::logic_error if params() was resized.
  const Matrix& Forward(const Eigen::Ref<const Matrix>& X, MlpWorkspace* ws) const;

  /// Backpropagation through the last Forward on `ws`.
  /// @param ws a workspace filled by Forward of this network (or one of the
  ///   same shape and parameters).
  /// @param dY ∂L/∂Y for a scalar loss L (output_size() × B, B that of the
  ///   Forward).
  /// @param grad if not null, receives ∂L/∂params (resized to num_params(),
  ///   layout of params(), overwritten, not accumulated). Null skips the
  ///   weight-gradient products (the actor update needs only ∂Q/∂a).
  /// @param dX if not null, receives rows [dx_first_row, input_size()) of
  ///   ∂L/∂X ((input_size() − dx_first_row) × B).
  /// @param dx_first_row the first input whose gradient dX receives, in
  ///   [0, input_size()); the actor update needs only the critic's action
  ///   inputs, and skipping the state rows saves their products.
  /// @throws std::invalid_argument if dY or ws do not match this network and
  ///   the batch of the last Forward, or dx_first_row is out of range.
  void Backward(const MlpWorkspace& ws, const Eigen::Ref<const Matrix>& dY, Vector* grad, Matrix* dX,
                int dx_first_row = 0) const;

  /// Single-sample forward pass (action selection); allocates.
  /// @param x one input (dim input_size()).
  /// @return y (dim output_size()), equal to the batched Forward's column for
  ///   x up to float rounding.
  /// @throws std::invalid_argument if x has the wrong size.
  Vector Forward(const Eigen::Ref<const Vector>& x) const;

  /// Polyak averaging, the DDPG target update:
  /// params ← ρ·source.params + (1 − ρ)·params.
  /// @param source the online network (same sizes()).
  /// @param rho ρ in [0, 1].
  /// @throws std::invalid_argument if the sizes differ or ρ ∉ [0, 1].
  void SoftUpdateFrom(const Mlp& source, float rho);

 private:
  using MatrixMap = Eigen::Map<const Matrix>;
  using VectorMap = Eigen::Map<const Vector>;
  using MutableMatrixMap = Eigen::Map<Matrix>;
  using MutableVectorMap = Eigen::Map<Vector>;

  // W_l and b_l as views into params_.
  MatrixMap Weight(int l) const;
  VectorMap Bias(int l) const;
  void CheckParamsSize() const;

  std::vector<int> sizes_;
  OutputActivation output_;
  Vector output_scale_;
  // offsets_[l]: start of W_l in params_; b_l follows at offsets_[l] + sizes[l+1]·sizes[l].
  std::vector<Eigen::Index> offsets_;
  Eigen::Index num_params_ = 0;
  Vector params_;
};

}  // namespace armtwin::agent
