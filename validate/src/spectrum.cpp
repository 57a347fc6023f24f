#include "sprung/validate/spectrum.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "format.h"
#include "sprung/errors.h"
#include "sprung/validate/signals.h"

namespace sprung::validate {
namespace {

using internal::Fmt;
using cd = std::complex<double>;

bool IsPowerOfTwo(std::size_t n) { return n && !(n & (n - 1)); }

void Radix2(std::vector<cd>& a, bool inverse) {
  const std::size_t n = a.size();
  for (std::size_t i = 1, j = 0; i < n; ++i) {
    std::size_t bit = n >> 1;
    for (; j & bit; bit >>= 1) j ^= bit;
    j ^= bit;
    if (i < j) std::swap(a[i], a[j]);
  }
  for (std::size_t len = 2; len <= n; len <<= 1) {
    const double ang = 2.0 * std::numbers::pi / static_cast<double>(len) * (inverse ? 1 : -1);
    for (std::size_t i = 0; i < n; i += len) {
      for (std::size_t k = 0; k < len / 2; ++k) {
        // Direct twiddles (no recurrence) keep the rounding error O(log N).
        const cd w = std::polar(1.0, ang * static_cast<double>(k));
        const cd u = a[i + k], v = a[i + k + len / 2] * w;
        a[i + k] = u + v;
        a[i + k + len / 2] = u - v;
      }
    }
  }
}

void RequireFinite(const std::vector<double>& x, const char* function) {
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!std::isfinite(x[i])) {
      throw InputError(std::string(function) + ": sample " + std::to_string(i) +
                       " is not finite; expected finite data (fill NaN with FillNanLinear "
                       "and say so, or cut the window)");
    }
  }
}

void CheckRate(double fs_hz, const char* function) {
  if (!(fs_hz > 0) || !std::isfinite(fs_hz)) {
    throw InputError(std::string(function) + ": sample rate " + Fmt(fs_hz) +
                     " Hz; expected a finite value > 0");
  }
}

}  // namespace

std::vector<cd> Fft(std::vector<cd> x, bool inverse) {
  const std::size_t n = x.size();
  if (n <= 1) return x;
  if (IsPowerOfTwo(n)) {
    Radix2(x, inverse);
    return x;
  }
  // Bluestein: X_k = conj(c_k) sum_n (x_n conj(c_n)) c_{k-n}, c_m = exp(i pi m^2 / N).
  std::size_t m = 1;
  while (m < 2 * n - 1) m <<= 1;
  const double sign = inverse ? -1.0 : 1.0;
  std::vector<cd> chirp(n);
  for (std::size_t k = 0; k < n; ++k) {
    // k^2 mod 2N keeps the angle argument small and exact.
    const std::size_t k2 = (k * k) % (2 * n);
    chirp[k] = std::polar(1.0, sign * std::numbers::pi * static_cast<double>(k2) /
                                   static_cast<double>(n));
  }
  std::vector<cd> a(m, 0.0), b(m, 0.0);
  for (std::size_t k = 0; k < n; ++k) a[k] = x[k] * std::conj(chirp[k]);
  b[0] = chirp[0];
  for (std::size_t k = 1; k < n; ++k) b[k] = b[m - k] = chirp[k];
  Radix2(a, false);
  Radix2(b, false);
  for (std::size_t k = 0; k < m; ++k) a[k] *= b[k];
  Radix2(a, true);
  for (std::size_t k = 0; k < n; ++k) {
    x[k] = a[k] / static_cast<double>(m) * std::conj(chirp[k]);
  }
  return x;
}

std::vector<double> WindowCoefficients(Window window, std::size_t n) {
  std::vector<double> w(n, 1.0);
  if (window == Window::kHann) {
    for (std::size_t i = 0; i < n; ++i) {
      w[i] = 0.5 * (1.0 - std::cos(2.0 * std::numbers::pi * static_cast<double>(i) /
                                   static_cast<double>(n)));
    }
  }
  return w;
}

