// sin and cos of one angle together, for the crank angle of every right-hand
// side (kinematics.cpp).
//
// Why not std::sin / std::cos (glibc's sincos): it costs ~140 instructions per
// call at the crank angles of an event (|theta| up to ~500 rad: its reduction
// for |x| > 0.86 and its correction terms), about 6 % of a right-hand side,
// and it is a call on the right-hand side's critical path (callgrind,
// bench/README.md "Issue 16, eighth pass"). Eigen 3.4.0 has a vectorised sin
// for float only, and no SLEEF is installed. Written here from the textbook,
// not copied from a library: the angle is reduced by pi/2 in two parts
// (Cody and Waite), r = x - n pi/2 with |r| <= pi/4, and sin r, cos r are their
// Taylor series to r^15 and r^16, about 60 instructions inline. The first
// omitted terms, r^17/17! and r^18/18!, are below 5e-17 at |r| = pi/4, i.e.
// under half an ulp of the results there, so the error is that of the Horner evaluation: within a couple
// of ulp of the correctly rounded values for |x| < 1e5 rad (tested against
// std::sin / std::cos in test_slider_crank). Beyond that, and for NaN and
// infinities, it falls back to the library.
#pragma once

#include <cmath>

namespace sprung::detail {

/// sin(x) and cos(x) (x in rad) to a few ulp; see the file comment.
inline void CrankSinCos(double x, double& sin_x, double& cos_x) {
  if (!(std::abs(x) < 1e5)) {  // also NaN and infinities
    sin_x = std::sin(x);
    cos_x = std::cos(x);
    return;
  }
  // n = nearest integer to x / (pi/2), by the 1.5 * 2^52 shift (exact in
  // round-to-nearest; no SSE4.1 round instruction in the baseline target).
  constexpr double kTwoOverPi = 0.63661977236758134308;  // 2 / pi
  constexpr double kShift = 6755399441055744.0;          // 1.5 * 2^52
  // pi/2 in two parts: kHalfPiHi holds its first 33 significant bits, so that
  // fn * kHalfPiHi is exact for |fn| < 2^20; kHalfPiLo = pi/2 - kHalfPiHi.
  constexpr double kHalfPiHi = 1.57079632673412561417;
  constexpr double kHalfPiLo = 6.07710050650619224932e-11;
  const double fn = (x * kTwoOverPi + kShift) - kShift;
  const long n = static_cast<long>(fn);
  // |n| < 2^17: fn * kHalfPiHi is exact and so is the subtraction; one
  // rounding in the second term.
  const double r = (x - fn * kHalfPiHi) - fn * kHalfPiLo;  // |r| <= ~pi/4
  const double z = r * r;
  // Taylor coefficients (-1)^k / (2k+1)! and (-1)^k / (2k)!, rounded once each.
  constexpr double S1 = -1.0 / 6.0, S2 = 1.0 / 120.0, S3 = -1.0 / 5040.0, S4 = 1.0 / 362880.0,
                   S5 = -1.0 / 39916800.0, S6 = 1.0 / 6227020800.0,
                   S7 = -1.0 / 1307674368000.0;
  constexpr double C1 = -1.0 / 2.0, C2 = 1.0 / 24.0, C3 = -1.0 / 720.0, C4 = 1.0 / 40320.0,
                   C5 = -1.0 / 3628800.0, C6 = 1.0 / 479001600.0, C7 = -1.0 / 87178291200.0,
                   C8 = 1.0 / 20922789888000.0;
  const double s =
      r + r * z * (S1 + z * (S2 + z * (S3 + z * (S4 + z * (S5 + z * (S6 + z * S7))))));
  const double c =
      1.0 + z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * (C6 + z * (C7 + z * C8)))))));
  switch (n & 3) {
    case 0: sin_x = s; cos_x = c; break;
    case 1: sin_x = c; cos_x = -s; break;
    case 2: sin_x = -s; cos_x = -c; break;
    default: sin_x = -c; cos_x = s; break;
  }
}

}  // namespace sprung::detail
