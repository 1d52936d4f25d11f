#include "agent/adam.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace armtwin::agent {
namespace {

void CheckLearningRate(float learning_rate) {
  if (!(std::isfinite(learning_rate) && learning_rate >= 0.0f)) {
    throw std::invalid_argument("Adam: learning_rate = " + std::to_string(learning_rate) +
                                " must be finite and >= 0");
  }
}

}  // namespace

Adam::Adam(Eigen::Index size, float learning_rate, float beta1, float beta2, float epsilon)
    : learning_rate_(learning_rate), beta1_(beta1), beta2_(beta2), epsilon_(epsilon) {
  if (size <= 0) throw std::invalid_argument("Adam: size = " + std::to_string(size) + " must be > 0");
  CheckLearningRate(learning_rate);
  if (!(beta1 >= 0.0f && beta1 < 1.0f)) {
    throw std::invalid_argument("Adam: beta1 = " + std::to_string(beta1) + " must be in [0, 1)");
  }
  if (!(beta2 >= 0.0f && beta2 < 1.0f)) {
    throw std::invalid_argument("Adam: beta2 = " + std::to_string(beta2) + " must be in [0, 1)");
  }
  if (!(std::isfinite(epsilon) && epsilon > 0.0f)) {
    throw std::invalid_argument("Adam: epsilon = " + std::to_string(epsilon) + " must be finite and > 0");
  }
  m_ = Vector::Zero(size);
  v_ = Vector::Zero(size);
}

void Adam::set_learning_rate(float learning_rate) {
  CheckLearningRate(learning_rate);
  learning_rate_ = learning_rate;
}

void Adam::Step(Vector* params, const Vector& grad) {
  if (params == nullptr) throw std::invalid_argument("Adam::Step: params is null");
  if (params->size() != size() || grad.size() != size()) {
    throw std::invalid_argument("Adam::Step: params has " + std::to_string(params->size()) + " entries, grad " +
                                std::to_string(grad.size()) + ", the optimiser " + std::to_string(size()));
  }
  ++t_;
  // Bias corrections in double: 1 − β₂ᵗ is ~1e-3 at t = 1 and loses digits in float.
  const double t = static_cast<double>(t_);
  const float inv_correction1 = static_cast<float>(1.0 / (1.0 - std::pow(static_cast<double>(beta1_), t)));
  const float inv_correction2 = static_cast<float>(1.0 / (1.0 - std::pow(static_cast<double>(beta2_), t)));
  m_ = beta1_ * m_ + (1.0f - beta1_) * grad;
  v_ = beta2_ * v_ + (1.0f - beta2_) * grad.cwiseAbs2();
  params->array() -=
      learning_rate_ * (m_.array() * inv_correction1) / ((v_.array() * inv_correction2).sqrt() + epsilon_);
}

void Adam::SetState(const Vector& m, const Vector& v, std::int64_t t) {
  if (m.size() != size() || v.size() != size()) {
    throw std::invalid_argument("Adam::SetState: m has " + std::to_string(m.size()) + " entries, v " +
                                std::to_string(v.size()) + ", the optimiser " + std::to_string(size()));
  }
  if (!(v.array() >= 0.0f).all() || !v.allFinite()) {
    throw std::invalid_argument("Adam::SetState: v must be finite and >= 0 entrywise");
  }
  if (t < 0) throw std::invalid_argument("Adam::SetState: t = " + std::to_string(t) + " must be >= 0");
  m_ = m;
  v_ = v;
  t_ = t;
}

float ClipGradNorm(Vector* grad, float max_norm) {
  if (grad == nullptr) throw std::invalid_argument("ClipGradNorm: grad is null");
  const float norm = grad->norm();
  if (max_norm > 0.0f && std::isfinite(norm) && norm > max_norm) *grad *= max_norm / norm;
  return norm;
}

}  // namespace armtwin::agent
