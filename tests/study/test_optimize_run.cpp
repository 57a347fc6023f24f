// The steps of `sprung optimize` around the solve (study/optimize_run.h) on
// the quick two-variable household problem (shell semi-axes a, b): the exact
// mesh gap of a design against its smooth estimate, the optimised case
// document, the constraints reported at their bounds when the solver gives no
// multipliers, and the Pareto options.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "sprung/errors.h"
#include "sprung/study/optimize_run.h"

namespace sprung::study {
namespace {

namespace fs = std::filesystem;

const fs::path kOptimizeRunCase = fs::path(SPRUNG_SOURCE_DIR) / "cases" / "household-r600a-optim";

const OptimizeModel& QuickModel() {
  static const OptimizeModel model(kOptimizeRunCase, "", kOptimizeRunCase / "variables_quick.csv", OptimizeSettings{});
  return model;
}

TEST(OptimizeRun, ExactGapOfTheBaseDesignIsCloseToItsSmoothEstimate) {
  const OptimizeModel& m = QuickModel();
  const std::vector<double> x0 = m.MakeProblem().InitialPoint();
  const ExactGap e = ComputeExactGap(m, x0);
  ASSERT_TRUE(e.ok) << e.message;
  EXPECT_FALSE(e.shell.faces.empty());
  EXPECT_FALSE(e.gap.penetration);
  const DesignReport d = m.Evaluate(x0);
  ASSERT_TRUE(d.ok) << d.message;
  const double smooth_mm = MinGap(d), exact_mm = e.gap.min_gap_m * 1e3;
  std::cout << "[ optimize ] base design: smooth gap " << smooth_mm << " mm, exact " << exact_mm
            << " mm\n";
  EXPECT_GT(exact_mm, 0.0);
  // The smooth sector estimate follows the mesh distance to a fraction of a millimetre (measured 8.212 vs 8.216 mm).
  EXPECT_NEAR(smooth_mm, exact_mm, 0.5);
  EXPECT_TRUE(std::isnan(MinGap(DesignReport{})));
}

TEST(OptimizeRun, OptimisedCaseHasTheNewShellAndAbsoluteDataPaths) {
  const OptimizeModel& m = QuickModel();
  const CaseFile c = OptimisedCase(m, m.MakeProblem().InitialPoint(), "shell_optimum.off");
  EXPECT_EQ(c.Get("meshes.shell"), "shell_optimum.off");
  EXPECT_EQ(c.Get("meshes.unit"), "1 mm");
  const fs::path pump = c.Get("meshes.pump_unit");
  EXPECT_TRUE(pump.is_absolute()) << pump;
  EXPECT_TRUE(fs::exists(pump)) << pump;
}

TEST(OptimizeRun, ConstraintsAtTheirBoundsAreNamedWithoutMultipliers) {
  const optim::Problem p = QuickModel().MakeProblem();
  ASSERT_GE(p.m(), 2u);
  const auto& c0 = p.constraints()[0];
  ASSERT_TRUE(std::isfinite(c0.lower));
  optim::Result r;
  r.g.assign(p.m(), c0.lower + 100.0);  // far from every bound
  r.g[0] = c0.lower;                    // at the gap margin
  AddConstraintsAtBounds(p, &r);
  ASSERT_EQ(r.active.size(), 1u);
  EXPECT_EQ(r.active[0].name, c0.name);
  EXPECT_TRUE(r.active[0].at_lower);
  EXPECT_NE(r.active[0].sentence.find("did not converge"), std::string::npos);
  // A result that has its active set (multipliers) is left alone.
  AddConstraintsAtBounds(p, &r);
  EXPECT_EQ(r.active.size(), 1u);
}

TEST(OptimizeRun, ParetoOptionsAreChecked) {
  ParetoOptions o;
  o.kind = "gap";
  EXPECT_NO_THROW(o.Validate());
  o.points = 1;
  EXPECT_THROW(o.Validate(), InputError);
  o.points = 5;
  o.kind = "volume";
  EXPECT_THROW(o.Validate(), InputError);
  o.kind = "force";
  o.range = std::make_pair(3.0, 2.0);
  EXPECT_THROW(o.Validate(), InputError);
}

}  // namespace
}  // namespace sprung::study
