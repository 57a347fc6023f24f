#include "sprung/validate/noise.h"

#include <algorithm>
#include <cmath>

#include "format.h"
#include "sprung/errors.h"
#include "sprung/validate/signals.h"

namespace sprung::validate {

void NoiseOptions::Validate() const {
  if (!(t1_s > t0_s)) {
    throw InputError("NoiseOptions: window [" + internal::Fmt(t0_s) + ", " + internal::Fmt(t1_s) +
                     ") s is empty; expected t0_s < t1_s");
  }
  if (detrend_degree < -1 || detrend_degree > 6) {
    throw InputError("NoiseOptions.detrend_degree = " + std::to_string(detrend_degree) +
                     "; expected -1..6");
  }
  if (!(sokal_c > 0)) {
    throw InputError("NoiseOptions.sokal_c = " + internal::Fmt(sokal_c) + "; expected > 0");
  }
  if (min_samples < 3) {
    throw InputError("NoiseOptions.min_samples = " + std::to_string(min_samples) +
                     "; expected >= 3");
  }
}

double EffectiveSampleSizeAr1(std::size_t n, double rho1) {
  if (n == 0) return 0.0;
  const double nn = static_cast<double>(n);
  const double r = std::clamp(rho1, -0.999999, 0.999999);
  return std::clamp(nn * (1.0 - r) / (1.0 + r), 1.0, nn);
}

NoiseEstimate EstimateNoise(const std::vector<double>& t, const std::vector<double>& x,
                            const NoiseOptions& options) {
  options.Validate();
  if (t.size() != x.size()) {
    throw InputError("EstimateNoise: " + std::to_string(t.size()) + " times but " +
                     std::to_string(x.size()) + " values; expected equal lengths");
  }
  NoiseEstimate r;
  const auto [b, e] = WindowIndices(t, options.t0_s, options.t1_s);
  std::vector<double> tw(t.begin() + static_cast<std::ptrdiff_t>(b),
                         t.begin() + static_cast<std::ptrdiff_t>(e));
  std::vector<double> xw(x.begin() + static_cast<std::ptrdiff_t>(b),
                         x.begin() + static_cast<std::ptrdiff_t>(e));
  for (double v : xw) r.n += std::isfinite(v) ? 1 : 0;
  if (r.n < options.min_samples) {
    r.message = "only " + std::to_string(r.n) + " finite samples in [" +
                internal::Fmt(options.t0_s) + ", " + internal::Fmt(options.t1_s) +
                ") s; expected at least " + std::to_string(options.min_samples) +
                " (record more pre-start data or give a quiet window)";
    return r;
  }
  r.mean = FiniteMean(xw);
  // detrend_degree -1: only the mean is removed (autocorrelation needs it).
  const std::vector<double> d = options.detrend_degree >= 0
                                    ? Detrend(tw, xw, options.detrend_degree)
                                    : RemoveMean(xw);
  double ss = 0;
  for (double v : d) {
    if (std::isfinite(v)) ss += v * v;
  }
  const double nn = static_cast<double>(r.n);
  r.sd = std::sqrt(ss / (nn - 1.0));
  if (!(ss > 0)) {
    r.ok = true;
    r.rho1 = 0;
    r.n_eff_ar1 = nn;
    r.n_eff_tau = nn;
    r.message = "noise is exactly zero (quantised constant?)";
    return r;
  }
  auto rho = [&](std::size_t k) {
    double s = 0;
    for (std::size_t i = 0; i + k < d.size(); ++i) {
      if (std::isfinite(d[i]) && std::isfinite(d[i + k])) s += d[i] * d[i + k];
    }
    return s / ss;  // biased estimator (standard, positive definite)
  };
  r.rho1 = rho(1);
  r.n_eff_ar1 = EffectiveSampleSizeAr1(r.n, r.rho1);
  double tau = 1.0;
  const std::size_t k_max = d.size() / 2;
  for (std::size_t k = 1; k < k_max; ++k) {
    tau += 2.0 * rho(k);
    if (static_cast<double>(k) >= options.sokal_c * tau) break;
  }
  r.tau_int = std::max(tau, 1.0 / nn);
  r.n_eff_tau = std::clamp(nn / r.tau_int, 1.0, nn);
  r.ok = true;
  r.message = "sd " + internal::Fmt(r.sd, 4) + " from " + std::to_string(r.n) +
              " samples, rho1 " + internal::Fmt(r.rho1, 3) + ", n_eff (AR1) " +
              internal::Fmt(r.n_eff_ar1, 4) + ", tau_int " + internal::Fmt(r.tau_int, 4);
  return r;
}

std::map<std::string, NoiseEstimate> EstimateNoiseAll(const Measurement& m,
                                                      const NoiseOptions& options) {
  std::map<std::string, NoiseEstimate> out;
  for (const auto& [name, values] : m.channels_si) out[name] = EstimateNoise(m.t, values, options);
  return out;
}

DifferenceNoise EstimateNoiseFromDifferences(const std::vector<double>& x,
                                             const std::vector<double>& rho, int order,
                                             std::size_t min_samples) {
  if (order < 1 || order > 4)
    throw InputError("EstimateNoiseFromDifferences: order " + std::to_string(order) +
                     "; expected 1..4");
  DifferenceNoise r;
  // Coefficients of D^d: (-1)^k binomial(d, k).
  std::vector<double> c(static_cast<std::size_t>(order) + 1, 1.0);
  for (int k = 1; k <= order; ++k) c[k] = -c[k - 1] * (order - k + 1) / k;
  const auto rho_at = [&](std::size_t lag) {
    return lag == 0 ? 1.0 : lag <= rho.size() ? rho[lag - 1] : 0.0;
  };
  r.factor = 0;
  for (std::size_t i = 0; i < c.size(); ++i)
    for (std::size_t j = 0; j < c.size(); ++j)
      r.factor += c[i] * c[j] * rho_at(i > j ? i - j : j - i);
  if (!(r.factor > 1e-6)) {
    r.message = "the noise autocorrelation leaves no variance in the differences";
    return r;
  }
  std::vector<double> d;
  d.reserve(x.size());
  for (std::size_t i = 0; i + c.size() <= x.size(); ++i) {
    double v = 0;
    bool finite = true;
    for (std::size_t k = 0; k < c.size(); ++k) {
      finite = finite && std::isfinite(x[i + k]);
      v += c[k] * x[i + k];
    }
    if (finite) d.push_back(v);
  }
  r.n = d.size();
  if (r.n < min_samples) {
    r.message = "only " + std::to_string(r.n) + " differences; expected at least " +
                std::to_string(min_samples);
    return r;
  }
  // Robust scale: 1.4826 MAD about the median; then the RMS of the
  // differences within 5 of those scales (the few large differences at
  // steps, such as switch-on or a clipped sample, are left out; Gaussian
  // noise loses 6e-7 of its variance there). Quantised data (encoder speed)
  // can put half the differences on one lattice value, so MAD = 0: then the
  // scale is the RMS of the central 98 %.
  std::vector<double> a = d;
  auto median = [](std::vector<double>& v) {
    const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
    std::nth_element(v.begin(), mid, v.end());
    return *mid;
  };
  const double med = median(a);
  for (double& v : a) v = std::abs(v - med);
  double scale = 1.482602218505602 * median(a);
  double ms_all = 0;
  for (double v : a) ms_all += v * v / static_cast<double>(a.size());
  if (!(scale > 0.2 * std::sqrt(ms_all))) {
    std::sort(a.begin(), a.end());
    const std::size_t keep = std::max<std::size_t>(1, a.size() * 98 / 100);
    double ms = 0;
    for (std::size_t i = 0; i < keep; ++i) ms += a[i] * a[i] / static_cast<double>(keep);
    scale = std::sqrt(ms);
  }
  double ss = 0;
  std::size_t used = 0;
  for (double v : a)
    if (v <= 5 * scale) ss += v * v, ++used;
  r.sd = used ? std::sqrt(ss / static_cast<double>(used) / r.factor) : 0.0;
  // Neighbouring differences share samples: for white input their
  // correlation at lag k is sum_i c_i c_{i+k} / sum c_i^2, and a variance
  // estimate from them is worth n / (1 + 2 sum_k rho_k^2) independent squares.
  double c2 = 0, tau_sq = 1;
  for (double v : c) c2 += v * v;
  for (std::size_t k = 1; k < c.size(); ++k) {
    double s = 0;
    for (std::size_t i = 0; i + k < c.size(); ++i) s += c[i] * c[i + k];
    tau_sq += 2 * (s / c2) * (s / c2);
  }
  r.n_eff = static_cast<double>(used) / tau_sq;
  r.ok = true;
  r.message = "sd " + internal::Fmt(r.sd, 4) + " from " + std::to_string(r.n) +
              " differences of order " + std::to_string(order) + " (RMS within 5 robust scales)";
  return r;
}

EncoderSpeedNoise EncoderSpeedNoiseModel(int counts_per_rev, double smoothing_s, double dt_s) {
  if (counts_per_rev <= 0)
    throw InputError("encoder_counts_per_rev = " + std::to_string(counts_per_rev) +
                     "; expected > 0");
  if (!(dt_s > 0) || !(smoothing_s >= 0))
    throw InputError("encoder speed noise: expected dt > 0 s and smoothing >= 0 s");
  EncoderSpeedNoise e;
  e.window_samples = std::max(1, static_cast<int>(std::lround(smoothing_s / dt_s)));
  const double q = 2.0 * std::acos(-1.0) / counts_per_rev;
  e.sd = q * std::sqrt(2.0 / 12.0) / (e.window_samples * dt_s);
  e.rho.assign(static_cast<std::size_t>(e.window_samples), 0.0);
  e.rho.back() = -0.5;
  return e;
}

}  // namespace sprung::validate
