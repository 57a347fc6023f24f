// Test-bench emulator: turns clean model signals on a fine time grid into a
// section 9 measurement as a bench would record it -- sensor high-pass,
// sampling, trigger offset, drift, Gaussian noise, ADC quantisation, dropped
// samples, empty cells -- deterministically from a seed.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "sprung/validate/measurement.h"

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
};

struct BenchOptions {
  double sample_rate_hz = 1000;   ///< bench sample rate, Hz
  double t_start_s = 0;           ///< first file time stamp, s
  double t_end_s = 1;             ///< last file time stamp (inclusive if on the grid), s
  /// The file's time axis lags the truth: the value written at file time t is
  /// the true value at t - trigger_offset_s (EstimateOffset recovers it).
  double trigger_offset_s = 0;
  std::size_t dropped_samples = 0;  ///< single interior rows removed (time gaps)
  std::size_t nan_cells = 0;        ///< interior cells (non-time) set to NaN
  std::uint64_t seed = 1;
  /// First-order IEPE high-pass applied to acc_*_ms2 on the fine grid
  /// (HighPassFirstOrderAt: first-order hold on the model grid, steady-state start) before
  /// sampling; also written to the header. 0 = DC coupled.
  double accelerometer_highpass_hz = 0.5;
  std::optional<std::array<double, 3>> accelerometer_position_m;  ///< header, m in B
  void Validate() const;  ///< throws InputError
};

/// Emulates the bench. The fine grid must cover every true sample time
/// [t_start_s - trigger_offset_s, t_end_s - trigger_offset_s] (InputError
/// otherwise: give the model a pre-start segment at rest if you want t < 0).
/// Per channel, in this order: sensor high-pass (acc only), linear
/// interpolation at the true times, drift, noise, quantisation (mid-tread:
/// code = round((x - min) / q), q = (max - min) / 2^bits, clipped to the
/// range); then rows are dropped and cells blanked. Each channel draws from
/// its own stream Rng(seed ^ (0x9E3779B97F4A7C15 * (index + 1))) in the
/// given order; row drops and NaN cells use Rng(seed ^ 0xD1B54A32D192ED03).
/// The returned Measurement's notes say what was applied.
Measurement EmulateBench(const std::vector<double>& t_model,
                         const std::vector<BenchChannel>& channels, const BenchOptions& options);

}  // namespace sprung::validate
