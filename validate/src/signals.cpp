#include "sprung/validate/signals.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "format.h"
#include "sprung/errors.h"
#include "sprung/constants.h"

namespace sprung::validate {
namespace {

using internal::Fmt;
using internal::Ordinal;

using sprung::kNaN;

void RequireNoNan(const std::vector<double>& x, const char* function) {
  std::size_t count = 0, first = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!std::isfinite(x[i])) {
      if (count == 0) first = i;
      ++count;
    }
  }
  if (count > 0) {
    throw InputError(std::string(function) + ": the signal has " + std::to_string(count) +
                     " non-finite samples (first at index " + std::to_string(first) +
                     "); expected finite values: fill them (FillNanLinear, and say so) or cut "
                     "the window");
  }
}

void CheckCorner(double fc_hz, double fs_hz, const char* function) {
  if (!(fs_hz > 0) || !std::isfinite(fs_hz)) {
    throw InputError(std::string(function) + ": sample rate " + Fmt(fs_hz) +
                     " Hz; expected a finite value > 0");
  }
  if (!(fc_hz > 0) || !(fc_hz < 0.5 * fs_hz)) {
    throw InputError(std::string(function) + ": corner frequency " + Fmt(fc_hz) +
                     " Hz; expected 0 < fc < fs/2 = " + Fmt(0.5 * fs_hz) + " Hz");
  }
}

std::vector<double> Reversed(std::vector<double> x) {
  std::reverse(x.begin(), x.end());
  return x;
}

std::vector<double> HighPassOnePass(const std::vector<double>& x, double fs_hz, double fc_hz,
                                    HighPassMethod method, FilterInit init) {
  const std::size_t n = x.size();
  std::vector<double> y(n);
  if (n == 0) return y;
  const double T = 1.0 / fs_hz;
  const double wc = 2.0 * std::numbers::pi * fc_hz;
  if (method == HighPassMethod::kFirstOrderHold) {
    const double a = std::exp(-wc * T);
    const double g = -std::expm1(-wc * T) / (wc * T);  // (1 - a) / (wc T)
    double w = (init == FilterInit::kSteadyState) ? x[0] : 0.0;
    y[0] = x[0] - w;
    for (std::size_t i = 1; i < n; ++i) {
      w = a * w + (1.0 - g) * x[i] + (g - a) * x[i - 1];
      y[i] = x[i] - w;
    }
  } else {
    const double k = std::tan(std::numbers::pi * fc_hz / fs_hz);
    const double b0 = 1.0 / (1.0 + k);
    const double a1 = (k - 1.0) / (k + 1.0);
    double x_prev = (init == FilterInit::kSteadyState) ? x[0] : 0.0;
    double y_prev = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      y[i] = b0 * (x[i] - x_prev) - a1 * y_prev;
      x_prev = x[i];
      y_prev = y[i];
    }
  }
  return y;
}

std::string OrderName(int order) { return Ordinal(order) + "-order"; }

}  // namespace

std::vector<double> HighPassFirstOrder(const std::vector<double>& x, double fs_hz, double fc_hz,
                                       HighPassMethod method, FilterInit init, bool zero_phase) {
  if (fc_hz == 0.0) return x;
  CheckCorner(fc_hz, fs_hz, "HighPassFirstOrder");
  RequireNoNan(x, "HighPassFirstOrder");
  std::vector<double> y = HighPassOnePass(x, fs_hz, fc_hz, method, init);
  if (zero_phase) {
    y = Reversed(HighPassOnePass(Reversed(std::move(y)), fs_hz, fc_hz, method,
                                 FilterInit::kSteadyState));
  }
  return y;
}

