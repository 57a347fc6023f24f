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

/// Noise sd of a record where the motion is, from its d-th differences
/// (robust: their RMS within 5 MAD-based scales of the median). A slow model error hardly shows
/// in the differences (a tone of frequency f is scaled by (2 sin(pi f / fs))^d),
/// while the noise is kept: Var(D^d x) = sigma^2 sum_ij c_i c_j rho_|i-j|
/// with c the binomial coefficients of D^d, (1, -2, 1) for d = 2. `rho` is
/// the noise autocorrelation at lags 1..d (missing lags: 0, i.e. white).
struct DifferenceNoise {
  bool ok = false;
  std::string message;
  std::size_t n = 0;  ///< differences used (each of d + 1 finite consecutive samples)
  double sd = 0;      ///< noise sd, channel unit
  double factor = 0;  ///< Var(D^d x) / sigma^2 used (6 for white noise, d = 2)
  /// Effective number of independent squares behind `sd` (its relative
  /// variance is 2 / n_eff): the differences used over 1 + 2 sum_k rho_k^2 of
  /// their own (white-input) autocorrelation.
  double n_eff = 0;
};
DifferenceNoise EstimateNoiseFromDifferences(const std::vector<double>& x,
                                             const std::vector<double>& rho = {}, int order = 2,
                                             std::size_t min_samples = 20);

/// Crank speed from an encoder: the bench differentiates the quantised angle
/// over the smoothing window of M samples, omega_k = (theta_{k+M/2} -
/// theta_{k-M/2}) / (M dt). The angle's quantisation error (uniform, step
/// q = 2 pi / counts per revolution, independent between samples when the
/// crank moves by more than a few counts per sample) gives speed noise of sd
/// q sqrt(2 / 12) / (M dt), autocorrelation -1/2 at lag M and 0 elsewhere.
struct EncoderSpeedNoise {
  int window_samples = 1;   ///< M (>= 1)
  double sd = 0;            ///< rad/s
  std::vector<double> rho;  ///< autocorrelation at lags 1..M
};
/// @param counts_per_rev encoder counts per revolution (> 0).  @param smoothing_s
/// differentiation window, s (0: one sample).  @param dt_s sample period, s.
EncoderSpeedNoise EncoderSpeedNoiseModel(int counts_per_rev, double smoothing_s, double dt_s);

}  // namespace sprung::validate
