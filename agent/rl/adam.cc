#include "agent/rl/adam.h"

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
  // One pass over m, v, θ and g instead of three Eigen expressions (each
  // re-reading the ~5000-entry vectors), with the same operations in the
  // same order per entry: Eigen's packet operations where it used them
  // (including its psqrt), plain float ones for the tail it did scalar.
  //   m ← β₁m + (1 − β₁)g,  v ← β₂v + (1 − β₂)g²,  θ ← θ − α(m c₁) / (√(v c₂) + ε).
  namespace ei = Eigen::internal;
  using Packet = ei::packet_traits<float>::type;
  constexpr Eigen::Index kPacketSize = ei::packet_traits<float>::size;
  const float one_minus_beta1 = 1.0f - beta1_, one_minus_beta2 = 1.0f - beta2_;
  float* m = m_.data();
  float* v = v_.data();
  float* theta = params->data();
  const float* g = grad.data();
  const Eigen::Index n = size(), packet_end = n - n % kPacketSize;
  const Packet b1 = ei::pset1<Packet>(beta1_), b2 = ei::pset1<Packet>(beta2_);
  const Packet c_b1 = ei::pset1<Packet>(one_minus_beta1), c_b2 = ei::pset1<Packet>(one_minus_beta2);
  const Packet lr = ei::pset1<Packet>(learning_rate_), eps = ei::pset1<Packet>(epsilon_);
  const Packet c1 = ei::pset1<Packet>(inv_correction1), c2 = ei::pset1<Packet>(inv_correction2);
  for (Eigen::Index i = 0; i < packet_end; i += kPacketSize) {
    const Packet g_i = ei::ploadu<Packet>(g + i);
    const Packet m_i = ei::padd(ei::pmul(b1, ei::ploadu<Packet>(m + i)), ei::pmul(c_b1, g_i));
    const Packet v_i = ei::padd(ei::pmul(b2, ei::ploadu<Packet>(v + i)), ei::pmul(c_b2, ei::pmul(g_i, g_i)));
    const Packet step = ei::pdiv(ei::pmul(lr, ei::pmul(m_i, c1)), ei::padd(ei::psqrt(ei::pmul(v_i, c2)), eps));
    ei::pstoreu(m + i, m_i);
    ei::pstoreu(v + i, v_i);
    ei::pstoreu(theta + i, ei::psub(ei::ploadu<Packet>(theta + i), step));
  }
  // The tail (fewer than a packet) through the original Eigen expressions.
  const Eigen::Index tail = n - packet_end;
  auto m_tail = m_.tail(tail), v_tail = v_.tail(tail), theta_tail = params->tail(tail);
  const auto g_tail = grad.tail(tail);
  m_tail = beta1_ * m_tail + one_minus_beta1 * g_tail;
  v_tail = beta2_ * v_tail + one_minus_beta2 * g_tail.cwiseAbs2();
  theta_tail.array() -=
      learning_rate_ * (m_tail.array() * inv_correction1) / ((v_tail.array() * inv_correction2).sqrt() + epsilon_);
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
