// Test-bench measurement files (docs: /work/shared/spec/model.md section 9):
// CSV with '#' comment lines first ('# key: value' or '# key = value' header
// keys accelerometer_position_mm "x, y, z", accelerometer_highpass_hz (default
// 0.5), sample_rate_hz, speed_source, encoder_counts_per_rev,
// speed_smoothing_s, tacho_pulses_per_rev, tacho_timeout_s), then a header line of column names in any order:
// time_s (required), crank_angle_deg, crank_speed_rpm, cylinder_pressure_bar,
// acc_x_ms2, acc_y_ms2, acc_z_ms2 (each optional).
//
// Values are converted to SI on reading (deg -> rad, rpm -> rad/s, bar -> Pa,
// m/s^2 unchanged) and keep their column name. Nothing is resampled or filled
// unless the caller asks; everything unusual is reported in `notes`, and what
// cannot be used is refused with an InputError naming file, line and value.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace sprung::validate {

/// A column of the section 9 format.
struct ColumnInfo {
  std::string_view name;       ///< column name, e.g. "crank_speed_rpm"
  std::string_view file_unit;  ///< unit in the file, e.g. "rpm"
  std::string_view si_unit;    ///< unit in memory, e.g. "rad/s"
  double to_si = 1.0;          ///< SI value = file value * to_si
  std::string_view meaning;
};

/// The seven known columns, time_s first, in canonical order.
const std::vector<ColumnInfo>& KnownColumns();
/// The known column of that name, or nullptr.
const ColumnInfo* FindKnownColumn(std::string_view name);

/// A time gap of at least this many missing samples is a hole: compare,
/// calibrate and diagnose list it (where, how long) and leave it out of every
/// metric, fit and alignment, never interpolating across it. Shorter gaps
/// (a few dropped samples) are only noted.
inline constexpr std::size_t kHoleMinMissingSamples = 4;

/// True if a time step of `step_s` with nominal step `nominal_dt_s` (both s)
/// leaves a hole: round(step / dt) - 1 >= kHoleMinMissingSamples samples missing.
bool IsHoleStep(double step_s, double nominal_dt_s);
/// The smallest time step that IsHoleStep calls a hole, s: plots break their
/// lines at steps this long (report::Series::MakeBroken).
inline double HoleMinStep(double nominal_dt_s) {
  return (static_cast<double>(kHoleMinMissingSamples) + 0.5) * nominal_dt_s;
}

/// Index ranges [begin, end) of `t` (s, increasing) between holes, restricted
/// to [begin, end): the hole-free runs, in order.
std::vector<std::pair<std::size_t, std::size_t>> HoleFreeRuns(const std::vector<double>& t,
                                                              double nominal_dt_s,
                                                              std::size_t begin, std::size_t end);

/// A time gap of the record: consecutive samples further apart than
/// MeasurementReadOptions::gap_factor x the nominal step.
struct TimeGap {
  std::size_t index = 0;            ///< sample index just after the gap
  double t_before_s = 0;            ///< time of the last sample before the gap, s
  double t_after_s = 0;             ///< time of the first sample after it, s
  std::size_t missing_samples = 0;  ///< round(step / nominal dt) - 1 (at least 1)
  int line = 0;                     ///< source line of the sample before the gap
  bool hole = false;                ///< missing_samples >= kHoleMinMissingSamples
  double duration_s() const { return t_after_s - t_before_s; }  ///< the step, s
};

/// How crank_speed_rpm was obtained, from the header keys speed_source
/// ("encoder", "tachometer"; anything else is kept as written),
/// encoder_counts_per_rev and speed_smoothing_s (the differentiation window:
/// omega_k = (theta_{k+M/2} - theta_{k-M/2}) / (M dt), M = smoothing / dt),
/// tacho_pulses_per_rev and tacho_timeout_s (speed_chain.h: TachometerSpeed).
/// A file that does not say is detected from its data by the fits
/// (DetectSpeedChain, speed_chain.h).
struct SpeedSource {
  std::string kind;                ///< "" if the header does not say
  int encoder_counts_per_rev = 0;  ///< 0 if not given
  double smoothing_s = 0;          ///< s, 0 if not given
  int tacho_pulses_per_rev = 0;    ///< 0 if not given
  double tacho_timeout_s = 0;      ///< s, 0 if not given
};