std::vector<double> HighPassFirstOrderAt(const std::vector<double>& t,
                                         const std::vector<double>& x, double fc_hz,
                                         FilterInit init) {
  if (t.size() != x.size()) {
    throw InputError("HighPassFirstOrderAt: " + std::to_string(t.size()) + " times but " +
                     std::to_string(x.size()) + " values; expected equal lengths");
  }
  if (fc_hz == 0.0) return x;
  if (!(fc_hz > 0) || !std::isfinite(fc_hz)) {
    throw InputError("HighPassFirstOrderAt: corner frequency " + Fmt(fc_hz) +
                     " Hz; expected a finite value > 0");
  }
  RequireNoNan(x, "HighPassFirstOrderAt");
  const double wc = 2.0 * std::numbers::pi * fc_hz;
  std::vector<double> y(x.size());
  if (x.empty()) return y;
  double w = (init == FilterInit::kSteadyState) ? x[0] : 0.0;
  y[0] = x[0] - w;
  for (std::size_t i = 1; i < x.size(); ++i) {
    const double h = t[i] - t[i - 1];
    if (!(h > 0)) {
      throw InputError("HighPassFirstOrderAt: times not strictly increasing at index " +
                       std::to_string(i) + " (" + Fmt(t[i - 1], 12) + " s then " +
                       Fmt(t[i], 12) + " s)");
    }
    const double a = std::exp(-wc * h);
    const double g = -std::expm1(-wc * h) / (wc * h);
    w = a * w + (1.0 - g) * x[i] + (g - a) * x[i - 1];
    y[i] = x[i] - w;
  }
  return y;
}

std::vector<Biquad> DesignButterworth(int order, double fc_hz, double fs_hz, FilterType type) {
  if (order < 1 || order > 8) {
    throw InputError("DesignButterworth: order " + std::to_string(order) + "; expected 1..8");
  }
  CheckCorner(fc_hz, fs_hz, "DesignButterworth");
  const double k = std::tan(std::numbers::pi * fc_hz / fs_hz);
  std::vector<Biquad> sections;
  if (order % 2 == 1) {
    Biquad s;
    if (type == FilterType::kLowPass) {
      s.b0 = k / (1.0 + k);
      s.b1 = s.b0;
    } else {
      s.b0 = 1.0 / (1.0 + k);
      s.b1 = -s.b0;
    }
    s.a1 = (k - 1.0) / (k + 1.0);
    sections.push_back(s);
  }
  const int pairs = order / 2;
  for (int i = 0; i < pairs; ++i) {
    // Pole angle from the negative real axis of the analogue prototype.
    const double psi = (order % 2 == 0) ? std::numbers::pi * (2 * i + 1) / (2.0 * order)
                                        : std::numbers::pi * (i + 1) / order;
    const double q = 1.0 / (2.0 * std::cos(psi));
    const double norm = 1.0 / (1.0 + k / q + k * k);
    Biquad s;
    if (type == FilterType::kLowPass) {
      s.b0 = k * k * norm;
      s.b1 = 2.0 * s.b0;
      s.b2 = s.b0;
    } else {
      s.b0 = norm;
      s.b1 = -2.0 * norm;
      s.b2 = norm;
    }
    s.a1 = 2.0 * (k * k - 1.0) * norm;
    s.a2 = (1.0 - k / q + k * k) * norm;
    sections.push_back(s);
  }
  return sections;
}

std::vector<double> FilterCascade(const std::vector<Biquad>& sections,
                                  const std::vector<double>& x, FilterInit init) {
  RequireNoNan(x, "FilterCascade");
  std::vector<double> y = x;
  if (y.empty()) return y;
  for (const Biquad& s : sections) {
    double z1 = 0.0, z2 = 0.0;
    if (init == FilterInit::kSteadyState) {
      const double x0 = y[0];
      const double gain = (s.b0 + s.b1 + s.b2) / (1.0 + s.a1 + s.a2);
      const double y0 = gain * x0;
      z2 = s.b2 * x0 - s.a2 * y0;
      z1 = (s.b1 + s.b2) * x0 - (s.a1 + s.a2) * y0;
    }
    for (double& v : y) {
      const double in = v;
      const double out = s.b0 * in + z1;
      z1 = s.b1 * in - s.a1 * out + z2;
      z2 = s.b2 * in - s.a2 * out;
      v = out;
    }
  }
  return y;
}