Spectrum AmplitudeSpectrum(const std::vector<double>& x, double fs_hz, Window window,
                           bool remove_mean) {
  CheckRate(fs_hz, "AmplitudeSpectrum");
  RequireFinite(x, "AmplitudeSpectrum");
  const std::size_t n = x.size();
  if (n < 4) {
    throw InputError("AmplitudeSpectrum: " + std::to_string(n) +
                     " samples; expected at least 4");
  }
  const double mean = remove_mean ? FiniteMean(x) : 0.0;
  const auto w = WindowCoefficients(window, n);
  std::vector<cd> buf(n);
  Spectrum s;
  for (std::size_t i = 0; i < n; ++i) {
    buf[i] = (x[i] - mean) * w[i];
    s.window_sum += w[i];
    s.window_square_sum += w[i] * w[i];
  }
  buf = Fft(std::move(buf));
  const std::size_t half = n / 2;
  s.bin_width_hz = fs_hz / static_cast<double>(n);
  s.frequency_hz.resize(half + 1);
  s.amplitude.resize(half + 1);
  s.bins.assign(buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(half + 1));
  for (std::size_t k = 0; k <= half; ++k) {
    s.frequency_hz[k] = static_cast<double>(k) * s.bin_width_hz;
    const bool edge = (k == 0) || (n % 2 == 0 && k == half);
    s.amplitude[k] = (edge ? 1.0 : 2.0) * std::abs(buf[k]) / s.window_sum;
  }
  return s;
}

DominantFrequency FindDominantFrequency(const std::vector<double>& x, double fs_hz,
                                        double f_min_hz, double f_max_hz) {
  DominantFrequency r;
  const Spectrum s = AmplitudeSpectrum(x, fs_hz, Window::kHann, true);
  if (f_max_hz <= 0) f_max_hz = 0.5 * fs_hz;
  const std::size_t last = s.amplitude.size() - 1;
  std::size_t best = 0;
  double best_amp = -1;
  for (std::size_t k = 1; k < last; ++k) {
    const double f = s.frequency_hz[k];
    if (f < f_min_hz || f > f_max_hz) continue;
    const double a = s.amplitude[k];
    if (a >= s.amplitude[k - 1] && a >= s.amplitude[k + 1] && a > best_amp) {
      best = k;
      best_amp = a;
    }
  }
  if (best == 0 || !(best_amp > 0)) {
    r.message = "no spectral peak between " + Fmt(f_min_hz) + " and " + Fmt(f_max_hz) + " Hz";
    return r;
  }
  const double m0 = std::abs(s.bins[best]);
  const double mr = std::abs(s.bins[best + 1]), ml = std::abs(s.bins[best - 1]);
  double delta = 0.0;
  if (m0 > 0) {
    if (mr >= ml) {
      const double alpha = mr / m0;
      delta = (2.0 * alpha - 1.0) / (alpha + 1.0);
    } else {
      const double alpha = ml / m0;
      delta = -(2.0 * alpha - 1.0) / (alpha + 1.0);
    }
    delta = std::clamp(delta, -0.5, 0.5);
  }
  r.found = true;
  r.bin = static_cast<double>(best) + delta;
  r.frequency_hz = r.bin * s.bin_width_hz;
  r.amplitude = best_amp;
  return r;
}

std::vector<Band> OctaveBands(double f_lo_hz, double f_hi_hz) {
  if (!(f_lo_hz > 0) || !(f_hi_hz > f_lo_hz)) {
    throw InputError("OctaveBands: range [" + Fmt(f_lo_hz) + ", " + Fmt(f_hi_hz) +
                     "] Hz; expected 0 < f_lo < f_hi");
  }
  std::vector<Band> bands;
  const int k0 = static_cast<int>(std::floor(std::log2(f_lo_hz * std::sqrt(2.0))));
  for (int k = k0;; ++k) {
    const double fc = std::ldexp(1.0, k);
    const double lo = fc / std::sqrt(2.0), hi = fc * std::sqrt(2.0);
    if (lo >= f_hi_hz) break;
    if (hi <= f_lo_hz) continue;
    bands.push_back({"octave " + Fmt(fc) + " Hz", lo, hi});
  }
  return bands;
}

