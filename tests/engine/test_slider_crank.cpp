// model.md section 8.5: slider-crank kinematics against finite differences and
// the closed forms at top and bottom dead centre.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "fast_sincos.h"
#include "sprung/constants.h"
#include "sprung/slider_crank.h"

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

// The right-hand side's sin/cos of the crank angle (fast_sincos.h) against the
// library's: within about one ulp of 1 in absolute terms everywhere (near the
// zeros the reduction's absolute error, < 1e-22 rad, is what is left) and
// within 2 ulp of the value away from the zeros, over the crank angles of long
// events (|theta| up to 1e4 rad), at the quadrant boundaries, and through the
// library beyond 1e5 rad and for NaN.
TEST(SliderCrank, CrankSinCosMatchesLibrary) {
  double worst_abs = 0.0, worst_ulp = 0.0;
  const auto check = [&](double x) {
    double s, c;
    detail::CrankSinCos(x, s, c);
    const double rs = std::sin(x), rc = std::cos(x);
    worst_abs = std::max({worst_abs, std::abs(s - rs), std::abs(c - rc)});
    for (const auto& [v, r] : {std::pair{s, rs}, std::pair{c, rc}}) {
      if (std::abs(r) < 1e-3) continue;
      const double ulp = std::nextafter(std::abs(r), 2.0) - std::abs(r);
      worst_ulp = std::max(worst_ulp, std::abs(v - r) / ulp);
    }
  };
  for (double x = -1000.0; x <= 1000.0; x += 0.0137) check(x);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1e4, 1e4);
  for (int i = 0; i < 200000; ++i) check(u(rng));
  for (int k = -4000; k <= 4000; ++k) {
    const double x = k * (kPi / 4);
    check(x);
    check(std::nextafter(x, 1e9));
    check(std::nextafter(x, -1e9));
  }
  EXPECT_LT(worst_abs, 2.5e-16);
  EXPECT_LE(worst_ulp, 2.0);
  for (double x : {2e5, -3.3e6, 1e300}) {
    double s, c;
    detail::CrankSinCos(x, s, c);
    EXPECT_EQ(s, std::sin(x));
    EXPECT_EQ(c, std::cos(x));
  }
  double s, c;
  detail::CrankSinCos(std::numeric_limits<double>::quiet_NaN(), s, c);
  EXPECT_TRUE(std::isnan(s) && std::isnan(c));
}

}  // namespace
}  // namespace sprung
