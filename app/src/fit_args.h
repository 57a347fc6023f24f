// The fit options of `sprung calibrate` and `sprung diagnose` from their
// command-line arguments (the fit itself is sprung::validate, fit.h).
#pragma once

#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "sprung/report/table.h"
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

/// The noise sigma used per channel and window (validate::NoiseCell), as a
/// report table (sigmas in the channel's SI unit) ...
inline report::Table NoiseTable(const validate::FitSetup& setup) {
  report::Table t;
  t.columns = {"channel", "window", "sigma_si",  "sigma_prestart_si", "sigma_motion_si",
               "source",  "n",      "n_record", "n_eff", "n_behind_sigma"};
  for (const auto& c : setup.noise_cells)
    t.rows.push_back({c.channel, c.window, c.sigma, c.sigma_prestart, c.sigma_motion, c.source,
                      static_cast<long long>(c.n), static_cast<long long>(c.n_record), c.n_eff,
                      c.n_sigma});
  return t;
}

/// ... and as JSON rows.
inline nlohmann::json NoiseJson(const validate::FitSetup& setup) {
  nlohmann::json j = nlohmann::json::array();
  for (const auto& c : setup.noise_cells)
    j.push_back({{"channel", c.channel},
                 {"window", c.window},
                 {"sigma_si", c.sigma},
                 {"sigma_prestart_si", c.sigma_prestart},
                 {"sigma_motion_si", c.sigma_motion},
                 {"source", c.source},
                 {"n", c.n},
                 {"n_record", c.n_record},
                 {"n_eff", c.n_eff},
                 {"n_behind_sigma", c.n_sigma}});
  return j;
}

}  // namespace sprung::app
