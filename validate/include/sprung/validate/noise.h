// Measurement noise from samples where the pump unit is at rest (before the
// motor starts, t < 0, or a caller-given window), and the effective number of
// independent samples implied by the noise autocorrelation (for likelihoods
// and information criteria later).
#pragma once

#include <cstddef>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "sprung/validate/measurement.h"

namespace sprung::validate {

struct NoiseOptions {
  double t0_s = -std::numeric_limits<double>::infinity();  ///< window start, s
  double t1_s = 0.0;                                       ///< window end (exclusive), s
  int detrend_degree = 1;  ///< polynomial removed first (-1: none, 0: mean, 1: linear drift)
  std::size_t min_samples = 20;  ///< fewer valid samples -> ok = false
  double sokal_c = 5.0;    ///< Sokal window constant for the integrated time (> 0)
  void Validate() const;
};

/// Result of EstimateNoise (tier 3: check `ok`).
struct NoiseEstimate {
  bool ok = false;
  std::string message;
  std::size_t n = 0;         ///< finite samples used
  double mean = 0;           ///< mean before detrending, channel unit
  double sd = 0;             ///< sample standard deviation (n - 1) after detrending, channel unit
  double rho1 = 0;           ///< lag-1 autocorrelation
  /// AR(1) effective sample size n (1 - rho1) / (1 + rho1), clamped to [1, n].
  double n_eff_ar1 = 0;
  /// Integrated autocorrelation time tau = 1 + 2 sum_{k=1..K} rho_k with the
  /// smallest K >= sokal_c tau(K) (Sokal 1997), in samples (>= 1 when positive).
  double tau_int = 1;
  double n_eff_tau = 0;      ///< n / tau_int, clamped to [1, n]
};

/// Noise of one channel in the window [t0_s, t1_s) (default: all t < 0).
/// NaN samples are skipped (the lag products skip pairs with a NaN).
/// @param t s, increasing.  @param x channel values, SI unit.
NoiseEstimate EstimateNoise(const std::vector<double>& t, const std::vector<double>& x,
                            const NoiseOptions& options = {});

/// EstimateNoise for every channel of a measurement (same options), keyed by
/// channel name; values in the channel's SI unit.
std::map<std::string, NoiseEstimate> EstimateNoiseAll(const Measurement& m,
                                                      const NoiseOptions& options = {});

/// Effective sample size of a record of n samples whose noise has lag-1
/// autocorrelation rho1 (AR(1) model): n (1 - rho1) / (1 + rho1), in [1, n].
double EffectiveSampleSizeAr1(std::size_t n, double rho1);

}  // namespace sprung::validate
