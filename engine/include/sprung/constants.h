// Numeric constants shared by the whole project (one definition, so that the
// translation units of a unity build never see two).
#pragma once

#include <limits>
#include <numbers>

namespace sprung {

inline constexpr double kPi = std::numbers::pi;
/// "No value" in result tables and plots (written as an empty cell / a line break).
inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace sprung
