// Number formatting shared by the commands and their reports.
#pragma once

#include <iomanip>
#include <sstream>
#include <string>

namespace sprung::app {

/// v with `digits` significant digits (std::setprecision), e.g. 8.216 mm.
inline std::string FormatSignificant(double v, int digits) {
  std::ostringstream os;
  os << std::setprecision(digits) << v;
  return os.str();
}

}  // namespace sprung::app
