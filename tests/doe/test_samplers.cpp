#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <set>
#include <vector>

#include "sprung/doe/samplers.h"
#include "sprung/errors.h"

namespace sprung::doe {
namespace {

// Exhaustive maximin over 2-D Latin hypercubes on integer levels: the first
// column is 0..n-1 (w.l.o.g.), the second column runs over all permutations.
std::uint64_t ExhaustiveMaximin2D(std::size_t n) {
  std::vector<std::size_t> perm(n);
  std::iota(perm.begin(), perm.end(), 0);
  std::uint64_t best = 0;
  do {
    std::uint64_t m = ~std::uint64_t{0};
    for (std::size_t i = 0; i < n && m > best; ++i) {
      for (std::size_t j = i + 1; j < n; ++j) {
        const std::int64_t dx = static_cast<std::int64_t>(j - i);
        const std::int64_t dy =
            static_cast<std::int64_t>(perm[i]) - static_cast<std::int64_t>(perm[j]);
        m = std::min<std::uint64_t>(m, static_cast<std::uint64_t>(dx * dx + dy * dy));
      }
    }
    if (m != ~std::uint64_t{0}) best = std::max(best, m);
  } while (std::next_permutation(perm.begin(), perm.end()));
  return best;
}

TEST(DoeLatinHypercube, ExhaustiveMaximinOptimaMatchPublishedValues) {
  // Best minimum squared distance of 2-D LHS, n = 4..10 (e.g. van Dam et al.
  // 2007, "Maximin Latin hypercube designs in two dimensions").
  const std::uint64_t published[] = {5, 5, 5, 8, 8, 10, 10};
  for (std::size_t n = 4; n <= 10; ++n) {
    EXPECT_EQ(ExhaustiveMaximin2D(n), published[n - 4]) << "n = " << n;
  }
}

TEST(DoeLatinHypercube, OptimisedDesignReachesExhaustiveOptimum) {
  for (std::size_t n = 4; n <= 10; ++n) {
    const std::uint64_t optimum = ExhaustiveMaximin2D(n);
    LhsOptions o;
    o.runs = n;
    o.dims = 2;
    o.seed = 2024 + n;
    const auto levels = LatinHypercubeLevels(o);
    EXPECT_EQ(MinSquaredDistance(levels), optimum) << "n = " << n;
  }
}

TEST(DoeLatinHypercube, MaximinBeatsRandomOnLargerDesign) {
  LhsOptions o;
  o.runs = 30;
  o.dims = 4;
  o.seed = 9;
  const auto opt = MinSquaredDistance(LatinHypercubeLevels(o));
  o.criterion = LhsOptions::Criterion::kRandom;
  std::uint64_t best_random = 0;
  for (std::uint64_t s = 1; s <= 20; ++s) {
    o.seed = s;
    best_random = std::max(best_random, MinSquaredDistance(LatinHypercubeLevels(o)));
  }
  EXPECT_GT(opt, best_random);
}

void ExpectStratified(const UnitDesign& d, std::size_t n, std::size_t dims) {
  ASSERT_EQ(d.size(), n);
  for (std::size_t c = 0; c < dims; ++c) {
    std::vector<int> count(n, 0);
    for (const auto& row : d) {
      ASSERT_EQ(row.size(), dims);
      ASSERT_GE(row[c], 0.0);
      ASSERT_LT(row[c], 1.0);
      ++count[static_cast<std::size_t>(std::floor(row[c] * static_cast<double>(n)))];
    }
    for (std::size_t k = 0; k < n; ++k)
      EXPECT_EQ(count[k], 1) << "column " << c << " stratum " << k;
  }
}

TEST(DoeLatinHypercube, EveryColumnHasOnePointPerStratum) {
  for (auto crit : {LhsOptions::Criterion::kRandom, LhsOptions::Criterion::kMaximin}) {
    for (bool centered : {false, true}) {
      for (std::size_t n : {1u, 2u, 7u, 64u, 101u}) {
        LhsOptions o;
        o.runs = n;
        o.dims = 5;
        o.criterion = crit;
        o.centered = centered;
        o.iterations = 500;
        o.seed = n * 31 + 1;
        ExpectStratified(LatinHypercube(o), n, 5);
      }
    }
  }
}

TEST(DoeLatinHypercube, DeterministicInTheSeed) {
  LhsOptions o;
  o.runs = 20;
  o.dims = 3;
  o.seed = 77;
  o.iterations = 2000;
  const auto a = LatinHypercube(o), b = LatinHypercube(o);
  EXPECT_EQ(a, b);
  o.seed = 78;
  EXPECT_NE(a, LatinHypercube(o));
}

TEST(DoeLatinHypercube, OptionsValidated) {
  LhsOptions o;
  o.runs = 0;
  o.dims = 2;
  EXPECT_THROW(LatinHypercube(o), InputError);
  o.runs = 10000;
  EXPECT_THROW(LatinHypercube(o), InputError);  // maximin limited
  o.criterion = LhsOptions::Criterion::kRandom;
  EXPECT_EQ(LatinHypercube(o).size(), 10000u);
}

TEST(DoeSobol, FirstPointsOfDimensionsOneAndTwo) {
  SobolOptions o;
  o.runs = 8;
  o.dims = 3;
  const auto d = Sobol(o);
  const double dim1[] = {0, 0.5, 0.75, 0.25, 0.375, 0.875, 0.625, 0.125};
  const double dim2[] = {0, 0.5, 0.25, 0.75, 0.375, 0.875, 0.125, 0.625};
  // Dimension 3 (s = 2, a = 1, m = 1, 3) worked by hand from the definition.
  const double dim3[] = {0, 0.5, 0.25, 0.75, 0.625, 0.125, 0.875, 0.375};
  for (int i = 0; i < 8; ++i) {
    EXPECT_EQ(d[i][0], dim1[i]) << i;
    EXPECT_EQ(d[i][1], dim2[i]) << i;
    EXPECT_EQ(d[i][2], dim3[i]) << i;
  }
}

// Direction numbers computed in the test from Joe & Kuo's definition, with
// (s, a, m) typed from new-joe-kuo-6.21201 independently of the library.
std::vector<std::uint32_t> ReferenceDirections(unsigned s, unsigned a, std::vector<unsigned> m) {
  std::vector<std::uint32_t> v(33);
  for (unsigned k = 1; k <= 32; ++k) {
    if (k <= s) {
      v[k] = m[k - 1] << (32 - k);
    } else {
      v[k] = v[k - s] ^ (v[k - s] >> s);
      for (unsigned i = 1; i <= s - 1; ++i) v[k] ^= ((a >> (s - 1 - i)) & 1u) * v[k - i];
    }
  }
  return v;
}

TEST(DoeSobol, DirectionNumbersMatchJoeKuoDefinition) {
  struct Row {
    std::size_t dim;  // 1-based
    unsigned s, a;
    std::vector<unsigned> m;
  };
  const std::vector<Row> rows = {
      {2, 1, 0, {1}},
      {4, 3, 1, {1, 3, 1}},
      {7, 4, 4, {1, 3, 5, 13}},
      {13, 5, 14, {1, 3, 5, 5, 31}},
      {21, 7, 4, {1, 3, 7, 13, 13, 15, 69}},
      {32, 7, 42, {1, 3, 7, 3, 13, 59, 17}},
      {40, 8, 22, {1, 3, 1, 11, 11, 11, 77, 249}},
  };
  ASSERT_GE(SobolMaxDims(), 40u);
  for (const auto& r : rows) {
    const auto ref = ReferenceDirections(r.s, r.a, r.m);
    const auto got = SobolDirections(r.dim - 1);
    for (unsigned k = 1; k <= 32; ++k)
      EXPECT_EQ(got[k - 1], ref[k]) << "dim " << r.dim << " k " << k;
  }
}

TEST(DoeSobol, GrayCodeOrderEqualsDirectDefinitionAndSkip) {
  // x_i = XOR of v_k over the set bits k of gray(i) = i ^ (i >> 1).
  SobolOptions o;
  o.runs = 300;
  o.dims = SobolMaxDims();
  const auto d = Sobol(o);
  for (std::size_t j = 0; j < o.dims; ++j) {
    const auto v = SobolDirections(j);
    for (std::uint64_t i = 0; i < o.runs; ++i) {
      const std::uint64_t g = i ^ (i >> 1);
      std::uint32_t x = 0;
      for (int k = 0; k < 32; ++k) {
        if ((g >> k) & 1u) x ^= v[k];
      }
      ASSERT_EQ(d[i][j], x * 0x1.0p-32) << "dim " << j << " point " << i;
    }
  }
  o.skip = 37;
  o.runs = 50;
  const auto s = Sobol(o);
  for (std::size_t i = 0; i < 50; ++i) EXPECT_EQ(s[i], d[i + 37]);
}

// (0, m, s)-net checks: every dimension alone puts one point in each of the
// 2^m intervals of length 2^-m, and dimensions 1 and 2 together (t = 0) put
// one point in every elementary box 2^-a x 2^-(m-a).
void ExpectNet(const UnitDesign& d, int m, bool check_2d) {
  const std::size_t n = std::size_t{1} << m;
  ASSERT_EQ(d.size(), n);
  for (std::size_t j = 0; j < d[0].size(); ++j) {
    std::vector<int> c(n, 0);
    for (const auto& row : d) ++c[static_cast<std::size_t>(row[j] * static_cast<double>(n))];
    for (int x : c) ASSERT_EQ(x, 1) << "dim " << j;
  }
  if (!check_2d) return;
  for (int a = 0; a <= m; ++a) {
    const std::size_t nx = std::size_t{1} << a, ny = std::size_t{1} << (m - a);
    std::vector<int> c(n, 0);
    for (const auto& row : d) {
      const std::size_t ix = static_cast<std::size_t>(row[0] * static_cast<double>(nx));
      const std::size_t iy = static_cast<std::size_t>(row[1] * static_cast<double>(ny));
      ++c[ix * ny + iy];
    }
    for (int x : c) ASSERT_EQ(x, 1) << "a = " << a;
  }
}

TEST(DoeSobol, NetPropertiesPlainAndScrambled) {
  SobolOptions o;
  o.runs = 256;
  o.dims = 12;
  ExpectNet(Sobol(o), 8, true);
  o.scramble = SobolOptions::Scramble::kLinearMatrixShift;
  o.seed = 5;
  const auto s = Sobol(o);
  ExpectNet(s, 8, true);  // linear scrambling + digital shift keep the net
  EXPECT_NE(s[0][0], 0.0);
  EXPECT_EQ(s, Sobol(o));
  o.seed = 6;
  EXPECT_NE(s, Sobol(o));
}

TEST(DoeSobol, OptionsValidated) {
  SobolOptions o;
  o.runs = 4;
  o.dims = SobolMaxDims() + 1;
  EXPECT_THROW(Sobol(o), InputError);
  o.dims = 0;
  EXPECT_THROW(Sobol(o), InputError);
}

TEST(DoeFullFactorial, AllCombinationsFirstFactorFastest) {
  const auto d = FullFactorial({3, 2, 1});
  ASSERT_EQ(d.size(), 6u);
  EXPECT_EQ(d[0], (std::vector<double>{0.0, 0.0, 0.5}));
  EXPECT_EQ(d[1], (std::vector<double>{0.5, 0.0, 0.5}));
  EXPECT_EQ(d[2], (std::vector<double>{1.0, 0.0, 0.5}));
  EXPECT_EQ(d[3], (std::vector<double>{0.0, 1.0, 0.5}));
  EXPECT_EQ(d[5], (std::vector<double>{1.0, 1.0, 0.5}));
  EXPECT_THROW(FullFactorial({2, 0}), InputError);
}

TEST(DoeCentralComposite, FaceCentredAndCircumscribed) {
  CcdOptions o;
  o.dims = 3;
  o.center_points = 2;
  const auto f = CentralComposite(o);
  ASSERT_EQ(f.size(), 8u + 6u + 2u);
  for (std::size_t r = 0; r < 8; ++r) {
    for (double u : f[r]) EXPECT_TRUE(u == 0.0 || u == 1.0);
  }
  EXPECT_EQ(f[8], (std::vector<double>{0.0, 0.5, 0.5}));
  EXPECT_EQ(f[9], (std::vector<double>{1.0, 0.5, 0.5}));
  EXPECT_EQ(f[15], (std::vector<double>(3, 0.5)));
  o.type = CcdOptions::Type::kCircumscribed;
  const auto c = CentralComposite(o);
  const double alpha = std::pow(8.0, 0.25);  // rotatable, d = 3: 1.6818
  EXPECT_NEAR(c[0][0], 0.5 * (1 - 1 / alpha), 1e-15);
  EXPECT_NEAR(c[7][2], 0.5 * (1 + 1 / alpha), 1e-15);
  EXPECT_EQ(c[8][0], 0.0);
  EXPECT_EQ(c[13][2], 1.0);
}

TEST(DoeSaltelli, BlockLayout) {
  SaltelliOptions o;
  o.dims = 3;
  o.base_runs = 16;
  const auto d = Saltelli(o);
  ASSERT_EQ(d.size(), 16u * 5u);
  for (std::size_t k = 0; k < 16; ++k) {
    for (std::size_t i = 0; i < 3; ++i) {
      const auto& ab = d[(2 + i) * 16 + k];
      for (std::size_t j = 0; j < 3; ++j) {
        EXPECT_EQ(ab[j], j == i ? d[16 + k][j] : d[k][j]);
      }
    }
  }
  o.scrambled = false;
  const auto p = Saltelli(o);
  // Plain Sobol' skipping the first point: A row 0 is point 1 (all 0.5).
  EXPECT_EQ(p[0], (std::vector<double>(3, 0.5)));
}

TEST(DoeMorris, TrajectoriesMoveOneFactorByDelta) {
  MorrisOptions o;
  o.dims = 5;
  o.trajectories = 10;
  o.levels = 6;
  const auto d = Morris(o);
  ASSERT_EQ(d.size(), 10u * 6u);
  const double delta = 6.0 / (2.0 * 5.0);
  for (std::size_t t = 0; t < 10; ++t) {
    std::set<std::size_t> moved;
    for (std::size_t k = 0; k < 5; ++k) {
      const auto& a = d[t * 6 + k];
      const auto& b = d[t * 6 + k + 1];
      int changes = 0;
      for (std::size_t j = 0; j < 5; ++j) {
        EXPECT_GE(b[j], 0.0);
        EXPECT_LE(b[j], 1.0);
        const double g = b[j] * 5.0;  // on the grid {0, 1/5, ..., 1}
        EXPECT_NEAR(g, std::round(g), 1e-12);
        if (a[j] != b[j]) {
          ++changes;
          moved.insert(j);
          EXPECT_NEAR(std::abs(b[j] - a[j]), delta, 1e-12);
        }
      }
      EXPECT_EQ(changes, 1);
    }
    EXPECT_EQ(moved.size(), 5u);
  }
  EXPECT_EQ(d, Morris(o));
  o.levels = 5;
  EXPECT_THROW(Morris(o), InputError);
}

}  // namespace
}  // namespace sprung::doe
