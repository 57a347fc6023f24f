// Bounded least squares (FitLeastSquares): convergence on a nonlinear model,
// bounds, confidence-interval coverage with white and with autocorrelated
// noise (the n / n_eff inflation), correlation matrix, quantiles.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "sprung/errors.h"
#include "sprung/validate/calibrate.h"
#include "sprung/random.h"

namespace sprung::validate {
namespace {

// y(t) = a exp(-b t) + c sin(7 t), t in [0, 2), n samples, weighted by 1/sigma.
struct DecayProblem {
  std::vector<double> t, y;
  double sigma = 0.05;
  static double Model(const std::vector<double>& x, double t) {
    return x[0] * std::exp(-x[1] * t) + x[2] * std::sin(7 * t);
  }
  DecayProblem(const std::vector<double>& truth, std::size_t n, std::uint64_t seed, double phi) {
    Rng rng(seed);
    double e = 0;
    for (std::size_t i = 0; i < n; ++i) {
      t.push_back(2.0 * static_cast<double>(i) / static_cast<double>(n));
      // AR(1) noise of unit variance: e_i = phi e_{i-1} + sqrt(1 - phi^2) w_i.
      e = i == 0 ? rng.Normal() : phi * e + std::sqrt(1 - phi * phi) * rng.Normal();
      y.push_back(Model(truth, t.back()) + sigma * e);
    }
  }
  BatchResiduals Residuals(int* calls) const {
    return [this, calls](const std::vector<std::vector<double>>& xs,
                         std::vector<std::vector<double>>* rs, std::vector<char>* ok) {
      for (std::size_t j = 0; j < xs.size(); ++j) {
        if (calls) ++*calls;
        (*rs)[j].resize(t.size());
        for (std::size_t i = 0; i < t.size(); ++i)
          (*rs)[j][i] = (Model(xs[j], t[i]) - y[i]) / sigma;
        (*ok)[j] = 1;
      }
    };
  }
};

const std::vector<double> kTruth = {1.3, 2.1, 0.4};

std::vector<FitParameter> Params() {
  return {{"a", "1", 1.0, 0.1, 5.0}, {"b", "1/s", 1.0, 0.1, 10.0}, {"c", "1", 0.0, -2.0, 2.0}};
}

TEST(Calibrate, ConvergesToTruthWithoutNoiseAndCountsEvaluations) {
  DecayProblem p(kTruth, 400, 1, 0.0);
  p.y.clear();
  for (double t : p.t) p.y.push_back(DecayProblem::Model(kTruth, t));  // exact data
  int calls = 0;
  LeastSquaresOptions o;
  o.max_evaluations = 200;
  o.max_iterations = 50;
  o.x_tolerance = 1e-9;
  o.chi2_rtol = 0;
  const auto r = FitLeastSquares(Params(), p.Residuals(&calls), o);
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_EQ(calls, r.evaluations);
  EXPECT_LE(r.evaluations, o.max_evaluations);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(r.x[i], kTruth[i], 1e-4 * (1 + std::abs(kTruth[i]))) << i;
  EXPECT_LT(r.chi2, 1e-6 * r.chi2_initial);
}

TEST(Calibrate, RespectsBoundsAndFlagsThem) {
  DecayProblem p(kTruth, 300, 2, 0.0);
  auto params = Params();
  params[0].upper = 1.0;  // truth 1.3 is outside: the estimate must sit on the bound
  params[0].initial = 0.5;
  const auto r = FitLeastSquares(params, p.Residuals(nullptr), {});
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_DOUBLE_EQ(r.x[0], 1.0);
  EXPECT_TRUE(r.at_bound[0]);
  EXPECT_FALSE(r.at_bound[1]);
  EXPECT_THROW(FitLeastSquares({{"a", "", 2.0, 0.0, 1.0}}, p.Residuals(nullptr), {}), InputError);
  EXPECT_THROW(FitLeastSquares({}, p.Residuals(nullptr), {}), InputError);
}

TEST(Calibrate, FailedStartIsAResultNotAnException) {
  BatchResiduals bad = [](const std::vector<std::vector<double>>& xs,
                          std::vector<std::vector<double>>*, std::vector<char>* ok) {
    for (std::size_t j = 0; j < xs.size(); ++j) (*ok)[j] = 0;
  };
  const auto r = FitLeastSquares({{"a", "", 0.5, 0.0, 1.0}}, bad, {});
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.status, "failed");
}

// A first-order lag y = 1 - exp(-t / tau) sampled at 5 kHz over 20 ms,
// tau = 0.15 ms, fitted within [1 us, 0.1 s] from the 1 us "off" start (the
// motor_torque_lag candidate's bounds): on log(tau), with a start per decade
// evaluated once each, the fit starts from the best of them (0.1 ms) and
// reaches the truth; the statistics stay on the SI scale.
struct LagProblem {
  static constexpr double kTau = 1.5e-4;
  BatchResiduals Residuals(int* calls) const {
    return [calls](const std::vector<std::vector<double>>& xs,
                   std::vector<std::vector<double>>* rs, std::vector<char>* ok) {
      for (std::size_t j = 0; j < xs.size(); ++j) {
        if (calls) ++*calls;
        (*rs)[j].clear();
        for (int i = 0; i < 100; ++i) {
          const double t = i / 5000.0;
          (*rs)[j].push_back(((1 - std::exp(-t / xs[j][0])) - (1 - std::exp(-t / kTau))) / 0.01);
        }
        (*ok)[j] = 1;
      }
    };
  }
};

TEST(Calibrate, LogScaleAndOtherStartsFitATimeConstantFromFarBelow) {
  const LagProblem lag;
  const std::vector<FitParameter> logp = {{"tau", "s", 1e-6, 1e-6, 0.1, /*log_scale=*/true}};
  LeastSquaresOptions o;
  o.other_starts = {{1e-5}, {1e-4}, {1e-3}, {1e-2}};
  o.max_evaluations += 4;
  int calls = 0;
  const auto r = FitLeastSquares(logp, lag.Residuals(&calls), o);
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_NEAR(r.x[0], LagProblem::kTau, 1e-3 * LagProblem::kTau) << r.message;
  EXPECT_DOUBLE_EQ(r.x_initial[0], 1e-6);  // the given start stays the reported start
  EXPECT_GT(r.chi2_initial, 500.0);
  EXPECT_NE(r.message.find("started from start 2 of 5"), std::string::npos) << r.message;
  EXPECT_LT(r.chi2, 1e-6);
  EXPECT_EQ(calls, r.evaluations);
  // The standard error is on the SI scale (dr/dtau, not dr/dlog(tau)):
  // sqrt(s2 / sum (dr_i/dtau)^2), to the accuracy of the 12 % forward
  // difference step in tau.
  double jj = 0;
  for (int i = 0; i < 100; ++i) {
    const double t = i / 5000.0, tau = r.x[0];
    const double d = -(t / (tau * tau)) * std::exp(-t / tau) / 0.01;
    jj += d * d;
  }
  EXPECT_NEAR(r.standard_error[0], std::sqrt(r.residual_variance / jj),
              0.25 * std::sqrt(r.residual_variance / jj));
  // A start point of the wrong size, a log scale through zero: input errors.
  o.other_starts = {{1e-5, 1.0}};
  EXPECT_THROW(FitLeastSquares(logp, lag.Residuals(nullptr), o), InputError);
  EXPECT_THROW(FitLeastSquares({{"c", "", 0.5, 0.0, 1.0, /*log_scale=*/true}},
                               lag.Residuals(nullptr), {}),
               InputError);
}

// y = a + b t with white noise: Gauss-Newton converges in one step, so the
// fit ends where its last Jacobian was taken and reuses it for the
// statistics (no extra batch of p simulations); the standard errors are the
// analytic ones of linear regression, sigma_hat sqrt(diag((X^T X)^-1)).
TEST(Calibrate, StatisticsReuseTheLastJacobianWhereTheFitEnds) {
  const std::size_t n = 300;
  const double sigma = 0.1;
  Rng rng(5);
  std::vector<double> t, y;
  for (std::size_t i = 0; i < n; ++i) {
    t.push_back(static_cast<double>(i) / n);
    y.push_back(0.7 - 1.9 * t.back() + sigma * rng.Normal());
  }
  std::vector<std::size_t> batches;
  BatchResiduals res = [&](const std::vector<std::vector<double>>& xs,
                           std::vector<std::vector<double>>* rs, std::vector<char>* ok) {
    batches.push_back(xs.size());
    for (std::size_t j = 0; j < xs.size(); ++j) {
      (*rs)[j].resize(n);
      for (std::size_t i = 0; i < n; ++i) (*rs)[j][i] = (xs[j][0] + xs[j][1] * t[i] - y[i]) / sigma;
      (*ok)[j] = 1;
    }
  };
  const auto r = FitLeastSquares({{"a", "1", 0.0, -5.0, 5.0}, {"b", "1", 0.0, -5.0, 5.0}}, res, {});
  ASSERT_TRUE(r.ok) << r.message;
  ASSERT_FALSE(batches.empty());
  EXPECT_EQ(batches.back(), 1u) << "a final Jacobian batch was evaluated";
  // Analytic: (X^T X)^-1 of [1, t], scaled by the residual variance.
  double st = 0, stt = 0;
  for (double v : t) st += v, stt += v * v;
  const double det = n * stt - st * st;
  const double s2 = r.chi2 / (n - 2.0) * sigma * sigma;
  EXPECT_NEAR(r.standard_error[0], std::sqrt(s2 * stt / det), 1e-6 * std::sqrt(s2 * stt / det));
  EXPECT_NEAR(r.standard_error[1], std::sqrt(s2 * n / det), 1e-6 * std::sqrt(s2 * n / det));
}

// Coverage of the 95 % intervals over many noise realisations.
double Coverage(double phi, double n_eff_ratio, int reps, double* mean_se_b) {
  int covered = 0, total = 0;
  double se_sum = 0;
  for (int k = 0; k < reps; ++k) {
    DecayProblem p(kTruth, 200, 1000 + static_cast<std::uint64_t>(k), phi);
    LeastSquaresOptions o;
    o.n_eff_ratio = n_eff_ratio;
    const auto r = FitLeastSquares(Params(), p.Residuals(nullptr), o);
    EXPECT_TRUE(r.ok) << r.message;
    for (int i = 0; i < 3; ++i) {
      covered += r.ci_low[i] <= kTruth[i] && kTruth[i] <= r.ci_high[i];
      ++total;
    }
    se_sum += r.standard_error[1];
  }
  *mean_se_b = se_sum / reps;
  return static_cast<double>(covered) / total;
}

TEST(Calibrate, ConfidenceIntervalsCoverTheTruthWithWhiteNoise) {
  double se;
  const double cov = Coverage(0.0, 1.0, 200, &se);
  // 600 intervals at 95 %: binomial sd 0.9 %; accept 91..99 %.
  EXPECT_GT(cov, 0.91);
  EXPECT_LT(cov, 0.99);
  std::cout << "[ calibrate ] 95 % CI coverage, white noise: " << cov << "\n";
}

TEST(Calibrate, EffectiveSampleSizeRestoresCoverageWithCorrelatedNoise) {
  // AR(1), phi = 0.8: n_eff / n = (1 - phi) / (1 + phi) = 1/9.
  const double phi = 0.8, ratio = (1 - phi) / (1 + phi);
  double se_naive, se_corr;
  const double naive = Coverage(phi, 1.0, 150, &se_naive);
  const double corrected = Coverage(phi, ratio, 150, &se_corr);
  std::cout << "[ calibrate ] 95 % CI coverage, AR(1) 0.8 noise: naive " << naive
            << ", n_eff-corrected " << corrected << "\n";
  EXPECT_LT(naive, 0.75);  // the raw count makes the intervals 3x too narrow
  EXPECT_GT(corrected, 0.88);
  EXPECT_LT(corrected, 0.995);
  // sqrt(n / n_eff) = 3, times the dof correction of s^2 = chi2 / (n - p n / n_eff):
  // sqrt((200 - 3) / (200 - 27)).
  EXPECT_NEAR(se_corr / se_naive, 3.0 * std::sqrt(197.0 / 173.0), 1e-3);
}

// The standard errors do not depend on the parameters' units: a clearance
// of ~1 mm beside a contact stiffness of ~1e6 N/m^1.5 makes J^T J's
// eigenvalues differ by ~1e-14, and a rank cut on J^T J itself gave the
// stiffness a standard error of ~1e-16 (session 11: "2.2e6 +- 1.5e-16").
// Closed form of linear regression: se = sqrt(s2 diag((X^T X)^-1)), the
// same with the second column scaled by 1e-7 and its se by 1e7. A column
// without information gives an infinite error and zero correlations, and
// leaves the other parameter's error that of the one-parameter regression.
TEST(Calibrate, StandardErrorsDoNotDependOnTheParametersUnits) {
  const Eigen::Index n = 200;
  Eigen::MatrixXd x(n, 2);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / n;
    x(i, 0) = 1.0 + t;
    x(i, 1) = t * t - 0.3 * t;
  }
  LeastSquaresResult base;
  base.x = {1e-3, 2.0};
  base.chi2 = 180.0;
  base.n = static_cast<std::size_t>(n);
  base.n_eff = static_cast<double>(n);
  const double s2 = base.chi2 / (n - 2.0);
  const Eigen::Matrix2d cov = s2 * (x.transpose() * x).inverse();
  LeastSquaresResult plain = base;
  FillFitStatistics(x, {}, &plain);
  EXPECT_NEAR(plain.standard_error[0], std::sqrt(cov(0, 0)), 1e-9 * std::sqrt(cov(0, 0)));
  EXPECT_NEAR(plain.standard_error[1], std::sqrt(cov(1, 1)), 1e-9 * std::sqrt(cov(1, 1)));
  const double rho = cov(0, 1) / std::sqrt(cov(0, 0) * cov(1, 1));
  EXPECT_NEAR(plain.correlation(0, 1), rho, 1e-9);

