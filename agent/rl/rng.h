#pragma once

/// @file
/// The agent's one seeded generator. Every random draw of a component
/// (weight initialisation, exploration noise, minibatch sampling, target
/// smoothing) comes from the Rng it is handed, so the same seed gives the
/// same training bit for bit. The distributions are written here rather
/// than taken from <random>, whose normal and uniform distributions are
/// implementation-defined: a checkpoint resumed by another standard library
/// continues the same sequence.

#include <cmath>
#include <cstdint>
#include <istream>
#include <ostream>
#include <random>


namespace armtwin::agent {

/// A seeded pseudo-random generator (64-bit Mersenne Twister) with the few
/// distributions the agent needs. Its whole state can be saved and restored.
class Rng {
 public:
  explicit Rng(std::uint64_t seed = 0) : engine_(seed) {}

  /// A raw 64-bit draw.
  std::uint64_t Next() { return engine_(); }

  /// Uniform in [0, 1) with 53 random bits.
  double Uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }

  /// Uniform in [lo, hi).
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }

  /// Uniform integer in [0, n) for n ≥ 1 (Lemire's rejection, unbiased).
  std::uint64_t UniformIndex(std::uint64_t n) {
    // Rejection on the top of the range keeps it unbiased.
    const std::uint64_t limit = ~std::uint64_t{0} - (~std::uint64_t{0} % n);
    std::uint64_t x = engine_();
    while (x >= limit) x = engine_();
    return x % n;
  }

  /// Standard normal draw (Marsaglia's polar method; the second value of
  /// each pair is kept for the next call).
  double Normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u = 0.0, v = 0.0, s = 0.0;
    do {
      u = Uniform(-1.0, 1.0);
      v = Uniform(-1.0, 1.0);
      s = u * u + v * v;
    } while (s >= 1.0 || s == 0.0);
    const double m = std::sqrt(-2.0 * std::log(s) / s);
    spare_ = v * m;
    has_spare_ = true;
    return u * m;
  }

  /// Writes the full state (text, exact).
  void Save(std::ostream& out) const {
    out << engine_ << ' ' << has_spare_ << ' ';
    out.write(reinterpret_cast<const char*>(&spare_), sizeof(spare_));
  }
  /// Restores a state written by Save().
  void Load(std::istream& in) {
    in >> engine_ >> has_spare_;
    in.get();
    in.read(reinterpret_cast<char*>(&spare_), sizeof(spare_));
  }

  friend bool operator==(const Rng& a, const Rng& b) {
    return a.engine_ == b.engine_ && a.has_spare_ == b.has_spare_ && (!a.has_spare_ || a.spare_ == b.spare_);
  }

 private:
  std::mt19937_64 engine_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

}  // namespace armtwin::agent
