// study::ComputeCaseGap (the library call of `sprung gap`) on the household
// case: the minimum gap and its responses agree, the envelope offset by the
// safety margin lies outside the envelope, the shell gap map has the asked
// grid and its smallest cell is not below the exact minimum; a case without
// meshes and bad options are refused.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>

#include "sprung/case_file.h"
#include "sprung/errors.h"
#include "sprung/study/case_gap.h"

namespace sprung::study {
namespace {

namespace fs = std::filesystem;

TEST(CaseGap, HouseholdGapResponsesEnvelopeAndMapAgree) {
  const CaseFile file = CaseFile::Load(fs::path(SPRUNG_SOURCE_DIR) / "cases/household-r600a/case.toml");
  CaseGapOptions o;
  o.map_azimuth_bins = 36;
  o.map_height_bins = 12;
  int progress_lines = 0;
  o.progress = [&](std::string_view) { ++progress_lines; };
  const CaseGapResult r = ComputeCaseGap(file, o);
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_EQ(progress_lines, 1);
  EXPECT_EQ(r.case_name, "household-r600a");
  EXPECT_GT(r.poses, 100u);
  EXPECT_FALSE(r.gap.penetration);
  // A few millimetres between pump unit and shell, above the 3 mm margin.
  EXPECT_GT(r.gap.min_gap_m, r.meshes.safety_margin_m);
  EXPECT_LT(r.gap.min_gap_m, 0.03);
  double gap_min_mm = NAN, margin_mm = NAN;
  for (const auto& resp : r.responses) {
    if (resp.name == "gap_min_mm") gap_min_mm = resp.value;
    if (resp.name == "gap_margin_mm") margin_mm = resp.value;
  }
  EXPECT_DOUBLE_EQ(gap_min_mm, r.gap.min_gap_m * 1e3);
  EXPECT_NEAR(margin_mm, (r.gap.min_gap_m - r.meshes.safety_margin_m) * 1e3, 1e-9);
  EXPECT_FALSE(r.envelope.mesh.faces.empty());
  EXPECT_NEAR(r.envelope_offset.offset_m - r.envelope.offset_m, r.meshes.safety_margin_m, 1e-9);
  ASSERT_EQ(r.map.azimuth_deg.size(), 36u);
  ASSERT_EQ(r.map.height_mm.size(), 12u);
  ASSERT_EQ(r.map.gap_mm.size(), 36u * 12u);
  double map_min = HUGE_VAL;
  for (double g : r.map.gap_mm)
    if (std::isfinite(g)) map_min = std::min(map_min, g);
  EXPECT_GE(map_min, r.gap.min_gap_m * 1e3 - 1e-6);  // interpolated: never below the minimum
}

TEST(CaseGap, RefusesACaseWithoutMeshesAndBadOptions) {
  const CaseFile no_meshes =
      CaseFile::Load(fs::path(SPRUNG_SOURCE_DIR) / "tests/data/validate/hidden/case.toml");
  try {
    ComputeCaseGap(no_meshes);
    FAIL() << "no exception";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no [meshes] table"), std::string::npos) << e.what();
  }
  CaseGapOptions o;
  o.envelope = "hull";
  EXPECT_THROW(o.Validate(), InputError);
}

}  // namespace
}  // namespace sprung::study
