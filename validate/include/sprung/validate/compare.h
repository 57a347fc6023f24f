// `sprung compare` as a library call: a case simulated through the virtual
// sensor where the real one was (the measurement's accelerometer position and
// high-pass), aligned on the crank speed (trigger offset by
// cross-correlation), compared per channel and window (start, steady, stop;
// metrics.h), with the record's coverage and holes and where the residual
// sits (localize.h). The report is written by the caller.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "sprung/case_file.h"
#include "sprung/validate/align.h"
#include "sprung/validate/localize.h"
#include "sprung/validate/measurement.h"
#include "sprung/validate/metrics.h"

namespace sprung::validate {

struct CompareOptions {
  bool align = true;  ///< shift the measurement by the trigger offset found
  /// Model output rate = max(min_model_rate_hz, model_rate_factor * measurement rate).
  double min_model_rate_hz = 10000.0;  ///< Hz
  double model_rate_factor = 4.0;
  void Validate() const;  ///< throws InputError
};

/// One channel both the model and the measurement have, on the measurement's
/// (aligned) time grid, SI units (channel names as in section 9).
struct ComparedChannel {
  std::string name;
  std::vector<double> model, measured;
  std::vector<double> residual;  ///< model - measured
};

/// Coverage of one comparison window by the record (over all channels).
struct WindowCoverage {
  TimeWindow window;
  bool covered = false;
  double fraction = 0;  ///< largest covered fraction any channel reaches, 0..1
};

struct CompareResult {
  explicit CompareResult(CaseFile compared) : compared_case(std::move(compared)) {}
  std::string case_name;
  /// The compared case: the case as given with the measurement's sensor
  /// position and high-pass (what the history keeps).
  CaseFile compared_case;
  std::string model_revision;  ///< CaseRevision(compared_case)
  Measurement measurement;
  std::vector<double> t;       ///< measurement times after alignment, s
  Alignment alignment;
  std::string align_channel;
  double t_on_s = 0, t_off_s = 0;      ///< motor on and off, s
  std::vector<TimeWindow> windows;     ///< start, steady, stop of the case
  std::vector<WindowCoverage> coverage;  ///< per window
  std::vector<TimeGap> holes;          ///< holes of the record (left out of every metric)
  /// Holes and windows not (fully) covered, each naming the file, one line each.
  std::vector<std::string> record_notes;
  std::vector<ComparedChannel> channels;
  std::vector<ChannelMetrics> metrics;  ///< channel-major, windows in order
  std::optional<Localization> localization;  ///< where the residual sits
  std::string localization_error;       ///< why it is not available ("" if it is)
  /// Mean NRMSE (by the measured range) over every finite channel-window
  /// metric except the crank angle.
  double mean_nrmse = 0;
};

/// A short content hash (FNV-1a of CaseFile::ToToml, 10 hex digits): the
/// model revision a compare belongs to.
std::string CaseRevision(const CaseFile& file);

/// Compares `file` with `measurement`. Throws InputError if they have no
/// channel in common or the record covers none of the windows, SolverError if
/// the simulation fails.
CompareResult CompareCase(const CaseFile& file, Measurement measurement,
                          const CompareOptions& options = {});

}  // namespace sprung::validate
