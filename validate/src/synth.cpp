#include "sprung/validate/synth.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>
#include <map>
#include <set>

#include "format.h"
#include "sprung/errors.h"
#include "sprung/random.h"
#include "sprung/validate/signals.h"
#include "sprung/validate/spectrum.h"
#include "sprung/validate/speed_chain.h"

namespace sprung::validate {

using internal::Fmt;

std::string SpeedSensorName(SpeedSensor source) {
  switch (source) {
    case SpeedSensor::kDirect:
      return "direct";
    case SpeedSensor::kEncoder:
      return "encoder";
    case SpeedSensor::kTachometer:
      return "tachometer";
  }
  return "?";
}

SpeedSensor ParseSpeedSensor(const std::string& name) {
  for (SpeedSensor s : {SpeedSensor::kDirect, SpeedSensor::kEncoder, SpeedSensor::kTachometer})
    if (SpeedSensorName(s) == name) return s;
  throw InputError("speed source '" + name + "'; expected direct, encoder or tachometer");
}

void SpeedChain::Validate() const {
  if (encoder_counts_per_rev < 4 || encoder_counts_per_rev > (1 << 24)) {
    throw InputError("SpeedChain.encoder_counts_per_rev = " +
                     std::to_string(encoder_counts_per_rev) + "; expected 4..16777216");
  }
  if (!(smoothing_s >= 0) || !std::isfinite(smoothing_s) || smoothing_s > 1.0) {
    throw InputError("SpeedChain.smoothing_s = " + Fmt(smoothing_s) + "; expected 0..1 s");
  }
  if (tacho_pulses_per_rev < 1 || tacho_pulses_per_rev > 100000) {
    throw InputError("SpeedChain.tacho_pulses_per_rev = " + std::to_string(tacho_pulses_per_rev) +
                     "; expected 1..100000");
  }
  if (!(tacho_timeout_s > 0) || !std::isfinite(tacho_timeout_s)) {
    throw InputError("SpeedChain.tacho_timeout_s = " + Fmt(tacho_timeout_s) +
                     "; expected a finite value > 0 s");
  }
}

std::vector<double> PinkNoise(std::size_t n, double fs_hz, double rms_si, Rng& rng) {
  if (n < 4 || !(fs_hz > 0)) {
    throw InputError("PinkNoise: n = " + std::to_string(n) + ", fs = " + Fmt(fs_hz) +
                     " Hz; expected n >= 4 and fs > 0");
  }
  // Shape white noise by f^-1/2 in the frequency domain (Hermitian spectrum:
  // the result is real). Bin k holds f_k = k fs / n; DC is set to zero.
  std::vector<std::complex<double>> spec(n, 0.0);
  for (std::size_t k = 1; k <= n / 2; ++k) {
    const double g = 1.0 / std::sqrt(static_cast<double>(k));
    const double re = rng.Normal(), im = rng.Normal();
    spec[k] = {g * re, g * im};
    if (k == n - k) spec[k] = g * re;  // Nyquist bin of an even n is real
    else spec[n - k] = std::conj(spec[k]);
  }
  const auto x = Fft(std::move(spec), /*inverse=*/true);
  std::vector<double> out(n);
  double ss = 0;
  for (std::size_t i = 0; i < n; ++i) {
    out[i] = x[i].real();
    ss += out[i] * out[i];
  }
  const double scale = ss > 0 ? rms_si / std::sqrt(ss / static_cast<double>(n)) : 0.0;
  for (double& v : out) v *= scale;
  return out;
}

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
  for (double a : accelerometer_tilt_rad) {
    if (!std::isfinite(a) || std::abs(a) > std::numbers::pi) {
      throw InputError("BenchOptions.accelerometer_tilt_rad has " + Fmt(a) +
                       "; expected finite components within +-pi rad");
    }
  }
  if (holes > 0 && (!(hole_length_s > 0) || !std::isfinite(hole_length_s))) {
    throw InputError("BenchOptions.hole_length_s = " + Fmt(hole_length_s) +
                     "; expected a finite value > 0 s");
  }
  speed.Validate();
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
  // Sensor tilt: the three acc channels rotated together on the fine grid.
  std::map<std::string, std::vector<double>> tilted;
  const Eigen::Vector3d tilt(options.accelerometer_tilt_rad[0], options.accelerometer_tilt_rad[1],
                             options.accelerometer_tilt_rad[2]);
  if (tilt.norm() > 0) {
    const std::vector<double>* acc[3] = {nullptr, nullptr, nullptr};
    for (const BenchChannel& ch : channels)
      for (int a = 0; a < 3; ++a)
        if (ch.name == std::string("acc_") + "xyz"[a] + "_ms2") acc[a] = &ch.values_si;
    for (int a = 0; a < 3; ++a) {
      if (!acc[a] || acc[a]->size() != t_model.size()) {
        throw InputError("EmulateBench: a sensor tilt needs all three channels acc_x_ms2, "
                         "acc_y_ms2, acc_z_ms2 on the model grid");
      }
    }
    const Eigen::Matrix3d rt =
        Eigen::AngleAxisd(tilt.norm(), tilt.normalized()).toRotationMatrix().transpose();
    for (int a = 0; a < 3; ++a) tilted[std::string("acc_") + "xyz"[a] + "_ms2"].resize(t_model.size());
    for (std::size_t i = 0; i < t_model.size(); ++i) {
      const Eigen::Vector3d f((*acc[0])[i], (*acc[1])[i], (*acc[2])[i]);
      const Eigen::Vector3d r = rt * f;
      for (int a = 0; a < 3; ++a) tilted[std::string("acc_") + "xyz"[a] + "_ms2"][i] = r[a];
    }
    m.notes.push_back("accelerometer tilted by " + Fmt(tilt.norm() * 180 / std::numbers::pi) +
                      " deg about (" + Fmt(tilt.x() / tilt.norm(), 3) + ", " +
                      Fmt(tilt.y() / tilt.norm(), 3) + ", " + Fmt(tilt.z() / tilt.norm(), 3) +
                      ") in B");
  }
  // Speed chain: encoder angle at the bench samples, or tachometer speed.
  const SpeedChain& sc = options.speed;
  std::vector<double> encoder_angle;
  if (sc.source != SpeedSensor::kDirect) {
    const BenchChannel* angle = nullptr;
    for (const BenchChannel& ch : channels)
      if (ch.name == "crank_angle_deg") angle = &ch;
    if (!angle || angle->values_si.size() != t_model.size()) {
      throw InputError("EmulateBench: speed source " + SpeedSensorName(sc.source) +
                       " needs the channel crank_angle_deg (true crank angle, rad) on the model "
                       "grid");
    }
    if (sc.source == SpeedSensor::kEncoder) {
      encoder_angle = EncoderAngle(InterpolateLinear(t_model, angle->values_si, t_true),
                                   sc.encoder_counts_per_rev);
      if (sc.write_header) {
        m.header["speed_source"] = "encoder";
        m.header["encoder_counts_per_rev"] = std::to_string(sc.encoder_counts_per_rev);
        // The window actually used (2h samples), which may differ from the
        // requested one by rounding.
        const auto h = static_cast<std::size_t>(
            std::max(1.0, std::round(0.5 * sc.smoothing_s * options.sample_rate_hz)));
        m.header["speed_smoothing_s"] = Fmt(2.0 * static_cast<double>(h) * dt, 10);
      }
    } else if (sc.write_header) {
      m.header["speed_source"] = "tachometer";
      m.header["tacho_pulses_per_rev"] = std::to_string(sc.tacho_pulses_per_rev);
      m.header["tacho_timeout_s"] = Fmt(sc.tacho_timeout_s, 10);
    }
  }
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
    if (ch.noise_sd_si < 0 || ch.drift_walk_sd_si_per_sqrt_s < 0 || !(ch.pink_sd_si >= 0)) {
      throw InputError("EmulateBench: channel '" + ch.name + "': negative noise or drift sd");
    }
    const bool is_acc = ch.name.rfind("acc_", 0) == 0;
    std::vector<double> clean = tilted.count(ch.name) ? tilted.at(ch.name) : ch.values_si;
    std::string what;
    if (is_acc && options.accelerometer_highpass_hz > 0) {
      // The sensor filters the continuous signal; the model grid is dense.
      clean = HighPassFirstOrderAt(t_model, clean, options.accelerometer_highpass_hz,
                                   FilterInit::kSteadyState);
      what += "IEPE high-pass " + Fmt(options.accelerometer_highpass_hz) + " Hz; ";
    }
    std::vector<double> x;
    if (sc.source == SpeedSensor::kEncoder && ch.name == "crank_angle_deg") {
      x = encoder_angle;
      what += "encoder " + std::to_string(sc.encoder_counts_per_rev) + " counts/rev; ";
    } else if (sc.source == SpeedSensor::kEncoder && ch.name == "crank_speed_rpm") {
      const auto h = static_cast<std::size_t>(
          std::max(1.0, std::round(0.5 * sc.smoothing_s * options.sample_rate_hz)));
      x = CentredDifference(t_true, encoder_angle, h);
      what += "from the encoder angle (" + std::to_string(sc.encoder_counts_per_rev) +
              " counts/rev), centred difference over " + Fmt(2.0 * h * dt) + " s" +
              (sc.write_header ? "" : " (not stated in the header)") + "; ";
    } else if (sc.source == SpeedSensor::kTachometer && ch.name == "crank_speed_rpm") {
      const BenchChannel* angle = nullptr;
      for (const BenchChannel& a : channels)
        if (a.name == "crank_angle_deg") angle = &a;
      x = TachometerSpeed(t_model, angle->values_si, sc.tacho_pulses_per_rev, sc.tacho_timeout_s,
                          t_true);
      what += "tachometer " + std::to_string(sc.tacho_pulses_per_rev) + " pulses/rev" +
              (sc.write_header ? "" : " (not stated in the header)") + "; ";
    } else {
      x = InterpolateLinear(t_model, clean, t_true);
    }
    if (ch.pink_sd_si > 0) {
      Rng pink_rng(options.seed ^ (0xBF58476D1CE4E5B9ULL * (c + 1)));
      const std::vector<double> pink = PinkNoise(n, options.sample_rate_hz, ch.pink_sd_si, pink_rng);
      for (std::size_t i = 0; i < n; ++i) x[i] += pink[i];
      what += "1/f drift RMS " + Fmt(ch.pink_sd_si) + "; ";
    }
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
  const std::set<std::size_t> single_drops = drop;
  std::vector<std::pair<std::size_t, std::size_t>> hole_rows;  // [first, last] rows removed
  if (options.holes > 0) {
    const auto len = static_cast<std::size_t>(std::max(1.0, std::round(options.hole_length_s / dt)));
    if (options.holes * (len + 2) > n / 2) {
      throw InputError("EmulateBench: " + std::to_string(options.holes) + " holes of " +
                       Fmt(options.hole_length_s) + " s; expected them to cover at most half of "
                       "the " + std::to_string(n) + " samples");
    }
    Rng hole_rng(options.seed ^ 0x94D049BB133111EBULL);
    while (hole_rows.size() < options.holes) {
      const std::size_t first = 1 + hole_rng.BelowByModulo(n - len - 1);
      const std::size_t last = first + len - 1;
      bool clash = false;  // keep at least one sample between holes and single drops
      for (const auto& [a, b] : hole_rows) clash = clash || (first <= b + 1 && last + 1 >= a);
      for (std::size_t d : single_drops) clash = clash || (d + 1 >= first && d <= last + 1);
      if (clash) continue;
      hole_rows.emplace_back(first, last);
    }
    for (const auto& [a, b] : hole_rows)
      for (std::size_t i = a; i <= b; ++i) drop.insert(i);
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
  for (const auto& [a, b] : hole_rows) {
    m.notes.push_back("hole: " + std::to_string(b - a + 1) + " samples missing from file time " +
                      Fmt(t_file[a], 10) + " s to " + Fmt(t_file[b], 10) + " s");
  }
  if (!single_drops.empty()) {
    std::string rows;
    for (std::size_t i : single_drops) rows += (rows.empty() ? "" : ", ") + Fmt(t_file[i], 10);
    m.notes.push_back("dropped " + std::to_string(single_drops.size()) + " samples at file times " +
                      rows + " s");
  }
  if (!blank.empty()) {
    m.notes.push_back("blanked " + std::to_string(blank.size()) + " cells (NaN)");
  }
  return m;
}

}  // namespace sprung::validate
