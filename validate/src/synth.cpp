#include "sprung/validate/synth.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "format.h"
#include "sprung/errors.h"
#include "sprung/random.h"
#include "sprung/validate/signals.h"

namespace sprung::validate {

using internal::Fmt;

void BenchOptions::Validate() const {
  if (!(sample_rate_hz > 0) || !std::isfinite(sample_rate_hz)) {
    throw InputError("BenchOptions.sample_rate_hz = " + Fmt(sample_rate_hz) +
                     "; expected a finite value > 0 Hz");
  }
  if (!(t_end_s > t_start_s)) {
    throw InputError("BenchOptions: t_start_s = " + Fmt(t_start_s) + " s, t_end_s = " +
                     Fmt(t_end_s) + " s; expected t_start_s < t_end_s");
  }
  if (!std::isfinite(trigger_offset_s)) {
    throw InputError("BenchOptions.trigger_offset_s is not finite");
  }
  if (accelerometer_highpass_hz < 0 || accelerometer_highpass_hz >= 0.5 * sample_rate_hz) {
    throw InputError("BenchOptions.accelerometer_highpass_hz = " +
                     Fmt(accelerometer_highpass_hz) + "; expected 0 <= fc < fs/2");
  }
}

Measurement EmulateBench(const std::vector<double>& t_model,
                         const std::vector<BenchChannel>& channels, const BenchOptions& options) {
  options.Validate();
  if (t_model.size() < 2) {
    throw InputError("EmulateBench: the model grid has " + std::to_string(t_model.size()) +
                     " samples; expected at least 2");
  }
  const double dt = 1.0 / options.sample_rate_hz;
  const auto n = static_cast<std::size_t>(
      std::floor((options.t_end_s - options.t_start_s) / dt + 1e-9)) + 1;
  std::vector<double> t_file(n), t_true(n);
  for (std::size_t i = 0; i < n; ++i) {
    t_file[i] = options.t_start_s + static_cast<double>(i) * dt;
    t_true[i] = t_file[i] - options.trigger_offset_s;
  }
  if (t_true.front() < t_model.front() || t_true.back() > t_model.back()) {
    throw InputError("EmulateBench: the model grid [" + Fmt(t_model.front()) + ", " +
                     Fmt(t_model.back()) + "] s does not cover the true sample times [" +
                     Fmt(t_true.front()) + ", " + Fmt(t_true.back()) +
                     "] s (file times minus trigger offset); expected a model run covering "
                     "them (add a pre-start segment at rest for t < 0)");
  }
  Measurement m;
  m.accelerometer_highpass_hz = options.accelerometer_highpass_hz;
  m.highpass_from_header = true;
  m.accelerometer_position_m = options.accelerometer_position_m;
  m.sample_rate_hz = options.sample_rate_hz;
  m.header_sample_rate_hz = options.sample_rate_hz;
  m.nominal_dt_s = dt;
  m.header["source"] = "sprung bench emulator, seed " + std::to_string(options.seed);
  m.notes.push_back("synthetic: " + std::to_string(n) + " samples at " +
                    Fmt(options.sample_rate_hz) + " Hz, trigger offset " +
                    Fmt(options.trigger_offset_s) + " s, seed " + std::to_string(options.seed));
  for (std::size_t c = 0; c < channels.size(); ++c) {
    const BenchChannel& ch = channels[c];
    if (!FindKnownColumn(ch.name) || ch.name == "time_s") {
      throw InputError("EmulateBench: channel '" + ch.name +
                       "' is not a section 9 column (crank_angle_deg, crank_speed_rpm, "
                       "cylinder_pressure_bar, acc_x_ms2, acc_y_ms2, acc_z_ms2)");
    }
    if (ch.values_si.size() != t_model.size()) {
      throw InputError("EmulateBench: channel '" + ch.name + "' has " +
                       std::to_string(ch.values_si.size()) + " values but the model grid " +
                       std::to_string(t_model.size()));
    }
    if (ch.adc_bits != 0 && (ch.adc_bits < 2 || ch.adc_bits > 32 || !(ch.adc_max_si > ch.adc_min_si))) {
      throw InputError("EmulateBench: channel '" + ch.name + "': adc_bits = " +
                       std::to_string(ch.adc_bits) + ", range [" + Fmt(ch.adc_min_si) + ", " +
                       Fmt(ch.adc_max_si) + "]; expected 2..32 bits and min < max");
    }
    if (ch.noise_sd_si < 0 || ch.drift_walk_sd_si_per_sqrt_s < 0) {
      throw InputError("EmulateBench: channel '" + ch.name + "': negative noise or drift sd");
    }
    std::vector<double> clean = ch.values_si;
    const bool is_acc = ch.name.rfind("acc_", 0) == 0;
    std::string what;
    if (is_acc && options.accelerometer_highpass_hz > 0) {
      // The sensor filters the continuous signal; the model grid is dense.
      clean = HighPassFirstOrderAt(t_model, clean, options.accelerometer_highpass_hz,
                                   FilterInit::kSteadyState);
      what += "IEPE high-pass " + Fmt(options.accelerometer_highpass_hz) + " Hz; ";
    }
    std::vector<double> x = InterpolateLinear(t_model, clean, t_true);
    Rng rng(options.seed ^ (0x9E3779B97F4A7C15ULL * (c + 1)));
    double walk = 0;
    std::size_t clipped = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (i > 0 && ch.drift_walk_sd_si_per_sqrt_s > 0) {
        walk += ch.drift_walk_sd_si_per_sqrt_s * std::sqrt(dt) * rng.Normal();
      }
      x[i] += ch.drift_rate_si_per_s * (t_file[i] - t_file[0]) + walk;
      if (ch.noise_sd_si > 0) x[i] += ch.noise_sd_si * rng.Normal();
      if (ch.adc_bits > 0) {
        const double levels = std::ldexp(1.0, ch.adc_bits);
        const double q = (ch.adc_max_si - ch.adc_min_si) / levels;
        double code = std::round((x[i] - ch.adc_min_si) / q);
        if (code < 0 || code > levels - 1) {
          ++clipped;
          code = std::clamp(code, 0.0, levels - 1);
        }
        x[i] = ch.adc_min_si + code * q;
      }
    }
    if (ch.drift_rate_si_per_s != 0) what += "linear drift " + Fmt(ch.drift_rate_si_per_s) + "/s; ";
    if (ch.drift_walk_sd_si_per_sqrt_s > 0) {
      what += "random-walk drift " + Fmt(ch.drift_walk_sd_si_per_sqrt_s) + "/sqrt(s); ";
    }
    if (ch.noise_sd_si > 0) what += "noise sd " + Fmt(ch.noise_sd_si) + "; ";
    if (ch.adc_bits > 0) {
      what += std::to_string(ch.adc_bits) + "-bit ADC [" + Fmt(ch.adc_min_si) + ", " +
              Fmt(ch.adc_max_si) + "]";
      if (clipped) what += " (" + std::to_string(clipped) + " samples clipped)";
      what += "; ";
    }
    m.notes.push_back(ch.name + " (SI " + std::string(Measurement::SiUnit(ch.name)) + "): " +
                      (what.empty() ? std::string("clean") : what.substr(0, what.size() - 2)));
    m.channels_si[ch.name] = std::move(x);
  }
  // Dropped rows and NaN cells (interior only, distinct).
  Rng rng(options.seed ^ 0xD1B54A32D192ED03ULL);
  std::set<std::size_t> drop;
  if (options.dropped_samples > 0) {
    if (options.dropped_samples > n / 4) {
      throw InputError("EmulateBench: dropped_samples = " + std::to_string(options.dropped_samples) +
                       "; expected at most a quarter of the " + std::to_string(n) + " samples");
    }
    while (drop.size() < options.dropped_samples) drop.insert(1 + rng.BelowByModulo(n - 2));
  }
  std::vector<std::string> names;
  for (const auto& [name, v] : m.channels_si) names.push_back(name);
  std::set<std::pair<std::size_t, std::size_t>> blank;
  if (options.nan_cells > 0 && !names.empty()) {
    if (options.nan_cells > n / 4) {
      throw InputError("EmulateBench: nan_cells = " + std::to_string(options.nan_cells) +
                       "; expected at most a quarter of the samples");
    }
    while (blank.size() < options.nan_cells) {
      const std::size_t row = 1 + rng.BelowByModulo(n - 2);
      if (drop.count(row)) continue;
      blank.insert({row, rng.BelowByModulo(names.size())});
    }
  }
  for (const auto& [row, col] : blank) m.channels_si[names[col]][row] = std::nan("");
  for (std::size_t i = 0; i < n; ++i) {
    if (drop.count(i)) continue;
    m.t.push_back(t_file[i]);
  }
  for (auto& [name, v] : m.channels_si) {
    std::vector<double> kept;
    kept.reserve(m.t.size());
    for (std::size_t i = 0; i < n; ++i) {
      if (!drop.count(i)) kept.push_back(v[i]);
    }
    v = std::move(kept);
  }
  m.filled.assign(m.t.size(), 0);
  m.line_of_sample.assign(m.t.size(), 0);
  m.missing_samples = drop.size();
  if (!drop.empty()) {
    std::string rows;
    for (std::size_t i : drop) rows += (rows.empty() ? "" : ", ") + Fmt(t_file[i], 10);
    m.notes.push_back("dropped " + std::to_string(drop.size()) + " samples at file times " +
                      rows + " s");
  }
  if (!blank.empty()) {
    m.notes.push_back("blanked " + std::to_string(blank.size()) + " cells (NaN)");
  }
  return m;
}

}  // namespace sprung::validate
