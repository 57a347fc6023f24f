// Cubic Hermite interpolation between two accepted integrator steps, from the
// values x and rates v at both ends: used to find peaks between steps without
// extra right-hand-side evaluations (O(h^4) accurate).
#pragma once

#include <cmath>

namespace sprung {

/// Value at tq in [t0, t1] of the cubic Hermite interpolant (x0, v0), (x1, v1).
inline double HermiteValue(double t0, double t1, double x0, double x1, double v0, double v1,
                           double tq) {
  const double h = t1 - t0, s = (tq - t0) / h, s2 = s * s, s3 = s2 * s;
  return (2 * s3 - 3 * s2 + 1) * x0 + (s3 - 2 * s2 + s) * h * v0 + (-2 * s3 + 3 * s2) * x1 +
         (s3 - s2) * h * v1;
}

/// Extremum of the interpolant when the rate changes sign inside (t0, t1):
/// writes its value (and time, if t_ext is not null) and returns true.
inline bool HermiteExtremum(double t0, double t1, double x0, double x1, double v0, double v1,
                            double* x_ext, double* t_ext = nullptr) {
  if (!(v0 * v1 < 0.0)) return false;
  const double h = t1 - t0;
  if (!(h > 0)) return false;
  // dx/ds = a s^2 + b s + c for s in [0, 1].
  const double a = 6 * x0 + 3 * h * v0 - 6 * x1 + 3 * h * v1;
  const double b = -6 * x0 - 4 * h * v0 + 6 * x1 - 2 * h * v1;
  const double c = h * v0;
  double s;
  if (std::abs(a) < 1e-300) {
    s = -c / b;
  } else {
    const double disc = b * b - 4 * a * c;
    if (disc < 0) return false;
    const double sq = std::sqrt(disc);
    const double q = -0.5 * (b + (b >= 0 ? sq : -sq));
    const double r1 = q / a, r2 = q != 0 ? c / q : -1.0;
    s = (r1 >= 0 && r1 <= 1) ? r1 : r2;
  }
  if (!(s >= 0 && s <= 1)) return false;
  *x_ext = HermiteValue(t0, t1, x0, x1, v0, v1, t0 + s * h);
  if (t_ext) *t_ext = t0 + s * h;
  return true;
}

}  // namespace sprung
