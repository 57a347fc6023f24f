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
  if (t.empty()) {
    Alignment none;
    none.message = "no usable correlation: the record is empty";
    return none;
  }
  // The whole record on its nominal grid: sample i at index round((t_i - t_0)
  // / dt), the cells of holes and dropped samples NaN (left out of every
  // lag's sum), so an index lag is a time lag across them. Aligning on the
  // longest hole-free run alone lost the run-up where a hole fell before the
  // middle of the record: on the session-9 blind bearing_friction s1026
  // (hole 0.669-0.733 s) only the end of the steady run and the coast-down
  // were left, whose shape is what friction changes, and the offset came out
  // 6.11 ms against the true 2.84 ms, beyond the 2 ms the per-model
  // refinement takes (over the whole record: 3.62 ms, refined to 2.84 ms).
  const double t0 = t.front();
  std::vector<long> cell(t.size(), -1);
  long last = -1;
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (!std::isfinite(t[i])) continue;
    const long k = std::lround((t[i] - t0) / nominal_dt_s);
    if (k <= last) continue;  // out of order or within half a step of the previous sample
    cell[i] = last = k;
  }
  const std::size_t n_grid = static_cast<std::size_t>(last + 1);
  if (n_grid > 4 * t.size() + 16) {
    throw InputError("AlignToModel: the record spans " + std::to_string(n_grid) +
                     " nominal steps of " + Fmt(nominal_dt_s) + " s for " +
                     std::to_string(t.size()) + " samples; expected mostly uniform times");
  }
  const std::vector<double> model_at_t = ResampleLinear(model_t, model_values, t);
  std::vector<double> a(n_grid, std::numeric_limits<double>::quiet_NaN()), b = a;
  std::size_t missing = n_grid;
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (cell[i] < 0) continue;
    const std::size_t k = static_cast<std::size_t>(cell[i]);
    --missing;
    // Samples the model grid does not cover (e.g. the last sample just past
    // the model's last output) or missing values are left out of the
    // correlation (NaN: Correlation skips them). Zeroing them instead put a
    // (0, 0) pair far from the mean of a ramp-like channel (the crank angle)
    // at one lag only and pinned the peak at lag 0: a 12 ms trigger offset
    // was found as 0.0065 ms.
    if (!std::isfinite(model_at_t[i]) || !std::isfinite(measured[i])) continue;
    a[k] = model_at_t[i];
    b[k] = measured[i];
  }
  Alignment al = EstimateOffset(a, b, 1.0 / nominal_dt_s, options);
  if (missing > 0) {
    al.message += (al.message.empty() ? "" : "; ") + std::to_string(missing) +
                  " samples of the nominal grid missing (holes, dropped samples): left out of "
                  "the correlation, the rest of the record on either side used";
  }
  return al;
}

std::vector<double> ShiftTime(const std::vector<double>& t, double offset_s) {
  std::vector<double> out = t;
  for (double& v : out) v -= offset_s;
  return out;
}

}  // namespace sprung::validate
