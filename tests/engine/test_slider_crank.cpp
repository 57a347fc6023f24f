// model.md section 8.5: slider-crank kinematics against finite differences and
// the closed forms at top and bottom dead centre.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "sprung/slider_crank.h"
#include "sprung/constants.h"

namespace sprung {
namespace {

using sprung::kPi;

SliderCrankGeometry Geometry(double delta) {
  SliderCrankGeometry g;
  g.eccentricity = 0.00725;
  g.rod_length = 0.035;
  g.pin_offset = delta;
  g.bore = 0.025;
  return g;
}

TEST(SliderCrank, DerivativesMatchCentralDifferences) {
  for (double delta : {0.0, 0.002, -0.003}) {
    const SliderCrankGeometry g = Geometry(delta);
    for (double th = -kPi; th < kPi; th += 0.37) {
      const double h = 1e-5;
      const SliderCrankState s0 = EvalSliderCrank(g, th);
      const SliderCrankState sp = EvalSliderCrank(g, th + h), sm = EvalSliderCrank(g, th - h);
      // Central differences: truncation O(h^2 e) ~ 1e-12 m; round-off ~ 1e-17/h.
      EXPECT_NEAR(s0.ds, (sp.s - sm.s) / (2 * h), 1e-9) << "theta " << th;
      EXPECT_NEAR(s0.dds, (sp.ds - sm.ds) / (2 * h), 1e-9) << "theta " << th;
      EXPECT_NEAR(s0.dds, (sp.s - 2 * s0.s + sm.s) / (h * h), 1e-6) << "theta " << th;
    }
  }
}

TEST(SliderCrank, DeadCentreClosedForms) {
  const SliderCrankGeometry g = Geometry(0.0);
  const double e = g.eccentricity, L = g.rod_length;
  const SliderCrankState tdc = EvalSliderCrank(g, 0.0), bdc = EvalSliderCrank(g, -kPi);
  EXPECT_NEAR(tdc.s, e + L, 1e-15);
  EXPECT_NEAR(bdc.s, L - e, 1e-15);
  EXPECT_NEAR(tdc.ds, 0.0, 1e-15);
  EXPECT_NEAR(bdc.ds, 0.0, 1e-15);
  EXPECT_NEAR(tdc.dds, -e - e * e / L, 1e-15);
  EXPECT_NEAR(bdc.dds, e - e * e / L, 1e-15);
  // Stroke is 2e.
  EXPECT_NEAR(tdc.s - bdc.s, 2 * e, 1e-15);
  // At 90 deg the piston speed factor is -e (pin straight above the axis).
  EXPECT_NEAR(EvalSliderCrank(g, kPi / 2).ds, -e, 1e-15);
}

TEST(SliderCrank, PinOffsetShiftsDeadCentres) {
  // With an offset the stroke is sqrt((L+e)^2 - delta^2) - sqrt((L-e)^2 - delta^2) > 2e.
  const double delta = 0.003;
  const SliderCrankGeometry g = Geometry(delta);
  const double e = g.eccentricity, L = g.rod_length;
  double smax = -1, smin = 1;
  for (int i = 0; i < 200000; ++i) {
    const double s = EvalSliderCrank(g, -kPi + 2 * kPi * i / 200000).s;
    smax = std::max(smax, s);
    smin = std::min(smin, s);
  }
  EXPECT_NEAR(smax, std::sqrt((L + e) * (L + e) - delta * delta), 1e-9);
  EXPECT_NEAR(smin, std::sqrt((L - e) * (L - e) - delta * delta), 1e-9);
  EXPECT_NEAR(g.PistonArea(), kPi * 0.025 * 0.025 / 4, 1e-18);
}

}  // namespace
}  // namespace sprung
