// Test-bench emulator: turns clean model signals on a fine time grid into a
// section 9 measurement as a bench would record it -- sensor high-pass and
// tilt, sampling, trigger offset, drift (linear, random walk, 1/f), Gaussian
// noise, ADC quantisation, crank speed from a quantised encoder angle or a
// tachometer, dropped samples, holes, empty cells -- deterministically from a
// seed. docs/measurements.md ("Measurement chains") describes each element.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "sprung/validate/measurement.h"
#include "sprung/random.h"

namespace sprung::validate {

/// One channel to emulate.
struct BenchChannel {
  std::string name;               ///< section 9 column, e.g. "acc_y_ms2" (KnownColumns())
  std::vector<double> values_si;  ///< clean model values on the fine grid, SI (rad, rad/s, Pa, m/s^2)
  double noise_sd_si = 0;         ///< white Gaussian noise sd, SI unit
  int adc_bits = 0;               ///< 0: no quantisation; else 2..32
  double adc_min_si = 0;          ///< ADC range, SI (clipped outside; counted in notes)
  double adc_max_si = 0;
  double drift_rate_si_per_s = 0;          ///< linear drift from the first sample, SI/s
  double drift_walk_sd_si_per_sqrt_s = 0;  ///< random-walk drift, SI/sqrt(s)
  /// 1/f (pink) drift: RMS over the record, SI. Power spectral density
  /// proportional to 1/f from 1/T (T the record length) to fs/2, mean zero.
  double pink_sd_si = 0;
};

/// Where crank_speed_rpm comes from.
enum class SpeedSensor {
  kDirect,      ///< the model speed plus the channel's noise (an ideal sensor)
  kEncoder,     ///< differentiated quantised encoder angle (see SpeedChain)
  kTachometer,  ///< pulses per revolution, speed = pulse spacing / period
};

/// The speed measurement chain. Encoder: the crank angle is quantised to
/// counts of 2 pi / encoder_counts_per_rev (floor, index at 0 rad = TDC) at
/// each bench sample; crank_angle_deg is that quantised angle and the speed
/// is its centred difference over h = max(1, round(smoothing_s fs / 2))
/// samples either side, (theta_q[i+h] - theta_q[i-h]) / (t[i+h] - t[i-h])
/// (one-sided near the ends): a centred boxcar of width 2h/fs ~ smoothing_s on
/// the true speed, plus a quantisation error of less than one count per window
/// (q fs / 2h; at constant speed its RMS is that step times sqrt(f (1 - f)),
/// f the fractional count advance per window), and exactly zero while the
/// crank stands still. Tachometer: a pulse each
/// time the angle passes a multiple of 2 pi / tacho_pulses_per_rev (crossing
/// time interpolated on the model grid); at each sample the speed is
/// (2 pi / P) / (t_k - t_{k-1}) of the last two pulses (zero-order hold), 0
/// before the second pulse or when the last pulse is older than
/// tacho_timeout_s. The channels' own noise, drift and ADC fields still apply
/// on top (set them to 0 for a pure encoder).
struct SpeedChain {
  SpeedSensor source = SpeedSensor::kDirect;
  int encoder_counts_per_rev = 4096;  ///< counts per revolution (lines x 4 in quadrature)
  double smoothing_s = 2e-3;          ///< encoder differentiation window, s
  int tacho_pulses_per_rev = 1;       ///< tachometer pulses per revolution
  double tacho_timeout_s = 0.1;       ///< tachometer: speed 0 after this without a pulse, s
  /// Write the chain into the file header (speed_source, encoder_counts_per_rev,
  /// speed_smoothing_s = the window used, 2h / fs; or tacho_pulses_per_rev).
  /// false: a bench that does not say.
  bool write_header = true;
  void Validate() const;  ///< throws InputError
};

/// Names of the speed sources for the CLI and headers: "direct", "encoder", "tachometer".
std::string SpeedSensorName(SpeedSensor source);
/// Inverse of SpeedSensorName; InputError listing the names otherwise.
SpeedSensor ParseSpeedSensor(const std::string& name);

struct BenchOptions {
  double sample_rate_hz = 1000;   ///< bench sample rate, Hz
  double t_start_s = 0;           ///< first file time stamp, s
  double t_end_s = 1;             ///< last file time stamp (inclusive if on the grid), s
  /// The file's time axis lags the truth: the value written at file time t is
  /// the true value at t - trigger_offset_s (EstimateOffset recovers it).
  double trigger_offset_s = 0;
  std::size_t dropped_samples = 0;  ///< single interior rows removed (time gaps)
  std::size_t nan_cells = 0;        ///< interior cells (non-time) set to NaN
  std::size_t holes = 0;            ///< interior runs of hole_length_s removed (record gaps)
  double hole_length_s = 0.05;      ///< length of each hole, s
  std::uint64_t seed = 1;
  /// First-order IEPE high-pass applied to acc_*_ms2 on the fine grid
  /// (HighPassFirstOrderAt: first-order hold on the model grid, steady-state start) before
  /// sampling; also written to the header. 0 = DC coupled.
  double accelerometer_highpass_hz = 0.5;
  std::optional<std::array<double, 3>> accelerometer_position_m;  ///< header, m in B
  /// Sensor tilt: rotation vector (axis * angle, rad, block axes B) of the
  /// sensor's axes against the block's. The sensor reads R^T f, f the specific
  /// force in B and R = exp(tilt); applied to acc_x/y/z_ms2 on the fine grid
  /// before the high-pass (all three channels must be given if it is not zero).
  std::array<double, 3> accelerometer_tilt_rad{0, 0, 0};
  SpeedChain speed;
  void Validate() const;  ///< throws InputError
};

/// Emulates the bench. The fine grid must cover every true sample time
/// [t_start_s - trigger_offset_s, t_end_s - trigger_offset_s] (InputError
/// otherwise: give the model a pre-start segment at rest if you want t < 0).
/// Sensor tilt first (acc only, all three axes), then per channel, in this
/// order: sensor high-pass (acc only), linear interpolation at the true
/// times (the speed and angle from the encoder or tachometer instead when
/// options.speed says so; the angle channel must then be given), drift, 1/f
/// drift, noise, quantisation (mid-tread: code = round((x - min) / q),
/// q = (max - min) / 2^bits, clipped to the range); then holes and rows are
/// dropped and cells blanked. Each channel draws from its own stream
/// Rng(seed ^ (0x9E3779B97F4A7C15 * (index + 1))) in the given order, the
/// 1/f drift from Rng(seed ^ (0xBF58476D1CE4E5B9 * (index + 1))); row drops
/// and NaN cells use Rng(seed ^ 0xD1B54A32D192ED03), holes
/// Rng(seed ^ 0x94D049BB133111EB). So the chain elements that are off leave
/// the other ones' numbers unchanged.
/// The returned Measurement's notes say what was applied.
Measurement EmulateBench(const std::vector<double>& t_model,
                         const std::vector<BenchChannel>& channels, const BenchOptions& options);

/// 1/f noise of n samples at fs_hz, mean zero, RMS exactly rms_si (n >= 4):
/// white Gaussian deviates shaped in the frequency domain by f^-1/2 (Fft),
/// DC removed. Deterministic in rng.
std::vector<double> PinkNoise(std::size_t n, double fs_hz, double rms_si, Rng& rng);

}  // namespace sprung::validate
