// Candidate scoring and verdicts (diagnose.h) and the candidate library
// (candidates.h): every candidate writes a case the engine accepts, "off"
// values reproduce the base model, plausibility checks.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <set>
#include <unistd.h>

#include "sprung/case_file.h"
#include "sprung/case_loader.h"
#include "sprung/errors.h"
#include "sprung/validate/candidates.h"
#include "sprung/validate/diagnose.h"
#include "sprung/validate/fit.h"
#include "sprung/validate/signals.h"
#include "sprung/validate/synth_case.h"
#include "sprung/random.h"
#include "sprung/simulation.h"

#ifndef SPRUNG_SOURCE_DIR
#define SPRUNG_SOURCE_DIR "."
#endif

namespace sprung::validate {
namespace {

ModelFitSummary Fit(std::string name, int k, double chi2_train, double chi2_holdout,
                    bool placebo = false) {
  ModelFitSummary s;
  s.name = std::move(name);
  s.parameters = k;
  s.chi2_train = chi2_train;
  s.chi2_holdout = chi2_holdout;
  s.n_train = 10000;
  s.n_holdout = 10000;
  s.placebo = placebo;
  return s;
}

TEST(DiagnoseScoring, InformationCriteriaUseTheEffectiveSampleSize) {
  const auto ic = ComputeInformationCriteria(20000.0, 10000, 2, 0.1);
  EXPECT_DOUBLE_EQ(ic.n_eff, 1000.0);
  EXPECT_DOUBLE_EQ(ic.chi2_eff, 2000.0);
  EXPECT_DOUBLE_EQ(ic.aic, 2004.0);
  EXPECT_NEAR(ic.bic, 2000.0 + 2 * std::log(1000.0), 1e-12);
}

TEST(DiagnoseScoring, RanksAndAcceptsAClearWinner) {
  DiagnoseOptions o;
  o.n_eff_ratio = 0.2;
  const auto base = Fit("", 0, 30000, 30000);  // chi2/n = 3
  const std::vector<ModelFitSummary> cands = {
      Fit("weak", 1, 29900,
          29950),  // Delta chi2_eff = -20, BIC penalty 7.6: Delta BIC -12.4, held-out drop 10
      Fit("winner", 2, 10100, 10150),         // at the noise level
      Fit("placebo", 1, 29000, 29800, true),  // improves but is a placebo
  };
  const auto ranked = ScoreCandidates(base, cands, o);
  ASSERT_EQ(ranked.size(), 3u);
  EXPECT_EQ(ranked[0].name, "winner");
  EXPECT_EQ(ranked[0].rank, 1);
  EXPECT_TRUE(ranked[0].accepted);
  EXPECT_NEAR(ranked[0].delta_bic, (10100 - 30000) * 0.2 + 2 * std::log(2000.0), 1e-9);
  EXPECT_NEAR(ranked[0].holdout_drop_rel, 1 - 10150.0 / 30000, 1e-12);
  EXPECT_EQ(ranked[1].name, "placebo");
  EXPECT_FALSE(ranked[1].accepted);  // placebos are never accepted
  EXPECT_EQ(ranked[2].name, "weak");
  EXPECT_TRUE(ranked[2].accepted);
  EXPECT_NEAR(NoiseLevelLimit(10000, o), 1 + 3 * std::sqrt(2.0 / 2000) + 0.05, 1e-12);
}

TEST(DiagnoseScoring, HeldOutFailuresAreNotAcceptedAndImplausibleValuesWarn) {
  DiagnoseOptions o;
  o.n_eff_ratio = 0.5;
  const auto base = Fit("", 0, 20000, 20000);
  auto implausible = Fit("implausible", 1, 10000, 10000);
  implausible.plausible = false;
  implausible.plausibility_note = "c = 900 N s/m outside [0, 60]";
  const auto overfit = Fit("overfit", 3, 19000, 20100);  // training improves, held-out does not
  const auto ranked = ScoreCandidates(base, {implausible, overfit}, o);
  // The best explanation is accepted; its out-of-range value is a warning.
  EXPECT_TRUE(ranked[0].accepted);
  EXPECT_NE(ranked[0].warning.find("c = 900 N s/m"), std::string::npos) << ranked[0].warning;
  EXPECT_FALSE(ranked[1].accepted);
  EXPECT_NE(ranked[1].reason.find("held-out"), std::string::npos) << ranked[1].reason;
  // The old behaviour on request.
  o.require_plausible = true;
  const auto strict = ScoreCandidates(base, {implausible}, o);
  EXPECT_FALSE(strict[0].accepted);
  EXPECT_NE(strict[0].reason.find("implausible"), std::string::npos) << strict[0].reason;
}

TEST(DiagnoseScoring, LikelihoodRatioPValues) {
  // chi2 survival: P(chi2_1 >= 3.841) = 0.05, P(chi2_2 >= 5.991) = 0.05, P(chi2_2 >= x) = e^{-x/2}.
  EXPECT_NEAR(ChiSquareSurvival(3.841458820694124, 1), 0.05, 1e-9);
  EXPECT_NEAR(ChiSquareSurvival(5.991464547107979, 2), 0.05, 1e-9);
  EXPECT_NEAR(ChiSquareSurvival(30.0, 2), std::exp(-15.0), 1e-15);
  EXPECT_DOUBLE_EQ(ChiSquareSurvival(-1.0, 3), 1.0);
  DiagnoseOptions o;
  o.n_eff_ratio = 0.5;
  const auto base = Fit("", 1, 10100, 10100);
  // Delta chi2_eff = 0.5 * 60 = 30 for one more parameter (k 1 -> 2).
  const auto ranked = ScoreCandidates(base, {Fit("a", 2, 10040, 10040)}, o, 4);
  EXPECT_NEAR(ranked[0].p_value, ChiSquareSurvival(30.0, 1), 1e-15);
  EXPECT_NEAR(ranked[0].p_value_adjusted, 4 * ChiSquareSurvival(30.0, 1), 1e-15);
}

// A linear stand-in for the simulation: each candidate is a column of a design
// matrix, the "fit" is least squares on the even samples, the held-out error is
// taken on the odd ones. So the forward selection sees exactly the statistics a
// real fit gives, with known truth.
struct LinearProblem {
  std::vector<std::string> names;
  std::vector<Eigen::VectorXd> columns;
  Eigen::VectorXd y;
  std::set<std::string> implausible;

