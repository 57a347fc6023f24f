// Tests for piecewise-linear tables (sprung/table1d.h).
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "expect_error.h"
#include "sprung/errors.h"
#include "sprung/table1d.h"

namespace sprung {
namespace {

using test::ErrorOf;

using Ex = Table1D::Extrapolation;

// y = force in N against deflection in m: 0 -> 0, 0.01 -> 50, 0.02 -> 150.
Table1D ForceLaw(Ex e) { return Table1D({0.0, 0.01, 0.02}, {0.0, 50.0, 150.0}, e, "law"); }


TEST(Table1D, InterpolatesAndHitsKnots) {
  const Table1D t = ForceLaw(Ex::kLinear);
  EXPECT_DOUBLE_EQ(t(0.0), 0.0);
  EXPECT_DOUBLE_EQ(t(0.01), 50.0);
  EXPECT_DOUBLE_EQ(t(0.02), 150.0);
  EXPECT_NEAR(t(0.005), 25.0, 1e-12);
  EXPECT_NEAR(t(0.015), 100.0, 1e-12);
  EXPECT_NEAR(t.Slope(0.005), 5000.0, 1e-9);
  EXPECT_NEAR(t.Slope(0.015), 10000.0, 1e-9);
  EXPECT_NEAR(t.Slope(0.01), 10000.0, 1e-9);  // right-hand segment at a knot
  EXPECT_NEAR(t.Slope(0.02), 10000.0, 1e-9);  // last segment at the end
}

TEST(Table1D, LinearExtrapolation) {
  const Table1D t = ForceLaw(Ex::kLinear);
  EXPECT_NEAR(t(-0.01), -50.0, 1e-12);
  EXPECT_NEAR(t(0.03), 250.0, 1e-12);
  EXPECT_NEAR(t.Slope(-1.0), 5000.0, 1e-9);
  EXPECT_NEAR(t.Slope(1.0), 10000.0, 1e-9);
}

TEST(Table1D, Clamp) {
  const Table1D t = ForceLaw(Ex::kClamp);
  EXPECT_DOUBLE_EQ(t(-1.0), 0.0);
  EXPECT_DOUBLE_EQ(t(1.0), 150.0);
  EXPECT_DOUBLE_EQ(t.Slope(-1.0), 0.0);
  EXPECT_DOUBLE_EQ(t.Slope(1.0), 0.0);
  EXPECT_NEAR(t.Integral(0.03), 1.25 + 150.0 * 0.01, 1e-12);
  EXPECT_NEAR(t.Integral(-0.01), 0.0, 1e-15);
}

TEST(Table1D, IntegralExactIncludingExtrapolation) {
  const Table1D t = ForceLaw(Ex::kLinear);
  // Segment 1: 0.5*50*0.01 = 0.25 J, segment 2: 0.5*(50+150)*0.01 = 1.0 J.
  EXPECT_NEAR(t.Integral(0.0), 0.0, 1e-15);
  EXPECT_NEAR(t.Integral(0.01), 0.25, 1e-14);
  EXPECT_NEAR(t.Integral(0.02), 1.25, 1e-14);
  EXPECT_NEAR(t.Integral(0.005), 0.5 * 25.0 * 0.005, 1e-14);
  // Beyond the right end the line y = 150 + 1e4 (x - 0.02): exact integral.
  const double h = 0.01;
  EXPECT_NEAR(t.Integral(0.03), 1.25 + 150.0 * h + 0.5 * 1e4 * h * h, 1e-12);
  // Left of the start, y = 5000 x: integral from 0 to -0.01 = 0.5*5000*1e-4 (sign: positive,
  // since both the interval and y are negative).
  EXPECT_NEAR(t.Integral(-0.01), 0.25, 1e-14);
  // Derivative of the integral is the table (central difference).
  for (double x : {-0.013, 0.004, 0.012, 0.027}) {
    const double d = 1e-7;
    EXPECT_NEAR((t.Integral(x + d) - t.Integral(x - d)) / (2 * d), t(x), 1e-5) << x;
  }
}

TEST(Table1D, Periodic) {
  // A sawtooth-like periodic map over [-180, 180] (degrees as plain numbers).
  const Table1D t({-180.0, 0.0, 90.0, 180.0}, {1.0, 3.0, 2.0, 1.0}, Ex::kPeriodic, "map");
  EXPECT_NEAR(t(-90.0), 2.0, 1e-12);
  EXPECT_NEAR(t(-90.0 + 360.0), 2.0, 1e-12);
  EXPECT_NEAR(t(-90.0 - 3 * 360.0), 2.0, 1e-12);
  EXPECT_NEAR(t(180.0), 1.0, 1e-12);
  EXPECT_NEAR(t(540.0), 1.0, 1e-12);
  EXPECT_NEAR(t(45.0 + 7200.0), 2.5, 1e-9);
  EXPECT_NEAR(t.Slope(45.0 + 360.0), -1.0 / 90.0, 1e-12);
  // One period integrates to 0.5*(1+3)*180 + 0.5*(3+2)*90 + 0.5*(2+1)*90 = 720.
  EXPECT_NEAR(t.Integral(180.0), 720.0, 1e-9);
  EXPECT_NEAR(t.Integral(180.0 + 2 * 360.0), 3 * 720.0, 1e-9);
  EXPECT_NEAR(t.Integral(-180.0 - 360.0), -720.0, 1e-9);
  EXPECT_NEAR(t.Integral(0.0 + 360.0), 720.0 + 360.0, 1e-9);
  // Continuity of the integral across a period boundary.
  EXPECT_NEAR(t.Integral(180.0 - 1e-9), t.Integral(180.0 + 1e-9), 1e-6);
}

TEST(Table1D, Errors) {
  const std::string order = ErrorOf([] {
    Table1D({0.0, 1.0, 1.0, 2.0}, {0, 1, 2, 3}, Ex::kLinear, "motor torque");
  });
  EXPECT_NE(order.find("motor torque"), std::string::npos) << order;
  EXPECT_NE(order.find("x[2] = 1 <= x[1] = 1"), std::string::npos) << order;
  EXPECT_NE(ErrorOf([] {
              Table1D({0.0, 2.0, 1.0}, {0, 1, 2}, Ex::kLinear, "t");
            }).find("x[2]"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] {
              Table1D({0.0, 1.0}, {0.0}, Ex::kLinear, "t");
            }).find("same length"),
            std::string::npos);
  EXPECT_THROW(Table1D({0.0}, {0.0}, Ex::kLinear, "t"), InputError);
  EXPECT_THROW(Table1D({}, {}, Ex::kLinear, "t"), InputError);
  EXPECT_THROW(Table1D({0.0, NAN}, {0.0, 1.0}, Ex::kLinear, "t"), InputError);
  EXPECT_THROW(Table1D({0.0, 1.0}, {0.0, INFINITY}, Ex::kLinear, "t"), InputError);
  // Periodic table whose end does not match its start.
  EXPECT_NE(ErrorOf([] {
              Table1D({0.0, 1.0, 2.0}, {0.0, 1.0, 2.0}, Ex::kPeriodic, "pmap");
            }).find("periodic"),
            std::string::npos);
}

TEST(Table1D, EmptyAndNan) {
  const Table1D empty;
  EXPECT_TRUE(empty.empty());
  EXPECT_TRUE(std::isnan(empty(1.0)));
  const Table1D t = ForceLaw(Ex::kLinear);
  EXPECT_TRUE(std::isnan(t(NAN)));
  EXPECT_TRUE(std::isnan(t.Integral(NAN)));
}

}  // namespace
}  // namespace sprung
