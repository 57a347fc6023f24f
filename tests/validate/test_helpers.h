// Shared helpers for the validate tests.
#pragma once

#include <cmath>
#include <complex>
#include <cstddef>
#include <numbers>
#include <vector>

namespace sprung::validate::testing {

inline std::vector<double> Grid(double t0, double fs, std::size_t n) {
  std::vector<double> t(n);
  for (std::size_t i = 0; i < n; ++i) t[i] = t0 + static_cast<double>(i) / fs;
  return t;
}

/// Least-squares fit y ~ c + a cos(w t) + b sin(w t) over [i0, i1); returns
/// the complex amplitude A with y ~ Re(A exp(i w t)) = |A| cos(w t + arg A).
inline std::complex<double> FitTone(const std::vector<double>& t, const std::vector<double>& y,
                                    double f_hz, std::size_t i0, std::size_t i1) {
  const double w = 2.0 * std::numbers::pi * f_hz;
  // Normal equations for [1, cos, sin].
  double m[3][3] = {}, r[3] = {};
  for (std::size_t i = i0; i < i1; ++i) {
    const double v[3] = {1.0, std::cos(w * t[i]), std::sin(w * t[i])};
    for (int a = 0; a < 3; ++a) {
      r[a] += v[a] * y[i];
      for (int b = 0; b < 3; ++b) m[a][b] += v[a] * v[b];
    }
  }
  // Gaussian elimination (3x3, well conditioned over whole periods).
  for (int p = 0; p < 3; ++p) {
    for (int q = p + 1; q < 3; ++q) {
      const double f = m[q][p] / m[p][p];
      for (int c = p; c < 3; ++c) m[q][c] -= f * m[p][c];
      r[q] -= f * r[p];
    }
  }
  double x[3];
  for (int p = 2; p >= 0; --p) {
    double s = r[p];
    for (int c = p + 1; c < 3; ++c) s -= m[p][c] * x[c];
    x[p] = s / m[p][p];
  }
  // a cos + b sin = Re((a - i b) e^{i w t}).
  return {x[1], -x[2]};
}

}  // namespace sprung::validate::testing
