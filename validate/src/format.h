// Small private helpers for messages and labels.
#pragma once

#include <cmath>
#include <cstdio>
#include <string>

namespace sprung::validate::internal {

/// printf "%.*g" formatting.
inline std::string Fmt(double v, int precision = 6) {
  if (std::isnan(v)) return "NaN";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", precision, v);
  return buf;
}

/// Fixed-point formatting with `decimals` digits after the point.
inline std::string Fixed(double v, int decimals) {
  if (std::isnan(v)) return "NaN";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

/// "1st", "2nd", "3rd", "4th", ...
inline std::string Ordinal(int n) {
  const char* suffix = "th";
  if (n % 100 < 11 || n % 100 > 13) {
    if (n % 10 == 1) suffix = "st";
    if (n % 10 == 2) suffix = "nd";
    if (n % 10 == 3) suffix = "rd";
  }
  return std::to_string(n) + suffix;
}

}  // namespace sprung::validate::internal
