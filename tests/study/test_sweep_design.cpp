// study::MakeSweepDesign and study::SweepEvaluator (the design and the runs
// of `sprung sweep`) on the household case: a sampled factor sheet maps the
// unit design into each factor's range; a key that does not exist or a range
// end without a valid model is refused when the sheet is read; a design
// point runs to the study's responses, an invalid combination is a failed
// run with NaN responses.
#include <gtest/gtest.h>

#include <algorithm>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "sprung/errors.h"
#include "sprung/study/sweep_design.h"

namespace sprung::study {
namespace {

namespace fs = std::filesystem;

const CaseStudy& SweepDesignStudy() {
  static const CaseStudy s(fs::path(SPRUNG_SOURCE_DIR) / "cases/household-r600a", false);
  return s;
}

fs::path Sheet(const std::string& name, const std::string& text) {
  const fs::path p = fs::temp_directory_path() /
                     ("sprung_sweep_design_" + std::to_string(getpid()) + "_" + name + ".csv");
  std::ofstream(p) << text;
  return p;
}

doe::DesignOptions Maximin(std::size_t runs) {
  doe::DesignOptions o;
  o.sampler = "maximin";
  o.runs = runs;
  o.seed = 3;
  return o;
}

TEST(SweepDesign, FactorSheetSampledIntoItsRangesAndRun) {
  const fs::path sheet = Sheet("ok",
                               "name,key,distribution,low,high,unit\n"
                               "k_axial,spring_law.axial.k,uniform,3.5,6.5,N/mm\n"
                               "torque_scale,motor.torque_scale,uniform,0.8,1.2,\n");
  const SweepDesign d = MakeSweepDesign(SweepDesignStudy(), sheet, "", "", Maximin(5));
  ASSERT_EQ(d.factors.size(), 2u);
  ASSERT_EQ(d.unit_design.size(), 5u);
  ASSERT_EQ(d.design.size(), 5u);
  for (std::size_t k = 0; k < d.design.size(); ++k) {
    const double k_axial = d.design.rows[k][0].value, scale = d.design.rows[k][1].value;
    // Uniform: low + u (high - low), in the sheet's unit.
    EXPECT_NEAR(k_axial, 3.5 + 3.0 * d.unit_design[k][0], 1e-9);
    EXPECT_NEAR(scale, 0.8 + 0.4 * d.unit_design[k][1], 1e-9);
  }
  const doe::EvaluateFn run = SweepEvaluator(SweepDesignStudy(), d.design);
  const doe::RunResult r = run(d.design.run_ids[0], d.design.rows[0]);
  EXPECT_EQ(r.status, "ok") << r.message;
  // The values alone, in the order of the study's response names.
  const std::vector<std::string>& names = SweepDesignStudy().response_names();
  EXPECT_TRUE(r.responses.empty());
  ASSERT_EQ(r.values.size(), names.size());
  const auto stress = std::find(names.begin(), names.end(), "spring_stress_max_MPa");
  ASSERT_NE(stress, names.end());
  EXPECT_GT(r.values[static_cast<std::size_t>(stress - names.begin())], 0.0);
  fs::remove(sheet);
}

TEST(SweepDesign, BadKeysRangesAndSheetChoiceAreRefused) {
  auto message = [](const fs::path& sheet) {
    try {
      MakeSweepDesign(SweepDesignStudy(), sheet, "", "", Maximin(4));
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  const fs::path typo = Sheet("typo", "name,key,distribution,low,high,unit\n"
                                      "k,spring_law.axial.kk,uniform,3.5,6.5,N/mm\n");
  EXPECT_NE(message(typo).find("spring_law.axial.kk"), std::string::npos) << message(typo);
  // A negative spring rate at the low end: the model refuses it when the sheet is read.
  const fs::path range = Sheet("range", "name,key,distribution,low,high,unit\n"
                                        "k,spring_law.axial.k,uniform,-1,6.5,N/mm\n");
  EXPECT_NE(message(range), "no exception");
  EXPECT_THROW(MakeSweepDesign(SweepDesignStudy(), "", "", "", Maximin(4)), InputError);
  EXPECT_THROW(MakeSweepDesign(SweepDesignStudy(), typo, range, "", Maximin(4)), InputError);
  fs::remove(typo);
  fs::remove(range);
}

}  // namespace
}  // namespace sprung::study
