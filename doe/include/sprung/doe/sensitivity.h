// Global sensitivity measures from design results. Inputs are plain matrices
// (rows[run][factor]) and response vectors; runs with a non-finite response
// (failed runs) are left out and counted. References in doe/README.md.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace sprung::doe {

/// Standardised regression coefficients of a linear least-squares fit
/// y ~ b0 + sum b_j x_j: SRC_j = b_j sd(x_j) / sd(y). Dimensionless.
struct RegressionResult {
  std::vector<double> src;  ///< one per factor; NaN for a constant column
  double r2 = 0.0;          ///< coefficient of determination of the fit
  std::size_t runs_used = 0;
};

/// SRC with R^2 from any design. x[run][factor] in any units, y the response.
/// Throws InputError if sizes differ or fewer than (factors + 2) usable runs.
RegressionResult StandardizedRegression(const std::vector<std::vector<double>>& x,
                                        const std::vector<double>& y);

/// Partial rank correlation coefficients (ranks with ties averaged): the
/// correlation of the residuals of rank(x_j) and rank(y), each regressed on
/// the ranks of the other factors. One per factor in [-1, 1]; NaN for a
/// constant column; 0 when rank(x_j) or rank(y) is fully explained by the
/// other factors (nothing left to correlate). Same preconditions as
/// StandardizedRegression.
std::vector<double> PartialRankCorrelation(const std::vector<std::vector<double>>& x,
                                           const std::vector<double>& y);

struct SobolIndexOptions {
  std::size_t bootstrap = 200;  ///< bootstrap resamples (0 = no intervals)
  double confidence = 0.95;     ///< level of the percentile intervals, in (0,1)
  std::uint64_t seed = 1;       ///< bootstrap seed
  void Validate() const;
};

/// First-order and total Sobol' indices with bootstrap percentile intervals.
struct SobolIndices {
  std::vector<double> s1, st;           ///< per factor
  std::vector<double> s1_low, s1_high;  ///< confidence interval of s1
  std::vector<double> st_low, st_high;  ///< confidence interval of st
  double variance = 0.0;                ///< total variance of y (units of y^2)
  std::size_t base_runs_used = 0;       ///< N after dropping incomplete rows
};

/// Sobol' indices from the responses of a Saltelli design (samplers.h:
/// blocks A, B, AB_0..AB_{d-1} of N rows each, y.size() == N (d + 2)).
/// V = variance of [f(A), f(B)];
/// S_i = mean(f(B) (f(AB_i) - f(A))) / V      (Saltelli et al. 2010);
/// ST_i = mean((f(A) - f(AB_i))^2) / (2 V)     (Jansen 1999).
/// Base rows k with a non-finite response in any block are dropped.
/// Throws InputError on a size mismatch or fewer than 2 complete rows.
SobolIndices SobolIndicesFromSaltelli(std::size_t dims, const std::vector<double>& y,
                                      const SobolIndexOptions& options = {});

/// Morris elementary-effects statistics, in units of y per unit-cube range.
struct MorrisResult {
  std::vector<double> mu;            ///< mean elementary effect
  std::vector<double> mu_star;       ///< mean absolute elementary effect (Campolongo 2007)
  std::vector<double> sigma;         ///< sample standard deviation of the effects
  std::vector<std::size_t> effects;  ///< number of effects used per factor
};

/// Morris statistics from a Morris design (rows in unit-cube coordinates,
/// trajectories of dims+1 rows as produced by Morris()) and its responses.
/// EE = (y_{k+1} - y_k) / (u_{k+1,j} - u_{k,j}) for the factor j that moves.
/// Effects touching a non-finite response are skipped. Throws InputError if
/// sizes differ or a step does not move exactly one factor.
MorrisResult MorrisIndices(const std::vector<std::vector<double>>& design,
                           const std::vector<double>& y, std::size_t dims);

}  // namespace sprung::doe
