// Filters, resampling, detrending and double integration against closed forms.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>

#include "sprung/errors.h"
#include "sprung/validate/signals.h"
#include "sprung/constants.h"
#include "test_helpers.h"

namespace sprung::validate {
namespace {

using testing::FitTone;
using testing::Grid;
using sprung::kPi;

std::complex<double> Response(const std::vector<Biquad>& sections, double f, double fs) {
  const std::complex<double> z1 = std::polar(1.0, -2.0 * kPi * f / fs);  // z^-1
  std::complex<double> h = 1.0;
  for (const Biquad& s : sections) {
    h *= (s.b0 + s.b1 * z1 + s.b2 * z1 * z1) / (1.0 + s.a1 * z1 + s.a2 * z1 * z1);
  }
  return h;
}

TEST(HighPassFirstOrder, FirstOrderHoldIsExactForARamp) {
  // x = t from rest: y(t) = (1 - exp(-wc t)) / wc exactly (analogue response).
  const double fs = 200.0, fc = 0.5, wc = 2 * kPi * fc;
  const auto t = Grid(0.0, fs, 2000);
  const auto y = HighPassFirstOrder(t, fs, fc, HighPassMethod::kFirstOrderHold, FilterInit::kZero);
  for (std::size_t i = 0; i < t.size(); i += 97) {
    EXPECT_NEAR(y[i], -std::expm1(-wc * t[i]) / wc, 1e-12) << "t = " << t[i];
  }
}

TEST(HighPassFirstOrder, SteadyStateStartGivesZeroForConstant) {
  const std::vector<double> x(500, 9.81);
  for (auto method : {HighPassMethod::kFirstOrderHold, HighPassMethod::kBilinear}) {
    const auto y = HighPassFirstOrder(x, 1000.0, 0.5, method);
    for (double v : y) EXPECT_NEAR(v, 0.0, 1e-12);
  }
}

TEST(HighPassFirstOrder, BilinearHasExactAnalogueResponseAtCorner) {
  // Pre-warped bilinear: at fc, |H| = 1/sqrt(2) and phase +45 deg exactly.
  const double fs = 1000.0, fc = 20.0;
  const auto t = Grid(0.0, fs, 20000);
  std::vector<double> x(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) x[i] = std::cos(2 * kPi * fc * t[i]);
  const auto y = HighPassFirstOrder(x, fs, fc, HighPassMethod::kBilinear, FilterInit::kZero);
  const auto a = FitTone(t, y, fc, 10000, 20000);  // after the transient (tau = 8 ms)
  EXPECT_NEAR(std::abs(a), 1.0 / std::sqrt(2.0), 1e-9);
  EXPECT_NEAR(std::arg(a), kPi / 4, 1e-9);
  // Zero phase: |H|^2 = 1/2, no phase.
  const auto z = HighPassFirstOrder(x, fs, fc, HighPassMethod::kBilinear, FilterInit::kZero, true);
  const auto b = FitTone(t, z, fc, 5000, 15000);
  EXPECT_NEAR(std::abs(b), 0.5, 1e-9);
  EXPECT_NEAR(std::arg(b), 0.0, 1e-9);
}

TEST(HighPassFirstOrder, FirstOrderHoldCloseToAnalogueForSinusoid) {
  // Dense sampling (100 samples per period): the analogue |H| = w/sqrt(w^2+wc^2).
  const double fs = 1000.0, fc = 2.0, f = 10.0;
  const auto t = Grid(0.0, fs, 20000);
  std::vector<double> x(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) x[i] = std::cos(2 * kPi * f * t[i]);
  const auto y = HighPassFirstOrder(x, fs, fc);
  const auto a = FitTone(t, y, f, 10000, 20000);
  EXPECT_NEAR(std::abs(a), f / std::hypot(f, fc), 2e-4);
  EXPECT_NEAR(std::arg(a), std::atan(fc / f), 2e-3);
}

TEST(HighPassFirstOrder, RefusesNanAndBadCorner) {
  std::vector<double> x(10, 1.0);
  EXPECT_THROW(HighPassFirstOrder(x, 100.0, 60.0), InputError);
  x[3] = std::nan("");
  EXPECT_THROW(HighPassFirstOrder(x, 100.0, 1.0), InputError);
}

TEST(Butterworth, MagnitudeMatchesClosedFormForAllOrders) {
  const double fs = 1000.0, fc = 50.0;
  const double kc = std::tan(kPi * fc / fs);
  for (int order = 1; order <= 8; ++order) {
    const auto lp = DesignButterworth(order, fc, fs, FilterType::kLowPass);
    const auto hp = DesignButterworth(order, fc, fs, FilterType::kHighPass);
    EXPECT_EQ(lp.size(), static_cast<std::size_t>((order + 1) / 2));
    for (double f : {1.0, 20.0, 50.0, 80.0, 200.0, 450.0}) {
      const double r = std::tan(kPi * f / fs) / kc;
      EXPECT_NEAR(std::norm(Response(lp, f, fs)), 1.0 / (1.0 + std::pow(r, 2 * order)), 1e-12)
          << "order " << order << " f " << f;
      EXPECT_NEAR(std::norm(Response(hp, f, fs)), 1.0 / (1.0 + std::pow(1.0 / r, 2 * order)),
                  1e-12)
          << "order " << order << " f " << f;
    }
  }
}

TEST(Butterworth, CascadeSteadyStateAndFiltFiltAtCorner) {
  const double fs = 1000.0, fc = 50.0;
  const auto lp = DesignButterworth(4, fc, fs, FilterType::kLowPass);
  const auto y = FilterCascade(lp, std::vector<double>(200, 3.0));
  for (double v : y) EXPECT_NEAR(v, 3.0, 1e-12);
  // filtfilt: amplitude |H(fc)|^2 = 1/2, zero phase, in the interior.
  const auto t = Grid(0.0, fs, 4000);
  std::vector<double> x(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) x[i] = std::cos(2 * kPi * fc * t[i] + 0.3);
  const auto z = LowPassButterworthZeroPhase(x, fs, fc, 4);
  EXPECT_EQ(z.label, "LP 50 Hz 4th-order Butterworth filtfilt");
  const auto a = FitTone(t, z.values, fc, 1000, 3000);
  EXPECT_NEAR(std::abs(a), 0.5, 1e-6);
  EXPECT_NEAR(std::arg(a), 0.3, 1e-6);
  // A tone well below the corner passes unchanged.
  for (std::size_t i = 0; i < t.size(); ++i) x[i] = std::cos(2 * kPi * 5.0 * t[i]);
  const auto p = LowPassButterworthZeroPhase(x, fs, fc, 2);
  const auto b = FitTone(t, p.values, 5.0, 1000, 3000);
  EXPECT_NEAR(std::abs(b), 1.0 / (1.0 + std::pow(std::tan(kPi * 5 / fs) / std::tan(kPi * fc / fs), 4)),
              1e-6);
}

TEST(ResampleLinear, ExactForLinearAndRefusesCoarseSource) {
  const auto ts = Grid(0.0, 1000.0, 1001);  // 0..1 s
  std::vector<double> xs(ts.size());
  for (std::size_t i = 0; i < ts.size(); ++i) xs[i] = 2.0 + 3.0 * ts[i];
  const std::vector<double> td = {0.0, 0.0105, 0.5, 0.99999, 1.0, 1.2, -0.1};
  const auto y = ResampleLinear(ts, xs, td);
  for (std::size_t j = 0; j < 5; ++j) EXPECT_NEAR(y[j], 2.0 + 3.0 * td[j], 1e-12);
  EXPECT_TRUE(std::isnan(y[5]));
  EXPECT_TRUE(std::isnan(y[6]));
  const auto fine = Grid(0.0, 5000.0, 100);
  EXPECT_THROW(ResampleLinear(ts, xs, fine), InputError);
}

TEST(Detrend, RemovesPolynomialAndKeepsNan) {
  const auto t = Grid(10.0, 100.0, 500);
  std::vector<double> x(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) x[i] = 1.0 - 2.0 * t[i] + 0.5 * t[i] * t[i];
  x[7] = std::nan("");
  const auto y = Detrend(t, x, 2);
  EXPECT_TRUE(std::isnan(y[7]));
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (i != 7) {
      EXPECT_NEAR(y[i], 0.0, 1e-9);
    }
  }
  const auto m = RemoveMean({1.0, 2.0, std::nan(""), 3.0});
  EXPECT_DOUBLE_EQ(m[0], -1.0);
  EXPECT_DOUBLE_EQ(m[3], 1.0);
}

TEST(FillNanLinear, InterpolatesInteriorAndHoldsEnds) {
  const std::vector<double> t = {0, 1, 2, 3, 4, 5};
  const double nan = std::nan("");
  std::size_t count = 0;
  const auto y = FillNanLinear(t, {nan, 1.0, nan, nan, 4.0, nan}, &count);
  EXPECT_EQ(count, 4u);
  EXPECT_DOUBLE_EQ(y[0], 1.0);
  EXPECT_DOUBLE_EQ(y[2], 2.0);
  EXPECT_DOUBLE_EQ(y[3], 3.0);
  EXPECT_DOUBLE_EQ(y[5], 4.0);
}

TEST(DoubleIntegrate, RecoversSinusoidalDisplacement) {
  // x = A sin(w t), a = -A w^2 sin(w t); f = 20 Hz, fs = 2 kHz, 4 s.
  const double fs = 2000.0, f = 20.0, amp = 1e-3, w = 2 * kPi * f;
  const auto t = Grid(0.0, fs, 8000);
  std::vector<double> acc(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) acc[i] = -amp * w * w * std::sin(w * t[i]);
  const auto d = DoubleIntegrate(t, acc);
  EXPECT_EQ(d.unit, "m");
  EXPECT_NE(d.label.find("HP 2 Hz 2nd-order Butterworth filtfilt"), std::string::npos) << d.label;
  // Expected loss: trapezoid gain (wT/2)/tan(wT/2) per integration and
  // |H_HP|^2 = 1/(1+(fc/f)^4) per filtfilt (3 passes): within 1e-3 overall.
  const auto a = FitTone(t, d.values, f, 2000, 6000);
  EXPECT_NEAR(std::abs(a), amp, 1e-3 * amp);
  EXPECT_NEAR(std::arg(a), -kPi / 2, 1e-3);  // sin = cos(wt - pi/2)

  DoubleIntegrateOptions poly;
  poly.correction = DriftCorrection::kPolynomialBaseline;
  const auto e = DoubleIntegrate(t, acc, poly);
  EXPECT_NE(e.label.find("polynomial baseline"), std::string::npos);
  const auto b = FitTone(t, e.values, f, 2000, 6000);
  EXPECT_NEAR(std::abs(b), amp, 2e-3 * amp);
}

TEST(DoubleIntegrate, RefusesNan) {
  const auto t = Grid(0.0, 100.0, 100);
  std::vector<double> acc(100, 0.0);
  acc[50] = std::nan("");
  EXPECT_THROW(DoubleIntegrate(t, acc), InputError);
}

}  // namespace
}  // namespace sprung::validate

