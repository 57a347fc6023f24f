#include "sprung/validate/localize.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <tuple>

#include "format.h"
#include "sprung/errors.h"
#include "sprung/validate/measurement.h"
#include "sprung/validate/signals.h"
#include "sprung/constants.h"

namespace sprung::validate {
namespace {

using internal::Fixed;
using internal::Fmt;
using sprung::kNaN;

std::string Percent(double share) { return Fixed(100.0 * share, 0) + " %"; }

std::string FreqText(double f) { return Fixed(f, f < 100 ? 1 : 0) + " Hz"; }

// Order shares from an order spectrum (power ~ amplitude^2).
void OrderShares(const OrderSpectrum& s, const LocalizeOptions& options, ResidualCell* cell) {
  double total = 0;
  for (std::size_t k = 1; k < s.amplitude.size(); ++k) total += s.amplitude[k] * s.amplitude[k];
  cell->order_share.assign(static_cast<std::size_t>(options.max_order), 0.0);
  if (!(total > 0)) return;
  const double hw = std::min(0.5, std::max(options.order_half_width, 1.5 * s.order_resolution));
  for (std::size_t k = 1; k < s.amplitude.size(); ++k) {
    const double o = s.order[k];
    const int nearest = static_cast<int>(std::lround(o));
    if (nearest < 1 || nearest > options.max_order || std::abs(o - nearest) > hw) continue;
    cell->order_share[static_cast<std::size_t>(nearest - 1)] +=
        s.amplitude[k] * s.amplitude[k] / total;
  }
  cell->orders_available = true;
  for (int k = 1; k <= options.max_order; ++k) {
    if (cell->order_share[static_cast<std::size_t>(k - 1)] > cell->top_order_share) {
      cell->top_order_share = cell->order_share[static_cast<std::size_t>(k - 1)];
      cell->top_order = k;
    }
  }
}

}  // namespace

void LocalizeOptions::Validate() const {
  if (!(peak_band_ratio > 1.0)) {
    throw InputError("LocalizeOptions.peak_band_ratio = " + Fmt(peak_band_ratio) +
                     "; expected > 1");
  }
  if (max_order < 1 || max_order > 200) {
    throw InputError("LocalizeOptions.max_order = " + std::to_string(max_order) +
                     "; expected 1..200");
  }
  if (!(order_half_width > 0 && order_half_width <= 0.5)) {
    throw InputError("LocalizeOptions.order_half_width = " + Fmt(order_half_width) +
                     "; expected 0 < w <= 0.5");
  }
  if (samples_per_rev < 8) {
    throw InputError("LocalizeOptions.samples_per_rev = " + std::to_string(samples_per_rev) +
                     "; expected >= 8");
  }
  if (!(min_share >= 0 && min_share < 1)) {
    throw InputError("LocalizeOptions.min_share = " + Fmt(min_share) + "; expected 0 <= s < 1");
  }
  for (const Band& b : bands) {
    if (!(b.hi_hz > b.lo_hz) || b.lo_hz < 0) {
      throw InputError("LocalizeOptions.bands: band '" + b.name + "' [" + Fmt(b.lo_hz) + ", " +
                       Fmt(b.hi_hz) + ") Hz; expected 0 <= lo < hi");
    }
  }
}

std::string Localization::Summary() const {
  std::string out;
  for (const Finding& f : findings) out += f.sentence + "\n";
  return out;
}

Localization LocalizeResiduals(const std::vector<double>& t,
                               const std::vector<ResidualChannel>& residuals,
                               const std::vector<TimeWindow>& windows,
                               const std::vector<ModelMode>& modes,
                               const std::vector<double>* crank_angle_rad,
                               const LocalizeOptions& options) {
  options.Validate();
  if (windows.empty()) throw InputError("LocalizeResiduals: no windows given; expected at least one");
  if (t.size() < 16) {
    throw InputError("LocalizeResiduals: " + std::to_string(t.size()) +
                     " samples; expected at least 16");
  }
  for (const auto& w : windows) {
    if (!(w.t1_s > w.t0_s)) {
      throw InputError("LocalizeResiduals: window '" + w.name + "' [" + Fmt(w.t0_s) + ", " +
                       Fmt(w.t1_s) + ") s is empty; expected t0 < t1");
    }
  }
  if (crank_angle_rad && crank_angle_rad->size() != t.size()) {
    throw InputError("LocalizeResiduals: crank angle has " +
                     std::to_string(crank_angle_rad->size()) + " samples, time " +
                     std::to_string(t.size()));
  }
  const double fs = SampleRateFromTime(t);
  const double dt = 1.0 / fs;
  Localization result;
  result.bands = options.bands.empty() ? OctaveBands(1.0, 0.5 * fs) : options.bands;
  bool any_unit_scale = false;
  for (const ResidualChannel& rc : residuals) {
    if (rc.values.size() != t.size()) {
      throw InputError("LocalizeResiduals: residual '" + rc.name + "' has " +
                       std::to_string(rc.values.size()) + " samples, time " +
                       std::to_string(t.size()) + "; expected the same grid");
    }
    if (!(rc.scale > 0) || !std::isfinite(rc.scale)) {
      throw InputError("LocalizeResiduals: residual '" + rc.name + "' scale " + Fmt(rc.scale) +
                       "; expected a finite value > 0 in the channel unit");
    }
    any_unit_scale |= rc.scale == 1.0;
  }
  if (residuals.size() > 1 && any_unit_scale) {
    result.notes.push_back(
        "some residuals have scale = 1: cross-channel ranking compares raw unit^2 energies "
        "(give each channel a scale, e.g. its measured range, to compare channels of "
        "different units)");
  }
  double grand_total = 0;
  for (const ResidualChannel& rc : residuals) {
    const std::size_t first_cell = result.cells.size();
    double channel_total = 0;
    for (const TimeWindow& w : windows) {
      ResidualCell cell;
      cell.channel = rc.name;
      cell.window = w.name;
      cell.t0_s = w.t0_s;
      cell.t1_s = w.t1_s;
      cell.peak_frequency_hz = kNaN;
      auto [b, e] = WindowIndices(t, w.t0_s, w.t1_s);
      // A hole of the record (measurement.h) is never bridged: the spectra
      // need a uniform grid, so the cell is the window's longest hole-free run.
      if (const auto runs = HoleFreeRuns(t, dt, b, e); runs.size() > 1) {
        auto best = runs.front();
        for (const auto& r : runs) {
          if (r.second - r.first > best.second - best.first) best = r;
        }
        result.notes.push_back(rc.name + " in window '" + w.name + "': the record has " +
                               std::to_string(runs.size() - 1) +
                               (runs.size() == 2 ? " hole" : " holes") +
                               " there; split on the longest hole-free run, " +
                               Fmt(t[best.first]) + " to " + Fmt(t[best.second - 1]) + " s");
        std::tie(b, e) = best;
      }
      cell.samples = e - b;
      if (cell.samples < 16) {
        result.notes.push_back("window '" + w.name + "' has " + std::to_string(cell.samples) +
                               " samples for " + rc.name + ": skipped (need 16)");
        result.cells.push_back(cell);
        continue;
      }
      std::vector<double> tw(t.begin() + static_cast<std::ptrdiff_t>(b),
                             t.begin() + static_cast<std::ptrdiff_t>(e));
      std::vector<double> rw(rc.values.begin() + static_cast<std::ptrdiff_t>(b),
                             rc.values.begin() + static_cast<std::ptrdiff_t>(e));
      for (double& v : rw) v /= rc.scale;
      std::size_t filled = 0;
      rw = FillNanLinear(tw, rw, &filled);
      if (filled > 0) {
        result.notes.push_back(rc.name + " in window '" + w.name + "': " +
                               std::to_string(filled) +
                               " NaN samples filled by linear interpolation for the split");
      }
      if (!std::isfinite(rw[0])) {
        result.notes.push_back(rc.name + " in window '" + w.name + "': all NaN, skipped");
        result.cells.push_back(cell);
        continue;
      }
      double sum = 0;
      for (double v : rw) {
        cell.energy += v * v * dt;
        sum += v;
      }
      cell.mean_square = cell.energy / (static_cast<double>(cell.samples) * dt);
      const double mean_scaled = sum / static_cast<double>(cell.samples);
      cell.mean = mean_scaled * rc.scale;
      cell.offset_share = cell.mean_square > 0 ? mean_scaled * mean_scaled / cell.mean_square : 0;
      channel_total += cell.energy;
      const DominantFrequency peak = FindDominantFrequency(rw, fs);
      std::vector<Band> bands = result.bands;
      if (peak.found) {
        cell.peak_frequency_hz = peak.frequency_hz;
        bands.push_back({"peak", peak.frequency_hz / options.peak_band_ratio,
                         peak.frequency_hz * options.peak_band_ratio});
      }
      const BandEnergy be = ComputeBandEnergy(rw, fs, bands);
      cell.band_share.assign(be.fraction.begin(),
                             be.fraction.begin() + static_cast<std::ptrdiff_t>(result.bands.size()));
      if (peak.found) cell.peak_band_share = be.fraction.back();
      if (crank_angle_rad) {
        // Longest strictly increasing run of the angle in the window.
        std::size_t best_b = b, best_e = b, run_b = b;
        for (std::size_t i = b + 1; i <= e; ++i) {
          if (i == e || !((*crank_angle_rad)[i] > (*crank_angle_rad)[i - 1])) {
            if (i - run_b > best_e - best_b) {
              best_b = run_b;
              best_e = i;
            }
            run_b = i;
          }
        }
        const double revs = best_e > best_b ? ((*crank_angle_rad)[best_e - 1] -
                                               (*crank_angle_rad)[best_b]) /
                                                  (2.0 * std::numbers::pi)
                                            : 0.0;
        if (revs >= 2.0) {
          const std::vector<double> ts(t.begin() + static_cast<std::ptrdiff_t>(best_b),
                                       t.begin() + static_cast<std::ptrdiff_t>(best_e));
          const std::vector<double> th(
              crank_angle_rad->begin() + static_cast<std::ptrdiff_t>(best_b),
              crank_angle_rad->begin() + static_cast<std::ptrdiff_t>(best_e));
          const std::vector<double> xs(rw.begin() + static_cast<std::ptrdiff_t>(best_b - b),
                                       rw.begin() + static_cast<std::ptrdiff_t>(best_e - b));
          OrderShares(ComputeOrderSpectrum(ts, th, xs, options.samples_per_rev), options, &cell);
        } else {
          result.notes.push_back("window '" + w.name + "': the crank turns " + Fmt(revs, 3) +
                                 " revolutions monotonically; no order split for " + rc.name);
        }
      }
      result.cells.push_back(cell);
    }
    for (std::size_t i = first_cell; i < result.cells.size(); ++i) {
      result.cells[i].share_of_channel =
          channel_total > 0 ? result.cells[i].energy / channel_total : 0.0;
    }
    grand_total += channel_total;
  }
  for (ResidualCell& c : result.cells) c.share_of_all = grand_total > 0 ? c.energy / grand_total : 0;

  // Findings.
  std::vector<const ResidualCell*> order;
  for (const ResidualCell& c : result.cells) order.push_back(&c);
  std::stable_sort(order.begin(), order.end(), [](const ResidualCell* a, const ResidualCell* b) {
    return a->share_of_all > b->share_of_all;
  });
  for (const ResidualCell* c : order) {
    if (result.findings.size() >= options.max_findings) break;
    if (c->share_of_all < options.min_share || c->energy <= 0) continue;
    Finding f;
    f.channel = c->channel;
    f.window = c->window;
    f.frequency_hz = c->peak_frequency_hz;
    f.share_in_window = c->peak_band_share;
    f.share_of_channel = c->share_of_channel;
    f.share_of_all = c->share_of_all;
    f.top_order = c->top_order;
    f.top_order_share = c->top_order_share;
    std::string s = "residual in " + c->channel + " ";
    const bool tonal = std::isfinite(c->peak_frequency_hz) && c->peak_band_share >= 0.5;
    const std::string near_text =
        std::abs(options.peak_band_ratio - 1.122462048309373) < 1e-9
            ? std::string("within a third octave of the peak")
            : "within a factor " + Fmt(options.peak_band_ratio, 4) + " of the peak";
    if (c->offset_share >= 0.5) {
      s += "is mostly a constant offset in the " + c->window + " window (mean " +
           Fmt(c->mean, 3) + " in the channel unit, " + Percent(c->offset_share) +
           " of the window's residual energy; the window holds " + Percent(c->share_of_channel) +
           " of the channel's residual energy)";
    } else if (tonal) {
      s += "is concentrated near " + FreqText(c->peak_frequency_hz) + " in the " + c->window +
           " window (" + Percent(c->peak_band_share) + " of the window's residual energy " +
           near_text + "; the window holds " + Percent(c->share_of_channel) +
           " of the channel's residual energy)";
    } else {
      std::size_t best = 0;
      for (std::size_t i = 1; i < c->band_share.size(); ++i) {
        if (c->band_share[i] > c->band_share[best]) best = i;
      }
      s += "is broadband in the " + c->window + " window (the window holds " +
           Percent(c->share_of_channel) + " of the channel's residual energy";
      if (!c->band_share.empty()) {
        s += "; largest band " + result.bands[best].name + " with " +
             Percent(c->band_share[best]);
      }
      if (std::isfinite(c->peak_frequency_hz)) {
        s += "; strongest peak " + FreqText(c->peak_frequency_hz) + " with only " +
             Percent(c->peak_band_share);
      }
      s += ")";
    }
    if (!modes.empty() && tonal && c->offset_share < 0.5) {
      const ModelMode* nearest = &modes[0];
      for (const ModelMode& m : modes) {
        if (std::abs(std::log(m.frequency_hz / c->peak_frequency_hz)) <
            std::abs(std::log(nearest->frequency_hz / c->peak_frequency_hz))) {
          nearest = &m;
        }
      }
      f.nearest_mode = nearest->name;
      f.nearest_mode_hz = nearest->frequency_hz;
      const double rel = (c->peak_frequency_hz - nearest->frequency_hz) / nearest->frequency_hz;
      if (std::abs(rel) <= 0.5) {
        s += "; the nearest model mode is " + nearest->name + " at " +
             FreqText(nearest->frequency_hz) + " (the peak is " + Percent(std::abs(rel)) +
             (rel >= 0 ? " above" : " below") + " it)";
      } else {
        s += "; no model mode within 50 % of it (nearest: " + nearest->name + " at " +
             FreqText(nearest->frequency_hz) + ")";
      }
    }
    if (c->offset_share < 0.5 && c->orders_available && c->top_order > 0 &&
        c->top_order_share >= 0.25) {
      s += "; " + Percent(c->top_order_share) + " of it is at crank order " +
           std::to_string(c->top_order);
    }
    f.sentence = s;
    result.findings.push_back(std::move(f));
  }
  return result;
}

}  // namespace sprung::validate
