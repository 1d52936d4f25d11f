#include "agent/rl/noise.h"

#include <charconv>
#include <cmath>
#include <stdexcept>
#include <string>

namespace armtwin::agent {
namespace {

[[noreturn]] void ThrowInvalid(const char* where, const std::string& what) {
  throw std::invalid_argument(std::string(where) + ": " + what);
}

// The shortest text that reads back as `x`.
std::string Str(double x) {
  char text[32];
  return std::string(text, std::to_chars(text, text + sizeof(text), x).ptr);
}

void CheckSize(const char* where, int size) {
  if (size <= 0) ThrowInvalid(where, "size (" + std::to_string(size) + ") must be >= 1");
}

// Throws unless `value` is finite and passes `in_range`, described by `range`.
template <typename InRange>
void CheckParameter(const char* where, const char* name, double value, InRange in_range,
                    const char* range) {
  if (!std::isfinite(value) || !in_range(value)) {
    std::string msg = std::string(name) + " (" + Str(value) + ") must be finite";
    if (range[0] != '\0') msg += std::string(" and ") + range;
    ThrowInvalid(where, msg);
  }
}

}  // namespace

OrnsteinUhlenbeckNoise::OrnsteinUhlenbeckNoise(int size, double theta, double sigma, double dt,
                                               double mu)
    : size_(size), theta_(theta), sigma_(sigma), dt_(dt), mu_(mu), step_sigma_(0.0) {
  constexpr const char* kWhere = "OrnsteinUhlenbeckNoise";
  CheckSize(kWhere, size);
  CheckParameter(
      kWhere, "theta", theta, [](double v) { return v >= 0.0; }, ">= 0");
  CheckParameter(
      kWhere, "sigma", sigma, [](double v) { return v >= 0.0; }, ">= 0");
  CheckParameter(
      kWhere, "dt", dt, [](double v) { return v > 0.0; }, "> 0");
  CheckParameter(
      kWhere, "mu", mu, [](double) { return true; }, "");
  // |1 − θdt| ≥ 1 makes the Euler–Maruyama recursion grow without bound.
  if (!(theta * dt < 2.0)) {
    ThrowInvalid(kWhere, "theta * dt (" + Str(theta) + " * " + Str(dt) + ") must be < 2");
  }
  step_sigma_ = sigma * std::sqrt(dt);
  state_ = Vector::Constant(size, static_cast<float>(mu));
}

const Vector& OrnsteinUhlenbeckNoise::Sample(Rng& rng) {
  for (int i = 0; i < size_; ++i) {
    const double x = state_(i);
    state_(i) = static_cast<float>(x + theta_ * (mu_ - x) * dt_ + step_sigma_ * rng.Normal());
  }
  return state_;
}

void OrnsteinUhlenbeckNoise::Reset() { state_.setConstant(static_cast<float>(mu_)); }

void OrnsteinUhlenbeckNoise::set_state(const Vector& x) {
  constexpr const char* kWhere = "OrnsteinUhlenbeckNoise::set_state";
  if (x.size() != size_) {
    ThrowInvalid(kWhere, "x has size " + std::to_string(x.size()) +
                             "; expected size = " + std::to_string(size_));
  }
  if (!x.allFinite()) ThrowInvalid(kWhere, "x has a non-finite entry");
  state_ = x;
}

GaussianNoise::GaussianNoise(int size, double sigma) : size_(size), sigma_(sigma) {
  constexpr const char* kWhere = "GaussianNoise";
  CheckSize(kWhere, size);
  CheckParameter(
      kWhere, "sigma", sigma, [](double v) { return v >= 0.0; }, ">= 0");
  sample_ = Vector::Zero(size);
}

const Vector& GaussianNoise::Sample(Rng& rng) {
  for (int i = 0; i < size_; ++i) sample_(i) = static_cast<float>(sigma_ * rng.Normal());
  return sample_;
}

}  // namespace armtwin::agent