  std::vector<ModelFitSummary> Fit(const std::vector<std::string>& accepted,
                                   const std::vector<std::string>& trial) const {
    std::vector<ModelFitSummary> out;
    for (const auto& t : trial) {
      std::vector<std::string> cols = accepted;
      cols.push_back(t);
      out.push_back(FitColumns(cols, t));
    }
    return out;
  }
  ModelFitSummary FitColumns(const std::vector<std::string>& cols, const std::string& name) const {
    const Eigen::Index n = y.size() / 2;
    Eigen::MatrixXd a_tr(n, static_cast<Eigen::Index>(cols.size()));
    Eigen::MatrixXd a_ho(n, static_cast<Eigen::Index>(cols.size()));
    for (std::size_t j = 0; j < cols.size(); ++j) {
      const auto it = std::find(names.begin(), names.end(), cols[j]);
      const Eigen::VectorXd& c = columns[static_cast<std::size_t>(it - names.begin())];
      for (Eigen::Index i = 0; i < n; ++i) {
        a_tr(i, static_cast<Eigen::Index>(j)) = c(2 * i);
        a_ho(i, static_cast<Eigen::Index>(j)) = c(2 * i + 1);
      }
    }
    Eigen::VectorXd y_tr(n), y_ho(n);
    for (Eigen::Index i = 0; i < n; ++i) y_tr(i) = y(2 * i), y_ho(i) = y(2 * i + 1);
    ModelFitSummary s;
    s.name = name;
    s.parameters = static_cast<int>(cols.size());
    s.n_train = s.n_holdout = static_cast<std::size_t>(n);
    const Eigen::VectorXd beta = a_tr.colPivHouseholderQr().solve(y_tr);
    s.chi2_train = (y_tr - a_tr * beta).squaredNorm();
    s.chi2_holdout = (y_ho - a_ho * beta).squaredNorm();
    s.plausible = !implausible.count(name);
    if (!s.plausible) s.plausibility_note = "value outside its physical range";
    return s;
  }
  ModelFitSummary Base() const {
    ModelFitSummary s;
    const Eigen::Index n = y.size() / 2;
    s.n_train = s.n_holdout = static_cast<std::size_t>(n);
    for (Eigen::Index i = 0; i < n; ++i)
      s.chi2_train += y(2 * i) * y(2 * i), s.chi2_holdout += y(2 * i + 1) * y(2 * i + 1);
    return s;
  }
  StepFitter Fitter() const {
    return [this](const std::vector<std::string>& a, const std::vector<std::string>& t) {
      return Fit(a, t);
    };
  }
};

// Columns: a (3 Hz), b (mostly a, a little 7 Hz: it soaks up part of a's
// signature), c (11 Hz), a_alt (an alternative form of a: a second group
// member), p (a placebo: seeded noise). y = truth + unit white noise.
LinearProblem MakeProblem(double amp_a, double amp_c, std::uint64_t seed) {
  const int n = 4000;
  LinearProblem lp;
  lp.names = {"a", "b", "c", "a_alt", "p"};
  lp.columns.assign(5, Eigen::VectorXd(n));
  lp.y.resize(n);
  Rng placebo(77), noise(seed);
  for (int i = 0; i < n; ++i) {
    const double t = i * 1e-3;
    lp.columns[0](i) = std::sin(2 * std::numbers::pi * 3 * t);
    lp.columns[1](i) = 0.9 * std::sin(2 * std::numbers::pi * 3 * t + 0.3) + 0.3 * std::cos(2 * std::numbers::pi * 7 * t);
    lp.columns[2](i) = std::sin(2 * std::numbers::pi * 11 * t);
    lp.columns[3](i) = std::sin(2 * std::numbers::pi * 3 * t) * (1 + 0.2 * t);
    lp.columns[4](i) = placebo.Normal();
    lp.y(i) = amp_a * lp.columns[0](i) + amp_c * lp.columns[2](i) + noise.Normal();
  }
  return lp;
}

std::vector<SelectionCandidate> Library() {
  return {{"a", false, "A"}, {"b", false, ""}, {"c", false, ""}, {"a_alt", false, "A"},
          {"p", true, ""}};
}

TEST(ForwardSelection, OneHiddenEffectGivesOneAnswerNotAList) {
  const LinearProblem lp = MakeProblem(0.5, 0.0, 11);
  // With a the residual is at the noise level, so by default no step 2 is
  // tried (later_step_needs_excess) ...
  const SelectionResult r0 = ForwardSelect(lp.Base(), Library(), lp.Fitter());
  ASSERT_EQ(r0.accepted, std::vector<std::string>{"a"});
  EXPECT_EQ(r0.steps.size(), 1u);
  // ... and with step 2 forced (the conditional test alone, restated in
  // session 6), b does not pass on top of a.
  DiagnoseOptions forced;
  forced.later_step_needs_excess = false;
  const SelectionResult r = ForwardSelect(lp.Base(), Library(), lp.Fitter(), forced);
  // Alone, b also passes (it holds most of a's signature) ...
  ASSERT_GE(r.steps.size(), 2u);
  bool b_passes_alone = false;
  for (const auto& s : r.steps[0].ranked) b_passes_alone |= s.name == "b" && s.accepted;
  EXPECT_TRUE(b_passes_alone);
  // ... but on top of a it does not: one effect found.
  ASSERT_EQ(r.accepted, std::vector<std::string>{"a"});
  EXPECT_EQ(r.verdict.kind, VerdictKind::kOneFound) << r.verdict.sentence;
  EXPECT_TRUE(r.verdict.residual_at_noise) << r.verdict.sentence;
  EXPECT_EQ(r.steps[0].added, "a");
  EXPECT_TRUE(r.steps[1].added.empty());
  // a_alt is an alternative form of a: not tried again once a is accepted.
  EXPECT_EQ(std::count(r.steps[1].tried.begin(), r.steps[1].tried.end(), "a_alt"), 0);
  EXPECT_EQ(std::count(r.steps[1].tried.begin(), r.steps[1].tried.end(), "p"), 1);
  EXPECT_LT(r.steps[0].ranked[0].p_value_adjusted, 1e-10);
  EXPECT_NE(r.verdict.sentence.find("One effect found: a"), std::string::npos) << r.verdict.sentence;
}

// (Restated in session 6: c was 0.3, which leaves a held-out chi2/n of about
// 1.045 after a, below the noise limit 1.145: a later step is now tried only
// while the residual is above the noise, DiagnoseOptions::later_step_needs_excess.)
TEST(ForwardSelection, TwoHiddenEffectsAreAcceptedInTurn) {
  const LinearProblem lp = MakeProblem(1.0, 0.7, 12);
  const SelectionResult r = ForwardSelect(lp.Base(), Library(), lp.Fitter());
  ASSERT_EQ(r.accepted, (std::vector<std::string>{"a", "c"}));
  EXPECT_EQ(r.verdict.kind, VerdictKind::kSeveralFound);
  EXPECT_TRUE(r.verdict.residual_at_noise);
  ASSERT_EQ(r.steps.size(), 2u);  // at the noise level after c: no third step is tried
  // Each step's model is the one before the next: the error falls step by step.
  EXPECT_DOUBLE_EQ(r.steps[1].before.chi2_train, r.steps[0].after.chi2_train);
  EXPECT_LT(r.steps[1].after.chi2_holdout, r.steps[0].after.chi2_holdout);
  EXPECT_LT(r.steps[0].after.chi2_holdout, r.steps[0].before.chi2_holdout);
  EXPECT_EQ(r.final_model.parameters, 2);
}

// The session-9 blind wrong list bearing_friction s1026 ("bearing_friction,
// motor_pulsation"): the first effect's model had its trigger-offset
// refinement at the limit of its range (the alignment 3.3 ms off, the
// refinement stopped at -2 ms), so the residual left was a timing error that
// motor_pulsation soaked up at step 2. A model at the limit gets no later step
// (DiagnoseOptions::later_step_needs_free_offset): a and c of the two-effect
// problem, with every model holding a marked at the limit, give a alone and
// the note; with the offset inside its range (or the option off) c follows.
TEST(ForwardSelection, NoLaterStepWhileTheTriggerOffsetIsAtItsRefinementLimit) {
  const LinearProblem lp = MakeProblem(1.0, 0.7, 12);
  const StepFitter pinned = [&](const std::vector<std::string>& accepted,
                                const std::vector<std::string>& tried) {
    std::vector<ModelFitSummary> fits = lp.Fit(accepted, tried);
    for (std::size_t i = 0; i < fits.size(); ++i)
      fits[i].time_shift_at_limit =
          tried[i] == "a" || std::find(accepted.begin(), accepted.end(), "a") != accepted.end();
    return fits;
  };
  const SelectionResult r = ForwardSelect(lp.Base(), Library(), pinned);
  ASSERT_EQ(r.accepted, std::vector<std::string>{"a"}) << r.verdict.sentence;
  EXPECT_EQ(r.verdict.kind, VerdictKind::kOneFound);
  EXPECT_FALSE(r.verdict.residual_at_noise);  // c's signature is left: 0.7 of a unit noise
  EXPECT_EQ(r.steps.size(), 1u);               // step 2 is not fitted
  EXPECT_NE(r.verdict.form_note.find("trigger offset"), std::string::npos) << r.verdict.form_note;
  EXPECT_NE(r.verdict.sentence.find("timing error"), std::string::npos) << r.verdict.sentence;
  DiagnoseOptions off;
  off.later_step_needs_free_offset = false;
  EXPECT_EQ(ForwardSelect(lp.Base(), Library(), pinned, off).accepted,
            (std::vector<std::string>{"a", "c"}));
  EXPECT_EQ(ForwardSelect(lp.Base(), Library(), lp.Fitter()).accepted,
            (std::vector<std::string>{"a", "c"}));
}

// The issue-14 failure "lists instead of answers" at large signatures: the
// hidden effect is a (3 Hz) plus a structure d (17 Hz) that no candidate has
// (its form differs from the library's); q holds a quarter of d's power
// besides its own 29 Hz part. After a is accepted, q passes the
// likelihood-ratio test by far (held-out chi2 falls by ~250 for one
// parameter) but removes only about a third of the excess left above the
// noise level: it is not named.
TEST(ForwardSelection, ACandidateSoakingUpAFormMismatchIsNotASecondEffect) {
  const int n = 4000;
  LinearProblem lp;
  lp.names = {"a", "q", "p"};
  lp.columns.assign(3, Eigen::VectorXd(n));
  lp.y.resize(n);
  Rng placebo(78), noise(21);
  for (int i = 0; i < n; ++i) {
    const double t = i * 1e-3, w = 2 * std::numbers::pi;
    lp.columns[0](i) = std::sin(w * 3 * t);
    lp.columns[1](i) = 0.5 * std::sin(w * 17 * t) + 0.866 * std::cos(w * 29 * t);
    lp.columns[2](i) = placebo.Normal();
    lp.y(i) = 1.5 * lp.columns[0](i) + 1.0 * std::sin(w * 17 * t) + noise.Normal();
  }
  const std::vector<SelectionCandidate> lib = {{"a", false, ""}, {"q", false, ""}, {"p", true, ""}};
  const SelectionResult r = ForwardSelect(lp.Base(), lib, lp.Fitter());
  ASSERT_EQ(r.accepted, std::vector<std::string>{"a"}) << r.verdict.sentence;
  EXPECT_EQ(r.verdict.kind, VerdictKind::kOneFound) << r.verdict.sentence;
  EXPECT_FALSE(r.verdict.residual_at_noise) << r.verdict.sentence;  // d is left
  ASSERT_EQ(r.steps.size(), 2u);
  ASSERT_GE(r.steps[1].ranked.size(), 1u);
  const CandidateScore& q = r.steps[1].ranked[0];
  EXPECT_EQ(q.name, "q");
  // The likelihood-ratio test alone would name q as a second effect ...
  EXPECT_LT(q.delta_bic, -100);
  EXPECT_LT(q.p_value_adjusted, 1e-20);
  EXPECT_GT(q.holdout_drop_eff, 100);
  // ... it removes about a third of the excess left above the noise level
  // (0.125 of 1.5 - 1.145 per sample).
  const auto& before = r.steps[1].before;
  const double excess = before.chi2_holdout - static_cast<double>(before.n_holdout) *
                                                  NoiseLevelLimit(before.n_holdout, {});
  EXPECT_NEAR(q.holdout_drop_eff / excess, 0.35, 0.1);
  EXPECT_FALSE(q.accepted);
  EXPECT_NE(q.reason.find("too small for a later step"), std::string::npos) << q.reason;
  EXPECT_NE(r.verdict.form_note.find("q passes the likelihood-ratio test on top of a"),
            std::string::npos)
      << r.verdict.form_note;
  EXPECT_NE(r.verdict.sentence.find("more likely the form of a"), std::string::npos)
      << r.verdict.sentence;
  // With the effect-size condition off, q is named: the condition is what stops it.
  DiagnoseOptions old;
  old.later_step_fraction = old.later_excess_fraction = 0;
  EXPECT_EQ(ForwardSelect(lp.Base(), lib, lp.Fitter(), old).accepted,
            (std::vector<std::string>{"a", "q"}));
}

// The same stand-in with the case's base chi2 dominated by something no
// candidate holds (wrong noise weights, e.g. an unmodelled speed chain): the
// best candidate passes every significance test but removes only a small
// share of the excess, so it is not named: "evidence too weak".
TEST(ForwardSelection, ABestCandidateExplainingLittleOfTheExcessIsTooWeak) {
  const int n = 4000;
  LinearProblem lp;
  lp.names = {"a", "p"};
  lp.columns.assign(2, Eigen::VectorXd(n));
  lp.y.resize(n);
  Rng placebo(79), noise(22);
  for (int i = 0; i < n; ++i) {
    const double t = i * 1e-3, w = 2 * std::numbers::pi;
    lp.columns[0](i) = std::sin(w * 3 * t);
    lp.columns[1](i) = placebo.Normal();
    lp.y(i) = 0.6 * lp.columns[0](i) + 1.5 * std::sin(w * 17 * t) + noise.Normal();
  }
  const std::vector<SelectionCandidate> lib = {{"a", false, ""}, {"p", true, ""}};
  const SelectionResult r = ForwardSelect(lp.Base(), lib, lp.Fitter());
  EXPECT_TRUE(r.accepted.empty()) << r.verdict.sentence;
  EXPECT_EQ(r.verdict.kind, VerdictKind::kTooWeak) << r.verdict.sentence;
  ASSERT_EQ(r.steps.size(), 1u);
  const CandidateScore& a = r.steps[0].ranked[0];
  EXPECT_EQ(a.name, "a");
  EXPECT_LT(a.p_value_adjusted, 1e-20);  // significant, but a small share (0.18 of 1.2)
  EXPECT_NE(r.verdict.sentence.find("the best candidate a removes only"), std::string::npos)
      << r.verdict.sentence;
  DiagnoseOptions old;
  old.first_excess_fraction = 0;
  EXPECT_EQ(ForwardSelect(lp.Base(), lib, lp.Fitter(), old).accepted,
            std::vector<std::string>{"a"});
}

// Fits that diagnose recorded on a real file, step by step: each row is one
// candidate's chi2/n on the training and held-out samples, replayed as the
// StepFitter of ForwardSelect (a step or candidate not recorded is a failed
// fit, scored as not accepted).
struct RecordedStepFit {
  const char* name;
  bool placebo;
  int k;
  double train_per_n, holdout_per_n;
};

struct RecordedSteps {
  std::size_t n_train, n_holdout;
  std::vector<std::vector<RecordedStepFit>> steps;

