#include "sprung/validate/metrics.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>

#include "format.h"
#include "sprung/errors.h"
#include "sprung/validate/measurement.h"
#include "sprung/validate/signals.h"
#include "sprung/validate/spectrum.h"
#include "sprung/constants.h"

namespace sprung::validate {
namespace {

using internal::Fmt;
using sprung::kNaN;

void CheckLengths(const std::vector<double>& a, const std::vector<double>& b, const char* what) {
  if (a.size() != b.size()) {
    throw InputError(std::string(what) + ": model has " + std::to_string(a.size()) +
                     " samples, measured " + std::to_string(b.size()) +
                     "; expected both on the same sample times (ResampleLinear the model)");
  }
}

double Score(double error, double max_error, double exponent) {
  if (error <= 0) return 1.0;
  if (error >= max_error) return 0.0;
  return std::pow((max_error - error) / max_error, exponent);
}

double Pearson(const double* a, const double* b, std::size_t n) {
  if (n < 2) return kNaN;
  double ma = 0, mb = 0;
  for (std::size_t i = 0; i < n; ++i) {
    ma += a[i];
    mb += b[i];
  }
  ma /= static_cast<double>(n);
  mb /= static_cast<double>(n);
  double sab = 0, saa = 0, sbb = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double da = a[i] - ma, db = b[i] - mb;
    sab += da * db;
    saa += da * da;
    sbb += db * db;
  }
  if (saa <= 0 || sbb <= 0) return (saa <= 0 && sbb <= 0) ? 1.0 : 0.0;
  return sab / std::sqrt(saa * sbb);
}

// DTW with a Sakoe-Chiba band; returns the warped copies of a and b.
void Dtw(const std::vector<double>& a, const std::vector<double>& b, std::size_t radius,
         std::vector<double>* aw, std::vector<double>* bw) {
  const std::size_t n = a.size();
  const std::size_t width = 2 * radius + 1;
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> prev(width, inf), cur(width, inf);
  std::vector<std::uint8_t> dir(n * width, 0);  // 0 diag, 1 from (i-1, j), 2 from (i, j-1)
  // Column index j = i - radius + k, k in [0, width).
  auto band_index = [&](std::size_t i, std::size_t j) -> std::ptrdiff_t {
    return static_cast<std::ptrdiff_t>(j) - static_cast<std::ptrdiff_t>(i) +
           static_cast<std::ptrdiff_t>(radius);
  };
  for (std::size_t i = 0; i < n; ++i) {
    std::fill(cur.begin(), cur.end(), inf);
    const std::size_t j_lo = i > radius ? i - radius : 0;
    const std::size_t j_hi = std::min(n - 1, i + radius);
    for (std::size_t j = j_lo; j <= j_hi; ++j) {
      const std::size_t k = static_cast<std::size_t>(band_index(i, j));
      const double d = (a[i] - b[j]) * (a[i] - b[j]);
      if (i == 0 && j == 0) {
        cur[k] = d;
        continue;
      }
      double best = inf;
      std::uint8_t from = 0;
      if (i > 0 && j > 0) {  // diagonal: (i-1, j-1) has band index k in prev
        best = prev[k];
        from = 0;
      }
      if (i > 0 && k + 1 < width && prev[k + 1] < best) {  // (i-1, j): index k+1 in prev
        best = prev[k + 1];
        from = 1;
      }
      if (j > j_lo && cur[k - 1] < best) {  // (i, j-1): index k-1 in cur
        best = cur[k - 1];
        from = 2;
      }
      cur[k] = d + best;
      dir[i * width + k] = from;
    }
    std::swap(prev, cur);
  }
  std::vector<std::pair<std::size_t, std::size_t>> path;
  std::size_t i = n - 1, j = n - 1;
  path.emplace_back(i, j);
  while (i > 0 || j > 0) {
    const std::uint8_t from = dir[i * width + static_cast<std::size_t>(band_index(i, j))];
    if (i == 0) {
      --j;
    } else if (j == 0) {
      --i;
    } else if (from == 0) {
      --i;
      --j;
    } else if (from == 1) {
      --i;
    } else {
      --j;
    }
    path.emplace_back(i, j);
  }
  aw->clear();
  bw->clear();
  for (auto it = path.rbegin(); it != path.rend(); ++it) {
    aw->push_back(a[it->first]);
    bw->push_back(b[it->second]);
  }
}

std::vector<double> SmoothedSlope(const std::vector<double>& x) {
  const std::size_t n = x.size();
  std::vector<double> d(n);
  // Central differences (per sample; dt cancels in the ratio).
  for (std::size_t i = 0; i < n; ++i) {
    if (i == 0) {
      d[i] = x[1] - x[0];
    } else if (i == n - 1) {
      d[i] = x[n - 1] - x[n - 2];
    } else {
      d[i] = 0.5 * (x[i + 1] - x[i - 1]);
    }
  }
  std::vector<double> s(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t half = std::min<std::size_t>({4, i, n - 1 - i});
    double sum = 0;
    for (std::size_t k = i - half; k <= i + half; ++k) sum += d[k];
    s[i] = sum / static_cast<double>(2 * half + 1);
  }
  return s;
}

double L1Ratio(const std::vector<double>& c, const std::vector<double>& e) {
  double num = 0, den = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    num += std::abs(c[i] - e[i]);
    den += std::abs(e[i]);
  }
  if (den <= 0) return num <= 0 ? 0.0 : std::numeric_limits<double>::infinity();
  return num / den;
}

}  // namespace