/// A measurement in memory (SI units).
struct Measurement {
  std::filesystem::path source;  ///< file it was read from (empty if synthetic)
  std::vector<double> t;         ///< time_s: time from motor on, s, strictly increasing
  /// Known channels present in the file, keyed by their column name
  /// ("crank_speed_rpm", ...) but holding SI values (rad, rad/s, Pa, m/s^2;
  /// see KnownColumns()). NaN where the file had an empty/NaN cell.
  std::map<std::string, std::vector<double>> channels_si;
  /// Unrecognised columns, values as read (no unit known, no conversion).
  std::map<std::string, std::vector<double>> unknown_columns;
  /// accelerometer_position_mm converted to m, block frame B.
  std::optional<std::array<double, 3>> accelerometer_position_m;
  /// IEPE first-order high-pass corner, Hz (0 = DC coupled).
  double accelerometer_highpass_hz = 0.5;
  bool highpass_from_header = false;  ///< false: the default 0.5 Hz was used
  SpeedSource speed_source;           ///< how the crank speed was measured
  std::optional<double> header_sample_rate_hz;  ///< sample_rate_hz key, Hz
  double sample_rate_hz = 0;  ///< from the time column: 1 / median(dt), Hz
  double nominal_dt_s = 0;    ///< median(dt), s
  std::map<std::string, std::string> header;  ///< all '# key: value' entries, raw
  std::vector<int> line_of_sample;  ///< 1-based source line per sample, 0 if inserted
  std::vector<std::uint8_t> filled; ///< 1 where a sample was inserted by gap filling
  std::size_t missing_samples = 0;  ///< samples missing in time gaps (before any filling)
  std::vector<TimeGap> gaps;        ///< every time gap, in order (before any filling)
  std::vector<std::string> notes;   ///< everything unusual, in reading order

  std::size_t size() const { return t.size(); }
  bool Has(std::string_view name) const;
  /// The gaps that are holes (TimeGap::hole), in order.
  std::vector<TimeGap> Holes() const;
  /// The SI values of a known channel; throws InputError naming the file and
  /// listing the channels present if it is absent.
  const std::vector<double>& Channel(std::string_view name) const;
  /// The unit of a channel in memory ("m/s^2"), "" if unknown.
  static std::string_view SiUnit(std::string_view name);
};

struct MeasurementReadOptions {
  /// Fill time gaps (steps > gap_factor * nominal dt) with samples on the
  /// nominal grid, linearly interpolated; a note says how many. Off by default.
  bool fill_gaps = false;
  double gap_factor = 1.5;  ///< > 1
  /// Implausible values for a column's unit (e.g. a pressure median of 63000
  /// "bar") are errors (true, default) or only notes (false).
  bool unit_checks_are_errors = true;
  void Validate() const;  ///< throws InputError
};

/// Reads a section 9 file. Throws InputError for: no time_s column (the
/// message lists the columns present), a column with a wrong unit suffix
/// (e.g. crank_speed_rads: expected crank_speed_rpm), non-numeric cells,
/// NaN or non-increasing time (names the line), bad header values, and
/// implausible units (see MeasurementReadOptions). Notes: columns present and
/// absent, NaN cells per column, time gaps (where, how many samples),
/// disagreeing sample_rate_hz, unknown columns and header keys.
Measurement ReadMeasurement(const std::filesystem::path& path,
                            const MeasurementReadOptions& options = {});

/// Same from text; `virtual_path` names the source in messages.
Measurement ParseMeasurement(std::string_view text, const std::filesystem::path& virtual_path,
                             const MeasurementReadOptions& options = {});

/// Renders a measurement in the section 9 format: header keys
/// (sample_rate_hz: m.sample_rate_hz, or 1/median dt if 0; accelerometer_highpass_hz;
/// accelerometer_position_mm
/// if set, then the other `header` entries), then time_s, the known channels
/// in canonical order converted back to file units, the unknown columns.
/// NaN is written as "nan". @param significant_digits 6..17.
std::string FormatMeasurement(const Measurement& m, int significant_digits = 10);

/// Writes FormatMeasurement atomically (tmp file + rename).
void WriteMeasurement(const std::filesystem::path& path, const Measurement& m,
                      int significant_digits = 10);

}  // namespace sprung::validate