  ModelFitSummary Summary(const RecordedStepFit& r) const {
    ModelFitSummary s;
    s.name = r.name;
    s.placebo = r.placebo;
    s.parameters = r.k;
    s.n_train = n_train;
    s.n_holdout = n_holdout;
    s.chi2_train = r.train_per_n * static_cast<double>(n_train);
    s.chi2_holdout = r.holdout_per_n * static_cast<double>(n_holdout);
    return s;
  }
  StepFitter Fitter() const {
    return [this](const std::vector<std::string>& accepted, const std::vector<std::string>& trial) {
      std::vector<ModelFitSummary> out;
      for (const auto& t : trial) {
        ModelFitSummary s = Summary({"", false, 0, 0, 0});
        s.name = t;
        s.ok = false;  // a step the run did not record
        if (accepted.size() < steps.size())
          for (const auto& r : steps[accepted.size()])
            if (t == r.name) s = Summary(r);
        out.push_back(s);
      }
      return out;
    };
  }
};

// A recorded scorecard file (tuning range, stoppers-s1: encoder speed,
// signature/noise 13.7, contact at 0.72 mm that the stoppers candidate never
// reached from its 2.5 mm start): the fits of steps 1 and 2 as diagnose
// recorded them (chi2/n on 12872 training and 12731 held-out samples, n_eff/n
// 0.4446). Before the effect-size conditions the verdict named oil_damping,
// tube_stiffness and two more (confident-wrong); the best candidate removes
// only 22 % of the excess over the noise, so now the evidence is too weak.
TEST(ForwardSelection, RecordedStopperFileIsTooWeakNotAWrongList) {
  const RecordedSteps recorded{12872, 12731, {
      {
          {"oil_damping", false, 2, 74.89334414, 96.2064728},
          {"spring_stiffening", false, 1, 92.8677259, 115.9068739},
          {"tube_stiffness", false, 2, 100.3730598, 115.4037411},
          {"placebo_force_y", true, 1, 104.0510614, 122.8636093},
          {"sensor_position", false, 3, 104.4351913, 122.3383508},
          {"motor_pulsation", false, 2, 105.2895269, 123.9585549},
          {"placebo_drift", true, 1, 105.4794527, 122.952735},
          {"crank_unbalance", false, 2, 105.5587656, 123.2385157},
          {"motor_pulsation_absolute", false, 2, 105.5926718, 123.5424724},
          {"bearing_friction", false, 2, 105.698579, 123.6026975},
          {"sensor_orientation", false, 3, 105.7357532, 123.3985481},
          {"placebo_force_x", true, 1, 105.7933729, 123.318525},
          {"spring_lateral_stiffness", false, 1, 105.8113102, 123.3198925},
          {"stoppers", false, 1, 105.8124542, 123.3121202},
          {"motor_torque_lag", false, 1, 105.8214971, 123.3127988},
      },
      {
          {"tube_stiffness", false, 4, 70.42133368, 89.21758324},
          {"sensor_position", false, 5, 71.30336203, 92.74974362},
          {"placebo_force_y", true, 3, 72.84496676, 97.08626553},
          {"motor_pulsation", false, 4, 73.68254483, 95.74986145},
          {"motor_pulsation_absolute", false, 4, 74.01329335, 95.5243542},
          {"sensor_orientation", false, 5, 74.27475016, 96.12753666},
          {"placebo_force_x", true, 3, 74.71491202, 96.17641256},
          {"crank_unbalance", false, 4, 74.72916143, 95.82744523},
          {"spring_stiffening", false, 3, 74.88192978, 96.35087427},
          {"placebo_drift", true, 3, 74.88947342, 96.30016855},
          {"bearing_friction", false, 4, 74.89334414, 96.2064728},
      }}};
  const auto& steps = recorded.steps;
  const StepFitter fitter = recorded.Fitter();
  std::vector<SelectionCandidate> lib;
  for (const auto& r : steps[0]) lib.push_back({r.name, r.placebo, ""});
  const RecordedStepFit base_row{"", false, 0, 105.8124542, 123.3121202};
  DiagnoseOptions o;
  o.n_eff_ratio = 0.444585561;
  const SelectionResult r = ForwardSelect(recorded.Summary(base_row), lib, fitter, o);
  EXPECT_TRUE(r.accepted.empty()) << r.verdict.sentence;
  EXPECT_EQ(r.verdict.kind, VerdictKind::kTooWeak) << r.verdict.sentence;
  EXPECT_NE(r.verdict.sentence.find("the best candidate oil_damping removes only 22 %"),
            std::string::npos)
      << r.verdict.sentence;
  // The conditions of session 4 (significance only) name two wrong effects.
  o.first_excess_fraction = o.later_step_fraction = o.later_excess_fraction = 0;
  EXPECT_EQ(ForwardSelect(recorded.Summary(base_row), lib, fitter, o).accepted,
            (std::vector<std::string>{"oil_damping", "tube_stiffness"}));
}

// After a, the residual is at the noise level (c = 0.25 leaves chi2/n ~1.03,
// below the limit 1.145), yet c passes the likelihood-ratio test and the
// effect-size conditions (a quarter of a's fall; the excess left is zero):
// the session-5 two-step lists. The accepted model already fits to the
// noise, so no later step is tried.
TEST(ForwardSelection, NoLaterStepOnceTheResidualIsAtTheNoiseLevel) {
  const LinearProblem lp = MakeProblem(0.5, 0.25, 16);
  const SelectionResult r = ForwardSelect(lp.Base(), Library(), lp.Fitter());
  ASSERT_EQ(r.accepted, std::vector<std::string>{"a"}) << r.verdict.sentence;
  EXPECT_EQ(r.verdict.kind, VerdictKind::kOneFound);
  EXPECT_TRUE(r.verdict.residual_at_noise);
  EXPECT_EQ(r.steps.size(), 1u);  // step 2 is not even fitted
  DiagnoseOptions old;
  old.later_step_needs_excess = false;
  EXPECT_EQ(ForwardSelect(lp.Base(), Library(), lp.Fitter(), old).accepted,
            (std::vector<std::string>{"a", "c"}));
}

// Two candidates of different effects that explain nearly the same (b2 is a
// 3 Hz sine 0.1 rad off a's: 99 % of a's signature): the data do not tell
// them apart, so neither is named: "evidence too weak: ambiguous: a or b2".
// a_alt (another form of a, group A) is never a rival.
TEST(ForwardSelection, TwoEffectsExplainingTheSameAreAmbiguousNotANamedOne) {
  LinearProblem lp = MakeProblem(0.5, 0.0, 17);
  const Eigen::Index n = lp.y.size();
  Eigen::VectorXd b2(n);
  for (Eigen::Index i = 0; i < n; ++i) b2(i) = std::sin(2 * std::numbers::pi * 3 * i * 1e-3 + 0.1);
  lp.names.push_back("b2");
  lp.columns.push_back(b2);
  auto lib = Library();
  lib.push_back({"b2", false, "B2"});
  const SelectionResult r = ForwardSelect(lp.Base(), lib, lp.Fitter());
  EXPECT_TRUE(r.accepted.empty()) << r.verdict.sentence;
  EXPECT_EQ(r.verdict.kind, VerdictKind::kTooWeak) << r.verdict.sentence;
  EXPECT_NE(r.verdict.sentence.find("ambiguous: "), std::string::npos) << r.verdict.sentence;
  const std::string winner = r.steps[0].ranked[0].name;
  EXPECT_TRUE(winner == "a" || winner == "b2") << winner;
  EXPECT_EQ(r.verdict.ambiguous_with, winner == "a" ? "b2" : "a");
  // Without b2 the same data give a alone (a_alt, of a's group, is no rival).
  EXPECT_EQ(ForwardSelect(lp.Base(), Library(), lp.Fitter()).accepted,
            std::vector<std::string>{"a"});
  DiagnoseOptions off;
  off.ambiguity_fraction = 0;
  EXPECT_EQ(ForwardSelect(lp.Base(), lib, lp.Fitter(), off).accepted.size(), 1u);
}

// Step 1 of a recorded household file (session-7 blind report,
// spring_lateral_stiffness s1006: lateral k 3809 N/m against the case's
// 3500, ratio 6.9): spring_lateral_stiffness takes the held-out chi2/n from
// 25.5 to 0.93 (limit 1.24), tube_stiffness to 3.31, a 90.3 % share of the
// fall: "ambiguous" by the share alone, but only the winner reaches the
// noise level, so the fit tells them apart (ambiguity_fit_separates).
TEST(ForwardSelection, AWinnerAtTheNoiseLevelIsNotAmbiguousWithARivalAboveIt) {
  const std::size_t n_holdout = 12988;
  const RecordedSteps recorded{12980, n_holdout, {{
      {"spring_lateral_stiffness", false, 1, 0.9156502481, 0.931816132},
      {"tube_stiffness", false, 2, 3.063068287, 3.311782983},
      {"spring_stiffening", false, 1, 20.00209737, 18.16027565},
      {"oil_damping", false, 2, 24.41344959, 22.42923544},
      {"sensor_position", false, 3, 26.35229462, 25.14548551},
      {"placebo_drift", true, 1, 26.78058888, 24.82327026},
      {"friction_ripple", false, 2, 27.17298236, 25.9018677},
      {"placebo_force_x", true, 1, 27.29013341, 26.17810603},
      {"motor_torque_lag", false, 1, 27.29026291, 25.70043995},
      {"motor_pulsation", false, 2, 27.41628779, 25.72775306},
      {"motor_pulsation_absolute", false, 2, 27.42836737, 25.66342638},
      {"bearing_friction", false, 2, 27.5164437, 26.06769992},
      {"placebo_force_y", true, 1, 27.5427676, 25.33172318},
  }}};
  const auto& rows = recorded.steps[0];
  const StepFitter fitter = recorded.Fitter();
  std::vector<SelectionCandidate> lib;
  for (const auto& r : rows)
    lib.push_back({r.name, r.placebo,
                   std::string(r.name).rfind("motor_pulsation", 0) == 0 ? "motor_pulsation" : ""});
  DiagnoseOptions o;
  o.n_eff_ratio = 1.0;
  o.noise_estimate_samples = 500;  // the file's noise limit, 1.243
  const ModelFitSummary base = recorded.Summary({"", false, 0, 27.60862993, 25.50982006});
  ASSERT_NEAR(NoiseLevelLimit(n_holdout, o), 1.2434, 0.001);
  const SelectionResult r = ForwardSelect(base, lib, fitter, o);
  EXPECT_EQ(r.verdict.kind, VerdictKind::kOneFound) << r.verdict.sentence;
  EXPECT_EQ(r.accepted, std::vector<std::string>{"spring_lateral_stiffness"});
  EXPECT_TRUE(r.verdict.residual_at_noise);
  // By the share alone (the rule of session 6) the verdict was "ambiguous".
  o.ambiguity_fit_separates = false;
  o.ambiguity_excess_ratio = 0;
  o.ambiguity_separation_sigmas = 0;
  const SelectionResult r0 = ForwardSelect(base, lib, fitter, o);
  EXPECT_EQ(r0.verdict.kind, VerdictKind::kTooWeak) << r0.verdict.sentence;
  EXPECT_EQ(r0.verdict.ambiguous_with, "tube_stiffness");
}

// Step 1 of a recorded household file (session-7 blind report,
// bearing_friction s1010: c_v 0.203 mN m s/rad and T_c 10.15 mN m against
// the case's 0.2 and 10, direct speed, ratio 12): bearing_friction takes the
// held-out chi2/n from 79.0 to 1.50, just above the limit 1.25;
// motor_torque_lag to 6.92, a 93 % share of the fall. Neither reaches the
// noise level, so ambiguity_fit_separates does not apply; the rival leaves
// 5.92 / 0.50 = 12 times the winner's excess over chi2/n = 1, so the fit
// tells them apart (ambiguity_excess_ratio 5, winner within 1.5 x the limit).
TEST(ForwardSelection, AWinnerNearTheNoiseLevelIsNotAmbiguousWithARivalFarAboveIt) {
  const std::size_t n_holdout = 12992;
  const RecordedSteps recorded{12992, n_holdout, {{
      {"bearing_friction", false, 2, 1.487391445, 1.498040477},
      {"motor_torque_lag", false, 1, 6.634398749, 6.916151687},
      {"friction_ripple", false, 2, 11.31100553, 11.88048768},
      {"motor_pulsation", false, 2, 51.3974137, 59.17756727},
      {"motor_pulsation_absolute", false, 2, 64.80431683, 51.81209526},
      {"sensor_position", false, 3, 92.51442755, 81.44669176},
      {"spring_stiffening", false, 1, 93.04956164, 73.83078713},
      {"tube_stiffness", false, 2, 94.98304918, 80.81461293},
      {"oil_damping", false, 2, 95.01205874, 74.32294853},
      {"spring_lateral_stiffness", false, 1, 95.01477736, 82.73384859},
      {"placebo_drift", true, 1, 95.58724029, 78.22812354},
      {"placebo_force_x", true, 1, 96.06458283, 78.51523592},
      {"crank_unbalance", false, 2, 96.07054176, 78.94561312},
      {"placebo_force_y", true, 1, 96.12650945, 78.71798581},
      {"sensor_orientation", false, 3, 96.15652691, 79.11600902},
      {"stoppers", false, 1, 96.33893988, 78.96896294},
  }}};
  std::vector<SelectionCandidate> lib;
  for (const auto& r : recorded.steps[0])
    lib.push_back({r.name, r.placebo,
                   std::string(r.name).rfind("motor_pulsation", 0) == 0 ? "motor_pulsation" : ""});
  DiagnoseOptions o;
  o.n_eff_ratio = 0.34364125548682173;
  o.noise_estimate_samples = 500;  // the file's noise limit, 1.2501
  const ModelFitSummary base = recorded.Summary({"", false, 0, 96.33893988, 78.96896294});
  ASSERT_NEAR(NoiseLevelLimit(n_holdout, o), 1.2501, 0.0005);
  int fitted_steps = 0;
  const StepFitter counting = [&](const std::vector<std::string>& accepted,
                                  const std::vector<std::string>& trial) {
    ++fitted_steps;
    return recorded.Fitter()(accepted, trial);
  };
  const SelectionResult r = ForwardSelect(base, lib, counting, o);
  EXPECT_EQ(r.verdict.kind, VerdictKind::kOneFound) << r.verdict.sentence;
  EXPECT_EQ(r.accepted, std::vector<std::string>{"bearing_friction"});
  EXPECT_FALSE(r.verdict.residual_at_noise);
  // Step 2 is not fitted: the held-out chi2_eff left (1.50 n_eff) is below
  // 10 % of the first step's fall (77.5 n_eff), so nothing could pass it.
  EXPECT_EQ(fitted_steps, 1);
  EXPECT_NE(r.verdict.form_note.find("no further effect can pass"), std::string::npos)
      << r.verdict.form_note;
  // Without the rule: "ambiguous: bearing_friction or motor_torque_lag"
  // (the published verdict of that run).
  o.ambiguity_excess_ratio = 0;
  const SelectionResult r0 = ForwardSelect(base, lib, recorded.Fitter(), o);
  EXPECT_EQ(r0.verdict.kind, VerdictKind::kTooWeak) << r0.verdict.sentence;
  EXPECT_EQ(r0.verdict.ambiguous_with, "motor_torque_lag");
  // With "near" at the limit itself (the rule of session 7) it stays so.
  o.ambiguity_excess_ratio = 5;
  o.ambiguity_near_noise = 1.0;
  EXPECT_EQ(ForwardSelect(base, lib, recorded.Fitter(), o).verdict.kind, VerdictKind::kTooWeak);
}

// The same rule for a rival just under the limit (session-8 rerun of the
// session-7 blind bearing_friction s1009, ratio 4.6, tachometer speed):
// bearing_friction takes the held-out chi2/n from 35.5 to 0.90,
// motor_torque_lag to 1.29 (limit 1.42), a 98.9 % share of the fall. Both
// are at the noise level, so ambiguity_fit_separates does not apply; the
// winner's excess counts as 3 sigma of the held-out chi2/n (0.048 at n_eff
// 7422) and the rival's, 0.29, is 6 times that.
TEST(ForwardSelection, ARivalJustUnderTheLimitIsNoRivalOfAWinnerFarBelowIt) {
  const std::size_t n_holdout = 11822;
  const RecordedSteps recorded{12689, n_holdout, {{
      {"bearing_friction", false, 2, 0.8466320885, 0.9031434688},
      {"motor_torque_lag", false, 1, 1.223844705, 1.292633813},
      {"friction_ripple", false, 2, 2.935433336, 2.921138402},
      {"motor_pulsation", false, 2, 71.75371472, 13.67327615},
      {"motor_pulsation_absolute", false, 2, 182.4555075, 27.52837326},
      {"oil_damping", false, 2, 207.3436986, 34.54462313},
      {"spring_stiffening", false, 1, 207.5034346, 35.2143275},
      {"placebo_force_x", true, 1, 207.6512085, 35.21777356},
      {"tube_stiffness", false, 2, 207.6911123, 35.34218811},
      {"crank_unbalance", false, 2, 207.7484531, 35.34363746},
      {"spring_lateral_stiffness", false, 1, 207.8532576, 35.74934779},
      {"sensor_orientation", false, 3, 207.8919604, 35.55535528},
      {"placebo_drift", true, 1, 225.7203101, 35.28932793},
      {"sensor_position", false, 3, 225.7383047, 35.78113581},
      {"placebo_force_y", true, 1, 225.8339185, 35.35121327},
      {"stoppers", false, 1, 225.9299238, 35.45519799},
  }}};
  std::vector<SelectionCandidate> lib;
  for (const auto& r : recorded.steps[0])
    lib.push_back({r.name, r.placebo,
                   std::string(r.name).rfind("motor_pulsation", 0) == 0 ? "motor_pulsation" : ""});
  DiagnoseOptions o;
  o.n_eff_ratio = 0.6277969471324449;
  o.noise_estimate_samples = 132.0229;  // the file's noise limit, 1.4225
  const ModelFitSummary base = recorded.Summary({"", false, 0, 225.9299238, 35.45519799});
  ASSERT_NEAR(NoiseLevelLimit(n_holdout, o), 1.4225, 0.0005);
  const SelectionResult r = ForwardSelect(base, lib, recorded.Fitter(), o);
  EXPECT_EQ(r.verdict.kind, VerdictKind::kOneFound) << r.verdict.sentence;
  EXPECT_EQ(r.accepted, std::vector<std::string>{"bearing_friction"});
  EXPECT_TRUE(r.verdict.residual_at_noise);
  // With a floor of 10 sigma (0.16: the rival's excess is 1.8 times it) the
  // two are ambiguous, as they were without the rule (and without the
  // separation rule of session 9, which also tells them apart: both at the
  // noise level, falls 27 sigma apart).
  o.ambiguity_excess_floor_sigmas = 10;
  o.ambiguity_separation_sigmas = 0;
  const SelectionResult r10 = ForwardSelect(base, lib, recorded.Fitter(), o);
  EXPECT_EQ(r10.verdict.kind, VerdictKind::kTooWeak) << r10.verdict.sentence;
  EXPECT_EQ(r10.verdict.ambiguous_with, "motor_torque_lag");
}

// Session-8 merged blind motor_torque_lag s1020 (tau 0.106 ms, ratio 3.3,
// tachometer 60 pulses/rev): motor_torque_lag takes the held-out chi2/n
// from 16.4 to 0.770, bearing_friction to 0.908, both under the limit 1.337,
// a 99.1 % share of the fall, so the old rule said "ambiguous". The falls
// differ by D = 0.138 x 12465 x 0.745 = 1284 chi2_eff, z = sqrt(D) / 2 = 17.9
// sigma of that difference: the data do tell them apart
// (ambiguity_separation_sigmas 5.5).
TEST(ForwardSelection, BothAtTheNoiseLevelButTheRivalSignificantlyWorseIsNoRival) {
  const std::size_t n_holdout = 12465;
  const RecordedSteps recorded{12021, n_holdout, {{
      {"motor_torque_lag", false, 1, 0.7633389659, 0.7696088873},
      {"bearing_friction", false, 2, 0.9389354721, 0.9078527011},
      {"friction_ripple", false, 2, 1.237025856, 1.170496833},
      {"motor_pulsation", false, 2, 1.819179891, 2.078476759},
      {"motor_pulsation_absolute", false, 2, 238.0381231, 12.90998952},
      {"oil_damping", false, 2, 238.4248251, 13.22886141},
      {"tube_stiffness", false, 2, 240.6838727, 16.15735027},
      {"spring_stiffening", false, 1, 240.687738, 16.26887464},
      {"placebo_force_y", true, 1, 240.7394451, 16.35741903},
      {"placebo_force_x", true, 1, 240.7624738, 16.40503179},
      {"sensor_orientation", false, 3, 240.7787819, 16.44825617},
      {"sensor_position", false, 3, 240.7795603, 16.44454497},
      {"crank_unbalance", false, 2, 240.7863507, 16.45098129},
      {"spring_lateral_stiffness", false, 1, 240.7886005, 16.44106105},
      {"stoppers", false, 1, 240.7886005, 16.44106105},
      {"placebo_drift", true, 1, 240.7886005, 16.44106105},
  }}};
  std::vector<SelectionCandidate> lib;
  for (const auto& r : recorded.steps[0])
    lib.push_back({r.name, r.placebo,
                   std::string(r.name).rfind("motor_pulsation", 0) == 0 ? "motor_pulsation" : ""});
  DiagnoseOptions o;
  o.n_eff_ratio = 0.7451288251951081;
  o.noise_estimate_samples = 223.98740814;  // the file's noise limit, 1.3369
  const ModelFitSummary base = recorded.Summary({"", false, 0, 240.7886005, 16.44106105});
  ASSERT_NEAR(NoiseLevelLimit(n_holdout, o), 1.3369, 0.0005);
  const SelectionResult r = ForwardSelect(base, lib, recorded.Fitter(), o);
  EXPECT_EQ(r.verdict.kind, VerdictKind::kOneFound) << r.verdict.sentence;
  EXPECT_EQ(r.accepted, std::vector<std::string>{"motor_torque_lag"});
  EXPECT_TRUE(r.verdict.residual_at_noise);
  // Without the rule: the published "ambiguous" verdict of that run.
  o.ambiguity_separation_sigmas = 0;
  const SelectionResult r0 = ForwardSelect(base, lib, recorded.Fitter(), o);
  EXPECT_EQ(r0.verdict.kind, VerdictKind::kTooWeak) << r0.verdict.sentence;
  EXPECT_EQ(r0.verdict.ambiguous_with, "bearing_friction");
}

// Session-8 merged blind tube(rotational) s1017 (ratio 0.15, below the
// detection limit), the one confident-wrong verdict of that run: on a base
// already at the noise level (0.995, limit 1.464) spring_lateral_stiffness
// removes 38.6 chi2_eff of the held-out error and tube_stiffness 31.3 (81 %,
// under the 90 % share). The falls differ by 7.3, z = 1.35 sigma: not told
// apart, so "evidence too weak: ambiguous" (ambiguity_min_sigmas 2).
TEST(ForwardSelection, RivalsWhoseFallsDifferByLessThanTwoSigmaAreAmbiguous) {
  const std::size_t n_holdout = 12936;
  const RecordedSteps recorded{12992, n_holdout, {{
      {"spring_lateral_stiffness", false, 1, 0.9952834993, 0.9891757606},
      {"tube_stiffness", false, 2, 0.9947963238, 0.9902470392},
      {"spring_stiffening", false, 1, 1.007456152, 0.9944838178},
      {"placebo_force_x", true, 1, 1.009781815, 0.9959081967},
      {"placebo_force_y", true, 1, 1.010616172, 0.9940715334},
      {"placebo_drift", true, 1, 1.010931594, 0.9938489424},
      {"stoppers", false, 1, 1.011175136, 0.994874839},
      {"motor_torque_lag", false, 1, 1.011307139, 0.9951179862},
      {"motor_pulsation", false, 2, 1.01084842, 0.9950030435},
      {"motor_pulsation_absolute", false, 2, 1.01085726, 0.9945579162},
      {"crank_unbalance", false, 2, 1.010866099, 0.9962943168},
      {"friction_ripple", false, 2, 1.011054995, 0.9948597918},
      {"bearing_friction", false, 2, 1.011143336, 0.9946989346},
      {"oil_damping", false, 2, 1.011153219, 0.994752803},
      {"sensor_orientation", false, 3, 1.010876962, 0.9958099378},
      {"sensor_position", false, 3, 1.011076722, 0.9943385202},
  }}};
  std::vector<SelectionCandidate> lib;
  for (const auto& r : recorded.steps[0])
    lib.push_back({r.name, r.placebo,
                   std::string(r.name).rfind("motor_pulsation", 0) == 0 ? "motor_pulsation" : ""});
  DiagnoseOptions o;
  o.n_eff_ratio = 0.5236264756454347;
  o.noise_estimate_samples = 106.70774784;  // the file's noise limit, 1.4639
  const ModelFitSummary base = recorded.Summary({"", false, 0, 1.011175136, 0.994874839});
  ASSERT_NEAR(NoiseLevelLimit(n_holdout, o), 1.4639, 0.0005);
  const SelectionResult r = ForwardSelect(base, lib, recorded.Fitter(), o);
  EXPECT_TRUE(r.accepted.empty());
  EXPECT_EQ(r.verdict.kind, VerdictKind::kTooWeak) << r.verdict.sentence;
  EXPECT_EQ(r.verdict.ambiguous_with, "tube_stiffness");
  EXPECT_NE(r.verdict.sentence.find("sigma, ambiguous below 2"), std::string::npos)
      << r.verdict.sentence;
  // Without the rule: the published confident-wrong verdict.
  o.ambiguity_min_sigmas = 0;
  const SelectionResult r0 = ForwardSelect(base, lib, recorded.Fitter(), o);
  EXPECT_EQ(r0.accepted, std::vector<std::string>{"spring_lateral_stiffness"});
}

// Session-9 blind motor_torque_lag s1022 (ratio 0.54, base at the noise
// level), its one confident-wrong verdict: friction_ripple removes 76.6
// chi2_eff, bearing_friction 70.6 (1.2 sigma behind) but at a Delta BIC
// share of 0.69, under ambiguity_bic_fraction, so it was no rival. Within
// ambiguity_min_sigmas any passing candidate of another group is one.
TEST(ForwardSelection, ACandidateWithinTwoSigmaIsARivalWhateverItsBicShare) {
  const std::size_t n_holdout = 12465;
  const RecordedSteps recorded{12675, n_holdout, {{
      {"friction_ripple", false, 2, 1.053738672, 1.028014835},
      {"bearing_friction", false, 2, 1.054956048, 1.028617184},
      {"placebo_force_x", true, 1, 1.056611107, 1.03820055},
      {"motor_torque_lag", false, 1, 1.057738381, 1.033676246},
      {"motor_pulsation_absolute", false, 2, 1.057438384, 1.03396536},
      {"motor_pulsation", false, 2, 1.057867049, 1.032647947},
      {"placebo_drift", true, 1, 1.058859633, 1.035848958},
      {"spring_lateral_stiffness", false, 1, 1.058866972, 1.035062496},
      {"tube_stiffness", false, 2, 1.058178456, 1.039407364},
      {"placebo_force_y", true, 1, 1.059407515, 1.035611073},
      {"spring_stiffening", false, 1, 1.059437757, 1.035684966},
      {"sensor_position", false, 3, 1.058963205, 1.036195719},
  }}};
  std::vector<SelectionCandidate> lib;
  for (const auto& r : recorded.steps[0])
    lib.push_back({r.name, r.placebo,
                   std::string(r.name).rfind("motor_pulsation", 0) == 0 ? "motor_pulsation" : ""});
  DiagnoseOptions o;
  o.n_eff_ratio = 0.8010235783655898;
  o.noise_estimate_samples = 430.32337135;  // the file's noise limit, 1.2589
  const ModelFitSummary base = recorded.Summary({"", false, 0, 1.059437757, 1.035684966});
  ASSERT_NEAR(NoiseLevelLimit(n_holdout, o), 1.2589, 0.0005);
  const SelectionResult r = ForwardSelect(base, lib, recorded.Fitter(), o);
  EXPECT_TRUE(r.accepted.empty()) << r.verdict.sentence;
  EXPECT_EQ(r.verdict.kind, VerdictKind::kTooWeak) << r.verdict.sentence;
  EXPECT_EQ(r.verdict.ambiguous_with, "bearing_friction");
  o.ambiguity_min_sigmas = 0;  // the blind run's verdict
  EXPECT_EQ(ForwardSelect(base, lib, recorded.Fitter(), o).accepted,
            std::vector<std::string>{"friction_ripple"});
}

// A winner no better than a placebo on a base already at the noise level
// (held-out chi2/n ~1.06 < 1.145): nothing to explain, so "none found" (the
// placebo named in the sentence), not "evidence too weak".
TEST(ForwardSelection, APlaceboCloseToTheWinnerOnNoiseLevelDataIsNoneFound) {
  LinearProblem lp = MakeProblem(0.0, 0.0, 18);
  lp.y += 0.2 * lp.columns[4] + 0.2 * lp.columns[0];
  const SelectionResult r = ForwardSelect(lp.Base(), Library(), lp.Fitter());
  EXPECT_TRUE(r.accepted.empty());
  EXPECT_EQ(r.verdict.kind, VerdictKind::kNoneNoise) << r.verdict.sentence;
  EXPECT_NE(r.verdict.sentence.find("placebo p"), std::string::npos) << r.verdict.sentence;
}

TEST(ForwardSelection, NullDataAcceptsNothingOverTwentySeeds) {
  int accepted = 0;
  for (std::uint64_t seed = 100; seed < 120; ++seed) {
    const LinearProblem lp = MakeProblem(0.0, 0.0, seed);
    const SelectionResult r = ForwardSelect(lp.Base(), Library(), lp.Fitter());
    accepted += r.accepted.empty() ? 0 : 1;
    EXPECT_EQ(r.verdict.kind, VerdictKind::kNoneNoise) << seed << ": " << r.verdict.sentence;
  }
  EXPECT_EQ(accepted, 0);
}

TEST(ForwardSelection, AnOutOfRangeBestExplanationIsAcceptedWithAWarning) {
  LinearProblem lp = MakeProblem(0.5, 0.0, 13);
  lp.implausible = {"a"};
  const SelectionResult r = ForwardSelect(lp.Base(), Library(), lp.Fitter());
  ASSERT_EQ(r.accepted, std::vector<std::string>{"a"});
  ASSERT_EQ(r.verdict.warnings.size(), 1u);
  EXPECT_NE(r.verdict.sentence.find("Warning: a: value outside its physical range"),
            std::string::npos)
      << r.verdict.sentence;
}

TEST(ForwardSelection, APlaceboCloseToTheWinnerMeansTooWeak) {
  LinearProblem lp = MakeProblem(0.0, 0.0, 14);
  lp.y += 0.35 * lp.columns[4] + 0.42 * lp.columns[0];  // the placebo holds more
  const SelectionResult r = ForwardSelect(lp.Base(), Library(), lp.Fitter());
  EXPECT_TRUE(r.accepted.empty());
  EXPECT_EQ(r.verdict.kind, VerdictKind::kTooWeak) << r.verdict.sentence;
  EXPECT_NE(r.verdict.sentence.find("placebo p"), std::string::npos) << r.verdict.sentence;
}

TEST(ForwardSelection, ResidualAboveTheNoiseWithNothingToExplainItIsUnexplained) {
  LinearProblem lp = MakeProblem(0.0, 0.0, 15);
  for (Eigen::Index i = 0; i < lp.y.size(); ++i) lp.y(i) += 0.8 * std::sin(2 * std::numbers::pi * 23e-3 * i);
  const SelectionResult r = ForwardSelect(lp.Base(), Library(), lp.Fitter());
  EXPECT_TRUE(r.accepted.empty());
  EXPECT_EQ(r.verdict.kind, VerdictKind::kUnexplained) << r.verdict.sentence;
}

TEST(DiagnoseScoring, MismatchedSamplesAreRefused) {
  auto base = Fit("", 0, 100, 100);
  auto c = Fit("c", 1, 90, 90);
  c.n_train = 5;
  EXPECT_THROW(ScoreCandidates(base, {c}, {}), InputError);
}

const std::filesystem::path kHidden =
    std::filesystem::path(SPRUNG_SOURCE_DIR) / "tests/data/validate/hidden/case.toml";

// A held channel (a tachometer's speed) carries one measurement per run of
// identical values: the sample nearest the run's middle is kept, a run
// without candidates gives none.
TEST(HeldSpeed, OneSampleNearestTheMiddleOfEachRunIsKept) {
  //                            0  1  2  3  4  5  6  7  8  9 10 11 12 13 14
  const std::vector<double> y = {5, 5, 5, 6, 6, 6, 6, 6, 7, 8, 8, 8, 8, 9, 9};
  EXPECT_EQ(OneSamplePerHeldValue(y, {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14}),
            (std::vector<std::size_t>{1, 5, 8, 10, 13}));  // ties: the earlier sample
  // The middles left out (next to a pulse, held out elsewhere): the nearest
  // candidate of each run; runs 6 and 9 have none.
  EXPECT_EQ(OneSamplePerHeldValue(y, {0, 2, 9, 10}), (std::vector<std::size_t>{0, 10}));
  EXPECT_TRUE(OneSamplePerHeldValue(y, {}).empty());
}

// A 2-pulse tachometer on the short household case (2 kHz, about 100 pulses
// per second in the steady run): its speed is fitted at one sample per pulse
// interval, so each window's n and n_eff count the held values (at most the
// value changes there, about 20x fewer than the record's samples), not the
// samples that repeat them (session-10 blind motor_torque_lag s1032: 2419
// held samples of the start window counted as 2419 independent ones, and the
// speed outweighed the accelerometers).
TEST(HeldSpeed, TachometerSpeedCountsItsHeldValuesNotItsSamples) {
  validate::SynthCaseOptions so;
  so.seed = 11;
  so.speed_source = "tachometer";
  so.tacho_pulses_per_rev = 2;
  const auto bench = std::filesystem::temp_directory_path() /
                     ("sprung_held_speed_" + std::to_string(::getpid()) + ".csv");
  validate::WriteMeasurement(bench, validate::SynthesizeCase(CaseFile::Load(kHidden), so));
  validate::FitSetupOptions fo;
  fo.rtol = 1e-7;
  const validate::FitSetup s = validate::PrepareFit(kHidden, bench, fo);
  std::filesystem::remove(bench);
  const auto& y = s.measurement.Channel("crank_speed_rpm");
  const auto k = static_cast<std::size_t>(
      std::find(s.channels.begin(), s.channels.end(), "crank_speed_rpm") - s.channels.begin());
  ASSERT_LT(k, s.channels.size());
  std::vector<std::size_t> fitted = s.train[k];
  fitted.insert(fitted.end(), s.holdout[k].begin(), s.holdout[k].end());
  std::sort(fitted.begin(), fitted.end());
  ASSERT_GE(fitted.size(), 20u);
  for (std::size_t j = 1; j < fitted.size(); ++j) {  // never two samples of one held value
    bool change = false;
    for (std::size_t i = fitted[j - 1]; i < fitted[j]; ++i) change = change || y[i + 1] != y[i];
    EXPECT_TRUE(change) << "samples " << fitted[j - 1] << " and " << fitted[j] << " hold "
                        << y[fitted[j]] << " rad/s";
  }
  int cells = 0;
  for (const auto& c : s.noise_cells) {
    if (c.channel != "crank_speed_rpm") continue;
    ++cells;
    const auto w = std::find_if(s.windows.begin(), s.windows.end(),
                                [&](const auto& x) { return x.name == c.window; });
    ASSERT_NE(w, s.windows.end());
    const auto [i0, i1] = validate::WindowIndices(s.t, w->t0_s, w->t1_s);
    std::size_t changes = 0;
    for (std::size_t i = i0 + 1; i < i1; ++i) changes += y[i] != y[i - 1];
    EXPECT_GE(c.n, 3u) << c.window;
    EXPECT_LE(c.n, changes + 1) << c.window;
    EXPECT_DOUBLE_EQ(c.n_eff, static_cast<double>(c.n)) << c.window;
    EXPECT_GE(c.n_record, 10 * c.n) << c.window << ": " << c.n_record << " record samples";
  }
  EXPECT_EQ(cells, static_cast<int>(s.windows.size()));
}

TEST(CandidateLibrary, EveryCandidateWritesACaseTheEngineAccepts) {
  const CaseFile base = CaseFile::Load(kHidden);
  std::vector<std::string> notes;
  const auto lib = BuiltinCandidates(base, &notes);
  std::vector<std::string> names;
  for (const auto& c : lib) names.push_back(c.name);
  for (const char* expected :
       {"tube_stiffness", "spring_lateral_stiffness", "spring_stiffening", "stoppers",
        "bearing_friction", "motor_pulsation", "motor_torque_lag", "crank_unbalance", "oil_damping",
        "sensor_position", "sensor_orientation", "motor_pulsation_absolute", "placebo_force_y", "placebo_force_x", "placebo_drift"})
    EXPECT_NE(std::find(names.begin(), names.end(), expected), names.end()) << expected;
  int placebos = 0;
  for (const auto& c : lib) {
    placebos += c.placebo;
    ASSERT_GE(c.parameters.size(), 1u) << c.name;
    ASSERT_LE(c.parameters.size(), 3u) << c.name;
    for (const auto& at : {0, 1, 2}) {  // start, lower, upper bounds
      std::vector<double> x;
      for (const auto& p : c.parameters) {
        EXPECT_LE(p.lower, p.start) << c.name;
        EXPECT_LE(p.start, p.upper) << c.name;
        x.push_back(at == 0 ? p.start : at == 1 ? p.lower : p.upper);
      }
      CaseFile f = base;
      c.apply(f, x);
      EXPECT_NO_THROW(BuildModel(f)) << c.name << " at " << at << ":\n" << f.ToToml();
      EXPECT_FALSE(c.snippet(x).empty());
    }
  }
  EXPECT_EQ(placebos, 3);
}

TEST(CandidateLibrary, ExistingEffectsAreRefitsFromTheCaseValues) {
  const CaseFile hh =
      CaseFile::Load(std::filesystem::path(SPRUNG_SOURCE_DIR) / "cases/household-r600a/case.toml");
  const auto lib = BuiltinCandidates(hh, nullptr);
  for (const auto& c : lib) {
    if (c.name == "tube_stiffness") {
      EXPECT_TRUE(c.refit);
      EXPECT_DOUBLE_EQ(c.parameters[0].start, 1500.0);
    }
    if (c.name == "bearing_friction") {
      EXPECT_TRUE(c.refit);
      EXPECT_DOUBLE_EQ(c.parameters[0].start, 0.0002);
      EXPECT_DOUBLE_EQ(c.parameters[1].start, 0.01);
    }
  }
}

// The stoppers candidate starts in contact (a clearance below the largest
// lateral excursion of the case's event at the springs): from a clearance the
// block never reaches the fit has no gradient and stays there (session 5:
// start 2.5 mm, bench contact from 0.72 mm, the candidate never found it).
TEST(CandidateLibrary, StoppersStartInContact) {
  const CaseFile base = CaseFile::Load(kHidden);
  const auto lib = BuiltinCandidates(base, nullptr);
  const auto sel = SelectCandidates(lib, {"stoppers"});
  ASSERT_EQ(sel.size(), 1u);
  const auto& p = sel[0].parameters[0];
  EXPECT_LT(p.start, 2.5e-3);
  EXPECT_GE(p.start, p.lower);
  EXPECT_NE(p.range_source.find("largest lateral excursion"), std::string::npos) << p.range_source;
  CaseFile f = base;
  sel[0].apply(f, {p.start});
  SimulationOptions o;
  o.time_series = true;
  const SimulationResult r = Simulate(*BuildModel(f), o);
  ASSERT_TRUE(r.ok) << r.message;
  double penetration = 0;
  for (std::size_t i = 0; i < r.series.names.size(); ++i)
    if (r.series.names[i].find(".penetration") != std::string::npos)
      for (double v : r.series.columns[i]) penetration = std::max(penetration, v);
  EXPECT_GT(penetration, 0.0) << "no contact at the start clearance " << p.start;
}

// Deep in contact the clearance's chi2 minimum is a narrow well (session-7
// blind stoppers s1007, truth 0.658 mm = 0.56 of the excursion: reached from
// 0.60-0.66 mm, not from 0.70 mm), so the other starts lie at most 5 % apart
// from about 40 % to 95 % of the excursion (the 70 % start among them).
TEST(CandidateLibrary, StopperStartsCoverDeepContactInFivePercentSteps) {
  const CaseFile base = CaseFile::Load(kHidden);
  const auto sel = SelectCandidates(BuiltinCandidates(base, nullptr), {"stoppers"});
  ASSERT_EQ(sel.size(), 1u);
  std::vector<double> starts = {sel[0].parameters[0].start};
  for (const auto& g : sel[0].start_grid) {
    ASSERT_EQ(g.size(), 1u);
    starts.push_back(g[0]);
  }
  std::sort(starts.begin(), starts.end());
  const double excursion = sel[0].parameters[0].start / 0.7;
  EXPECT_LE(starts.front(), 0.45 * excursion);
  EXPECT_GE(starts.back(), 0.9 * excursion);
  for (std::size_t i = 1; i < starts.size(); ++i)
    EXPECT_LE(starts[i] / starts[i - 1], 1.0501) << starts[i - 1] << " -> " << starts[i];
}

TEST(CandidateLibrary, PlausibilityAndSelection) {
  const CaseFile base = CaseFile::Load(kHidden);
  const auto lib = BuiltinCandidates(base, nullptr);
  const auto sel = SelectCandidates(lib, {"oil_damping", "crank_unbalance"});
  ASSERT_EQ(sel.size(), 2u);
  EXPECT_EQ(sel[0].name, "crank_unbalance");  // library order
  EXPECT_EQ(CheckPlausibility(sel[1], {20.0}), "");
  EXPECT_NE(CheckPlausibility(sel[1], {90.0}).find("plausible"), std::string::npos);
  EXPECT_NE(CheckPlausibility(sel[0], {4e-4, 4e-4}), "");  // |m e| = 566 g mm
  EXPECT_THROW(SelectCandidates(lib, {"oil_damper"}), InputError);
}

}  // namespace
}  // namespace sprung::validate
