#include "sprung/doe/random.h"

#include <cmath>
#include <limits>

namespace sprung::doe {

std::uint64_t SplitMix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

std::uint64_t Mix64(std::uint64_t x) {
  std::uint64_t s = x - 0x9e3779b97f4a7c15ULL;
  return SplitMix64(s);
}

namespace {
inline std::uint64_t Rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
}  // namespace

Xoshiro256::Xoshiro256(std::uint64_t seed) {
  std::uint64_t sm = seed;
  for (auto& s : s_) s = SplitMix64(sm);
}

std::uint64_t Xoshiro256::Next() {
  const std::uint64_t result = Rotl(s_[1] * 5, 7) * 9;
  const std::uint64_t t = s_[1] << 17;
  s_[2] ^= s_[0];
  s_[3] ^= s_[1];
  s_[1] ^= s_[2];
  s_[0] ^= s_[3];
  s_[2] ^= t;
  s_[3] = Rotl(s_[3], 45);
  return result;
}

double Xoshiro256::Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }

std::uint64_t Xoshiro256::Below(std::uint64_t n) {
  // Bitmask with rejection on the top bits: exact, no modulo bias.
  if (n <= 1) return 0;
  int bits = 64 - __builtin_clzll(n - 1);
  for (;;) {
    const std::uint64_t x = Next() >> (64 - bits);
    if (x < n) return x;
  }
}

double Xoshiro256::Normal() {
  double u;
  do {
    u = Uniform();
  } while (u == 0.0);
  return NormalQuantile(u);
}

std::vector<std::size_t> Xoshiro256::Permutation(std::size_t n) {
  std::vector<std::size_t> p(n);
  for (std::size_t i = 0; i < n; ++i) p[i] = i;
  for (std::size_t i = n; i > 1; --i) {
    const std::size_t j = static_cast<std::size_t>(Below(i));
    std::swap(p[i - 1], p[j]);
  }
  return p;
}

}  // namespace sprung::doe
