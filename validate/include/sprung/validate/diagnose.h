// Which effect is missing? Scores candidate effects fitted to a measurement,
// selects them by greedy forward selection with conditional acceptance, and
// states a verdict. This module only does the statistics: the caller
// (sprung diagnose) fits each candidate with FitLeastSquares on training
// samples and evaluates the fitted model on held-out samples.
//
// Information criteria use the effective sample size n_eff from the noise
// autocorrelation, not the raw sample count: with weighted residuals
// r_i = (model - measured) / sigma and chi2 = sum r^2 over n samples of which
// n_eff are independent,
//   -2 ln L ~ chi2_eff = chi2 n_eff / n   (up to a constant),
//   AIC = chi2_eff + 2 k,   BIC = chi2_eff + k ln n_eff,
// k the number of fitted parameters. Differences are taken against the
// current model of the selection step (the base at step 1, the base plus the
// accepted effects later), with the same calibration keys fitted.
//
// p-value of a step: the likelihood-ratio statistic of the nested fits,
// Delta chi2_eff (training) ~ chi2 with Delta k degrees of freedom under the
// null hypothesis that the added effect is absent (Wilks); Bonferroni-adjusted
// for the number of physical candidates tried at that step.
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

namespace sprung::validate {

/// Fit summary of one model (the base, or the base plus candidates).
struct ModelFitSummary {
  std::string name;       ///< candidate name ("" = the base model)
  bool placebo = false;   ///< non-physical control candidate
  bool ok = true;         ///< the fit ran (false: scored as not accepted)
  int parameters = 0;     ///< k, fitted parameters (calibration keys and accepted effects included)
  double chi2_train = 0;  ///< sum r^2 on the training samples
  std::size_t n_train = 0;
  double chi2_holdout = 0;  ///< sum r^2 on the held-out samples, at the training optimum
  std::size_t n_holdout = 0;
  bool plausible = true;          ///< fitted values within the candidate's physical range
  std::string plausibility_note;  ///< which value is outside its range, and why (a warning)
  /// The model's own refinement of the trigger offset ended at its limit
  /// (FitSetupOptions::refine_offset_max_s): the alignment is off by more
  /// than the refinement can take, so the residual left holds a timing error
  /// (ForwardSelect then attributes nothing more to a later step).
  bool time_shift_at_limit = false;
};

struct DiagnoseOptions {
  double n_eff_ratio = 1.0;  ///< n_eff / n of the residual samples, (0, 1]
  /// A candidate is accepted if Delta BIC <= -bic_threshold (10: "very
  /// strong" on the Kass & Raftery scale) ...
  double bic_threshold = 10.0;
  /// ... AND the held-out chi2_eff falls by at least this much (same scale) ...
  double holdout_threshold = 10.0;
  /// ... AND its Bonferroni-adjusted likelihood-ratio p-value is at most this ...
  double p_threshold = 1e-3;
  /// ... AND (only if true) its fitted values are within their physical
  /// ranges. Default false: an out-of-range value is a warning in the
  /// verdict, never a silent rejection of the best explanation.
  bool require_plausible = false;
  /// A placebo whose BIC is within this margin of the winner's (or better)
  /// at the same step makes the evidence too weak.
  double placebo_margin = 10.0;
  /// The residual is consistent with noise if the held-out chi2 / n is below
  /// 1 + noise_sigmas sqrt(2 / n_eff_holdout + 2 / noise_estimate_samples) + noise_slack.
  double noise_sigmas = 3.0;
  double noise_slack = 0.05;  ///< model/sampling error allowance (fraction of the noise variance)
  /// Effective samples behind the noise sigmas (0 = exact sigmas): their
  /// relative variance 2 / m widens the noise limit.
  double noise_estimate_samples = 0;
  /// Effect size of the first step: the step-1 winner must remove at least
  /// this fraction of the case's held-out excess over the noise,
  /// (chi2_holdout - n_holdout) n_eff / n. A best candidate that removes
  /// less explains only a part of what is missing (or the noise weights are
  /// wrong, e.g. a speed channel whose chain is not modelled): naming it
  /// would be a confident verdict on weak grounds, so the verdict is
  /// "evidence too weak" (the candidate and its share are stated).
  double first_excess_fraction = 0.5;
  /// Effect size of the steps after the first. At n ~ 30 000 samples the
  /// residual left by an accepted effect whose form differs a little from
  /// the bench's (or by the measurement chain) is still many sigma, and some
  /// other candidate always absorbs a part of it with a tiny likelihood-ratio
  /// p-value: the test is right that the residual is not noise, not that the
  /// candidate is its cause. So a candidate at step k >= 2 is accepted only
  /// if, besides the tests above, its held-out chi2_eff fall is at least
  /// later_step_fraction of the first step's fall ...
  double later_step_fraction = 0.1;
  /// ... and at least later_excess_fraction of the held-out excess over the
  /// noise left before the step, (chi2_holdout - n_holdout) n_eff / n: a
  /// second effect explains most of what is left, a candidate soaking up a
  /// form mismatch only a part. Failing either stops the selection with a
  /// note ("effect X, but its form differs": the residual is reported, not
  /// attributed to a second effect).
  double later_excess_fraction = 0.5;
  /// A later step is tried only while the residual is above the noise: if the
  /// held-out chi2 / n of the accepted effects is at or below NoiseLevelLimit
  /// (the same limit as "none found", 3 sigma of the held-out chi2 under the
  /// noise), the accepted model already fits to the noise and the selection
  /// stops (a goodness-of-fit test before each later step). Without it, a
  /// candidate soaking up a few sigma of the residual's small structure was
  /// named as a second effect (session-5 scorecard: two-step lists).
  bool later_step_needs_excess = true;
  /// A later step needs the accepted model's trigger offset inside its
  /// refinement range (ModelFitSummary::time_shift_at_limit false): if the
  /// refinement ended at its limit, the residual left holds a timing error
  /// that a second candidate would soak up (session-9 blind bearing_friction
  /// s1026: alignment 3.3 ms off, refinement at -2 ms, motor_pulsation
  /// accepted at step 2 on the timing residual), so selection stops there.
  bool later_step_needs_free_offset = true;
  /// Ambiguity at step 1: if a physical candidate of another group also
  /// passes and removes at least this fraction of the winner's held-out
  /// chi2_eff fall, the data do not tell the two apart: the verdict is
  /// "evidence too weak: ambiguous: X or Y" (both named, with their shares),
  /// not a confident name (0 = off; > 1 never ambiguous).
  double ambiguity_fraction = 0.9;
  /// ... and whose Delta BIC is at least this fraction of the winner's (both
  /// negative): at a few sigma the held-out fall of a candidate that only
  /// just passes can match the winner's by chance (scorecard, ratio 0.11 and
  /// 0.21: Delta BIC 0.59 and 0.42 of the winner's, held-out 1.30 and 0.96;
  /// every rival of a wrong or false-alarm verdict measured came within 0.91).
  double ambiguity_bic_fraction = 0.75;
  /// ... and (if true) a candidate is no rival when the winner takes the
  /// held-out chi2 / n to the noise level (NoiseLevelLimit) and it does not:
  /// the goodness of fit tells them apart even when both remove nearly the
  /// same share of a large residual (session-7 blind files, ratio 5.6-26:
  /// the right winner at 0.93-1.36 against a rival at 1.88-3.72, limit
  /// 1.24-1.54, "ambiguous" at a 90-97 % share).
  bool ambiguity_fit_separates = true;
  /// ... and (if > 0) a candidate is no rival when the winner comes near the
  /// noise level (held-out chi2 / n at most ambiguity_near_noise times
  /// NoiseLevelLimit) and the rival's held-out excess over chi2 / n = 1 is
  /// at least this many times the winner's (the winner's counted as at
  /// least ambiguity_excess_floor_sigmas sigma of the held-out chi2 / n,
  /// sqrt(2 / n_eff)): the rule above for a winner just over the limit, or
  /// a rival just under it. Session-7 blind bearing_friction s1010 (ratio
  /// 12): winner 1.50 against a rival at 6.92, limit 1.25, 93 % share;
  /// session-8 rerun of bearing_friction s1009 (4.6, tachometer): 0.90
  /// against 1.29, limit 1.42, 98.9 %. On every stored scorecard run of
  /// sessions 5-8 (322 files of sessions 5-7, 27 of them null, and the
  /// session-8 reruns) it changes only these two verdicts (bench/README.md, session 8).
  double ambiguity_excess_ratio = 5.0;
  double ambiguity_near_noise = 1.5;           ///< see ambiguity_excess_ratio, >= 1
  double ambiguity_excess_floor_sigmas = 3.0;  ///< see ambiguity_excess_ratio, >= 0
  /// Both rules below measure how far apart the winner's and a rival's
  /// held-out falls are in sigmas of their difference: D = winner's fall -
  /// rival's fall (held-out chi2_eff, divided by the winner's held-out
  /// chi2 / n when that is above 1, i.e. at the noise level the winner
  /// implies); if the winner is the truth, D = sum d^2 + 2 sum e d (d the
  /// two models' difference over sigma, e the noise) has mean S = sum d^2 and
  /// sd 2 sqrt(S), so z = D / (2 sqrt(D)) = sqrt(D) / 2.
  /// (if > 0) A candidate is no rival when the winner takes the held-out
  /// chi2 / n to the noise level (NoiseLevelLimit) and z >= this: both at
  /// the noise level, but the rival's held-out error is significantly worse
  /// (session-8 merged blind motor_torque_lag s1020, ratio 3.3, tachometer:
  /// winner 0.770, bearing_friction 0.908, limit 1.34, 99.1 % share, z 17.9).
  /// Replayed on every stored scorecard run of sessions 5-8 (bench/README.md,
  /// session 9) it turns 19 "ambiguous" verdicts right (z 5.9-17.9) and
  /// none wrong; at 5 it would also name tube_stiffness on session-7
  /// spring_lateral(one spring) s1005 (ratio 0.8, z 5.2, neither candidate
  /// the bench's form), hence 5.5.
  double ambiguity_separation_sigmas = 5.5;
  /// (if > 0) A passing candidate of another group whose fall is within
  /// this many sigmas (z) of the winner's makes the verdict ambiguous
  /// whatever its share: the data do not tell them apart (session-8 merged
  /// blind tube(rotational) s1017, ratio 0.15: spring_lateral_stiffness
  /// named with tube_stiffness at 81 % of its fall, D = 7.3, z 1.35: the one
  /// confident-wrong verdict of that run). On every stored run of sessions
  /// 5-8 it changes only that verdict (at 3 it would also turn three right
  /// verdicts at z 2.2-2.96 too weak). It applies to every passing
  /// candidate of another group, whatever its Delta BIC share and the rules
  /// above (after the session-9 blind run: motor_torque_lag s1022, ratio
  /// 0.54, friction_ripple named with bearing_friction 1.2 sigma behind at
  /// a BIC share of 0.69; replayed on every stored run of sessions 5-9 this
  /// also turns three right verdicts at ratio 0.11-0.21 too weak, none wrong).
  double ambiguity_min_sigmas = 2.0;
  int max_steps = 4;  ///< forward-selection steps (effects accepted) at most, >= 1
  void Validate() const;  ///< throws InputError
};

struct CandidateScore {
  std::string name;
  bool placebo = false;
  bool ok = true;
  int parameters = 0;
  double chi2_train_per_n = 0;    ///< chi2_train / n_train (1 = noise level)
  double chi2_holdout_per_n = 0;  ///< chi2_holdout / n_holdout
  double delta_aic = 0;           ///< AIC(candidate) - AIC(current model)
  double delta_bic = 0;           ///< BIC(candidate) - BIC(current model)
  double holdout_drop_eff = 0;    ///< chi2_eff_holdout(current) - chi2_eff_holdout(candidate)
  double holdout_drop_rel = 0;    ///< fraction of the current held-out chi2 removed
  /// Likelihood-ratio p-value P(chi2_{dk} >= Delta chi2_eff,train) and its
  /// Bonferroni adjustment (times the physical candidates tried, at most 1).
  double p_value = 1, p_value_adjusted = 1;
  bool plausible = true;
  std::string warning;  ///< e.g. a fitted value outside its physical range ("" if none)
  bool accepted = false;
  std::string reason;  ///< why (not) accepted, one phrase
  int rank = 0;        ///< 1 = best (lowest Delta BIC)
};

/// Ranks the candidates (lowest Delta BIC first; failed fits last) against
/// the current model `base` and decides acceptance (see DiagnoseOptions).
/// `tested` = physical candidates tried at this step for the Bonferroni
/// adjustment (0: the physical candidates among `candidates`).
std::vector<CandidateScore> ScoreCandidates(const ModelFitSummary& base,
                                            const std::vector<ModelFitSummary>& candidates,
                                            const DiagnoseOptions& options = {},
                                            std::size_t tested = 0);

/// P(X >= x) for X ~ chi2 with k degrees of freedom (k > 0, x >= 0).
double ChiSquareSurvival(double x, double k);

/// The held-out chi2 / n below which a residual counts as noise (see DiagnoseOptions).
double NoiseLevelLimit(std::size_t n_holdout, const DiagnoseOptions& options);

enum class VerdictKind {
  kOneFound,      ///< one candidate accepted
  kSeveralFound,  ///< several, each accepted conditionally on the ones before it
  kNoneNoise,     ///< nothing accepted; the residual is consistent with noise
  kUnexplained,   ///< nothing explains the residual
  kTooWeak,  ///< a placebo competes with the winner, the winner explains too little, or two
             ///< candidates of different effects explain nearly the same (step 1: "ambiguous")
};
std::string VerdictName(VerdictKind kind);  ///< "one effect found", ...

struct DiagnoseVerdict {
  VerdictKind kind = VerdictKind::kNoneNoise;
  std::vector<std::string> found;  ///< accepted physical candidates, in the order accepted
  bool residual_at_noise = false;  ///< held-out chi2 / n after the accepted ones at the noise level
  double noise_limit_per_n = 1;    ///< the held-out chi2 / n limit used
  std::vector<std::string> warnings;  ///< out-of-range fitted values of accepted effects
  /// Set when a later step's best candidate passed the likelihood-ratio test
  /// but not the effect-size condition (DiagnoseOptions::later_step_fraction):
  /// why it is not named ("" otherwise). The residual is then the form of
  /// the accepted effect(s) or the chain, not a second effect.
  std::string form_note;
  /// The runner-up of another effect when the verdict is "ambiguous: X or Y"
  /// (DiagnoseOptions::ambiguity_fraction; "" otherwise).
  std::string ambiguous_with;
  std::string sentence;  ///< the verdict in words (caller appends where the residual sits)
};

/// One candidate of the selection: its name, whether it is a placebo, and its
/// group (alternative forms of one effect share a group: once one form is
/// accepted the others are not tried again; "" = its own group).
struct SelectionCandidate {
  std::string name;
  bool placebo = false;
  std::string group;
};

/// Fits the base plus `accepted` (in that order, their values refitted) plus
/// each candidate of `trial` in turn; returns one summary per trial name,
/// named as the trial candidate, on the same samples as the base.
using StepFitter = std::function<std::vector<ModelFitSummary>(
    const std::vector<std::string>& accepted, const std::vector<std::string>& trial)>;

/// One row of the forward selection.
struct SelectionStep {
  int step = 0;                        ///< 1-based
  std::vector<std::string> tried;      ///< candidates fitted on top of the accepted ones
  std::vector<CandidateScore> ranked;  ///< their scores against the model before the step
  ModelFitSummary before;              ///< the model before the step
  std::string added;                   ///< the candidate accepted ("" = none: selection stops)
  ModelFitSummary after;               ///< the model after (= before if nothing was added)
  std::string note;                    ///< why the selection stops here, or "" if it goes on
};

struct SelectionResult {
  std::vector<SelectionStep> steps;
  std::vector<std::string> accepted;  ///< in the order accepted
  ModelFitSummary final_model;        ///< the base plus every accepted effect
  DiagnoseVerdict verdict;
};

/// Greedy forward selection with conditional acceptance: at each step every
/// remaining candidate (and every placebo) is refitted on top of the accepted
/// ones and scored against the current model; the best is accepted only if it
/// passes (ScoreCandidates), no placebo comes within placebo_margin of its
/// BIC and it is large enough (first_excess_fraction at step 1: else the
/// verdict is too weak; later_step_fraction and later_excess_fraction after:
/// else the selection stops with verdict.form_note); the selection stops
/// when nothing passes or after max_steps. At steps
/// after the first, only the physical candidates that lowered the BIC at step
/// 1 (Delta BIC < 0) are tried again (they are the only ones that can pass
/// conditionally unless effects mask each other; a candidate that did not fit
/// at all is not retried). `base` is the base model's fit.
SelectionResult ForwardSelect(const ModelFitSummary& base,
                              const std::vector<SelectionCandidate>& library,
                              const StepFitter& fit, const DiagnoseOptions& options = {});

/// Information criteria of one fit: chi2_eff = chi2 ratio, AIC, BIC (see file comment).
struct InformationCriteria {
  double chi2_eff = 0, aic = 0, bic = 0, n_eff = 0;
};
InformationCriteria ComputeInformationCriteria(double chi2, std::size_t n, int parameters,
                                               double n_eff_ratio);

}  // namespace sprung::validate