namespace sprung::validate {
namespace {

TEST(ProcessingChain, SameChainSameLabelAndRemovesDrift) {
  const double fs = 1000.0;
  const auto t = testing::Grid(0.0, fs, 4000);
  std::vector<double> x(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) {
    x[i] = 0.5 + 0.2 * t[i] + std::cos(2 * std::numbers::pi * 20 * t[i]) +
           0.3 * std::cos(2 * std::numbers::pi * 400 * t[i]);
  }
  ProcessingChain chain;
  chain.detrend_degree = 1;
  chain.highpass_hz = 2.0;
  chain.lowpass_hz = 100.0;
  const auto p = ApplyProcessing(chain, t, x);
  EXPECT_EQ(p.label,
            "detrended (degree 1), HP 2 Hz 2nd-order Butterworth filtfilt, LP 100 Hz 4th-order "
            "Butterworth filtfilt");
  // 20 Hz passes with |H_HP|^2 |H_LP|^2 (both ~1), 400 Hz is attenuated by > 1e4.
  const auto a = testing::FitTone(t, p.values, 20.0, 1000, 3000);
  EXPECT_NEAR(std::abs(a), 1.0, 1e-3);
  const auto b = testing::FitTone(t, p.values, 400.0, 1000, 3000);
  EXPECT_LT(std::abs(b), 0.3e-4);
  EXPECT_EQ(ApplyProcessing({}, t, x).label, "unprocessed");
  ProcessingChain bad;
  bad.highpass_hz = 50;
  bad.lowpass_hz = 10;
  EXPECT_THROW(ApplyProcessing(bad, t, x), InputError);
}

}  // namespace
}  // namespace sprung::validate

