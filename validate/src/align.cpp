#include "sprung/validate/align.h"

#include <cmath>
#include <cstddef>
#include <limits>

#include "format.h"
#include "sprung/errors.h"
#include "sprung/validate/measurement.h"
#include "sprung/validate/signals.h"

namespace sprung::validate {
namespace {

using internal::Fmt;

// Normalised correlation of reference[i] and signal[i + lag] over the overlap.
double Correlation(const std::vector<double>& ref, const std::vector<double>& sig, long lag,
                   bool remove_mean, std::size_t* used) {
  const long n = static_cast<long>(ref.size());
  const long i0 = std::max(0L, -lag), i1 = std::min(n, n - lag);
  double sr = 0, ss = 0;
  std::size_t m = 0;
  for (long i = i0; i < i1; ++i) {
    const double a = ref[static_cast<std::size_t>(i)], b = sig[static_cast<std::size_t>(i + lag)];
    if (!std::isfinite(a) || !std::isfinite(b)) continue;
    sr += a;
    ss += b;
    ++m;
  }
  *used = m;
  if (m < 3) return std::numeric_limits<double>::quiet_NaN();
  const double mr = remove_mean ? sr / static_cast<double>(m) : 0.0;
  const double ms = remove_mean ? ss / static_cast<double>(m) : 0.0;
  double rs = 0, rr = 0, s2 = 0;
  for (long i = i0; i < i1; ++i) {
    const double a = ref[static_cast<std::size_t>(i)], b = sig[static_cast<std::size_t>(i + lag)];
    if (!std::isfinite(a) || !std::isfinite(b)) continue;
    rs += (a - mr) * (b - ms);
    rr += (a - mr) * (a - mr);
    s2 += (b - ms) * (b - ms);
  }
  if (rr <= 0 || s2 <= 0) return std::numeric_limits<double>::quiet_NaN();
  return rs / std::sqrt(rr * s2);
}

}  // namespace

void AlignOptions::Validate() const {
  if (!(max_shift_s > 0) || !std::isfinite(max_shift_s)) {
    throw InputError("AlignOptions.max_shift_s = " + Fmt(max_shift_s) +
                     "; expected a finite value > 0 s");
  }
  if (!(min_overlap > 0 && min_overlap <= 1)) {
    throw InputError("AlignOptions.min_overlap = " + Fmt(min_overlap) + "; expected 0 < f <= 1");
  }
}

Alignment EstimateOffset(const std::vector<double>& reference, const std::vector<double>& signal,
                         double fs_hz, const AlignOptions& options) {
  options.Validate();
  if (!(fs_hz > 0) || !std::isfinite(fs_hz)) {
    throw InputError("EstimateOffset: sample rate " + Fmt(fs_hz) + " Hz; expected > 0");
  }
  if (reference.size() != signal.size()) {
    throw InputError("EstimateOffset: reference has " + std::to_string(reference.size()) +
                     " samples, signal " + std::to_string(signal.size()) +
                     "; expected both on the same grid (resample the model first)");
  }
  Alignment r;
  const long n = static_cast<long>(reference.size());
  long max_lag = static_cast<long>(std::floor(options.max_shift_s * fs_hz));
  max_lag = std::min(max_lag, n - 3);
  const std::size_t min_used =
      static_cast<std::size_t>(std::ceil(options.min_overlap * static_cast<double>(n)));
  std::vector<double> rho(static_cast<std::size_t>(2 * std::max(max_lag, 0L) + 1),
                          std::numeric_limits<double>::quiet_NaN());
  long best = 0;
  double best_rho = -std::numeric_limits<double>::infinity();
  for (long lag = -max_lag; lag <= max_lag; ++lag) {
    std::size_t used = 0;
    const double c = Correlation(reference, signal, lag, options.remove_mean, &used);
    if (used < min_used || !std::isfinite(c)) continue;
    rho[static_cast<std::size_t>(lag + max_lag)] = c;
    // Ties: keep the smallest |lag| (scan order makes that the first for equal |lag|).
    if (c > best_rho || (c == best_rho && std::labs(lag) < std::labs(best))) {
      best_rho = c;
      best = lag;
    }
  }
  if (!std::isfinite(best_rho)) {
    r.message = "no usable correlation: signals constant, all NaN, or overlap below " +
                Fmt(options.min_overlap) + " of the record";
    return r;
  }
  double frac = 0.0;
  if (best > -max_lag && best < max_lag) {
    const double ym = rho[static_cast<std::size_t>(best - 1 + max_lag)];
    const double y0 = rho[static_cast<std::size_t>(best + max_lag)];
    const double yp = rho[static_cast<std::size_t>(best + 1 + max_lag)];
    const double den = ym - 2.0 * y0 + yp;
    if (std::isfinite(ym) && std::isfinite(yp) && den < 0) {
      frac = 0.5 * (ym - yp) / den;
      if (std::abs(frac) > 0.5) frac = 0.0;
    }
  } else {
    r.at_search_limit = true;
  }
  r.ok = true;
  r.offset_samples = static_cast<double>(best) + frac;
  r.offset_s = r.offset_samples / fs_hz;
  r.peak_correlation = best_rho;
  r.message = "offset " + Fmt(r.offset_s) + " s (" + Fmt(r.offset_samples) +
              " samples), correlation " + Fmt(best_rho, 4) +
              (r.at_search_limit ? "; peak at the search limit: widen max_shift_s" : "");
  return r;
}

Alignment AlignToModel(const std::vector<double>& model_t, const std::vector<double>& model_values,
                       const std::vector<double>& t, const std::vector<double>& measured,
                       double nominal_dt_s, const AlignOptions& options) {
  if (t.size() != measured.size()) {
    throw InputError("AlignToModel: " + std::to_string(t.size()) + " times but " +
                     std::to_string(measured.size()) + " measured values");
  }
  if (!(nominal_dt_s > 0)) {
    throw InputError("AlignToModel: nominal step " + Fmt(nominal_dt_s) + " s; expected > 0");
  }
  const auto runs = HoleFreeRuns(t, nominal_dt_s, 0, t.size());
  std::pair<std::size_t, std::size_t> run{0, 0};
  for (const auto& r : runs) {
    if (r.second - r.first > run.second - run.first) run = r;
  }
  const std::vector<double> t_run(t.begin() + static_cast<std::ptrdiff_t>(run.first),
                                  t.begin() + static_cast<std::ptrdiff_t>(run.second));
  std::vector<double> a = ResampleLinear(model_t, model_values, t_run);
  std::vector<double> b(measured.begin() + static_cast<std::ptrdiff_t>(run.first),
                        measured.begin() + static_cast<std::ptrdiff_t>(run.second));
  // Samples the model grid does not cover (e.g. the last sample just past the
  // model's last output) or missing values are left out of the correlation
  // (NaN: Correlation skips them). Zeroing them instead put a (0, 0) pair far
  // from the mean of a ramp-like channel (the crank angle) at one lag only and
  // pinned the peak at lag 0: a 12 ms trigger offset was found as 0.0065 ms.
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (!std::isfinite(a[i]) || !std::isfinite(b[i]))
      a[i] = b[i] = std::numeric_limits<double>::quiet_NaN();
  }
  Alignment al = EstimateOffset(a, b, 1.0 / nominal_dt_s, options);
  if (runs.size() > 1) {
    al.message += (al.message.empty() ? "" : "; ") + std::string("aligned on the longest ") +
                  "hole-free part of the record, " + Fmt(t_run.front()) + " to " +
                  Fmt(t_run.back()) + " s";
  }
  return al;
}

std::vector<double> ShiftTime(const std::vector<double>& t, double offset_s) {
  std::vector<double> out = t;
  for (double& v : out) v -= offset_s;
  return out;
}

}  // namespace sprung::validate