std::vector<Band> BandsAround(const std::vector<double>& frequencies_hz,
                              const std::vector<std::string>& names, double relative_half_width) {
  if (!(relative_half_width > 0 && relative_half_width < 1)) {
    throw InputError("BandsAround: relative half width " + Fmt(relative_half_width) +
                     "; expected 0 < r < 1");
  }
  if (names.size() != frequencies_hz.size()) {
    throw InputError("BandsAround: " + std::to_string(frequencies_hz.size()) +
                     " frequencies but " + std::to_string(names.size()) + " names");
  }
  std::vector<Band> bands;
  for (std::size_t i = 0; i < names.size(); ++i) {
    const double f = frequencies_hz[i];
    bands.push_back({names[i] + " " + Fmt(f, 4) + " Hz", f * (1 - relative_half_width),
                     f * (1 + relative_half_width)});
  }
  return bands;
}

BandEnergy ComputeBandEnergy(const std::vector<double>& x, double fs_hz,
                             const std::vector<Band>& bands, Window window) {
  const Spectrum s = AmplitudeSpectrum(x, fs_hz, window, true);
  const std::size_t n = x.size();
  const std::size_t half = n / 2;
  BandEnergy r;
  r.power.assign(bands.size(), 0.0);
  r.fraction.assign(bands.size(), 0.0);
  for (std::size_t k = 0; k <= half; ++k) {
    const bool edge = (k == 0) || (n % 2 == 0 && k == half);
    const double p = (edge ? 1.0 : 2.0) * std::norm(s.bins[k]) /
                     (static_cast<double>(n) * s.window_square_sum);
    r.total_power += p;
    const double f = s.frequency_hz[k];
    for (std::size_t b = 0; b < bands.size(); ++b) {
      if (f >= bands[b].lo_hz && f < bands[b].hi_hz) r.power[b] += p;
    }
  }
  for (std::size_t b = 0; b < bands.size(); ++b) {
    r.fraction[b] = r.total_power > 0 ? r.power[b] / r.total_power : 0.0;
  }
  return r;
}

namespace {

void CheckOrderInputs(const std::vector<double>& t, const std::vector<double>& theta,
                      const std::vector<double>& x, int samples_per_rev, const char* function) {
  if (t.size() != theta.size() || t.size() != x.size()) {
    throw InputError(std::string(function) + ": lengths differ (t " + std::to_string(t.size()) +
                     ", theta " + std::to_string(theta.size()) + ", x " +
                     std::to_string(x.size()) + "); expected equal lengths");
  }
  if (samples_per_rev < 4) {
    throw InputError(std::string(function) + ": samples_per_rev = " +
                     std::to_string(samples_per_rev) + "; expected >= 4");
  }
  RequireFinite(x, function);
  RequireFinite(theta, function);
}

// Order spectrum over theta in [th0, th0 + revs 2 pi], data strictly increasing there.
OrderSpectrum OrderSpectrumSpan(const std::vector<double>& t, const std::vector<double>& theta,
                                const std::vector<double>& x, double th0, int revs,
                                int samples_per_rev) {
  const std::size_t m = static_cast<std::size_t>(revs) * static_cast<std::size_t>(samples_per_rev);
  const double dth = 2.0 * std::numbers::pi / samples_per_rev;
  std::vector<double> grid(m);
  for (std::size_t j = 0; j < m; ++j) grid[j] = th0 + dth * static_cast<double>(j);
  const auto xs = InterpolateLinear(theta, x, grid);
  const double th_end = std::min(th0 + 2.0 * std::numbers::pi * revs, theta.back());
  const auto ts = InterpolateLinear(theta, t, {grid.front(), th_end});
  // The angle is the "time" axis here: sample rate samples_per_rev per revolution.
  const Spectrum s = AmplitudeSpectrum(xs, static_cast<double>(samples_per_rev), Window::kHann);
  OrderSpectrum r;
  r.order = s.frequency_hz;  // cycles per revolution
  r.amplitude = s.amplitude;
  r.order_resolution = s.bin_width_hz;
  r.revolutions = revs;
  r.t_start_s = ts[0];
  r.t_end_s = ts[1];
  r.mean_speed_rad_s = 2.0 * std::numbers::pi * revs / (r.t_end_s - r.t_start_s);
  return r;
}

}  // namespace

