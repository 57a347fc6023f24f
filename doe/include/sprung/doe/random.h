// Portable, seeded pseudo-random numbers for designs and bootstraps.
//
// std:: distributions differ between standard libraries, so sprung implements
// its own: SplitMix64 (Steele, Lea, Flood 2014) to expand seeds and
// xoshiro256** 1.0 (Blackman and Vigna 2018) as the generator. Uniform doubles
// take the top 53 bits; normal deviates use the inverse normal CDF. The same
// seed gives the same stream on every platform.
#pragma once

#include "sprung/normal_distribution.h"

#include <cstdint>
#include <vector>

namespace sprung::doe {

/// SplitMix64 step: advances `state` and returns the next 64-bit output.
std::uint64_t SplitMix64(std::uint64_t& state);

/// SplitMix64 finaliser of one value (a stateless hash): Mix64(x) is the
/// output SplitMix64 gives from state x - 0x9e3779b97f4a7c15. Used to derive
/// per-run / per-column seeds, e.g. Mix64(seed ^ run_id).
std::uint64_t Mix64(std::uint64_t x);

/// xoshiro256** 1.0 generator, state seeded from a 64-bit seed by SplitMix64.
class Xoshiro256 {
 public:
  explicit Xoshiro256(std::uint64_t seed);
  /// Next 64 random bits.
  std::uint64_t Next();
  /// Uniform double in [0, 1) with 53 random bits.
  double Uniform();
  /// Uniform integer in [0, n) without bias (bitmask rejection on the top bits). n > 0.
  std::uint64_t Below(std::uint64_t n);
  /// Standard normal deviate (inverse CDF of a Uniform in (0,1)).
  double Normal();
  /// A uniformly random permutation of 0..n-1 (Fisher-Yates).
  std::vector<std::size_t> Permutation(std::size_t n);

 private:
  std::uint64_t s_[4];
};

/// Standard normal CDF and quantile (sprung/normal_distribution.h).
using ::sprung::NormalCdf;
using ::sprung::NormalQuantile;

}  // namespace sprung::doe
