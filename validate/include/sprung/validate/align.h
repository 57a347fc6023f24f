// Time alignment of a measurement to the model: the bench trigger is not the
// model's motor-on instant. The offset is estimated by normalised
// cross-correlation of one chosen channel (crank speed is a good choice: its
// run-up is large and smooth), refined below one sample by a parabola through
// the correlation peak.
#pragma once

#include <string>
#include <vector>

namespace sprung::validate {

struct AlignOptions {
  double max_shift_s = 0.5;  ///< search |offset| <= max_shift_s, s (> 0)
  bool remove_mean = true;   ///< Pearson correlation (means removed per overlap)
  /// Minimum overlap, fraction of the shorter record (0 < f <= 1).
  double min_overlap = 0.5;
  void Validate() const;     ///< throws InputError
};

/// Result of EstimateOffset (tier-3 result: check `ok`).
struct Alignment {
  bool ok = false;
  std::string message;         ///< why not ok, or a summary
  double offset_s = 0;         ///< signal(t) ~ reference(t - offset_s): > 0 means the signal is late
  double offset_samples = 0;   ///< same in samples (fractional)
  double peak_correlation = 0; ///< normalised correlation at the integer peak (-1..1)
  bool at_search_limit = false;///< peak at the edge of the search range: widen it
};

/// Estimates the time offset between `signal` and `reference`, both sampled
/// on the same uniform grid of rate fs_hz (resample the model first).
/// The normalised correlation rho(L) of reference[i] with signal[i + L] is
/// computed for every integer lag |L| <= max_shift_s fs over the overlap
/// (NaN pairs skipped), the best L is refined by the vertex of the parabola
/// through rho(L-1), rho(L), rho(L+1).
/// To correct the measurement: t_corrected = t_measured - offset_s.
/// @param reference e.g. model crank speed on the measurement grid (any unit).
/// @param signal    the measured channel, same unit and length.
Alignment EstimateOffset(const std::vector<double>& reference, const std::vector<double>& signal,
                         double fs_hz, const AlignOptions& options = {});

/// EstimateOffset of a measured channel against the model's, for a record as
/// benches write it (NaN cells, dropped samples, holes; measurement.h): the
/// model is resampled linearly on the measurement times, pairs with a NaN
/// (or a sample outside the model grid) are left out of the correlation. The
/// record is put on its nominal grid (sample i at round((t_i - t_0) / dt)),
/// holes and dropped samples as NaN cells, so the whole record enters and a
/// lag in samples is a lag in time across the gaps; the message says how many
/// cells were missing. Throws InputError if the times span more than 4 nominal
/// steps per sample (not a sampled record).
/// @param model_t, model_values the model channel on its own grid (s; any unit)
/// @param t, measured the measured channel on the measurement times (s; same unit)
/// @param nominal_dt_s the record's nominal sample step, s
Alignment AlignToModel(const std::vector<double>& model_t, const std::vector<double>& model_values,
                       const std::vector<double>& t, const std::vector<double>& measured,
                       double nominal_dt_s, const AlignOptions& options = {});

/// Returns t - offset_s (a new time axis for the measurement).
std::vector<double> ShiftTime(const std::vector<double>& t, double offset_s);

}  // namespace sprung::validate
