#pragma once

/// @file
/// Exploration noise added to the actor's action: the Ornstein–Uhlenbeck
/// process of DDPG (temporally correlated) and independent Gaussian noise.
/// Each Sample() draws exactly one rng.Normal() per dimension, in index
/// order, from the Rng it is handed; neither class holds a generator.

#include "agent/rl/rng.h"
#include "agent/rl/types.h"

namespace armtwin::agent {

/// The Ornstein–Uhlenbeck process dx = θ(μ − x)dt + σ dW, one independent
/// process per action dimension, stepped by Euler–Maruyama:
///   x ← x + θ(μ − x)dt + σ√dt · n,  n ~ N(0, 1).
/// It reverts to μ with time constant 1/θ; its stationary variance is
/// σ²/(2θ) (exactly σ²/(θ(2 − θdt)) for the discrete step). With θ = 0 it is
/// a random walk of variance σ²t. The state persists between steps; Reset()
/// returns it to μ at the start of an episode.
class OrnsteinUhlenbeckNoise {
 public:
  /// Starts at x = μ in every dimension.
  /// @param size number of dimensions, ≥ 1
  /// @param theta mean-reversion rate θ in 1/s, ≥ 0
  /// @param sigma diffusion σ in (action units)/√s, ≥ 0
  /// @param dt time step in s, > 0
  /// @param mu long-run mean μ, in action units
  /// @throws std::invalid_argument naming the parameter when a value is out
  ///   of range or not finite, or when θ·dt ≥ 2 (the discrete step then
  ///   diverges).
  OrnsteinUhlenbeckNoise(int size, double theta, double sigma, double dt, double mu = 0.0);

  /// Advances the process one step of dt and returns the new state.
  /// @return x after the step (dim size); valid until the next non-const call
  const Vector& Sample(Rng& rng);
  /// Sets x = μ in every dimension; draws nothing.
  void Reset();

  /// The current state x. (dim size)
  const Vector& state() const { return state_; }
  /// Sets the state x, e.g. from a checkpoint.
  /// @throws std::invalid_argument when x's size is not size() or an entry
  ///   is not finite.
  void set_state(const Vector& x);

  /// Number of dimensions.
  int size() const { return size_; }
  /// Mean-reversion rate θ in 1/s.
  double theta() const { return theta_; }
  /// Diffusion σ in (action units)/√s.
  double sigma() const { return sigma_; }
  /// Time step in s.
  double dt() const { return dt_; }
  /// Long-run mean μ.
  double mu() const { return mu_; }

 private:
  int size_;
  double theta_;
  double sigma_;
  double dt_;
  double mu_;
  // σ√dt, the standard deviation of one step's increment.
  double step_sigma_;
  Vector state_;
};

/// Independent Gaussian noise n ~ N(0, σ²) in every dimension and at every
/// step; it has no state.
class GaussianNoise {
 public:
  /// @param size number of dimensions, ≥ 1
  /// @param sigma standard deviation σ, in action units, ≥ 0
  /// @throws std::invalid_argument naming the parameter when a value is out
  ///   of range or not finite.
  GaussianNoise(int size, double sigma);

  /// Draws a fresh sample σ · n, n ~ N(0, I).
  /// @return the sample (dim size); valid until the next call
  const Vector& Sample(Rng& rng);
  /// Does nothing (there is no state); present so both noises serve alike.
  void Reset() {}

  /// Number of dimensions.
  int size() const { return size_; }
  /// Standard deviation σ.
  double sigma() const { return sigma_; }

 private:
  int size_;
  double sigma_;
  Vector sample_;
};

}  // namespace armtwin::agent