SpragueGeers ComputeSpragueGeers(const std::vector<double>& model,
                                 const std::vector<double>& measured) {
  CheckLengths(model, measured, "ComputeSpragueGeers");
  double ee = 0, cc = 0, ec = 0;
  for (std::size_t i = 0; i < model.size(); ++i) {
    const double c = model[i], e = measured[i];
    if (!std::isfinite(c) || !std::isfinite(e)) continue;
    ee += e * e;
    cc += c * c;
    ec += e * c;
  }
  SpragueGeers r;
  if (ee <= 0 || cc <= 0) {
    r.magnitude = r.phase = r.combined = kNaN;
    return r;
  }
  r.magnitude = std::sqrt(cc / ee) - 1.0;
  r.phase = std::acos(std::clamp(ec / std::sqrt(ee * cc), -1.0, 1.0)) / std::numbers::pi;
  r.combined = std::hypot(r.magnitude, r.phase);
  r.valid = true;
  return r;
}

void IsoRatingOptions::Validate() const {
  auto positive = [](double v, const char* name) {
    if (!(v > 0) || !std::isfinite(v)) {
      throw InputError(std::string("IsoRatingOptions.") + name + " = " + Fmt(v) +
                       "; expected a finite value > 0");
    }
  };
  positive(a0, "a0");
  positive(b0, "b0");
  if (!(b0 > a0)) {
    throw InputError("IsoRatingOptions: b0 = " + Fmt(b0) + " must exceed a0 = " + Fmt(a0));
  }
  positive(k_z, "k_z");
  positive(eps_p, "eps_p");
  if (eps_p >= 1) throw InputError("IsoRatingOptions.eps_p = " + Fmt(eps_p) + "; expected < 1");
  positive(k_p, "k_p");
  positive(eps_m, "eps_m");
  positive(k_m, "k_m");
  positive(eps_s, "eps_s");
  positive(k_s, "k_s");
  positive(dtw_window, "dtw_window");
  const double w = w_z + w_p + w_m + w_s;
  if (std::abs(w - 1.0) > 1e-9 || w_z < 0 || w_p < 0 || w_m < 0 || w_s < 0) {
    throw InputError("IsoRatingOptions: weights sum to " + Fmt(w) +
                     "; expected non-negative weights summing to 1");
  }
}