  // The second parameter in units 1e7 times smaller (its SI value 1e7 times
  // larger, dr/dx 1e7 times smaller): its error 1e7 times larger.
  Eigen::MatrixXd xs = x;
  xs.col(1) *= 1e-7;
  LeastSquaresResult scaled = base;
  scaled.x[1] = 2e7;
  FillFitStatistics(xs, {}, &scaled);
  EXPECT_NEAR(scaled.standard_error[0], std::sqrt(cov(0, 0)), 1e-9 * std::sqrt(cov(0, 0)));
  EXPECT_NEAR(scaled.standard_error[1], 1e7 * std::sqrt(cov(1, 1)), 1e-9 * 1e7 * std::sqrt(cov(1, 1)));
  EXPECT_NEAR(scaled.correlation(0, 1), rho, 1e-9);

  // No information on the second parameter: infinite error, no correlation,
  // an unbounded interval; the first is the one-parameter regression's.
  Eigen::MatrixXd xz = x;
  xz.col(1).setZero();
  LeastSquaresResult none = base;
  FillFitStatistics(xz, {}, &none);
  EXPECT_TRUE(std::isinf(none.standard_error[1]));
  EXPECT_TRUE(std::isinf(none.ci_high[1]) && std::isinf(none.ci_low[1]));
  EXPECT_EQ(none.correlation(0, 1), 0.0);
  const double se0 = std::sqrt(s2 / x.col(0).squaredNorm());
  EXPECT_NEAR(none.standard_error[0], se0, 1e-9 * se0);

