// Signal processing for model/measurement comparison: the IEPE high-pass,
// Butterworth filters (biquads, zero-phase filtfilt), resampling of dense model
// output onto measurement times, mean/trend removal and double integration.
//
// Rule of the module: whatever is applied to the measured signal is applied,
// with the same function and the same parameters, to the model signal. The
// sensor's own analogue high-pass is already in the measured data, so it is
// applied to the model only (HighPassFirstOrder, causal).
//
// Sample rates are in Hz, times in s; signal values keep the unit of the input
// (functions are linear in the signal unless stated otherwise).
#pragma once

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

namespace sprung::validate {

/// A processed signal together with a description of what was done to it, so
/// that plots and reports can say it ("double-integrated, HP 2 Hz ...").
struct ProcessedSignal {
  std::vector<double> values;  ///< same length as the input
  std::string label;           ///< human-readable processing chain
  std::string unit;            ///< unit of `values` (e.g. "m"), empty if unknown
};

/// Discretisation of the first-order analogue high-pass H(s) = s / (s + wc).
enum class HighPassMethod {
  /// Exact for an input that is linear between samples (first-order hold,
  /// "ramp invariant"): with a = exp(-wc T) and g = (1 - a) / (wc T) the
  /// low-pass state is w[n] = a w[n-1] + (1 - g) x[n] + (g - a) x[n-1] and
  /// y[n] = x[n] - w[n]. Reproduces the analogue response at the sample
  /// times for piecewise-linear inputs (dense model output). Default.
  kFirstOrderHold,
  /// Bilinear (Tustin) with the corner pre-warped (K = tan(pi fc / fs)):
  /// y[n] = (x[n] - x[n-1]) / (1 + K) - (K - 1) / (K + 1) y[n-1].
  /// |H| = 1/sqrt(2) exactly at fc.
  kBilinear,
};

/// Initial state of a causal filter.
enum class FilterInit {
  /// As if the input had been constant at x[0] forever (an AC-coupled sensor
  /// at rest): the high-pass output starts at 0. Default.
  kSteadyState,
  /// All states zero: a step of height x[0] enters at the first sample.
  kZero,
};

/// First-order high-pass (the IEPE accelerometer's AC coupling).
/// @param x       signal, any unit; must not contain NaN (throws InputError).
/// @param fs_hz   sample rate, Hz (> 0); the signal is assumed uniformly sampled.
/// @param fc_hz   corner frequency, Hz (0 < fc < fs/2); 0 returns x unchanged.
/// @param method  discretisation (see HighPassMethod).
/// @param init    initial state.
/// @param zero_phase  if true, run forward then backward (filtfilt-like): zero
///        phase, magnitude |H|^2 (-6 dB at fc instead of -3 dB). This is NOT
///        what the sensor does; use only for analysis of both signals alike.
/// @return filtered signal, same unit and length.
std::vector<double> HighPassFirstOrder(const std::vector<double>& x, double fs_hz, double fc_hz,
                                       HighPassMethod method = HighPassMethod::kFirstOrderHold,
                                       FilterInit init = FilterInit::kSteadyState,
                                       bool zero_phase = false);

/// First-order high-pass on a possibly non-uniform time grid (e.g. model
/// output at solver steps): the first-order-hold recursion with the local
/// step h_n = t[n] - t[n-1], exact for an input linear between samples.
/// @param t strictly increasing, s.  @param x no NaN.  @param fc_hz > 0 (0 = off).
std::vector<double> HighPassFirstOrderAt(const std::vector<double>& t,
                                         const std::vector<double>& x, double fc_hz,
                                         FilterInit init = FilterInit::kSteadyState);

/// One second-order section, transposed direct form II:
/// H(z) = (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2).
struct Biquad {
  double b0 = 1, b1 = 0, b2 = 0, a1 = 0, a2 = 0;
};

/// Butterworth filter type.
enum class FilterType { kLowPass, kHighPass };

/// Designs a digital Butterworth filter as a cascade of biquads (bilinear
/// transform with the corner pre-warped, so |H(fc)| = 1/sqrt(2) exactly).
/// A first-order section (b2 = a2 = 0) is used for odd orders.
/// @param order  1..8.
/// @param fc_hz  corner, Hz, 0 < fc < fs/2.  @param fs_hz sample rate, Hz.
/// Throws InputError for out-of-range values.
std::vector<Biquad> DesignButterworth(int order, double fc_hz, double fs_hz, FilterType type);

/// Runs a biquad cascade causally. Initial state per FilterInit (steady state
/// for a constant input equal to x[0]). x must not contain NaN.
std::vector<double> FilterCascade(const std::vector<Biquad>& sections,
                                  const std::vector<double>& x,
                                  FilterInit init = FilterInit::kSteadyState);

/// Zero-phase forward-backward filtering (like scipy.signal.sosfiltfilt): the
/// signal is extended at both ends by odd reflection of
/// min(3 * (2 * sections + 1), n - 1) samples, filtered forward and backward
/// with steady-state initial conditions, and the extension cut off.
/// Effective magnitude |H|^2 (order doubled, -6 dB at fc), zero phase.
std::vector<double> FiltFilt(const std::vector<Biquad>& sections, const std::vector<double>& x);

/// Butterworth low-pass, forward-backward (zero phase). See FiltFilt.
/// @param order 1..8 (each pass); the label says "filtfilt".
ProcessedSignal LowPassButterworthZeroPhase(const std::vector<double>& x, double fs_hz,
                                            double fc_hz, int order);

/// Butterworth high-pass, forward-backward (zero phase). See FiltFilt.
ProcessedSignal HighPassButterworthZeroPhase(const std::vector<double>& x, double fs_hz,
                                             double fc_hz, int order);

/// Linear interpolation of a dense model signal onto measurement times.
/// Only for model output: refuses (InputError) a source whose median step is
/// larger than the target's median step (interpolating a coarse signal would
/// invent content; write model output at least at the measurement rate).
/// @param t_src strictly increasing, s.  @param x_src values at t_src.
/// @param t_dst target times, s (any order). Targets outside [t_src.front(),
///        t_src.back()] give NaN (metrics skip NaN); nothing is extrapolated.
std::vector<double> ResampleLinear(const std::vector<double>& t_src,
                                   const std::vector<double>& x_src,
                                   const std::vector<double>& t_dst);

/// Same without the density check (for internal use on uniform grids, e.g.
/// crank-angle resampling). t_src strictly increasing; NaN outside the range.
std::vector<double> InterpolateLinear(const std::vector<double>& t_src,
                                      const std::vector<double>& x_src,
                                      const std::vector<double>& t_dst);

/// Mean of the finite samples (NaN skipped); NaN if there are none.
double FiniteMean(const std::vector<double>& x);

/// Subtracts the mean of the finite samples; NaN stay NaN.
std::vector<double> RemoveMean(const std::vector<double>& x);

/// Least-squares polynomial trend removal, NaN skipped (kept NaN).
/// @param t sample times, s (same length as x).  @param degree 0..6
/// (0 = mean, 1 = linear). Time is centred and scaled internally.
std::vector<double> Detrend(const std::vector<double>& t, const std::vector<double>& x,
                            int degree = 1);

/// Replaces NaN by linear interpolation between the nearest finite
/// neighbours (constant at the ends). Returns the number replaced in *count.
/// The caller must say so in its labels/notes.
std::vector<double> FillNanLinear(const std::vector<double>& t, const std::vector<double>& x,
                                  std::size_t* count = nullptr);

/// Cumulative trapezoidal integral, starting at 0: y[0] = 0,
/// y[n] = y[n-1] + (t[n] - t[n-1]) (x[n] + x[n-1]) / 2. Unit: unit(x) * s.
std::vector<double> CumulativeTrapezoid(const std::vector<double>& t,
                                        const std::vector<double>& x);

/// Drift correction used by DoubleIntegrate.
enum class DriftCorrection {
  /// Zero-phase Butterworth high-pass (FiltFilt) of the acceleration and
  /// again after each integration. Default.
  kHighPassEachStage,
  /// Polynomial baseline (least squares, `baseline_degree`) removed from the
  /// acceleration and after each integration (over the whole input window).
  kPolynomialBaseline,
};

struct DoubleIntegrateOptions {
  DriftCorrection correction = DriftCorrection::kHighPassEachStage;
  double highpass_hz = 2.0;  ///< corner of the drift high-pass, Hz (> 0, < fs/2)
  int highpass_order = 2;    ///< Butterworth order per pass, 1..8
  int baseline_degree = 2;   ///< polynomial degree for kPolynomialBaseline, 0..6
  void Validate() const;     ///< throws InputError
};

/// Double integration of an acceleration (m/s^2) to a displacement (m) on a
/// uniform grid, trapezoidal rule, with the drift correction of `options`.
/// Everything below the high-pass corner is removed, so the result is only
/// meaningful for motion above it (state that when comparing).
/// @param t uniform sample times, s.  @param acc_ms2 acceleration, m/s^2, no NaN
/// (use FillNanLinear first and say so).
/// @return displacement in m, with a label such as "double-integrated (trapezoid),
///         HP 2 Hz 2nd-order Butterworth filtfilt before and after each integration".
ProcessedSignal DoubleIntegrate(const std::vector<double>& t, const std::vector<double>& acc_ms2,
                                const DoubleIntegrateOptions& options = {});

/// A processing chain applied identically to the model and the measured
/// signal before they are compared (the comparison is only fair if both went
/// through the same steps). Steps run in this order: fill NaN (optional),
/// trend removal, zero-phase Butterworth high-pass, zero-phase Butterworth
/// low-pass. Each step is named in the label.
struct ProcessingChain {
  bool fill_nan = false;       ///< FillNanLinear first (else NaN makes filters throw)
  int detrend_degree = -1;     ///< -1: none, 0: mean, 1: linear, ... 6
  double highpass_hz = 0;      ///< 0: none; else Butterworth filtfilt corner, Hz
  int highpass_order = 2;      ///< 1..8
  double lowpass_hz = 0;       ///< 0: none; else Butterworth filtfilt corner, Hz
  int lowpass_order = 4;       ///< 1..8
  void Validate() const;       ///< throws InputError
};

/// Applies `chain` to x(t) (t uniform, s). Returns the values and a label such
/// as "detrended (degree 1), HP 2 Hz 2nd-order Butterworth filtfilt, LP 200 Hz
/// 4th-order Butterworth filtfilt"; "unprocessed" for an empty chain.
ProcessedSignal ApplyProcessing(const ProcessingChain& chain, const std::vector<double>& t,
                                const std::vector<double>& x);

/// Median of the finite samples (NaN skipped); NaN if none.
double FiniteMedian(std::vector<double> x);

/// Sample rate from a time vector: 1 / median(diff(t)), Hz. Needs >= 2 samples.
double SampleRateFromTime(const std::vector<double>& t);

/// Indices [first, last) of the samples with t0 <= t < t1 (t increasing).
std::pair<std::size_t, std::size_t> WindowIndices(const std::vector<double>& t, double t0_s,
                                                  double t1_s);

}  // namespace sprung::validate