IsoRating ComputeIsoRating(const std::vector<double>& model, const std::vector<double>& measured,
                           const IsoRatingOptions& options) {
  options.Validate();
  CheckLengths(model, measured, "ComputeIsoRating");
  const std::size_t n = model.size();
  if (n < 10) {
    throw InputError("ComputeIsoRating: " + std::to_string(n) + " samples; expected >= 10");
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(model[i]) || !std::isfinite(measured[i])) {
      throw InputError("ComputeIsoRating: sample " + std::to_string(i) +
                       " is not finite; expected finite signals (fill NaN first)");
    }
  }
  IsoRating r;
  // Corridor.
  double t_norm = 0;
  for (double e : measured) t_norm = std::max(t_norm, std::abs(e));
  const double inner = options.a0 * t_norm, outer = options.b0 * t_norm;
  double z = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double d = std::abs(model[i] - measured[i]);
    if (d <= inner) {
      z += 1.0;
    } else if (d < outer) {
      z += std::pow((outer - d) / (outer - inner), options.k_z);
    }
  }
  r.corridor = z / static_cast<double>(n);
  // Phase: lag L > 0 pairs model[i + L] with measured[i].
  const int max_lag = static_cast<int>(std::floor(options.eps_p * static_cast<double>(n)));
  int best_lag = 0;
  double best_rho = Pearson(model.data(), measured.data(), n);
  for (int mag = 1; mag <= max_lag; ++mag) {
    for (int sign : {1, -1}) {
      const int lag = sign * mag;
      const std::size_t m = n - static_cast<std::size_t>(mag);
      const double* c = model.data() + (lag > 0 ? mag : 0);
      const double* e = measured.data() + (lag > 0 ? 0 : mag);
      const double rho = Pearson(c, e, m);
      if (rho > best_rho) {
        best_rho = rho;
        best_lag = lag;
      }
    }
  }
  r.shift_samples = best_lag;
  r.correlation = best_rho;
  const double allowed = options.eps_p * static_cast<double>(n);
  r.phase = Score(std::abs(best_lag), allowed, options.k_p);
  // Shifted overlapping parts.
  const std::size_t mag = static_cast<std::size_t>(std::abs(best_lag));
  const std::size_t m = n - mag;
  std::vector<double> cs(model.begin() + static_cast<std::ptrdiff_t>(best_lag > 0 ? mag : 0),
                         model.begin() + static_cast<std::ptrdiff_t>((best_lag > 0 ? mag : 0) + m));
  std::vector<double> es(
      measured.begin() + static_cast<std::ptrdiff_t>(best_lag > 0 ? 0 : mag),
      measured.begin() + static_cast<std::ptrdiff_t>((best_lag > 0 ? 0 : mag) + m));
  // Magnitude.
  std::vector<double> cw = cs, ew = es;
  if (options.use_dtw) {
    const std::size_t radius = static_cast<std::size_t>(
        std::max(0.0, std::ceil(options.dtw_window * static_cast<double>(m)) - 1.0));
    const double cells = static_cast<double>(m) * static_cast<double>(2 * radius + 1);
    if (cells <= options.dtw_max_cells) {
      Dtw(cs, es, radius, &cw, &ew);
      r.dtw_used = true;
    } else {
      r.note = "DTW skipped (" + Fmt(cells, 3) + " band cells > dtw_max_cells = " +
               Fmt(options.dtw_max_cells, 3) + "): magnitude error from the shifted signals";
    }
  }
  r.magnitude_error = L1Ratio(cw, ew);
  r.magnitude = Score(r.magnitude_error, options.eps_m, options.k_m);
  // Slope.
  r.slope_error = L1Ratio(SmoothedSlope(cs), SmoothedSlope(es));
  r.slope = Score(r.slope_error, options.eps_s, options.k_s);
  r.overall = options.w_z * r.corridor + options.w_p * r.phase + options.w_m * r.magnitude +
              options.w_s * r.slope;
  return r;
}

void MetricOptions::Validate() const {
  if (f_min_hz < 0 || !std::isfinite(f_min_hz)) {
    throw InputError("MetricOptions.f_min_hz = " + Fmt(f_min_hz) + "; expected >= 0 Hz");
  }
  iso.Validate();
}

