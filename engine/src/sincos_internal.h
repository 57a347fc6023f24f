// sin and cos of one angle together, for the right-hand side's crank angle.
//
// Why by hand: the one sincos per right-hand side (glibc's __sincos_fma) cost
// about 113 instructions of the ~2 660 of a household right-hand side; this
// costs about 45 (callgrind, bench/README.md, sixth pass of issue 16). Eigen
// 3.4 vectorises sin/cos for floats only, Boost.Math has no sin; both
// std::sin/std::cos and this are accurate to about 1 ulp. The algorithm is
// fdlibm's (Sun, also glibc's and musl's): reduction by pi/2 in two parts
// (Cody-Waite, exact for the quadrant counts |x| < 2^20 pi/2 allows: the
// first part pio2_1 has 33 significant bits), then the minimax polynomials
// __kernel_sin / __kernel_cos on [-pi/4, pi/4]. Outside that range (not a
// crank angle of a simulation: 1.6e6 rad) it falls back to std::sin/std::cos.
#pragma once

#include <cmath>

namespace sprung::detail {

/// sin(x) and cos(x), x in rad; within about 1 ulp of 1 (1.1e-16) of
/// std::sin / std::cos, absolutely (near a zero of sin or cos the relative
/// accuracy is less: pi/2 is carried to about 86 bits), tests/engine/test_slider_crank.cpp.
inline void CrankSinCos(double x, double* s, double* c) {
  constexpr double kInvPio2 = 6.36619772367581382433e-01;  // 2 / pi
  constexpr double kPio2_1 = 1.57079632673412561417e+00;   // first 33 bits of pi/2
  constexpr double kPio2_1t = 6.07710050650619224932e-11;  // pi/2 - kPio2_1
  constexpr double kRound = 6755399441055744.0;            // 1.5 * 2^52: round to nearest
  if (!(std::abs(x) < 1.6e6)) {
    *s = std::sin(x);
    *c = std::cos(x);
    return;
  }
  const double fn = (x * kInvPio2 + kRound) - kRound;  // nearest integer to x / (pi/2)
  const int quadrant = static_cast<int>(fn) & 3;
  const double r = (x - fn * kPio2_1) - fn * kPio2_1t;  // in [-pi/4, pi/4]
  const double z = r * r;
  // fdlibm __kernel_sin (y = 0) and __kernel_cos (y = 0).
  constexpr double S1 = -1.66666666666666324348e-01, S2 = 8.33333333332248946124e-03,
                   S3 = -1.98412698298579493134e-04, S4 = 2.75573137070700676789e-06,
                   S5 = -2.50507602534068634195e-08, S6 = 1.58969099521155010221e-10;
  constexpr double C1 = 4.16666666666666019037e-02, C2 = -1.38888888888741095749e-03,
                   C3 = 2.48015872894767294178e-05, C4 = -2.75573143513906633035e-07,
                   C5 = 2.08757232129817482790e-09, C6 = -1.13596475577881948265e-11;
  const double sin_r = r + r * z * (S1 + z * (S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)))));
  const double hz = 0.5 * z, w = 1.0 - hz;
  const double cos_r =
      w + (((1.0 - w) - hz) + z * z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6))))));
  switch (quadrant) {
    case 0: *s = sin_r; *c = cos_r; break;
    case 1: *s = cos_r; *c = -sin_r; break;
    case 2: *s = -sin_r; *c = -cos_r; break;
    default: *s = -cos_r; *c = sin_r; break;
  }
}

}  // namespace sprung::detail
