// `sprung synth` as a library call: a case simulated through the virtual
// bench (validate/fit.h) and recorded by a chosen measurement chain
// (validate/synth.h, EmulateBench) as a section 9 test-bench file. The chain
// presets and their defaults are documented in docs/measurements.md
// ("Measurement chains").
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "sprung/case_file.h"
#include "sprung/validate/measurement.h"

namespace sprung::validate {

/// The measurement chain of a synthetic bench file. Unset values take the
/// preset's: "typical" (a typical bench, default) or "ideal" (the model's
/// sensor plus white noise, the chain of sprung before 2026-12).
struct SynthCaseOptions {
  double sample_rate_hz = 0.0;      ///< Hz; 0: the case's sensor rate
  double trigger_offset_s = 0.0;    ///< s, file time = true time + offset
  std::size_t dropped_samples = 0;
  std::size_t nan_cells = 0;
  double noise_scale = 1.0;         ///< multiplies the default noise levels
  std::uint64_t seed = 1;
  std::string chain = "typical";    ///< typical or ideal
  std::optional<std::string> speed_source;  ///< direct, encoder or tachometer
  std::optional<int> encoder_counts_per_rev;
  std::optional<double> speed_smoothing_s;   ///< s
  std::optional<int> tacho_pulses_per_rev;
  bool no_chain_header = false;              ///< the header does not say how speed was measured
  std::optional<double> speed_noise_rpm;     ///< white noise on a direct speed, rpm
  std::optional<double> acc_noise_ms2;       ///< white accelerometer noise sd, m/s^2
  std::optional<double> acc_pink_ms2;        ///< 1/f accelerometer drift RMS, m/s^2
  std::optional<int> acc_bits;               ///< accelerometer ADC bits (0 = none)
  std::optional<double> acc_range_ms2;       ///< ADC range +-, m/s^2
  std::optional<double> acc_highpass_hz;     ///< AC-coupling corner, Hz (default: the case's)
  std::vector<double> sensor_offset_mm;      ///< true sensor = stated point + offset, mm (B axes)
  std::vector<double> sensor_tilt_deg;       ///< sensor tilt, rotation vector, deg (B axes)
  std::size_t holes = 0;                     ///< record holes
  double hole_length_s = 0.05;               ///< s
  bool clean = false;  ///< no noise, drift, quantisation: the chain's deterministic part only
  /// Throws InputError for a chain other than typical/ideal, a range <= 0 or
  /// a negative noise level.
  void Validate() const;
};

/// Simulates `file` on a grid 4x the bench rate and records it with the
/// chain of `options`. The file starts 0.1 s before motor-on (pre-start
/// samples at rest). Throws InputError for bad options or a bad case,
/// SolverError if the simulation fails.
Measurement SynthesizeCase(CaseFile file, const SynthCaseOptions& options);

}  // namespace sprung::validate