ChannelMetrics CompareChannel(const std::string& channel, const std::vector<double>& t,
                              const std::vector<double>& model,
                              const std::vector<double>& measured, const TimeWindow& window,
                              const MetricOptions& options) {
  options.Validate();
  CheckLengths(model, measured, ("CompareChannel(" + channel + ")").c_str());
  if (t.size() != measured.size()) {
    throw InputError("CompareChannel(" + channel + "): " + std::to_string(t.size()) +
                     " times but " + std::to_string(measured.size()) + " values");
  }
  ChannelMetrics r;
  r.channel = channel;
  r.window = window.name;
  r.t0_s = window.t0_s;
  r.t1_s = window.t1_s;
  const auto [b, e] = WindowIndices(t, window.t0_s, window.t1_s);
  const std::string wname = "window '" + window.name + "' [" + Fmt(window.t0_s) + ", " +
                            Fmt(window.t1_s) + ") s";
  // Nominal step (median: holes do not move it), coverage and holes.
  const double dt = t.size() >= 2 ? 1.0 / SampleRateFromTime(t) : 0.0;
  const auto runs = dt > 0 ? HoleFreeRuns(t, dt, b, e)
                           : std::vector<std::pair<std::size_t, std::size_t>>{{b, e}};
  double covered_s = 0;
  for (const auto& [rb, re] : runs) {
    if (re > rb) {
      covered_s += std::max(0.0, std::min(t[re - 1] + dt, window.t1_s) -
                                     std::max(t[rb], window.t0_s));
    }
  }
  const double width = window.t1_s - window.t0_s;
  r.covered_fraction = width > 0 ? std::clamp(covered_s / width, 0.0, 1.0) : 0.0;
  r.first_sample_s = e > b ? t[b] : kNaN;
  r.last_sample_s = e > b ? t[e - 1] : kNaN;
  for (std::size_t i = std::max<std::size_t>(b, 1); dt > 0 && i < std::min(e + 1, t.size()); ++i) {
    if (IsHoleStep(t[i] - t[i - 1], dt) && t[i - 1] < window.t1_s && t[i] > window.t0_s) {
      r.holes.emplace_back(t[i - 1], t[i]);
    }
  }

  std::vector<double> tw, cw, ew;
  double sq = 0, e_sq = 0, e_min = std::numeric_limits<double>::infinity(), e_max = -e_min;
  double c_peak = -1, e_peak = -1, t_c_peak = kNaN, t_e_peak = kNaN;
  for (std::size_t i = b; i < e; ++i) {
    tw.push_back(t[i]);
    cw.push_back(model[i]);
    ew.push_back(measured[i]);
    if (!std::isfinite(model[i]) || !std::isfinite(measured[i])) {
      ++r.n_skipped_nan;
      continue;
    }
    ++r.n_used;
    const double d = model[i] - measured[i];
    sq += d * d;
    e_sq += measured[i] * measured[i];
    e_min = std::min(e_min, measured[i]);
    e_max = std::max(e_max, measured[i]);
    if (std::abs(model[i]) > c_peak) {
      c_peak = std::abs(model[i]);
      t_c_peak = t[i];
    }
    if (std::abs(measured[i]) > e_peak) {
      e_peak = std::abs(measured[i]);
      t_e_peak = t[i];
    }
  }
  r.dominant_model_hz = r.dominant_measured_hz = r.dominant_error_hz = r.dominant_error_rel = kNaN;
  if (r.n_used < 10) {
    // Not covered by the record (it starts later or stops earlier): a result
    // that says so, not an error (benches often record only the start).
    r.covered = false;
    r.rmse = r.measured_range = r.measured_rms = r.nrmse_range = r.nrmse_rms = kNaN;
    r.peak_model = r.peak_measured = r.peak_error_rel = r.peak_time_error_s = kNaN;
    r.sprague_geers.magnitude = r.sprague_geers.phase = r.sprague_geers.combined = kNaN;
    r.iso.corridor = r.iso.phase = r.iso.magnitude = r.iso.slope = r.iso.overall = kNaN;
    r.iso.correlation = r.iso.magnitude_error = r.iso.slope_error = kNaN;
    r.notes.push_back(wname + " not covered by the record: " + std::to_string(r.n_used) +
                      " valid sample pairs (at least 10 needed)" +
                      (t.empty() ? std::string()
                                 : "; the samples span " + Fmt(t.front()) + " to " +
                                       Fmt(t.back()) + " s"));
    return r;
  }
  if (r.covered_fraction < 0.99) {
    r.notes.push_back(wname + " only partly covered: " + Fmt(100 * r.covered_fraction, 3) +
                      " % (samples from " + Fmt(r.first_sample_s) + " to " +
                      Fmt(r.last_sample_s) + " s" +
                      (r.holes.empty() ? std::string() : ", holes left out") + ")");
  }
  for (const auto& [h0, h1] : r.holes) {
    r.notes.push_back("hole of " + Fmt(h1 - h0, 4) + " s after t = " + Fmt(h0, 6) +
                      " s left out of every metric (no interpolation across it)");
  }
  const double nu = static_cast<double>(r.n_used);
  r.rmse = std::sqrt(sq / nu);
  r.measured_range = e_max - e_min;
  r.measured_rms = std::sqrt(e_sq / nu);
  r.nrmse_range = r.measured_range > 0 ? r.rmse / r.measured_range : kNaN;
  r.nrmse_rms = r.measured_rms > 0 ? r.rmse / r.measured_rms : kNaN;
  r.peak_model = c_peak;
  r.peak_measured = e_peak;
  r.peak_error_rel = e_peak > 0 ? (c_peak - e_peak) / e_peak : kNaN;
  r.peak_time_error_s = t_c_peak - t_e_peak;
  r.sprague_geers = ComputeSpragueGeers(cw, ew);
  if (r.n_skipped_nan > 0) {
    r.notes.push_back(std::to_string(r.n_skipped_nan) +
                      " sample pairs with NaN skipped for NRMSE, peaks and Sprague-Geers");
  }
  if (options.dominant_frequency || options.iso_rating) {
    if (runs.size() > 1) {
      // The spectral parts need a uniform grid: the longest hole-free run.
      std::pair<std::size_t, std::size_t> best{b, b};
      for (const auto& run : runs) {
        if (run.second - run.first > best.second - best.first) best = run;
      }
      const auto from = static_cast<std::ptrdiff_t>(best.first - b);
      const auto to = static_cast<std::ptrdiff_t>(best.second - b);
      tw.assign(tw.begin() + from, tw.begin() + to);
      cw.assign(cw.begin() + from, cw.begin() + to);
      ew.assign(ew.begin() + from, ew.begin() + to);
      r.notes.push_back("dominant frequency and ISO rating on the longest hole-free run, " +
                        Fmt(t[best.first]) + " to " + Fmt(t[best.second - 1]) + " s (" +
                        std::to_string(tw.size()) + " samples)");
    }
    std::size_t filled_c = 0, filled_e = 0;
    const auto cf = FillNanLinear(tw, cw, &filled_c);
    const auto ef = FillNanLinear(tw, ew, &filled_e);
    if (filled_c + filled_e > 0) {
      r.notes.push_back("for the dominant frequency and ISO rating, NaN filled by linear "
                        "interpolation: " +
                        std::to_string(filled_c) + " model and " + std::to_string(filled_e) +
                        " measured samples");
    }
    if (options.dominant_frequency && tw.size() >= 16) {
      const double fs = SampleRateFromTime(tw);
      const auto dc = FindDominantFrequency(cf, fs, options.f_min_hz, options.f_max_hz);
      const auto de = FindDominantFrequency(ef, fs, options.f_min_hz, options.f_max_hz);
      if (dc.found && de.found) {
        r.dominant_model_hz = dc.frequency_hz;
        r.dominant_measured_hz = de.frequency_hz;
        r.dominant_error_hz = dc.frequency_hz - de.frequency_hz;
        r.dominant_error_rel = r.dominant_error_hz / de.frequency_hz;
      } else {
        r.notes.push_back("dominant frequency not available: " +
                          (dc.found ? de.message : dc.message));
      }
    }
    if (options.iso_rating) {
      if (tw.size() >= 10) {
        r.iso = ComputeIsoRating(cf, ef, options.iso);
        if (!r.iso.note.empty()) r.notes.push_back("ISO rating: " + r.iso.note);
      } else {
        r.iso.overall = kNaN;
        r.notes.push_back("ISO rating not available: " + std::to_string(tw.size()) +
                          " samples in the longest hole-free run (at least 10 needed)");
      }
    }
  }
  return r;
}

std::vector<ChannelMetrics> CompareChannelWindows(const std::string& channel,
                                                  const std::vector<double>& t,
                                                  const std::vector<double>& model,
                                                  const std::vector<double>& measured,
                                                  const std::vector<TimeWindow>& windows,
                                                  const MetricOptions& options) {
  std::vector<ChannelMetrics> out;
  for (const TimeWindow& w : windows) {
    out.push_back(CompareChannel(channel, t, model, measured, w, options));
  }
  return out;
}

}  // namespace sprung::validate
