#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "sprung/random.h"

namespace sprung {
namespace {

TEST(Random, SplitMix64ReferenceOutputs) {
  // Reference outputs of SplitMix64 from state 0 (Vigna's splitmix64.c).
  std::uint64_t s = 0;
  EXPECT_EQ(SplitMix64(s), 0xe220a8397b1dcdafULL);
  EXPECT_EQ(SplitMix64(s), 0x6e789e6aa1b965f4ULL);
  EXPECT_EQ(SplitMix64(s), 0x06c45d188009454fULL);
  // Mix64(x) is the SplitMix64 output whose incremented state is x.
  EXPECT_EQ(Mix64(0x9e3779b97f4a7c15ULL), 0xe220a8397b1dcdafULL);
  EXPECT_EQ(Mix64(2 * 0x9e3779b97f4a7c15ULL), 0x6e789e6aa1b965f4ULL);
}

// The streams every seeded result of sprung depends on (LHS designs,
// bootstraps, synthetic bench files): numbers printed by the two generators
// this one replaced (doe::Xoshiro256 and validate::Rng), seed 2026.
TEST(Random, StreamsOfSeed2026AreFixed) {
  {
    Rng r(2026);
    EXPECT_EQ(r.Next(), 0x92e011592e98ae15ULL);
    EXPECT_EQ(r.Next(), 0x489f37946d6d18d8ULL);
    EXPECT_DOUBLE_EQ(r.Uniform(), 0.8125094267576175);
    for (std::uint64_t k : {915, 831, 807, 853, 848, 881}) EXPECT_EQ(r.Below(1000), k);
    EXPECT_EQ(r.Permutation(8), (std::vector<std::size_t>{7, 4, 0, 6, 3, 5, 2, 1}));
  }
  {
    Rng r(2026);
    EXPECT_EQ(r.Next(), 0x92e011592e98ae15ULL);
    EXPECT_DOUBLE_EQ(r.Normal(), 0.60755636447032202);
    EXPECT_DOUBLE_EQ(r.Normal(), -1.466525125075087);
    EXPECT_DOUBLE_EQ(r.Normal(), 0.18017302741111701);
    for (std::uint64_t k : {336, 772, 239, 931, 133, 79}) EXPECT_EQ(r.BelowByModulo(1000), k);
  }
}

TEST(Random, SameSeedSameStreamDifferentSeedDifferent) {
  Rng a(42), b(42), c(43);
  int differ = 0;
  for (int i = 0; i < 100; ++i) {
    const auto x = a.Next();
    EXPECT_EQ(x, b.Next());
    differ += (x != c.Next());
  }
  EXPECT_GT(differ, 95);
}

TEST(Random, UniformMomentsAndRange) {
  Rng r(7);
  const int n = 200000;
  double m = 0, m2 = 0;
  for (int i = 0; i < n; ++i) {
    const double u = r.Uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    m += u;
    m2 += u * u;
  }
  m /= n;
  m2 /= n;
  // Standard error of the mean: sqrt(1/12/n) = 6.5e-4; 5 sigma.
  EXPECT_NEAR(m, 0.5, 3.3e-3);
  EXPECT_NEAR(m2 - m * m, 1.0 / 12.0, 2e-3);
}

TEST(Random, BelowIsUnbiasedAndInRange) {
  Rng r(3);
  const int n = 70000;
  for (auto below : {&Rng::Below, &Rng::BelowByModulo}) {
    std::vector<int> counts(7, 0);
    for (int i = 0; i < n; ++i) {
      const auto k = (r.*below)(7);
      ASSERT_LT(k, 7u);
      ++counts[k];
    }
    // Each count ~ Binomial(n, 1/7): sd = 92.6; 5 sigma.
    for (int c : counts) EXPECT_NEAR(c, n / 7.0, 463);
    EXPECT_EQ((r.*below)(1), 0u);
  }
}

TEST(Random, PermutationIsAPermutation) {
  Rng r(5);
  auto p = r.Permutation(100);
  std::sort(p.begin(), p.end());
  for (std::size_t i = 0; i < p.size(); ++i) EXPECT_EQ(p[i], i);
}

TEST(Random, NormalQuantileAgainstTabulatedValues) {
  // Phi^-1(0.975) = 1.959963984540054, Phi^-1(0.5) = 0, Phi^-1(1e-10) = -6.361340902404056.
  EXPECT_NEAR(NormalQuantile(0.975), 1.959963984540054, 1e-12);
  EXPECT_NEAR(NormalQuantile(0.5), 0.0, 1e-15);
  EXPECT_NEAR(NormalQuantile(1e-10), -6.361340902404056, 1e-9);
  EXPECT_NEAR(NormalCdf(1.959963984540054), 0.975, 1e-14);
  for (double p : {1e-8, 0.01, 0.02425, 0.3, 0.7, 0.97575, 0.999}) {
    EXPECT_NEAR(NormalCdf(NormalQuantile(p)), p, 1e-13 * std::max(1.0, p / (1 - p)));
  }
  EXPECT_TRUE(std::isinf(NormalQuantile(0.0)));
  EXPECT_TRUE(std::isinf(NormalQuantile(1.0)));
}

TEST(Random, NormalMoments) {
  Rng r(11);
  const int n = 100000;
  double m = 0, m2 = 0;
  for (int i = 0; i < n; ++i) {
    const double x = r.Normal();
    m += x;
    m2 += x * x;
  }
  m /= n;
  m2 /= n;
  EXPECT_NEAR(m, 0.0, 0.016);           // 5 / sqrt(n)
  EXPECT_NEAR(m2 - m * m, 1.0, 0.023);  // 5 sqrt(2/n)
}

TEST(Random, NormalTailsFollowThePhiFunction) {
  // Box-Muller pairs: P(|z| > 1.96) = 0.05 and P(z < -1) = Phi(-1) = 0.1587
  // (binomial sd over n = 200000: 4.9e-4 and 8.2e-4; 5 sigma).
  Rng r(12);
  const int n = 200000;
  int beyond = 0, below_minus_one = 0;
  for (int i = 0; i < n; ++i) {
    const double z = r.Normal();
    beyond += std::abs(z) > 1.959963984540054;
    below_minus_one += z < -1;
  }
  EXPECT_NEAR(static_cast<double>(beyond) / n, 0.05, 2.5e-3);
  EXPECT_NEAR(static_cast<double>(below_minus_one) / n, NormalCdf(-1.0), 4.1e-3);
}

}  // namespace
}  // namespace sprung
