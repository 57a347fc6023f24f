// Candidate scoring and verdicts (diagnose.h) and the candidate library
// (candidates.h): every candidate writes a case the engine accepts, "off"
// values reproduce the base model, plausibility checks.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "sprung/case_file.h"
#include "sprung/case_loader.h"
#include "sprung/errors.h"
#include "sprung/validate/candidates.h"
#include "sprung/validate/diagnose.h"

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
  const ModelFitSummary& w = cands[1];
  const auto v = DecideVerdict(base, ranked, &w, nullptr, o);
  EXPECT_EQ(v.kind, VerdictKind::kOneFound);
  ASSERT_EQ(v.found.size(), 1u);
  EXPECT_EQ(v.found[0], "winner");
  EXPECT_TRUE(v.residual_at_noise);  // 1.015 < 1 + 3 sqrt(2 / 2000) + 0.05
  EXPECT_NE(v.sentence.find("One effect found: winner"), std::string::npos) << v.sentence;
}

TEST(DiagnoseScoring, ImplausibleOrHeldOutFailuresAreNotAccepted) {
  DiagnoseOptions o;
  o.n_eff_ratio = 0.5;
  const auto base = Fit("", 0, 20000, 20000);
  auto implausible = Fit("implausible", 1, 10000, 10000);
  implausible.plausible = false;
  implausible.plausibility_note = "c = 900 N s/m outside [0, 60]";
  const auto overfit = Fit("overfit", 3, 19000, 20100);  // training improves, held-out does not
  const auto ranked = ScoreCandidates(base, {implausible, overfit}, o);
  for (const auto& s : ranked) EXPECT_FALSE(s.accepted) << s.name;
  EXPECT_NE(ranked[0].reason.find("implausible"), std::string::npos) << ranked[0].reason;
  EXPECT_NE(ranked[1].reason.find("held-out"), std::string::npos) << ranked[1].reason;
  const auto v = DecideVerdict(base, ranked, nullptr, nullptr, o);
  EXPECT_EQ(v.kind, VerdictKind::kUnexplained);  // chi2/n = 2 is far above the noise
}

TEST(DiagnoseScoring, NoiseOnlyGivesNoneFound) {
  DiagnoseOptions o;
  o.n_eff_ratio = 0.3;
  const auto base = Fit("", 0, 10020, 10010);
  const auto ranked =
      ScoreCandidates(base, {Fit("a", 1, 10000, 10015), Fit("p", 1, 9990, 10030, true)}, o);
  const auto v = DecideVerdict(base, ranked, nullptr, nullptr, o);
  EXPECT_EQ(v.kind, VerdictKind::kNoneNoise);
  EXPECT_TRUE(v.found.empty());
  EXPECT_NEAR(v.noise_limit_per_n, 1 + 3 * std::sqrt(2.0 / 3000) + 0.05, 1e-12);
}

TEST(DiagnoseScoring, PlaceboCloseToTheWinnerMeansTooWeak) {
  DiagnoseOptions o;
  o.n_eff_ratio = 1.0;
  const auto base = Fit("", 0, 12000, 12000);
  const std::vector<ModelFitSummary> cands = {Fit("physical", 1, 11000, 11000),
                                              Fit("placebo", 1, 11005, 11010, true)};
  const auto ranked = ScoreCandidates(base, cands, o);
  const auto v = DecideVerdict(base, ranked, &cands[0], nullptr, o);
  EXPECT_EQ(v.kind, VerdictKind::kTooWeak);
  EXPECT_NE(v.sentence.find("too weak"), std::string::npos);
}

TEST(DiagnoseScoring, SeveralNeedsTheCombinedFitToBeatTheWinner) {
  DiagnoseOptions o;
  o.n_eff_ratio = 0.5;
  const auto base = Fit("", 0, 40000, 40000);
  const std::vector<ModelFitSummary> cands = {Fit("a", 1, 20000, 20000), Fit("b", 1, 30000, 30000)};
  const auto ranked = ScoreCandidates(base, cands, o);
  auto both = Fit("combined", 2, 10050, 10060);
  const auto v = DecideVerdict(base, ranked, &cands[0], &both, o);
  EXPECT_EQ(v.kind, VerdictKind::kSeveralFound);
  EXPECT_EQ(v.found.size(), 2u);
  auto no_gain = Fit("combined", 2, 19990, 19995);
  const auto v1 = DecideVerdict(base, ranked, &cands[0], &no_gain, o);
  EXPECT_EQ(v1.kind, VerdictKind::kOneFound);
  EXPECT_FALSE(v1.residual_at_noise);  // 2.0 per sample remains
}

TEST(DiagnoseScoring, MismatchedSamplesAreRefused) {
  auto base = Fit("", 0, 100, 100);
  auto c = Fit("c", 1, 90, 90);
  c.n_train = 5;
  EXPECT_THROW(ScoreCandidates(base, {c}, {}), InputError);
}

const std::filesystem::path kHidden =
    std::filesystem::path(SPRUNG_SOURCE_DIR) / "tests/data/validate/hidden/case.toml";

TEST(CandidateLibrary, EveryCandidateWritesACaseTheEngineAccepts) {
  const CaseFile base = CaseFile::Load(kHidden);
  std::vector<std::string> notes;
  const auto lib = BuiltinCandidates(base, &notes);
  std::vector<std::string> names;
  for (const auto& c : lib) names.push_back(c.name);
  for (const char* expected :
       {"tube_stiffness", "spring_lateral_stiffness", "spring_stiffening", "stoppers",
        "bearing_friction", "motor_pulsation", "motor_torque_lag", "crank_unbalance", "oil_damping",
        "sensor_position", "placebo_force_y", "placebo_force_x", "placebo_drift"})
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
