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

}  // namespace sprung::validate
