// The case keys of `sprung calibrate --keys` and `sprung diagnose --calibrate`:
// a comma list or a factor sheet (sprung::doe) turned into bounded SI
// parameters, and their values written back into a case document.
#pragma once

#include <string>
#include <vector>

#include "sprung/case_file.h"

namespace sprung::study {

/// A case key to calibrate, SI.
struct CalibrationKey {
  std::string key;                           ///< dotted case path
  std::string unit;                          ///< unit to write it in ("N/m"; "" dimensionless)
  double initial = 0, lower = 0, upper = 0;  ///< SI
};

/// Parses --keys: a factor sheet (CSV/XLSX with key, low, high, unit; an
/// existing file) or a comma list of "key" (bounds: half to twice the case
/// value) or "key:low:high" (in the unit the case writes the key in).
std::vector<CalibrationKey> ParseCalibrationKeys(const std::string& spec, const CaseFile& base);
/// Sets keys[i] to x[i] (SI) in `file`, written in keys[i].unit.
void ApplyCalibrationKeys(CaseFile& file, const std::vector<CalibrationKey>& keys,
                          const std::vector<double>& x);

}  // namespace sprung::study
