// Spectra: FFT (own radix-2 + Bluestein, any length), windowed amplitude
// spectrum, dominant frequency with sub-bin interpolation, band energy shares,
// crank-order spectra and short-time order maps.
//
// All spectral functions need uniformly sampled, finite data (NaN is refused
// with an InputError: fill or cut first, and say so). Frequencies in Hz,
// amplitudes in the unit of the signal (peak amplitude of a sinusoid), power
// in unit^2 (mean square).
#pragma once

#include <complex>
#include <cstddef>
#include <string>
#include <vector>

namespace sprung::validate {

/// Discrete Fourier transform of any length: X[k] = sum_n x[n] exp(-+ 2 pi i k n / N)
/// (minus sign forward). The inverse is NOT divided by N. Radix-2 for powers
/// of two, Bluestein's chirp-z otherwise. Deterministic (no plans, no threads).
std::vector<std::complex<double>> Fft(std::vector<std::complex<double>> x, bool inverse = false);

/// Analysis window.
enum class Window {
  kRectangular,
  /// Periodic (DFT-even) Hann: w[n] = 0.5 (1 - cos(2 pi n / N)), n = 0..N-1.
  kHann,
};

/// Window coefficients of length n.
std::vector<double> WindowCoefficients(Window window, std::size_t n);

/// One-sided amplitude spectrum.
struct Spectrum {
  std::vector<double> frequency_hz;  ///< k fs / N, k = 0..N/2
  std::vector<double> amplitude;     ///< peak amplitude per bin, signal unit: 2 |X_k| / sum(w) (DC: |X_0| / sum(w))
  std::vector<std::complex<double>> bins;  ///< raw windowed DFT X_k, k = 0..N/2
  double bin_width_hz = 0;           ///< fs / N
  double window_sum = 0;             ///< sum(w), coherent gain * N
  double window_square_sum = 0;      ///< sum(w^2)
};

/// Windowed amplitude spectrum of a uniformly sampled finite signal.
/// A sinusoid A cos(2 pi f t) with f on a bin shows amplitude A at that bin.
/// @param x signal (any unit), at least 4 samples, no NaN.
/// @param fs_hz sample rate, Hz.  @param remove_mean subtract the mean first.
Spectrum AmplitudeSpectrum(const std::vector<double>& x, double fs_hz, Window window = Window::kHann,
                           bool remove_mean = true);

/// Dominant spectral peak.
struct DominantFrequency {
  double frequency_hz = 0;  ///< interpolated peak frequency, Hz
  double amplitude = 0;     ///< amplitude at the peak bin (not interpolated), signal unit
  double bin = 0;           ///< fractional bin index of the peak
  bool found = false;       ///< false if no peak in the range (message says why)
  std::string message;
};

/// Frequency of the largest peak of the Hann-windowed spectrum within
/// [f_min_hz, f_max_hz], refined between bins with the exact three-bin
/// estimator for the Hann window (Grandke 1983): with alpha = |X_{k+1}| / |X_k|
/// (larger neighbour), delta = (2 alpha - 1) / (alpha + 1), f = (k + delta) fs / N.
/// Exact for a pure tone in the large-N limit (bias < 1e-3 bin for N >= 256,
/// tone not within 2 bins of DC or Nyquist).
/// @param f_max_hz <= 0 means fs/2.
DominantFrequency FindDominantFrequency(const std::vector<double>& x, double fs_hz,
                                        double f_min_hz = 0.0, double f_max_hz = 0.0);

/// A frequency band [lo, hi) with a name.
struct Band {
  std::string name;
  double lo_hz = 0;
  double hi_hz = 0;
};

/// Octave bands with centres 2^k Hz (k integer) covering [f_lo_hz, f_hi_hz]:
/// edges f_c / sqrt(2), f_c sqrt(2); names "octave 16 Hz". f_lo_hz > 0.
std::vector<Band> OctaveBands(double f_lo_hz, double f_hi_hz);

/// Bands around given frequencies (e.g. model modes): [f (1 - r), f (1 + r)),
/// named after the modes. @param relative_half_width r, 0 < r < 1.
std::vector<Band> BandsAround(const std::vector<double>& frequencies_hz,
                              const std::vector<std::string>& names, double relative_half_width);

/// Energy of a signal per band.
struct BandEnergy {
  std::vector<double> power;     ///< mean-square per band, unit^2 (window-normalised periodogram)
  std::vector<double> fraction;  ///< power / total power (0..1)
  double total_power = 0;        ///< mean square over all bins 0..fs/2, unit^2
};

/// Fraction of a signal's power in each band, from the one-sided periodogram
/// P_k = c_k |X_k|^2 / (N sum(w^2)) (c_k = 2 except DC and Nyquist), so that
/// sum_k P_k = mean square of the (windowed-normalised) signal. Bins are
/// assigned by their centre frequency. Mean removed first.
BandEnergy ComputeBandEnergy(const std::vector<double>& x, double fs_hz,
                             const std::vector<Band>& bands, Window window = Window::kHann);

/// Crank-order spectrum: amplitude versus order of rotation.
struct OrderSpectrum {
  std::vector<double> order;      ///< k / revolutions, k = 0..M/2
  std::vector<double> amplitude;  ///< peak amplitude per order bin, signal unit
  double order_resolution = 0;    ///< 1 / revolutions
  int revolutions = 0;            ///< whole revolutions analysed
  double t_start_s = 0, t_end_s = 0;  ///< time span analysed, s
  double mean_speed_rad_s = 0;    ///< mean crank speed over the span, rad/s
};

/// Order spectrum of x(t) given the crank angle theta(t) (rad, unwrapped,
/// strictly increasing over the data; a crank that rocks back must be cut off
/// before -- InputError names the sample). The signal is resampled by linear
/// interpolation onto `samples_per_rev` uniform angle steps over the largest
/// whole number of revolutions, Hann-windowed, mean removed, transformed.
/// An order-q component A cos(q theta) shows amplitude A at order q.
/// @param t s, @param theta_rad rad, @param x any unit; equal lengths, no NaN.
OrderSpectrum ComputeOrderSpectrum(const std::vector<double>& t,
                                   const std::vector<double>& theta_rad,
                                   const std::vector<double>& x, int samples_per_rev = 64);

/// Short-time order map (order vs time and speed).
struct OrderMap {
  std::vector<double> time_s;            ///< frame centre time, s
  std::vector<double> speed_rad_s;       ///< frame mean crank speed, rad/s
  std::vector<double> order;             ///< order axis (same for all frames)
  std::vector<std::vector<double>> amplitude;  ///< [frame][order bin], signal unit
};

/// Order map from frames of `revs_per_frame` whole revolutions advanced by
/// `hop_revs` revolutions, over the part of the record where theta increases
/// strictly (frames that would contain a non-increasing step are skipped).
OrderMap ComputeOrderMap(const std::vector<double>& t, const std::vector<double>& theta_rad,
                         const std::vector<double>& x, int revs_per_frame = 8, int hop_revs = 4,
                         int samples_per_rev = 64);

}  // namespace sprung::validate