namespace {

std::vector<double> FiltFiltPadded(const std::vector<Biquad>& sections,
                                   const std::vector<double>& x, std::size_t pad) {
  RequireNoNan(x, "FiltFilt");
  const std::size_t n = x.size();
  if (n < 2) return x;
  pad = std::min(pad, n - 1);
  std::vector<double> ext;
  ext.reserve(n + 2 * pad);
  for (std::size_t i = pad; i >= 1; --i) ext.push_back(2.0 * x[0] - x[i]);
  ext.insert(ext.end(), x.begin(), x.end());
  for (std::size_t i = 1; i <= pad; ++i) ext.push_back(2.0 * x[n - 1] - x[n - 1 - i]);
  std::vector<double> y = FilterCascade(sections, ext, FilterInit::kSteadyState);
  y = Reversed(FilterCascade(sections, Reversed(std::move(y)), FilterInit::kSteadyState));
  return std::vector<double>(y.begin() + static_cast<std::ptrdiff_t>(pad),
                             y.begin() + static_cast<std::ptrdiff_t>(pad + n));
}

std::size_t DefaultPad(const std::vector<Biquad>& sections) {
  return 3 * (2 * sections.size() + 1);
}

ProcessedSignal ButterworthZeroPhase(const std::vector<double>& x, double fs_hz, double fc_hz,
                                     int order, FilterType type) {
  const auto sections = DesignButterworth(order, fc_hz, fs_hz, type);
  // Pad by at least one period of the corner to tame the edge transients.
  const std::size_t pad =
      std::max(DefaultPad(sections), static_cast<std::size_t>(std::ceil(fs_hz / fc_hz)));
  ProcessedSignal out;
  out.values = FiltFiltPadded(sections, x, pad);
  out.label = std::string(type == FilterType::kLowPass ? "LP " : "HP ") + Fmt(fc_hz) + " Hz " +
              OrderName(order) + " Butterworth filtfilt";
  return out;
}

}  // namespace

std::vector<double> FiltFilt(const std::vector<Biquad>& sections, const std::vector<double>& x) {
  return FiltFiltPadded(sections, x, DefaultPad(sections));
}

ProcessedSignal LowPassButterworthZeroPhase(const std::vector<double>& x, double fs_hz,
                                            double fc_hz, int order) {
  return ButterworthZeroPhase(x, fs_hz, fc_hz, order, FilterType::kLowPass);
}

ProcessedSignal HighPassButterworthZeroPhase(const std::vector<double>& x, double fs_hz,
                                             double fc_hz, int order) {
  return ButterworthZeroPhase(x, fs_hz, fc_hz, order, FilterType::kHighPass);
}

std::vector<double> InterpolateLinear(const std::vector<double>& t_src,
                                      const std::vector<double>& x_src,
                                      const std::vector<double>& t_dst) {
  if (t_src.size() != x_src.size()) {
    throw InputError("InterpolateLinear: " + std::to_string(t_src.size()) + " times but " +
                     std::to_string(x_src.size()) + " values; expected equal lengths");
  }
  for (std::size_t i = 1; i < t_src.size(); ++i) {
    if (!(t_src[i] > t_src[i - 1])) {
      throw InputError("InterpolateLinear: source times not strictly increasing at index " +
                       std::to_string(i) + " (" + Fmt(t_src[i - 1], 10) + " s then " +
                       Fmt(t_src[i], 10) + " s)");
    }
  }
  std::vector<double> out(t_dst.size(), kNaN);
  if (t_src.empty()) return out;
  for (std::size_t j = 0; j < t_dst.size(); ++j) {
    const double t = t_dst[j];
    if (!(t >= t_src.front() && t <= t_src.back())) continue;
    if (t == t_src.back()) {
      out[j] = x_src.back();
      continue;
    }
    const auto it = std::upper_bound(t_src.begin(), t_src.end(), t);
    const std::size_t i = static_cast<std::size_t>(it - t_src.begin());  // t_src[i-1] <= t < t_src[i]
    const double u = (t - t_src[i - 1]) / (t_src[i] - t_src[i - 1]);
    out[j] = x_src[i - 1] + u * (x_src[i] - x_src[i - 1]);
  }
  return out;
}

