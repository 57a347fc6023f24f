// The case keys of `sprung calibrate --keys` and `sprung diagnose --calibrate`:
// a comma list or a factor sheet (sprung::doe) turned into bounded SI
// parameters, and their values written back into a case document.
#pragma once

#include <string>
#include <vector>

#include "sprung/case_file.h"
#include "sprung/case_key.h"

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

}  // namespace sprung::study
