#include "sprung/validate/speed_chain.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "format.h"

namespace sprung::validate {

using internal::Fmt;

namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
// Share of one encoder count's speed within which the speed column matches
// the angle's centred difference (DetectSpeedChain).
constexpr double kEncoderMatchCounts = 0.01;

double Share(std::size_t part, std::size_t total) {
  return total ? static_cast<double>(part) / static_cast<double>(total) : 0.0;
}

}  // namespace

std::vector<double> EncoderAngle(const std::vector<double>& theta, int counts) {
  const double q = kTwoPi / counts;
  std::vector<double> out(theta.size());
  for (std::size_t i = 0; i < theta.size(); ++i) out[i] = std::floor(theta[i] / q) * q;
  return out;
}

std::vector<double> CentredDifference(const std::vector<double>& t, const std::vector<double>& x,
                                      std::size_t h) {
  const std::size_t n = x.size();
  std::vector<double> v(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t a = i >= h ? i - h : 0, b = std::min(n - 1, i + h);
    if (b > a) v[i] = (x[b] - x[a]) / (t[b] - t[a]);
  }
  return v;
}

std::vector<double> TachometerSpeed(const std::vector<double>& t_angle,
                                    const std::vector<double>& theta, int pulses_per_rev,
                                    double timeout_s, const std::vector<double>& t_query) {
  std::vector<double> v(t_query.size(), 0.0);
  if (theta.size() < 2 || pulses_per_rev < 1) return v;
  const double step = kTwoPi / pulses_per_rev;
  std::vector<double> pulses;
  double next = (std::floor(theta.front() / step) + 1.0) * step;
  for (std::size_t i = 1; i < theta.size(); ++i) {
    while (theta[i] >= next) {  // crossings of the next multiple (monotone: reversals ignored)
      const double u = (next - theta[i - 1]) / (theta[i] - theta[i - 1]);
      pulses.push_back(t_angle[i - 1] + u * (t_angle[i] - t_angle[i - 1]));
      next += step;
    }
  }
  std::size_t k = 0;  // pulses[0..k) are at or before t
  for (std::size_t i = 0; i < t_query.size(); ++i) {
    while (k < pulses.size() && pulses[k] <= t_query[i]) ++k;
    if (k >= 2 && t_query[i] - pulses[k - 1] <= timeout_s)
      v[i] = step / (pulses[k - 1] - pulses[k - 2]);
  }
  return v;
}