std::vector<double> ResampleLinear(const std::vector<double>& t_src,
                                   const std::vector<double>& x_src,
                                   const std::vector<double>& t_dst) {
  if (t_src.size() >= 2 && t_dst.size() >= 2) {
    std::vector<double> d_src(t_src.size() - 1), d_dst;
    for (std::size_t i = 1; i < t_src.size(); ++i) d_src[i - 1] = t_src[i] - t_src[i - 1];
    for (std::size_t i = 1; i < t_dst.size(); ++i) d_dst.push_back(std::abs(t_dst[i] - t_dst[i - 1]));
    const double m_src = FiniteMedian(d_src), m_dst = FiniteMedian(d_dst);
    if (m_src > m_dst * (1.0 + 1e-9)) {
      throw InputError("ResampleLinear: the model signal is coarser (median dt " + Fmt(m_src) +
                       " s) than the target grid (median dt " + Fmt(m_dst) +
                       " s); expected dense model output: write the model at least at the "
                       "measurement rate (nothing is resampled from coarse data)");
    }
  }
  return InterpolateLinear(t_src, x_src, t_dst);
}

double FiniteMean(const std::vector<double>& x) {
  double sum = 0.0;
  std::size_t n = 0;
  for (double v : x) {
    if (std::isfinite(v)) {
      sum += v;
      ++n;
    }
  }
  return n ? sum / static_cast<double>(n) : kNaN;
}

std::vector<double> RemoveMean(const std::vector<double>& x) {
  const double m = FiniteMean(x);
  std::vector<double> y = x;
  for (double& v : y) v -= m;  // NaN stays NaN
  return y;
}

std::vector<double> Detrend(const std::vector<double>& t, const std::vector<double>& x,
                            int degree) {
  if (degree < 0 || degree > 6) {
    throw InputError("Detrend: polynomial degree " + std::to_string(degree) + "; expected 0..6");
  }
  if (t.size() != x.size()) {
    throw InputError("Detrend: " + std::to_string(t.size()) + " times but " +
                     std::to_string(x.size()) + " values; expected equal lengths");
  }
  std::vector<std::size_t> idx;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (std::isfinite(x[i]) && std::isfinite(t[i])) idx.push_back(i);
  }
  if (idx.size() < static_cast<std::size_t>(degree + 1)) {
    throw InputError("Detrend: " + std::to_string(idx.size()) +
                     " finite samples; expected at least degree + 1 = " +
                     std::to_string(degree + 1));
  }
  const double t_lo = t[idx.front()], t_hi = t[idx.back()];
  const double centre = 0.5 * (t_lo + t_hi);
  const double half = (t_hi > t_lo) ? 0.5 * (t_hi - t_lo) : 1.0;
  const int m = degree + 1;
  Eigen::MatrixXd a(static_cast<Eigen::Index>(idx.size()), m);
  Eigen::VectorXd b(static_cast<Eigen::Index>(idx.size()));
  for (std::size_t r = 0; r < idx.size(); ++r) {
    const double u = (t[idx[r]] - centre) / half;
    double p = 1.0;
    for (int c = 0; c < m; ++c) {
      a(static_cast<Eigen::Index>(r), c) = p;
      p *= u;
    }
    b(static_cast<Eigen::Index>(r)) = x[idx[r]];
  }
  const Eigen::VectorXd coef = a.colPivHouseholderQr().solve(b);
  std::vector<double> y = x;
  for (std::size_t i = 0; i < y.size(); ++i) {
    const double u = (t[i] - centre) / half;
    double p = 1.0, trend = 0.0;
    for (int c = 0; c < m; ++c) {
      trend += coef(c) * p;
      p *= u;
    }
    y[i] -= trend;
  }
  return y;
}

std::vector<double> FillNanLinear(const std::vector<double>& t, const std::vector<double>& x,
                                  std::size_t* count) {
  if (t.size() != x.size()) {
    throw InputError("FillNanLinear: " + std::to_string(t.size()) + " times but " +
                     std::to_string(x.size()) + " values; expected equal lengths");
  }
  std::vector<double> y = x;
  std::size_t filled = 0;
  const std::size_t n = x.size();
  std::size_t prev = n;  // index of the last finite sample, n = none yet
  for (std::size_t i = 0; i <= n; ++i) {
    if (i < n && !std::isfinite(x[i])) continue;
    // Fill (prev, i).
    for (std::size_t k = (prev == n ? 0 : prev + 1); k < i; ++k) {
      if (prev == n && i == n) break;  // no finite sample at all
      if (prev == n) {
        y[k] = x[i];
      } else if (i == n) {
        y[k] = x[prev];
      } else {
        const double u = (t[k] - t[prev]) / (t[i] - t[prev]);
        y[k] = x[prev] + u * (x[i] - x[prev]);
      }
      ++filled;
    }
    prev = i;
  }
  if (count) *count = filled;
  return y;
}

