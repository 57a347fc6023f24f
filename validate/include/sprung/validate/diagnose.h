// Which effect is missing? Scores candidate effects fitted to a measurement
// and states a verdict. This module only does the statistics: the caller
// (sprung diagnose) fits each candidate with FitLeastSquares on training
// samples and evaluates the fitted model on held-out samples.
//
// Information criteria use the effective sample size n_eff from the noise
// autocorrelation, not the raw sample count: with weighted residuals
// r_i = (model - measured) / sigma and chi2 = sum r^2 over n samples of which
// n_eff are independent,
//   -2 ln L ~ chi2_eff = chi2 n_eff / n   (up to a constant),
//   AIC = chi2_eff + 2 k,   BIC = chi2_eff + k ln n_eff,
// k the number of fitted parameters. Differences are taken against the base
// model (the case as given, with the same calibration keys fitted).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace sprung::validate {

/// Fit summary of one model (the base, or the base plus one candidate).
struct ModelFitSummary {
  std::string name;       ///< candidate name ("" = the base model)
  bool placebo = false;   ///< non-physical control candidate
  bool ok = true;         ///< the fit ran (false: scored as not accepted)
  int parameters = 0;     ///< k, fitted parameters (calibration keys included)
  double chi2_train = 0;  ///< sum r^2 on the training samples
  std::size_t n_train = 0;
  double chi2_holdout = 0;  ///< sum r^2 on the held-out samples, at the training optimum
  std::size_t n_holdout = 0;
  bool plausible = true;          ///< fitted values within the candidate's plausible range
  std::string plausibility_note;  ///< which value is implausible, and why
};

struct DiagnoseOptions {
  double n_eff_ratio = 1.0;  ///< n_eff / n of the residual samples, (0, 1]
  /// A candidate is accepted if Delta BIC <= -bic_threshold (10: "very
  /// strong" on the Kass & Raftery scale) ...
  double bic_threshold = 10.0;
  /// ... AND the held-out chi2_eff falls by at least this much (same scale) ...
  double holdout_threshold = 10.0;
  /// ... AND its fitted values are plausible.
  bool require_plausible = true;
  /// A placebo whose BIC is within this margin of the winner's (or better)
  /// makes the evidence too weak.
  double placebo_margin = 10.0;
  /// The residual is consistent with noise if the held-out chi2 / n is below
  /// 1 + noise_sigmas sqrt(2 / n_eff_holdout + 2 / noise_estimate_samples) + noise_slack.
  double noise_sigmas = 3.0;
  double noise_slack = 0.05;  ///< model/sampling error allowance (fraction of the noise variance)
  /// Effective samples behind the noise sigmas (pre-start record; 0 = exact
  /// sigmas): their relative variance 2 / m widens the noise limit.
  double noise_estimate_samples = 0;
  void Validate() const;  ///< throws InputError
};

struct CandidateScore {
  std::string name;
  bool placebo = false;
  bool ok = true;
  int parameters = 0;
  double chi2_train_per_n = 0;    ///< chi2_train / n_train (1 = noise level)
  double chi2_holdout_per_n = 0;  ///< chi2_holdout / n_holdout
  double delta_aic = 0;           ///< AIC(candidate) - AIC(base)
  double delta_bic = 0;           ///< BIC(candidate) - BIC(base)
  double holdout_drop_eff = 0;    ///< chi2_eff_holdout(base) - chi2_eff_holdout(candidate)
  double holdout_drop_rel = 0;    ///< fraction of the base's held-out chi2 removed
  bool plausible = true;
  bool accepted = false;
  std::string reason;  ///< why (not) accepted, one phrase
  int rank = 0;        ///< 1 = best (lowest Delta BIC)
};

enum class VerdictKind {
  kOneFound,      ///< one candidate accepted
  kSeveralFound,  ///< several accepted and jointly needed (caller's second stage)
  kNoneNoise,     ///< nothing accepted; the residual is consistent with noise
  kUnexplained,   ///< nothing (or not enough) explains the residual
  kTooWeak,       ///< a placebo competes with the winner
};
std::string VerdictName(VerdictKind kind);  ///< "one effect found", ...

struct DiagnoseVerdict {
  VerdictKind kind = VerdictKind::kNoneNoise;
  std::vector<std::string> found;  ///< accepted physical candidates, best first
  bool residual_at_noise = false;  ///< held-out chi2 / n after the winner(s) at the noise level
  double noise_limit_per_n = 1;    ///< the held-out chi2 / n limit used
  std::string sentence;  ///< the verdict in words (caller appends where the residual sits)
};

/// Ranks the candidates (lowest Delta BIC first; failed fits last) and
/// decides acceptance. @param base the base fit on the same samples.
std::vector<CandidateScore> ScoreCandidates(const ModelFitSummary& base,
                                            const std::vector<ModelFitSummary>& candidates,
                                            const DiagnoseOptions& options = {});

/// The held-out chi2 / n below which a residual counts as noise (see DiagnoseOptions).
double NoiseLevelLimit(std::size_t n_holdout, const DiagnoseOptions& options);

/// Verdict from ranked scores. `base` is the base fit; `combined` (may be
/// null) the fit of the base plus all accepted candidates when more than one
/// was accepted (the caller's second stage): "several" needs it to beat the
/// winner alone by the BIC threshold; `winner_fit` the winner's fit summary.
DiagnoseVerdict DecideVerdict(const ModelFitSummary& base,
                              const std::vector<CandidateScore>& ranked,
                              const ModelFitSummary* winner_fit, const ModelFitSummary* combined,
                              const DiagnoseOptions& options = {});

/// Information criteria of one fit: chi2_eff = chi2 ratio, AIC, BIC (see file comment).
struct InformationCriteria {
  double chi2_eff = 0, aic = 0, bic = 0, n_eff = 0;
};
InformationCriteria ComputeInformationCriteria(double chi2, std::size_t n, int parameters,
                                               double n_eff_ratio);

}  // namespace sprung::validate
