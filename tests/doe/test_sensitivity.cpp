#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "sprung/random.h"
#include "sprung/doe/samplers.h"
#include "sprung/doe/sensitivity.h"
#include "sprung/errors.h"

namespace sprung::doe {
namespace {

// Ishigami function on [-pi, pi]^3 from unit-cube coordinates.
double Ishigami(const std::vector<double>& u) {
  const double a = 7.0, b = 0.1;
  const double x1 = -M_PI + 2 * M_PI * u[0], x2 = -M_PI + 2 * M_PI * u[1],
               x3 = -M_PI + 2 * M_PI * u[2];
  return std::sin(x1) + a * std::sin(x2) * std::sin(x2) + b * std::pow(x3, 4) * std::sin(x1);
}

TEST(DoeSobolIndices, IshigamiAnalyticValues) {
  // Analytic indices for a = 7, b = 0.1 (Ishigami & Homma 1990; Saltelli et
  // al. 2008): S = (0.3139, 0.4424, 0), ST = (0.5576, 0.4424, 0.2437).
  const double s1_ref[] = {0.3139, 0.4424, 0.0};
  const double st_ref[] = {0.5576, 0.4424, 0.2437};
  SaltelliOptions o;
  o.dims = 3;
  o.base_runs = 1 << 14;  // N = 16384, 81920 evaluations
  o.seed = 12345;
  const auto design = Saltelli(o);
  std::vector<double> y;
  for (const auto& row : design) y.push_back(Ishigami(row));
  SobolIndexOptions so;
  so.bootstrap = 100;
  const SobolIndices r = SobolIndicesFromSaltelli(3, y, so);
  EXPECT_EQ(r.base_runs_used, 16384u);
  // Variance of Ishigami: a^2/8 + b pi^4/5 + b^2 pi^8/18 + 1/2 = 13.8446.
  EXPECT_NEAR(r.variance, 13.8446, 0.15);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(r.s1[i], s1_ref[i], 0.01) << "S" << i + 1;
    EXPECT_NEAR(r.st[i], st_ref[i], 0.01) << "ST" << i + 1;
    EXPECT_LE(r.s1_low[i], r.s1[i]);
    EXPECT_GE(r.s1_high[i], r.s1[i]);
    EXPECT_LE(r.st_low[i], r.st[i]);
    EXPECT_GE(r.st_high[i], r.st[i]);
    // The interval is informative (narrow) and near the truth.
    EXPECT_LT(r.s1_high[i] - r.s1_low[i], 0.1);
    EXPECT_GT(s1_ref[i], r.s1_low[i] - 0.02);
    EXPECT_LT(s1_ref[i], r.s1_high[i] + 0.02);
  }
  // Same seed, same intervals.
  const SobolIndices r2 = SobolIndicesFromSaltelli(3, y, so);
  EXPECT_EQ(r.s1_low, r2.s1_low);
  EXPECT_EQ(r.st_high, r2.st_high);
}

TEST(DoeSobolIndices, FailedRunsAreDropped) {
  SaltelliOptions o;
  o.dims = 3;
  o.base_runs = 1024;
  const auto design = Saltelli(o);
  std::vector<double> y;
  for (const auto& row : design) y.push_back(Ishigami(row));
  y[5] = std::nan("");             // A row 5
  y[2 * 1024 + 7] = std::nan("");  // AB_0 row 7
  SobolIndexOptions so;
  so.bootstrap = 0;
  const auto r = SobolIndicesFromSaltelli(3, y, so);
  EXPECT_EQ(r.base_runs_used, 1022u);
  EXPECT_THROW(SobolIndicesFromSaltelli(3, std::vector<double>(7, 1.0), so), InputError);
}

TEST(DoeRegression, SrcOfLinearModelIsExact) {
  LhsOptions o;
  o.runs = 50;
  o.dims = 3;
  o.criterion = LhsOptions::Criterion::kRandom;
  const auto x = LatinHypercube(o);
  const double c[] = {3.0, -2.0, 0.5};
  std::vector<double> y;
  for (const auto& r : x) y.push_back(1.0 + c[0] * r[0] + c[1] * r[1] + c[2] * r[2]);
  const auto res = StandardizedRegression(x, y);
  auto sd = [](const std::vector<double>& v) {
    double m = 0;
    for (double e : v) m += e;
    m /= static_cast<double>(v.size());
    double s = 0;
    for (double e : v) s += (e - m) * (e - m);
    return std::sqrt(s / static_cast<double>(v.size() - 1));
  };
  const double sy = sd(y);
  for (int j = 0; j < 3; ++j) {
    std::vector<double> col;
    for (const auto& r : x) col.push_back(r[j]);
    EXPECT_NEAR(res.src[j], c[j] * sd(col) / sy, 1e-12);
  }
  EXPECT_NEAR(res.r2, 1.0, 1e-12);
  EXPECT_EQ(res.runs_used, 50u);
}

TEST(DoeRegression, SrcSquaresSumToR2ForIndependentInputsWithNoise) {
  LhsOptions o;
  o.runs = 400;
  o.dims = 2;
  o.criterion = LhsOptions::Criterion::kRandom;
  const auto x = LatinHypercube(o);
  Rng rng(3);
  std::vector<double> y;
  for (const auto& r : x) y.push_back(2 * r[0] + r[1] + 0.1 * rng.Normal());
  const auto res = StandardizedRegression(x, y);
  // Var(y) = 4/12 + 1/12 + 0.01 = 0.42667; R^2 ~ 0.4167 / 0.4267 = 0.977.
  EXPECT_NEAR(res.r2, 0.977, 0.01);
  // For least squares, R^2 = src' R_xx src with R_xx the sample correlation
  // of the inputs (sum of SRC^2 only if the columns are exactly uncorrelated).
  double m0 = 0, m1 = 0;
  for (const auto& r : x) {
    m0 += r[0];
    m1 += r[1];
  }
  m0 /= 400;
  m1 /= 400;
  double s00 = 0, s11 = 0, s01 = 0;
  for (const auto& r : x) {
    s00 += (r[0] - m0) * (r[0] - m0);
    s11 += (r[1] - m1) * (r[1] - m1);
    s01 += (r[0] - m0) * (r[1] - m1);
  }
  const double r01 = s01 / std::sqrt(s00 * s11);
  EXPECT_NEAR(res.src[0] * res.src[0] + res.src[1] * res.src[1] + 2 * r01 * res.src[0] * res.src[1],
              res.r2, 1e-10);
}

TEST(DoePrcc, MonotoneTransformOfOneFactor) {
  LhsOptions o;
  o.runs = 60;
  o.dims = 3;
  o.criterion = LhsOptions::Criterion::kRandom;
  const auto x = LatinHypercube(o);
  std::vector<double> y;
  for (const auto& r : x) y.push_back(-std::exp(5 * r[1]));
  const auto p = PartialRankCorrelation(x, y);
  EXPECT_NEAR(p[1], -1.0, 1e-12);
  // rank(y) is explained by rank(x1) alone: nothing left for x0, x2.
  EXPECT_EQ(p[0], 0.0);
  EXPECT_EQ(p[2], 0.0);
}

TEST(DoePrcc, NoisyAdditiveModelRanksFactors) {
  LhsOptions o;
  o.runs = 300;
  o.dims = 3;
  o.criterion = LhsOptions::Criterion::kRandom;
  const auto x = LatinHypercube(o);
  Rng rng(8);
  std::vector<double> y;
  for (const auto& r : x) y.push_back(std::pow(r[0], 3) * 10 - 2 * r[1] + 0.3 * rng.Normal());
  const auto p = PartialRankCorrelation(x, y);
  EXPECT_GT(p[0], 0.9);
  EXPECT_LT(p[1], -0.5);
  EXPECT_LT(std::abs(p[2]), 0.15);  // ~ N(0, 1/sqrt(300)): 2.6 sigma
}

TEST(DoeMorrisIndices, LinearFunctionGivesExactEffects) {
  MorrisOptions o;
  o.dims = 4;
  o.trajectories = 12;
  o.levels = 4;
  o.seed = 4;
  const auto d = Morris(o);
  const double c[] = {2.0, -3.0, 0.0, 0.25};
  std::vector<double> y;
  for (const auto& r : d) y.push_back(c[0] * r[0] + c[1] * r[1] + c[2] * r[2] + c[3] * r[3] + 7);
  const auto m = MorrisIndices(d, y, 4);
  for (int j = 0; j < 4; ++j) {
    EXPECT_NEAR(m.mu_star[j], std::abs(c[j]), 1e-12);
    EXPECT_NEAR(m.mu[j], c[j], 1e-12);
    EXPECT_NEAR(m.sigma[j], 0.0, 1e-12);
    EXPECT_EQ(m.effects[j], 12u);
  }
}

TEST(DoeMorrisIndices, InteractionShowsInSigma) {
  MorrisOptions o;
  o.dims = 3;
  o.trajectories = 40;
  o.levels = 4;
  const auto d = Morris(o);
  std::vector<double> y;
  for (const auto& r : d) y.push_back(r[0] * r[1] + r[2]);
  const auto m = MorrisIndices(d, y, 3);
  // EE of x0 is x1 (or x1 +- nothing): varies over the grid -> sigma > 0.
  EXPECT_GT(m.sigma[0], 0.1);
  EXPECT_NEAR(m.sigma[2], 0.0, 1e-12);
  EXPECT_NEAR(m.mu_star[2], 1.0, 1e-12);
  std::vector<std::vector<double>> bad = {{0, 0, 0}, {1, 1, 0}, {1, 1, 1}, {1, 1, 1}};
  EXPECT_THROW(MorrisIndices(bad, {0, 1, 2, 3}, 3), InputError);
}

}  // namespace
}  // namespace sprung::doe
