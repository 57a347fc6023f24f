// The case keys of `sprung calibrate --keys` and `sprung diagnose --calibrate`:
// a comma list or a factor sheet (sprung::doe) turned into bounded SI
// parameters, and their values written back into a case document; and the
// calibration of `sprung calibrate` (the fit of validate/fit.h over them).
#pragma once

#include <string>
#include <vector>

#include "sprung/case_file.h"
#include "sprung/case_key.h"
#include "sprung/validate/fit.h"

namespace sprung::study {

/// A case key to calibrate, SI.
struct CalibrationKey {
  std::string key;                           ///< key address as given (sprung/case_key.h)
  std::string unit;                          ///< unit to write it in ("N/m"; "" dimensionless)
  double initial = 0, lower = 0, upper = 0;  ///< SI
  CaseKey address;                           ///< the key resolved in the base case
};

/// Parses --keys: a factor sheet (CSV/XLSX with key, low, high, unit; an
/// existing file) or a comma list of "key" (bounds: half to twice the case
/// value) or "key:low:high" (numbers in the unit the case writes the key in,
/// or quantities in any unit of its dimension: "key:0.5 N/mm:6 N/mm"). Keys
/// in every form of sprung/case_key.h: a vector key addressed as a whole is
/// one parameter for all its components; "key[0]" or "key.x" one component.
std::vector<CalibrationKey> ParseCalibrationKeys(const std::string& spec, const CaseFile& base);
/// Sets keys[i] to x[i] (SI) in `file`, written in keys[i].unit.
void ApplyCalibrationKeys(CaseFile& file, const std::vector<CalibrationKey>& keys,
                          const std::vector<double>& x);

/// What `sprung calibrate` computes (all SI).
struct CalibrationRun {
  explicit CalibrationRun(const CaseFile& original) : calibrated(original) {}
  /// The fit: estimates, standard errors, 95 % intervals, correlation (outcome.fit).
  validate::FitOutcome outcome;
  /// Residuals on every window with the model channels, at the start and at the optimum.
  validate::Residuals before, after;
  /// NRMSE per channel and window at the start and at the optimum.
  std::vector<validate::ChannelMetrics> metrics_before, metrics_after;
  /// The original case with the keys at the optimum, data-file paths absolute.
  CaseFile calibrated;
};

/// Fits `keys` to the setup's measurement (validate::FitCase) and evaluates
/// the start and the optimum on every window. Throws SolverError if the model
/// cannot be re-evaluated there; a fit that does not converge is a result
/// (outcome.fit.ok, status).
CalibrationRun Calibrate(const validate::FitSetup& setup, const std::vector<CalibrationKey>& keys,
                         const validate::LeastSquaresOptions& options);

}  // namespace sprung::study
