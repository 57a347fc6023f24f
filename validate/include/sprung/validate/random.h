// Portable seeded random numbers (the std:: distributions are not portable
// across standard libraries): SplitMix64 for seeding, xoshiro256** for the
// stream, Box-Muller for normal deviates. Same seed -> same numbers everywhere.
#pragma once

#include <cstdint>

namespace sprung::validate {

/// SplitMix64 step (Steele, Lea, Flood 2014): returns the next output and
/// advances *state.
std::uint64_t SplitMix64(std::uint64_t* state);

/// xoshiro256** (Blackman & Vigna 2018), seeded from SplitMix64(seed).
class Rng {
 public:
  explicit Rng(std::uint64_t seed);
  std::uint64_t Next();
  /// Uniform in [0, 1) with 53 random bits.
  double Uniform();
  /// Standard normal deviate (Box-Muller, both values of a pair used in turn).
  double Normal();
  /// Uniform integer in [0, n) (n > 0), by rejection (no modulo bias).
  std::uint64_t Below(std::uint64_t n);

 private:
  std::uint64_t s_[4];
  bool has_spare_ = false;
  double spare_ = 0;
};

}  // namespace sprung::validate
