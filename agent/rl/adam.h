#pragma once

/// @file
/// Adam (Kingma & Ba, "Adam: A method for stochastic optimization", ICLR
/// 2015, Algorithm 1) on a flat parameter vector, and gradient-norm
/// clipping. Both work on Mlp::params() and the gradients of Mlp::Backward.

#include <cstdint>

#include "agent/rl/mlp.h"

namespace armtwin::agent {

/// Adam with bias correction. For step t = 1, 2, … and gradient g:
///   m ← β₁ m + (1 − β₁) g,   v ← β₂ v + (1 − β₂) g∘g,
///   θ ← θ − α m̂ / (√v̂ + ε),  m̂ = m / (1 − β₁ᵗ), v̂ = v / (1 − β₂ᵗ).
/// The state (m, v, t) can be read and restored for checkpoints.
class Adam {
 public:
  /// @param size number of parameters (> 0); m and v start at zero, t at 0.
  /// @param learning_rate step size α (finite, ≥ 0).
  /// @param beta1 decay of the first-moment estimate β₁, in [0, 1).
  /// @param beta2 decay of the second-moment estimate β₂, in [0, 1).
  /// @param epsilon ε added to √v̂ (finite, > 0).
  /// @throws std::invalid_argument naming the offending argument.
  Adam(Eigen::Index size, float learning_rate, float beta1 = 0.9f, float beta2 = 0.999f, float epsilon = 1e-8f);

  /// One descent step θ ← θ − α m̂ / (√v̂ + ε); increments t.
  /// @param params θ, updated in place (dim size()).
  /// @param grad ∂L/∂θ (dim size()).
  /// @throws std::invalid_argument if params is null or a size differs.
  void Step(Vector* params, const Vector& grad);

  /// Number of parameters.
  Eigen::Index size() const { return m_.size(); }
  /// Step size α.
  float learning_rate() const { return learning_rate_; }
  /// Sets α (finite, ≥ 0), e.g. for a schedule; the moments are kept.
  /// @throws std::invalid_argument otherwise.
  void set_learning_rate(float learning_rate);
  /// β₁.
  float beta1() const { return beta1_; }
  /// β₂.
  float beta2() const { return beta2_; }
  /// ε.
  float epsilon() const { return epsilon_; }

  /// First-moment estimate m, biased (dim size()).
  const Vector& m() const { return m_; }
  /// Second-moment estimate v, biased (dim size()).
  const Vector& v() const { return v_; }
  /// Number of steps taken.
  std::int64_t t() const { return t_; }

  /// Restores the moment estimates and the step count (checkpoint resume).
  /// @param m first moment (dim size()).
  /// @param v second moment (dim size(), entries ≥ 0).
  /// @param t steps taken (≥ 0).
  /// @throws std::invalid_argument if a size differs, v has a negative or
  ///   non-finite entry, or t < 0.
  void SetState(const Vector& m, const Vector& v, std::int64_t t);

 private:
  float learning_rate_;
  float beta1_;
  float beta2_;
  float epsilon_;
  Vector m_;
  Vector v_;
  std::int64_t t_ = 0;
};

/// Scales `grad` so that its Euclidean norm is at most `max_norm`:
/// g ← g · max_norm / ‖g‖ when ‖g‖ > max_norm. A no-op if max_norm ≤ 0, and
/// if ‖g‖ is not finite (the caller sees that in the return value).
/// @param grad the gradient, scaled in place.
/// @return ‖g‖ before clipping.
/// @throws std::invalid_argument if grad is null.
float ClipGradNorm(Vector* grad, float max_norm);

}  // namespace armtwin::agent