std::vector<double> CumulativeTrapezoid(const std::vector<double>& t,
                                        const std::vector<double>& x) {
  if (t.size() != x.size()) {
    throw InputError("CumulativeTrapezoid: " + std::to_string(t.size()) + " times but " +
                     std::to_string(x.size()) + " values; expected equal lengths");
  }
  std::vector<double> y(x.size(), 0.0);
  for (std::size_t i = 1; i < x.size(); ++i) {
    y[i] = y[i - 1] + 0.5 * (t[i] - t[i - 1]) * (x[i] + x[i - 1]);
  }
  return y;
}

void DoubleIntegrateOptions::Validate() const {
  if (!(highpass_hz > 0) || !std::isfinite(highpass_hz)) {
    throw InputError("DoubleIntegrateOptions.highpass_hz = " + Fmt(highpass_hz) +
                     "; expected a finite value > 0 Hz");
  }
  if (highpass_order < 1 || highpass_order > 8) {
    throw InputError("DoubleIntegrateOptions.highpass_order = " + std::to_string(highpass_order) +
                     "; expected 1..8");
  }
  if (baseline_degree < 0 || baseline_degree > 6) {
    throw InputError("DoubleIntegrateOptions.baseline_degree = " +
                     std::to_string(baseline_degree) + "; expected 0..6");
  }
}

ProcessedSignal DoubleIntegrate(const std::vector<double>& t, const std::vector<double>& acc_ms2,
                                const DoubleIntegrateOptions& options) {
  options.Validate();
  if (t.size() != acc_ms2.size() || t.size() < 4) {
    throw InputError("DoubleIntegrate: " + std::to_string(t.size()) + " times and " +
                     std::to_string(acc_ms2.size()) +
                     " values; expected equal lengths of at least 4 samples");
  }
  RequireNoNan(acc_ms2, "DoubleIntegrate");
  ProcessedSignal out;
  out.unit = std::string(1, 'm');  // (not = "m": GCC 12 -Wrestrict false positive)
  if (options.correction == DriftCorrection::kHighPassEachStage) {
    const double fs = SampleRateFromTime(t);
    auto hp = [&](const std::vector<double>& v) {
      return HighPassButterworthZeroPhase(v, fs, options.highpass_hz, options.highpass_order)
          .values;
    };
    const auto vel = hp(CumulativeTrapezoid(t, hp(acc_ms2)));
    out.values = hp(CumulativeTrapezoid(t, vel));
    out.label = "double-integrated (trapezoid), HP " + Fmt(options.highpass_hz) + " Hz " +
                OrderName(options.highpass_order) +
                " Butterworth filtfilt on the acceleration and after each integration";
  } else {
    auto base = [&](const std::vector<double>& v) {
      return Detrend(t, v, options.baseline_degree);
    };
    const auto vel = base(CumulativeTrapezoid(t, base(acc_ms2)));
    out.values = base(CumulativeTrapezoid(t, vel));
    out.label = "double-integrated (trapezoid), degree-" +
                std::to_string(options.baseline_degree) +
                " polynomial baseline removed from the acceleration and after each integration "
                "over [" +
                Fmt(t.front()) + ", " + Fmt(t.back()) + "] s";
  }
  return out;
}