namespace sprung::validate {
namespace {

TEST(HighPassFirstOrderAt, NonUniformGridExactForRampAndMatchesUniform) {
  // Ramp from rest on an irregular grid: y = (1 - exp(-wc t)) / wc at every sample.
  const double fc = 0.5, wc = 2 * std::numbers::pi * fc;
  std::vector<double> t = {0.0};
  for (int i = 1; i < 3000; ++i) t.push_back(t.back() + (i % 3 == 0 ? 0.004 : 0.0013));
  const auto y = HighPassFirstOrderAt(t, t, fc, FilterInit::kZero);
  for (std::size_t i = 0; i < t.size(); i += 101) {
    EXPECT_NEAR(y[i], -std::expm1(-wc * t[i]) / wc, 1e-12);
  }
  const auto tu = testing::Grid(0.0, 1000.0, 500);
  std::vector<double> x(tu.size());
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = std::sin(37.0 * tu[i]) + 2.0;
  const auto a = HighPassFirstOrderAt(tu, x, 3.0);
  const auto b = HighPassFirstOrder(x, 1000.0, 3.0);
  for (std::size_t i = 0; i < x.size(); ++i) EXPECT_NEAR(a[i], b[i], 1e-12);
}

}  // namespace
}  // namespace sprung::validate
