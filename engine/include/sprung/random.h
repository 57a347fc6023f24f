// Portable, seeded pseudo-random numbers for the whole project (designs and
// bootstraps in doe, synthetic bench files and tests in validate, the placebo
// candidate in the engine).
//
// std:: distributions differ between standard libraries, so sprung implements
// its own: SplitMix64 (Steele, Lea, Flood 2014) to expand seeds and
// xoshiro256** 1.0 (Blackman and Vigna 2018) as the generator. Uniform doubles
// take the top 53 bits. The same seed gives the same stream on every platform.
// Dimensionless throughout.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "sprung/normal_distribution.h"

namespace sprung {

/// SplitMix64 step: advances `state` and returns the next 64-bit output.
std::uint64_t SplitMix64(std::uint64_t& state);

/// SplitMix64 finaliser of one value (a stateless hash): Mix64(x) is the
/// output SplitMix64 gives from state x - 0x9e3779b97f4a7c15. Used to derive
/// per-run / per-column seeds, e.g. Mix64(seed ^ run_id).
std::uint64_t Mix64(std::uint64_t x);

/// Uniform double in [0, 1) from the top 53 bits of a 64-bit word.
inline double UnitInterval(std::uint64_t bits) { return static_cast<double>(bits >> 11) * 0x1.0p-53; }

/// xoshiro256** 1.0 generator, state seeded from a 64-bit seed by SplitMix64.
/// Each method consumes the stream in a fixed, documented way, so that a
/// seed's numbers never change.
class Rng {
 public:
  explicit Rng(std::uint64_t seed);
  /// Next 64 random bits.
  std::uint64_t Next();
  /// Uniform double in [0, 1) with 53 random bits (one Next()).
  double Uniform();
  /// Uniform integer in [0, n) without bias: the top ceil(log2 n) bits of
  /// Next(), rejected while >= n (the designs and bootstraps of doe). n > 0.
  std::uint64_t Below(std::uint64_t n);
  /// Uniform integer in [0, n) without bias: Next() rejected while at or above
  /// the largest multiple of n, then taken modulo n. Kept because it defines
  /// the rows `sprung synth` drops and blanks for a seed; new code uses
  /// Below(). n > 0.
  std::uint64_t BelowByModulo(std::uint64_t n);
  /// Standard normal deviate by Box-Muller: one pair from two Next() (the
  /// first as u1 in (0, 1], the second as u2 in [0, 1)), r cos(2 pi u2) is
  /// returned first and r sin(2 pi u2) by the following call.
  double Normal();
  /// A uniformly random permutation of 0..n-1 (Fisher-Yates with Below()).
  std::vector<std::size_t> Permutation(std::size_t n);

 private:
  std::uint64_t s_[4];
  bool has_spare_ = false;
  double spare_ = 0;
};

}  // namespace sprung