void ProcessingChain::Validate() const {
  if (detrend_degree < -1 || detrend_degree > 6) {
    throw InputError("ProcessingChain.detrend_degree = " + std::to_string(detrend_degree) +
                     "; expected -1 (none) .. 6");
  }
  if (highpass_hz < 0 || lowpass_hz < 0 || !std::isfinite(highpass_hz) ||
      !std::isfinite(lowpass_hz)) {
    throw InputError("ProcessingChain: highpass_hz = " + Fmt(highpass_hz) + ", lowpass_hz = " +
                     Fmt(lowpass_hz) + "; expected finite values >= 0 (0 = off)");
  }
  if (highpass_hz > 0 && lowpass_hz > 0 && !(lowpass_hz > highpass_hz)) {
    throw InputError("ProcessingChain: lowpass_hz = " + Fmt(lowpass_hz) +
                     " Hz must exceed highpass_hz = " + Fmt(highpass_hz) + " Hz");
  }
  if (highpass_order < 1 || highpass_order > 8 || lowpass_order < 1 || lowpass_order > 8) {
    throw InputError("ProcessingChain: orders " + std::to_string(highpass_order) + ", " +
                     std::to_string(lowpass_order) + "; expected 1..8");
  }
}

ProcessedSignal ApplyProcessing(const ProcessingChain& chain, const std::vector<double>& t,
                                const std::vector<double>& x) {
  chain.Validate();
  if (t.size() != x.size()) {
    throw InputError("ApplyProcessing: " + std::to_string(t.size()) + " times but " +
                     std::to_string(x.size()) + " values; expected equal lengths");
  }
  ProcessedSignal out;
  out.values = x;
  std::vector<std::string> steps;
  if (chain.fill_nan) {
    std::size_t n = 0;
    out.values = FillNanLinear(t, out.values, &n);
    if (n > 0) steps.push_back(std::to_string(n) + " NaN filled linearly");
  }
  if (chain.detrend_degree >= 0) {
    out.values = Detrend(t, out.values, chain.detrend_degree);
    steps.push_back(chain.detrend_degree == 0
                        ? std::string("mean removed")
                        : "detrended (degree " + std::to_string(chain.detrend_degree) + ")");
  }
  if (chain.highpass_hz > 0 || chain.lowpass_hz > 0) {
    const double fs = SampleRateFromTime(t);
    if (chain.highpass_hz > 0) {
      auto r = HighPassButterworthZeroPhase(out.values, fs, chain.highpass_hz, chain.highpass_order);
      out.values = std::move(r.values);
      steps.push_back(r.label);
    }
    if (chain.lowpass_hz > 0) {
      auto r = LowPassButterworthZeroPhase(out.values, fs, chain.lowpass_hz, chain.lowpass_order);
      out.values = std::move(r.values);
      steps.push_back(r.label);
    }
  }
  for (const auto& s : steps) out.label += (out.label.empty() ? "" : ", ") + s;
  if (out.label.empty()) out.label = "unprocessed";
  return out;
}

double FiniteMedian(std::vector<double> x) {
  x.erase(std::remove_if(x.begin(), x.end(), [](double v) { return !std::isfinite(v); }), x.end());
  if (x.empty()) return kNaN;
  const std::size_t mid = x.size() / 2;
  std::nth_element(x.begin(), x.begin() + static_cast<std::ptrdiff_t>(mid), x.end());
  const double upper = x[mid];
  if (x.size() % 2 == 1) return upper;
  const double lower = *std::max_element(x.begin(), x.begin() + static_cast<std::ptrdiff_t>(mid));
  return 0.5 * (lower + upper);
}

double SampleRateFromTime(const std::vector<double>& t) {
  if (t.size() < 2) {
    throw InputError("SampleRateFromTime: " + std::to_string(t.size()) +
                     " samples; expected at least 2");
  }
  std::vector<double> d(t.size() - 1);
  for (std::size_t i = 1; i < t.size(); ++i) d[i - 1] = t[i] - t[i - 1];
  const double dt = FiniteMedian(d);
  if (!(dt > 0)) {
    throw InputError("SampleRateFromTime: median time step " + Fmt(dt) +
                     " s; expected increasing times");
  }
  return 1.0 / dt;
}

std::pair<std::size_t, std::size_t> WindowIndices(const std::vector<double>& t, double t0_s,
                                                  double t1_s) {
  const auto b = std::lower_bound(t.begin(), t.end(), t0_s);
  const auto e = std::lower_bound(b, t.end(), t1_s);
  return {static_cast<std::size_t>(b - t.begin()), static_cast<std::size_t>(e - t.begin())};
}

}  // namespace sprung::validate
