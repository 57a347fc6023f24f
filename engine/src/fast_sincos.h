// sin and cos of one angle together, for the crank angle of every right-hand
// side (kinematics.cpp).
//
// Why not std::sin / std::cos (glibc's sincos): it costs ~140 instructions per
// call at the crank angles of an event (|theta| up to ~500 rad: its reduction
// for |x| > 0.86 and its correction terms), about 6 % of a right-hand side,
// and it is a call on the right-hand side's critical path (callgrind,
// bench/README.md "Issue 16, eighth pass"). Eigen 3.4.0 has a vectorised sin
// for float only, and no SLEEF is installed. Here: the Cody-Waite reduction
// by pi/2 in two parts and the fdlibm kernels (FreeBSD k_sin.c / k_cos.c, the
// same minimax polynomials on [-pi/4, pi/4], without their tail term), ~60
// instructions. Error within a couple of ulp of the correctly rounded values
// for |x| < 1e5 rad (tested against std::sin / std::cos in test_slider_crank);
// beyond that, and for NaN, it falls back to the library.
//
// The polynomial coefficients and the reduction constants are fdlibm's:
// Copyright (C) 1993 by Sun Microsystems, Inc. All rights reserved.
// Developed at SunPro, a Sun Microsystems, Inc. business. Permission to use,
// copy, modify, and distribute this software is freely granted, provided
// that this notice is preserved.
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
  constexpr double kInvPio2 = 6.36619772367581382433e-01;
  constexpr double kShift = 6755399441055744.0;  // 1.5 * 2^52
  constexpr double kPio2Hi = 1.57079632673412561417e+00;  // first 33 bits of pi/2
  constexpr double kPio2Lo = 6.07710050650619224932e-11;  // pi/2 - kPio2Hi
  const double fn = (x * kInvPio2 + kShift) - kShift;
  const long n = static_cast<long>(fn);
  // |n| < 2^17: fn * kPio2Hi is exact (33 + 17 bits) and so is the
  // subtraction; one rounding in the second term.
  const double r = (x - fn * kPio2Hi) - fn * kPio2Lo;  // |r| <= ~pi/4
  const double z = r * r, w = z * z;
  // fdlibm __kernel_sin / __kernel_cos coefficients.
  constexpr double S1 = -1.66666666666666324348e-01, S2 = 8.33333333332248946124e-03,
                   S3 = -1.98412698298579493134e-04, S4 = 2.75573137070700676789e-06,
                   S5 = -2.50507602534068634195e-08, S6 = 1.58969099521155010221e-10;
  constexpr double C1 = 4.16666666666666019037e-02, C2 = -1.38888888888741095749e-03,
                   C3 = 2.48015872894767294178e-05, C4 = -2.75573143513906633035e-07,
                   C5 = 2.08757232129817482790e-09, C6 = -1.13596475577881948265e-11;
  const double ps = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
  const double s = r + z * r * (S1 + z * ps);
  const double pc = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
  const double hz = 0.5 * z, one_hz = 1.0 - hz;
  const double c = one_hz + (((1.0 - one_hz) - hz) + z * pc);
  switch (n & 3) {
    case 0: sin_x = s; cos_x = c; break;
    case 1: sin_x = c; cos_x = -s; break;
    case 2: sin_x = -s; cos_x = -c; break;
    default: sin_x = -c; cos_x = s; break;
  }
}

}  // namespace sprung::detail
