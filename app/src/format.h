// Number formatting shared by the commands and their reports.
#pragma once

#include <cmath>
#include <iomanip>
#include <sstream>
#include <string>

#include "sprung/units.h"

namespace sprung::app {

/// v with `digits` significant digits (std::setprecision), e.g. 8.216 mm.
inline std::string FormatSignificant(double v, int digits) {
  std::ostringstream os;
  os << std::setprecision(digits) << v;
  return os.str();
}

/// The reports' default: 4 significant digits.
inline std::string Fmt(double v, int digits = 4) { return FormatSignificant(v, digits); }
/// The optimisation reports' default: 5 significant digits.
inline std::string Fmt5(double v, int digits = 5) { return FormatSignificant(v, digits); }

/// An SI value in `unit` (a case key's unit; "" or "1": dimensionless, unchanged).
inline double InUnit(double si, const std::string& unit) {
  return unit.empty() || unit == "1" ? si : FromSi(si, unit);
}

/// "1.044 +- 0.0049 mm": a fitted value and its standard error, both SI,
/// written in `unit` (InUnit); a standard error that is not finite (the data
/// do not determine the parameter, FillFitStatistics) is said in words, not
/// printed as "+- inf".
inline std::string ValueWithError(double x_si, double se_si, const std::string& unit, int value_digits = 4,
                                  int error_digits = 2) {
  const std::string u = unit.empty() || unit == "1" ? "" : " " + unit;
  if (!std::isfinite(se_si)) return Fmt(InUnit(x_si, unit), value_digits) + u + " (not determined by the data)";
  return Fmt(InUnit(x_si, unit), value_digits) + " +- " + Fmt(InUnit(se_si, unit), error_digits) + u;
}

}  // namespace sprung::app