  // Two columns that are the same up to a factor: neither is determined.
  Eigen::MatrixXd xc = x;
  xc.col(1) = 3e-6 * x.col(0);
  LeastSquaresResult same = base;
  FillFitStatistics(xc, {}, &same);
  EXPECT_TRUE(std::isinf(same.standard_error[0]));
  EXPECT_TRUE(std::isinf(same.standard_error[1]));
}

TEST(Calibrate, CorrelationMatrixIsSymmetricUnitDiagonal) {
  DecayProblem p(kTruth, 300, 5, 0.0);
  const auto r = FitLeastSquares(Params(), p.Residuals(nullptr), {});
  ASSERT_EQ(r.correlation.rows(), 3);
  for (int i = 0; i < 3; ++i) {
    EXPECT_DOUBLE_EQ(r.correlation(i, i), 1.0);
    for (int j = 0; j < 3; ++j) {
      EXPECT_NEAR(r.correlation(i, j), r.correlation(j, i), 1e-12);
      EXPECT_LE(std::abs(r.correlation(i, j)), 1.0 + 1e-12);
    }
  }
  // a and b of a decay are strongly positively correlated over [0, 2).
  EXPECT_GT(r.correlation(0, 1), 0.3);
}

TEST(Calibrate, Quantiles) {
  EXPECT_NEAR(NormalQuantile(0.975), 1.959963985, 1e-8);
  EXPECT_NEAR(NormalQuantile(0.5), 0.0, 1e-12);
  EXPECT_NEAR(NormalQuantile(0.001), -3.090232306, 1e-7);
  EXPECT_NEAR(StudentTQuantile(0.975, 10), 2.228138852, 2e-3);
  EXPECT_NEAR(StudentTQuantile(0.975, 30), 2.042272456, 1e-4);
  EXPECT_NEAR(StudentTQuantile(0.975, 1e6), 1.959963985, 1e-5);
}

}  // namespace
}  // namespace sprung::validate