DetectedSpeedChain DetectSpeedChain(const Measurement& m) {
  DetectedSpeedChain d;
  if (!m.Has("crank_speed_rpm") || m.size() < 50) {
    d.note = "no crank_speed_rpm to detect a speed chain on";
    return d;
  }
  const std::vector<double>& t = m.t;
  const std::vector<double>& v = m.Channel("crank_speed_rpm");
  const std::size_t n = t.size();
  const double dt = m.nominal_dt_s;
  // gap[i]: time gaps among the steps up to sample i; samples i < j are
  // contiguous (nothing dropped between them) if gap[i] == gap[j].
  std::vector<std::size_t> gap(n, 0);
  for (std::size_t i = 1; i < n; ++i) gap[i] = gap[i - 1] + (t[i] - t[i - 1] > 1.5 * dt ? 1 : 0);
  auto pair_ok = [&](const std::vector<double>& x, std::size_t i) {
    return gap[i] == gap[i - 1] && std::isfinite(x[i]) && std::isfinite(x[i - 1]);
  };

  // Encoder: the angle's differences are whole counts.
  if (m.Has("crank_angle_deg")) {
    const std::vector<double>& a = m.Channel("crank_angle_deg");
    std::vector<double> diffs;
    for (std::size_t i = 1; i < n; ++i)
      if (pair_ok(a, i) && std::abs(a[i] - a[i - 1]) > 1e-9) diffs.push_back(std::abs(a[i] - a[i - 1]));
    int counts = 0;
    if (diffs.size() >= 20) {
      const double qmin = *std::min_element(diffs.begin(), diffs.end());
      for (int k = 1; k <= 16 && counts == 0; ++k) {
        // Refine the count from all differences (the smallest one alone
        // carries the file's rounding), then check that every one is whole.
        const double q0 = qmin / k;
        double sd = 0, sc = 0;
        for (double x : diffs) sd += x, sc += std::round(x / q0);
        if (!(sc > 0)) continue;
        const long nc = std::lround(kTwoPi / (sd / sc));
        if (nc < 4 || nc > (1L << 24)) continue;
        const double q = kTwoPi / static_cast<double>(nc);
        std::size_t whole = 0;
        for (double x : diffs) whole += std::abs(x / q - std::round(x / q)) < 1e-3 ? 1 : 0;
        if (Share(whole, diffs.size()) >= 0.999) counts = static_cast<int>(nc);
      }
    }
    if (counts > 0) {
      d.kind = "encoder";
      d.encoder_counts_per_rev = counts;
      // The window: the h for which the speed column is the angle's centred
      // difference. A sample matches within 1 % of the speed of one count
      // over the window, q / (t[i+h] - t[i-h]), besides 1e-6 relative: the
      // file's angle column carries ~10 significant digits, so at 30 000 deg
      // its rounding (1e-5 deg) moves the difference by 3e-4 rpm, which a
      // purely relative test missed at low speed (session-8 blind files: 11 %
      // of the samples off at the right h, the smoothing never found, the
      // model speed left unsmoothed: a false alarm on null data). At a wrong
      // h the difference is of the order of one count's speed.
      const double q_rad = kTwoPi / counts;
      std::size_t best_h = 0;
      double best = 0;
      for (std::size_t h = 1; h <= 100 && 2 * h < n; ++h) {
        const std::vector<double> vh = CentredDifference(t, a, h);
        std::size_t total = 0, match = 0;
        for (std::size_t i = h; i + h < n; ++i) {
          if (gap[i - h] != gap[i + h] || !std::isfinite(v[i]) || !std::isfinite(vh[i])) continue;
          ++total;
          const double tol = std::max(1e-6 * std::max(std::abs(v[i]), 1.0),
                                      kEncoderMatchCounts * q_rad / (t[i + h] - t[i - h]));
          match += std::abs(vh[i] - v[i]) <= tol ? 1 : 0;
        }
        const double f = Share(match, total);
        if (f > best) best = f, best_h = h;
        if (f > 0.99) break;
      }
      if (best >= 0.9) {
        d.smoothing_s = 2.0 * static_cast<double>(best_h) * dt;
        d.note = "encoder with " + std::to_string(counts) +
                 " counts/rev (the angle moves in whole counts), speed differentiated over " +
                 Fmt(d.smoothing_s * 1e3, 4) + " ms (the speed column is the angle's centred "
                 "difference over " + std::to_string(best_h) + " samples either side on " +
                 Fmt(100 * best, 3) + " % of the samples)";
      } else {
        d.note = "encoder with " + std::to_string(counts) +
                 " counts/rev (the angle moves in whole counts); no differentiation window "
                 "reproduces the speed column (best " + Fmt(100 * best, 3) +
                 " % of the samples): the model speed is not smoothed";
      }
      return d;
    }
  }

  // Held values while turning: a tachometer.
  std::size_t moving = 0, equal = 0;
  for (std::size_t i = 1; i < n; ++i) {
    if (!pair_ok(v, i) || v[i] == 0 || v[i - 1] == 0) continue;
    ++moving;
    equal += v[i] == v[i - 1] ? 1 : 0;
  }
  if (moving < 50) {
    d.note = "crank_speed_rpm is zero or missing on all but " + std::to_string(moving) +
             " samples: no speed chain recognised";
    return d;
  }
  const double held = Share(equal, moving);
  if (held < kTachoHeldFraction) {
    if (held < 0.05) {
      d.kind = "direct";
      d.note = "direct speed: it changes at " + Fmt(100 * (1 - held), 3) +
               " % of the samples while the crank turns, off any count lattice";
    } else {
      d.note = "crank_speed_rpm holds its value on " + Fmt(100 * held, 3) +
               " % of the samples while the crank turns: neither an encoder (the angle does "
               "not move in whole counts) nor a tachometer nor a direct sensor";
    }
    return d;
  }
  // Pulses per revolution: each new value v_k = (2 pi / P) / (p_k - p_{k-1})
  // appears at the first sample after pulse p_k, so between two changes
  // sum 2 pi / v_k = P sum (t_k - t_{k-1}) up to one sample in total.
  double num = 0, den = 0;
  std::size_t prev = 0, changes = 0;
  for (std::size_t i = 1; i < n; ++i) {
    if (!pair_ok(v, i) || v[i] == v[i - 1] || v[i] == 0) continue;
    ++changes;
    if (prev > 0 && gap[prev] == gap[i] && v[prev] != 0) {
      bool zero_between = false;
      for (std::size_t j = prev; j <= i && !zero_between; ++j) zero_between = v[j] == 0;
      if (!zero_between) num += kTwoPi / std::abs(v[i]), den += t[i] - t[prev];
    }
    prev = i;
  }
  if (!(den > 0) || !(num > 0)) {
    d.note = "crank_speed_rpm holds its values but changes too rarely (" +
             std::to_string(changes) + " changes) to find the pulses per revolution";
    return d;
  }
  int pulses = static_cast<int>(std::max(1L, std::lround(num / den)));
  std::string check;
  if (m.Has("crank_angle_deg")) {
    // The angle column gives the pulses directly: keep the P (near the
    // estimate) whose tachometer reproduces the speed column best.
    const std::vector<double>& a = m.Channel("crank_angle_deg");
    bool finite = true;
    for (double x : a) finite = finite && std::isfinite(x);
    if (finite) {
      double best = -1;
      int best_p = pulses;
      for (int p = std::max(1, pulses - 2); p <= pulses + 2; ++p) {
        const std::vector<double> vp = TachometerSpeed(t, a, p, 1e9, t);
        std::size_t total = 0, match = 0;
        for (std::size_t i = 0; i < n; ++i) {
          if (!std::isfinite(v[i]) || v[i] == 0 || vp[i] == 0) continue;
          ++total;
          match += std::abs(vp[i] - v[i]) <= 1e-3 * std::abs(v[i]) ? 1 : 0;
        }
        const double f = Share(match, total);
        if (f > best) best = f, best_p = p;
      }
      pulses = best_p;
      check = best >= 0.5 ? "; the crank angle's tachometer reproduces " + Fmt(100 * best, 3) +
                                " % of the speed samples"
                          : "; not confirmed by the crank angle (its tachometer reproduces only " +
                                Fmt(100 * best, 3) + " % of the speed samples)";
    }
  }
  d.kind = "tachometer";
  d.tacho_pulses_per_rev = pulses;
  // Timeout: the last drop of a held value to 0 after the crank turned.
  d.tacho_timeout_s = kDefaultTachoTimeoutS;
  std::string timeout = "no drop to 0 seen: timeout " + Fmt(kDefaultTachoTimeoutS) + " s assumed";
  for (std::size_t i = n - 1; i > 1; --i) {
    if (!(pair_ok(v, i) && v[i] == 0 && v[i - 1] != 0)) continue;
    // The first sample of the last held value (a dropped sample inside the
    // run does not end it: the value on both sides is the same pulse's).
    std::size_t c = i - 1;
    while (c > 0 && v[c - 1] == v[c]) --c;
    if (c > 0) {
      d.tacho_timeout_s = t[i] - t[c];
      timeout = "timeout " + Fmt(d.tacho_timeout_s * 1e3, 4) + " ms (the last held value drops to 0)";
    }
    break;
  }
  d.note = "tachometer with " + std::to_string(pulses) + " pulses/rev (the speed holds its value on " +
           Fmt(100 * held, 3) + " % of the samples while the crank turns; " +
           std::to_string(changes) + " pulse intervals give P = " + Fmt(num / den, 4) + check +
           "), " + timeout;
  return d;
}

}  // namespace sprung::validate