OrderSpectrum ComputeOrderSpectrum(const std::vector<double>& t,
                                   const std::vector<double>& theta_rad,
                                   const std::vector<double>& x, int samples_per_rev) {
  CheckOrderInputs(t, theta_rad, x, samples_per_rev, "ComputeOrderSpectrum");
  for (std::size_t i = 1; i < theta_rad.size(); ++i) {
    if (!(theta_rad[i] > theta_rad[i - 1])) {
      throw InputError("ComputeOrderSpectrum: crank angle does not increase at sample " +
                       std::to_string(i) + " (t = " + Fmt(t[i], 8) + " s, " +
                       Fmt(theta_rad[i - 1], 8) + " rad then " + Fmt(theta_rad[i], 8) +
                       " rad); expected a strictly increasing angle: cut the window before "
                       "the crank stops or rocks back");
    }
  }
  const double span = theta_rad.empty() ? 0.0 : theta_rad.back() - theta_rad.front();
  const int revs = static_cast<int>(std::floor(span / (2.0 * std::numbers::pi) + 1e-9));
  if (revs < 1) {
    throw InputError("ComputeOrderSpectrum: the crank turns " +
                     Fmt(span / (2.0 * std::numbers::pi)) +
                     " revolutions in the data; expected at least 1");
  }
  return OrderSpectrumSpan(t, theta_rad, x, theta_rad.front(), revs, samples_per_rev);
}

OrderMap ComputeOrderMap(const std::vector<double>& t, const std::vector<double>& theta_rad,
                         const std::vector<double>& x, int revs_per_frame, int hop_revs,
                         int samples_per_rev) {
  CheckOrderInputs(t, theta_rad, x, samples_per_rev, "ComputeOrderMap");
  if (revs_per_frame < 1 || hop_revs < 1) {
    throw InputError("ComputeOrderMap: revs_per_frame = " + std::to_string(revs_per_frame) +
                     ", hop_revs = " + std::to_string(hop_revs) + "; expected both >= 1");
  }
  OrderMap map;
  const double rev = 2.0 * std::numbers::pi;
  const std::size_t n = theta_rad.size();
  // Process each maximal strictly increasing run separately.
  std::size_t run_start = 0;
  while (run_start + 1 < n) {
    std::size_t run_end = run_start + 1;
    while (run_end < n && theta_rad[run_end] > theta_rad[run_end - 1]) ++run_end;
    const std::vector<double> tr(t.begin() + static_cast<std::ptrdiff_t>(run_start),
                                 t.begin() + static_cast<std::ptrdiff_t>(run_end));
    const std::vector<double> thr(theta_rad.begin() + static_cast<std::ptrdiff_t>(run_start),
                                  theta_rad.begin() + static_cast<std::ptrdiff_t>(run_end));
    const std::vector<double> xr(x.begin() + static_cast<std::ptrdiff_t>(run_start),
                                 x.begin() + static_cast<std::ptrdiff_t>(run_end));
    if (tr.size() >= 2) {
      for (double th0 = thr.front(); th0 + revs_per_frame * rev <= thr.back() + 1e-12;
           th0 += hop_revs * rev) {
        const OrderSpectrum s = OrderSpectrumSpan(tr, thr, xr, th0, revs_per_frame, samples_per_rev);
        if (map.order.empty()) map.order = s.order;
        map.time_s.push_back(0.5 * (s.t_start_s + s.t_end_s));
        map.speed_rad_s.push_back(s.mean_speed_rad_s);
        map.amplitude.push_back(s.amplitude);
      }
    }
    run_start = run_end;
  }
  return map;
}

}  // namespace sprung::validate
