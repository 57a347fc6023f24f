// model.md section 8.5: slider-crank kinematics against finite differences and
// the closed forms at top and bottom dead centre.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "sincos_internal.h"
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

// The right-hand side's inline sin/cos of the crank angle (fdlibm's kernels)
// against the C library's, over the crank angles of long runs in both
// directions, on the quadrant edges and beyond its range.
TEST(SliderCrank, CrankSinCosMatchesTheLibrary) {
  double worst_s = 0.0, worst_c = 0.0, worst_unit = 0.0;
  int bit_equal = 0, n = 0;
  auto check = [&](double x) {
    double s, c;
    detail::CrankSinCos(x, &s, &c);
    worst_s = std::max(worst_s, std::abs(s - std::sin(x)));
    worst_c = std::max(worst_c, std::abs(c - std::cos(x)));
    worst_unit = std::max(worst_unit, std::abs(s * s + c * c - 1.0));
    bit_equal += s == std::sin(x) && c == std::cos(x);
    ++n;
  };
  for (int i = -400000; i <= 400000; ++i) check(i * 2.5e-3 + 1e-7 * (i % 7));  // +-1000 rad
  for (int q = -2000; q <= 2000; ++q)
    for (double dx : {-1e-9, 0.0, 1e-9}) check(q * kPi / 4 + dx);  // quadrant edges, zeros
  for (double x : {0.0, -0.0, 1e-300, -1e-20, 1e6, -1.5e6, 2e6, -3e7}) check(x);
  std::printf("CrankSinCos on %d angles: |sin err| %.3g, |cos err| %.3g, |s^2 + c^2 - 1| %.3g, "
              "%.1f %% bit-equal to the library\n",
              n, worst_s, worst_c, worst_unit, 100.0 * bit_equal / n);
  // 1 ulp of 1 is 2.2e-16: within about an ulp of a correctly rounded result.
  EXPECT_LE(worst_s, 2.3e-16);
  EXPECT_LE(worst_c, 2.3e-16);
  EXPECT_LE(worst_unit, 4.5e-16);
  // Near a zero the accuracy is absolute (pi/2 is carried to about 86 bits
  // in the reduction, fdlibm's medium case without its third part): cos of
  // the double nearest pi/2 is 6.1232339957e-17, here within 1e-26 of it.
  double s, c;
  detail::CrankSinCos(kPi / 2, &s, &c);
  EXPECT_EQ(s, 1.0);
  EXPECT_NEAR(c, 6.123233995736766e-17, 1e-26);
}

}  // namespace
}  // namespace sprung
