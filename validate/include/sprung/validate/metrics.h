// Comparison metrics between a model signal and a measured signal on the same
// sample times, per channel and per time window: NRMSE, peak and peak-time
// errors, dominant-frequency error, Sprague-Geers M/P/C and an ISO/TS 18571
// style objective rating.
//
// Both signals must have had identical processing (same filters, same grid,
// the model passed through the sensor's high-pass): see signals.h. The
// measured signal is the reference. Values keep the channel's SI unit.
#pragma once

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

namespace sprung::validate {

/// A named time window [t0_s, t1_s) (e.g. "start", "steady", "stop"), s.
struct TimeWindow {
  std::string name;
  double t0_s = 0;
  double t1_s = 0;
};

/// Sprague & Geers (2004) comprehensive error factors, with e = measured,
/// c = model, psi_ee = sum e^2, psi_cc = sum c^2, psi_ec = sum e c (uniform
/// grid, so the time integrals reduce to sums; dt cancels):
///   M = sqrt(psi_cc / psi_ee) - 1,
///   P = acos(psi_ec / sqrt(psi_ee psi_cc)) / pi,
///   C = sqrt(M^2 + P^2).
/// A scaled copy c = s e gives M = s - 1, P = 0; a sinusoid shifted by phi
/// (0..pi) over whole periods gives M = 0, P = phi / pi.
struct SpragueGeers {
  double magnitude = 0;  ///< M, dimensionless (0 = perfect; > 0 model too large)
  double phase = 0;      ///< P, dimensionless in [0, 1]
  double combined = 0;   ///< C
  bool valid = false;    ///< false if a signal has zero energy (values NaN)
};

/// Sprague-Geers factors over the sample pairs where both values are finite.
/// @param model, measured equal lengths (InputError otherwise).
SpragueGeers ComputeSpragueGeers(const std::vector<double>& model,
                                 const std::vector<double>& measured);

/// Parameters of the ISO/TS 18571:2014 rating (defaults are the standard's).
struct IsoRatingOptions {
  double a0 = 0.05;   ///< inner corridor half width / max|measured|
  double b0 = 0.50;   ///< outer corridor half width / max|measured|
  double k_z = 2;     ///< corridor progression exponent
  double eps_p = 0.2; ///< maximum allowable time shift, fraction of the interval
  double k_p = 1;     ///< phase progression exponent
  double eps_m = 0.5; ///< maximum allowable magnitude error (L1, relative)
  double k_m = 1;     ///< magnitude progression exponent
  double eps_s = 2.0; ///< maximum allowable slope error (L1, relative)
  double k_s = 1;     ///< slope progression exponent
  double w_z = 0.4, w_p = 0.2, w_m = 0.2, w_s = 0.2;  ///< weights, sum 1
  bool use_dtw = true;        ///< dynamic time warping for the magnitude score
  double dtw_window = 0.1;    ///< Sakoe-Chiba band, fraction of the length
  double dtw_max_cells = 5e7; ///< larger problems skip DTW (noted in the result)
  void Validate() const;      ///< throws InputError
};

/// ISO/TS 18571 style rating, each score in [0, 1] (1 = identical).
struct IsoRating {
  double corridor = 0;   ///< Z: mean corridor score of the unshifted signals
  double phase = 0;      ///< E_P from the time shift maximising Pearson correlation
  double magnitude = 0;  ///< E_M from the L1 magnitude error of the shifted (warped) signals
  double slope = 0;      ///< E_S from the L1 error of the smoothed derivatives
  double overall = 0;    ///< w_z Z + w_p E_P + w_m E_M + w_s E_S
  int shift_samples = 0; ///< model is delayed by this many samples w.r.t. measured (> 0: late)
  double correlation = 0;       ///< Pearson correlation at that shift
  double magnitude_error = 0;   ///< eps_mag
  double slope_error = 0;       ///< eps_slope
  bool dtw_used = false;
  std::string note;      ///< e.g. why DTW was skipped
};

/// ISO/TS 18571 style rating of `model` against `measured` (uniform grid,
/// equal lengths >= 10, finite values; InputError otherwise).
/// Definitions (N samples, e = measured, c = model):
///  - corridor: delta_i = a0 max|e|, delta_o = b0 max|e|; per sample
///    1 if |c-e| < delta_i, 0 if > delta_o, else ((delta_o-|c-e|)/(delta_o-delta_i))^k_z; Z = mean.
///  - phase: lag n in [-floor(eps_p N), floor(eps_p N)] maximising the Pearson
///    correlation of the overlapping parts (ties: smallest |n|);
///    E_P = 1 if n = 0, 0 if |n| >= eps_p N, else ((eps_p N - |n|)/(eps_p N))^k_p.
///  - magnitude: on the overlapping (shifted) parts, DTW with a Sakoe-Chiba
///    band (symmetric step, squared difference); eps_mag = ||c_w - e_w||_1 / ||e_w||_1;
///    E_M = ((eps_m - eps_mag)/eps_m)^k_m, 0 beyond eps_m.
///  - slope: central-difference derivatives of the shifted parts, 9-point
///    moving average (shrinking symmetric at the ends); eps_slope = L1 ratio;
///    E_S = ((eps_s - eps_slope)/eps_s)^k_s, 0 beyond eps_s.
/// Simplified w.r.t. the standard: no resampling to 10 kHz (the given grid is
/// used, so the 9-point smoothing spans 9 samples of that grid); no check of
/// the standard's signal pre-conditions (the interval is the caller's window).
IsoRating ComputeIsoRating(const std::vector<double>& model, const std::vector<double>& measured,
                           const IsoRatingOptions& options = {});

struct MetricOptions {
  bool dominant_frequency = true;  ///< compute the dominant-frequency error
  double f_min_hz = 0.0;           ///< dominant-frequency search range, Hz
  double f_max_hz = 0.0;           ///< <= 0: fs/2
  bool iso_rating = true;          ///< compute the ISO/TS 18571 rating
  IsoRatingOptions iso;
  void Validate() const;
};

/// All metrics of one channel in one window.
struct ChannelMetrics {
  std::string channel;  ///< e.g. "acc_y_ms2"
  std::string window;   ///< window name
  double t0_s = 0, t1_s = 0;
  std::size_t n_used = 0;         ///< sample pairs with both values finite
  std::size_t n_skipped_nan = 0;  ///< pairs skipped because a value was NaN
  /// false: the record has fewer than 10 valid sample pairs in the window (it
  /// starts later or ends earlier); every metric is then NaN and a note says so.
  bool covered = true;
  /// Share of the window's duration the samples cover, 0..1: each hole-free
  /// run of samples covers [first, last + dt) clipped to the window.
  double covered_fraction = 0;
  double first_sample_s = 0, last_sample_s = 0;  ///< times of the window's samples, s (NaN: none)
  /// Holes (measurement.h: >= kHoleMinMissingSamples missing) inside the
  /// window, as (time before, time after) in s: no sample there enters any
  /// metric; the spectral parts use the longest hole-free run.
  std::vector<std::pair<double, double>> holes;
  double rmse = 0;                ///< sqrt(mean (c - e)^2), channel unit
  double measured_range = 0;      ///< max e - min e, channel unit
  double measured_rms = 0;        ///< sqrt(mean e^2), channel unit
  double nrmse_range = 0;         ///< rmse / measured_range (the primary NRMSE)
  double nrmse_rms = 0;           ///< rmse / measured_rms
  double peak_model = 0;          ///< max |c|, channel unit
  double peak_measured = 0;       ///< max |e|, channel unit
  double peak_error_rel = 0;      ///< (max|c| - max|e|) / max|e|, signed (> 0: model too large)
  double peak_time_error_s = 0;   ///< t(argmax|c|) - t(argmax|e|), s (> 0: model late)
  double dominant_model_hz = 0;   ///< NaN if not computed / not found
  double dominant_measured_hz = 0;
  double dominant_error_hz = 0;   ///< model - measured, Hz
  double dominant_error_rel = 0;  ///< (model - measured) / measured
  SpragueGeers sprague_geers;
  IsoRating iso;
  std::vector<std::string> notes; ///< e.g. NaN filled for spectral metrics
};

/// Computes the metrics of one channel over one window.
/// @param channel name for messages (e.g. "acc_y_ms2").
/// @param t measurement times, s, increasing, uniform (at its median step)
///        apart from gaps.
/// @param model, measured values on t, channel SI unit, equal lengths.
/// NaN pairs are skipped for NRMSE, peaks and Sprague-Geers; for the
/// dominant frequency and the ISO rating NaN are filled by linear
/// interpolation in both signals, and a note says how many. Holes in t
/// (IsHoleStep) are never interpolated across: NRMSE, peaks and
/// Sprague-Geers use the samples there are, the dominant frequency and the
/// ISO rating (which need a uniform grid) the longest hole-free run, noted.
/// A window with < 10 valid sample pairs (not covered by the record) gives
/// `covered = false`, NaN metrics and a note; a partly covered window gives a
/// note with the part covered.
/// Throws InputError for mismatched lengths.
ChannelMetrics CompareChannel(const std::string& channel, const std::vector<double>& t,
                              const std::vector<double>& model,
                              const std::vector<double>& measured, const TimeWindow& window,
                              const MetricOptions& options = {});

/// CompareChannel for each window in turn (same order as `windows`).
std::vector<ChannelMetrics> CompareChannelWindows(const std::string& channel,
                                                  const std::vector<double>& t,
                                                  const std::vector<double>& model,
                                                  const std::vector<double>& measured,
                                                  const std::vector<TimeWindow>& windows,
                                                  const MetricOptions& options = {});

}  // namespace sprung::validate
