// study::RunDiagnosis (the library call of `sprung diagnose`) on the short
// household case: bench data with a hidden oil damping of 20 N s/m; the
// forward selection over oil damping, tube stiffness and a placebo accepts
// the damping alone, fits it near the truth, brings the held-out error to
// the noise and gives the lines to add and the case with the effect.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "sprung/errors.h"
#include "sprung/study/diagnose_run.h"
#include "sprung/validate/synth_case.h"

namespace sprung::study {
namespace {

namespace fs = std::filesystem;

const fs::path kHiddenCase = fs::path(SPRUNG_SOURCE_DIR) / "tests/data/validate/hidden/case.toml";

TEST(DiagnoseRun, HiddenOilDampingIsTheOneEffectFound) {
  std::ifstream in(kHiddenCase);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string truth =
      ss.str() + "\n[oil_damping]\npoint = \"[8, 0, -45] mm\"\nc = \"20 N s/m\"\n";
  validate::SynthCaseOptions so;
  so.seed = 3;
  const fs::path bench =
      fs::temp_directory_path() / ("sprung_diagnose_run_" + std::to_string(getpid()) + ".csv");
  validate::WriteMeasurement(bench, validate::SynthesizeCase(CaseFile::Parse(truth, kHiddenCase), so));

  validate::FitSetupOptions fo;
  fo.rtol = 1e-7;  // as sprung diagnose
  const validate::FitSetup setup = validate::PrepareFit(kHiddenCase, bench, fo);
  DiagnoseRunOptions o;
  o.candidates = {"oil_damping", "tube_stiffness", "placebo_force_y"};
  int lines = 0;
  o.progress = [&](const std::string&) { ++lines; };
  const DiagnoseRun d = RunDiagnosis(setup, o);

  EXPECT_EQ(d.library.size(), 3u);
  EXPECT_GE(lines, 4);  // the summary, then one line per candidate fit
  EXPECT_EQ(validate::VerdictName(d.selection.verdict.kind), "one effect found") << d.sentence;
  ASSERT_EQ(d.selection.accepted.size(), 1u);
  EXPECT_EQ(d.selection.accepted[0], "oil_damping");
  ASSERT_EQ(d.accepted.size(), 1u);
  EXPECT_EQ(d.accepted[0]->name, "oil_damping");
  ASSERT_NE(d.final_run, nullptr);
  EXPECT_EQ(&d.RunAt(0, "oil_damping"), d.final_run);
  // c (translational) first, then c_rotational; the truth is 20 N s/m.
  const auto& x = d.final_run->outcome.fit.x;
  ASSERT_GE(x.size(), 1u);
  EXPECT_NEAR(x[0], 20.0, 2.0);
  EXPECT_TRUE(d.selection.verdict.residual_at_noise);
  ASSERT_TRUE(d.final_residuals.ok);
  ASSERT_TRUE(d.base_residuals.ok);
  double chi2_base = 0, chi2_final = 0;
  for (double v : d.base_residuals.holdout) chi2_base += v * v;
  for (double v : d.final_residuals.holdout) chi2_final += v * v;
  EXPECT_LT(chi2_final, 0.75 * chi2_base);
  EXPECT_EQ(d.effects_label, "oil_damping");
  EXPECT_NE(d.add_text.find("[oil_damping]"), std::string::npos) << d.add_text;
  ASSERT_TRUE(d.case_with_effects.has_value());
  EXPECT_TRUE(d.case_with_effects->Exists("oil_damping.c"));
  EXPECT_NE(d.sentence.find("oil_damping"), std::string::npos) << d.sentence;
  fs::remove(bench);
}

TEST(DiagnoseRun, UnknownCandidateIsRefused) {
  validate::SynthCaseOptions so;
  so.seed = 4;
  const fs::path bench =
      fs::temp_directory_path() / ("sprung_diagnose_run_bad_" + std::to_string(getpid()) + ".csv");
  validate::WriteMeasurement(bench, validate::SynthesizeCase(CaseFile::Load(kHiddenCase), so));
  const validate::FitSetup setup = validate::PrepareFit(kHiddenCase, bench, {});
  DiagnoseRunOptions o;
  o.candidates = {"oil_dampin"};
  EXPECT_THROW(RunDiagnosis(setup, o), InputError);
  fs::remove(bench);
}

}  // namespace
}  // namespace sprung::study
