// Bounded nonlinear least squares for calibrating model parameters against a
// measurement, with the statistics a calibration report needs: standard
// errors and confidence intervals from the Jacobian at the optimum, the
// parameter correlation matrix, and the error before and after.
//
// The residual function is a black box (a simulation): this module knows no
// physics. Residuals are dimensionless, already divided by each sample's
// noise sigma, so chi2 = sum r_i^2 ~ n if the model is right. Because bench
// noise is autocorrelated, only n_eff of the n samples are independent; the
// covariance is inflated by n / n_eff (see FitLeastSquares).
#pragma once

#include "sprung/normal_distribution.h"

#include <Eigen/Core>
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

namespace sprung::validate {

/// One fitted parameter, SI unit.
struct FitParameter {
  std::string name;    ///< e.g. "spring_law.axial.k" or "c"
  std::string unit;    ///< SI unit for display ("N/m"); informative
  double initial = 0;  ///< start value, SI, within [lower, upper]
  double lower = 0;    ///< bound, SI
  double upper = 1;    ///< bound, SI (> lower)
  /// Fitted on log(value) (needs lower > 0): the normalised variable is
  /// log(x / lower) / log(upper / lower), so the difference step and the
  /// damping act on ratios (a value spanning decades).
  bool log_scale = false;
};

/// Evaluates the weighted residual vectors at several parameter points
/// (the caller may evaluate them in parallel). For each point x[j] (SI, one
/// value per FitParameter) fill (*r)[j] with the residuals (same length for
/// every call) and set (*ok)[j] = 0 if the model could not be evaluated
/// (e.g. the simulation failed): such a point is treated as infinitely bad.
/// Must not throw for numerical failure.
using BatchResiduals =
    std::function<void(const std::vector<std::vector<double>>& x,
                       std::vector<std::vector<double>>* r, std::vector<char>* ok)>;

struct LeastSquaresOptions {
  int max_evaluations = 60;  ///< residual evaluations in total (>= 2 + parameters)
  int max_iterations = 15;   ///< Levenberg-Marquardt iterations (>= 1)
  /// Forward-difference step for the Jacobian, fraction of (upper - lower), (0, 0.5).
  double fd_step = 1e-2;
  /// Stop when every step component is below this fraction of its range.
  double x_tolerance = 1e-4;
  /// Stop when an accepted step lowers chi2 by less than this fraction.
  double chi2_rtol = 1e-5;
  double lambda_initial = 1e-3;  ///< initial LM damping (relative to diag(J^T J))
  /// n_eff / n of the residual samples (from the noise autocorrelation),
  /// (0, 1]: the covariance is inflated by n / n_eff and the dof use n_eff.
  double n_eff_ratio = 1.0;
  double confidence = 0.95;  ///< two-sided level of the intervals, (0, 1)
  /// Other start points (SI, one value per parameter, clamped to the
  /// bounds): evaluated in one batch with the start point, and the fit
  /// starts from the lowest chi2 of them (a grid for an objective that is
  /// flat or multi-modal at the start). x_initial and chi2_initial stay
  /// those of the parameters' `initial`.
  std::vector<std::vector<double>> other_starts;
  void Validate() const;     ///< throws InputError
};

/// Result (tier 3: check `ok`; a failed fit still returns its best point).
struct LeastSquaresResult {
  bool ok = false;
  std::string status;  ///< "converged", "max_evaluations", "max_iterations", "failed"
  std::string message;
  std::vector<double> x;          ///< best point, SI
  std::vector<double> x_initial;  ///< start point, SI
  double chi2_initial = 0;        ///< sum r^2 at the start point
  double chi2 = 0;                ///< sum r^2 at x
  std::size_t n = 0;              ///< residual samples
  double n_eff = 0;               ///< n * n_eff_ratio
  int evaluations = 0;            ///< residual vectors evaluated
  int iterations = 0;
  /// Residual variance per sample, corrected for the fitted parameters:
  /// s2 = chi2 / (n - p n / n_eff) (1 if the weights are right and the model fits).
  double residual_variance = 0;
  /// Covariance of x (SI^2): s2 (n / n_eff) (J^T J)^-1, J the weighted
  /// Jacobian at x (forward differences). The rank is judged on J^T J scaled
  /// to a unit diagonal (independent of the parameters' units): a parameter
  /// in a direction the data do not determine (condition number above 1e10
  /// there, or a zero column) gets an infinite variance, zero covariances and
  /// zero correlations; the others get the pseudo-inverse's.
  Eigen::MatrixXd covariance;
  std::vector<double> standard_error;   ///< sqrt(diag(covariance)), SI; +inf: not determined
  std::vector<double> ci_low, ci_high;  ///< x -+ t_{(1+confidence)/2, n_eff - p} se, SI
  Eigen::MatrixXd correlation;          ///< covariance normalised by the standard errors
  std::vector<char> at_bound;     ///< 1 if x sits on a bound (intervals then one-sided in truth)
  std::vector<double> residuals;  ///< r at x
};

/// Minimises chi2(x) = sum r_i(x)^2 over lower <= x <= upper by projected
/// Levenberg-Marquardt (Marquardt's diagonal scaling, parameters normalised
/// to their ranges, forward-difference Jacobian evaluated as one batch of p
/// points, variables on a bound whose gradient points outward frozen for the
/// step). Deterministic. Throws InputError for invalid parameters/options;
/// numerical trouble is a result with ok = false.
LeastSquaresResult FitLeastSquares(const std::vector<FitParameter>& parameters,
                                   const BatchResiduals& residuals,
                                   const LeastSquaresOptions& options = {});

/// Statistics of a given Jacobian: fills covariance, standard errors,
/// intervals and correlation of `result` (x, chi2, n, n_eff must be set).
/// @param jacobian n x p weighted Jacobian dr/dx (1/SI).
void FillFitStatistics(const Eigen::MatrixXd& jacobian, const LeastSquaresOptions& options,
                       LeastSquaresResult* result);

/// Two-sided Student-t quantile t_{q, dof} (q in (0.5, 1), dof > 0), by the
/// Cornish-Fisher expansion about the normal quantile (error < 1e-3 for dof >= 3).
double StudentTQuantile(double q, double dof);

/// Standard normal quantile (sprung/normal_distribution.h).
using ::sprung::NormalQuantile;

}  // namespace sprung::validate
