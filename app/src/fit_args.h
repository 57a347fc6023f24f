// The fit options of `sprung calibrate` and `sprung diagnose` from their
// command-line arguments (the fit itself is sprung::validate, fit.h).
#pragma once

#include <sstream>
#include <string>
#include <vector>

#include "commands.h"
#include "sprung/validate/fit.h"

namespace sprung::app {

/// "a, b,c" -> {"a", "b", "c"} (blanks trimmed, empty items dropped).
inline std::vector<std::string> SplitCommaList(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    item.erase(0, item.find_first_not_of(" \t"));
    item.erase(item.find_last_not_of(" \t") + 1);
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

/// The fit options of a command's arguments (channels, windows, holdout,
/// rtol, alignment).
inline validate::FitSetupOptions FitSetupOptionsFrom(const FitArgs& args) {
  validate::FitSetupOptions so;
  so.channels = SplitCommaList(args.channels);
  so.windows = SplitCommaList(args.windows);
  so.holdout = args.holdout;
  so.rtol = args.rtol;
  so.align = !args.no_align;
  return so;
}

}  // namespace sprung::app
