// Time alignment by cross-correlation; noise and effective sample size.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "sprung/errors.h"
#include "sprung/validate/align.h"
#include "sprung/validate/fit.h"
#include "sprung/validate/noise.h"
#include "sprung/random.h"
#include "test_helpers.h"

namespace sprung::validate {
namespace {

using testing::Grid;

// A crank-speed-like run-up: smooth, non-periodic.
double RunUpSpeed(double t) { return 300.0 * (1.0 + std::tanh((t - 0.6) / 0.15)) + 20.0 * std::sin(9.0 * t); }

// The per-model refinement of the trigger offset (FitSetupOptions::
// refine_offset_max_s, s): negative or a second and more is refused with the
// key, the value and what is expected; the default and 0 (off) are accepted.
TEST(Align, RefineOffsetLimitIsChecked) {
  FitSetupOptions o;
  EXPECT_NO_THROW(o.Validate());
  o.refine_offset_max_s = 0;
  EXPECT_NO_THROW(o.Validate());
  for (double bad : {-1e-3, 1.0, 5.0}) {
    o.refine_offset_max_s = bad;
    try {
      o.Validate();
      ADD_FAILURE() << "accepted refine_offset_max_s = " << bad;
    } catch (const InputError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("refine_offset_max_s"), std::string::npos) << what;
      EXPECT_NE(what.find("expected 0 <= value < 1 s"), std::string::npos) << what;
    }
  }
}

TEST(Align, RecoversKnownFractionalShift) {
  const double fs = 1000.0;
  const auto t = Grid(0.0, fs, 2000);
  for (double shift_samples : {0.0, 3.37, -12.81, 40.5}) {
    const double d = shift_samples / fs;
    std::vector<double> ref(t.size()), sig(t.size());
    for (std::size_t i = 0; i < t.size(); ++i) {
      ref[i] = RunUpSpeed(t[i]);
      sig[i] = RunUpSpeed(t[i] - d);  // the signal is late by d
    }
    const auto a = EstimateOffset(ref, sig, fs, {.max_shift_s = 0.1});
    ASSERT_TRUE(a.ok) << a.message;
    EXPECT_NEAR(a.offset_samples, shift_samples, 0.1) << a.message;
    EXPECT_NEAR(a.offset_s, d, 0.1 / fs);
    EXPECT_GT(a.peak_correlation, 0.999);
    EXPECT_FALSE(a.at_search_limit);
  }
}

TEST(Align, NoisyAndWithNanStillWithinTenthOfSample) {
  const double fs = 1000.0, d = 0.02537;
  const auto t = Grid(0.0, fs, 2000);
  Rng rng(11);
  std::vector<double> ref(t.size()), sig(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) {
    ref[i] = RunUpSpeed(t[i]);
    sig[i] = RunUpSpeed(t[i] - d) + 0.5 * rng.Normal();
  }
  sig[500] = sig[900] = std::nan("");
  const auto a = EstimateOffset(ref, sig, fs, {.max_shift_s = 0.2});
  ASSERT_TRUE(a.ok);
  EXPECT_NEAR(a.offset_samples, d * fs, 0.1);
  const auto shifted = ShiftTime({1.0, 2.0}, a.offset_s);
  EXPECT_NEAR(shifted[0], 1.0 - a.offset_s, 1e-15);
}

// A ramp-like channel (the crank angle) whose last measured sample lies just
// past the model grid's end: that sample must be left out, not paired as
// (0, 0), which pinned the correlation peak at lag 0 (a 12 ms trigger offset
// of a household-like run-up was found as 0.0065 ms).
TEST(Align, SampleOutsideTheModelGridDoesNotPinTheLag) {
  const double fs = 2000.0, d = 0.012;
  const auto t = Grid(-0.088, fs, 1777);  // -0.088 .. 0.8 s
  auto angle = [](double x) {             // at rest, then a run-up to a ramp, rad
    return x <= 0 ? -3.14159 : -3.14159 + 300.0 * (x - 0.08 * (1.0 - std::exp(-x / 0.08)));
  };
  std::vector<double> model_t, model_v, meas(t.size());
  for (double x = -0.2; x < 0.79995; x += 1.0 / 8000.0) {
    model_t.push_back(x);
    model_v.push_back(angle(x));
  }
  for (std::size_t i = 0; i < t.size(); ++i) meas[i] = angle(t[i] - d);
  ASSERT_GT(t.back(), model_t.back());  // the last sample is not covered by the model
  const auto a = AlignToModel(model_t, model_v, t, meas, 1.0 / fs);
  ASSERT_TRUE(a.ok) << a.message;
  EXPECT_NEAR(a.offset_s, d, 0.1 / fs) << a.message;
}

// A hole before the middle of the record (session-9 blind bearing_friction
// s1026: hole 0.669-0.733 s of a 1.6 s record): aligning on the longest
// hole-free run alone kept the part after the hole, which has no run-up and
// whose slow-down is what an effect changes (there: friction, the offset
// found 6.1 ms against 2.84 ms). Here the model's speed runs up at 0.15 s and
// holds; the bench's is 5 ms late and slows down after 0.45 s (an effect the
// model lacks); the record has a 50 ms hole at 0.40 s and two dropped samples
// before the run-up. On the grid the whole record enters (the dropped samples
// and the hole left out, the index lags still time lags): 4.82 ms. The part
// after the hole alone gives -0.25 ms.
TEST(Align, AHoleBeforeTheMiddleDoesNotLoseTheRunUp) {
  const double fs = 1000.0, d = 0.005;
  auto model = [](double x) { return 300.0 * (1.0 + std::tanh((x - 0.15) / 0.03)); };
  std::vector<double> t, meas, model_t, model_v;
  for (int i = 0; i <= 1000; ++i) {
    const double ti = i / fs;
    if ((ti >= 0.40 - 1e-9 && ti < 0.45 - 1e-9) || i == 50 || i == 60) continue;
    t.push_back(ti);
    const double x = ti - d;
    meas.push_back(model(x) - (x > 0.45 ? 30.0 * (x - 0.45) * (x - 0.45) : 0.0));
  }
  for (double x = -0.1; x < 1.1; x += 1.0 / 8000.0) {
    model_t.push_back(x);
    model_v.push_back(model(x));
  }
  const auto a = AlignToModel(model_t, model_v, t, meas, 1.0 / fs);
  ASSERT_TRUE(a.ok) << a.message;
  EXPECT_NEAR(a.offset_s, d, 0.3 / fs) << a.message;
  EXPECT_NE(a.message.find("52 samples of the nominal grid missing"), std::string::npos)
      << a.message;
  // The times must be mostly uniform: a record spanning far more nominal
  // steps than it has samples is refused with the numbers.
  EXPECT_THROW(AlignToModel(model_t, model_v, {0.0, 0.5, 1.0}, {1.0, 2.0, 3.0}, 1.0 / fs),
               InputError);
}

TEST(Align, SearchLimitFlaggedAndConstantRefused) {
  const double fs = 1000.0;
  const auto t = Grid(0.0, fs, 2000);
  std::vector<double> ref(t.size()), sig(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) {
    ref[i] = RunUpSpeed(t[i]);
    sig[i] = RunUpSpeed(t[i] - 0.05);
  }
  const auto a = EstimateOffset(ref, sig, fs, {.max_shift_s = 0.01});
  EXPECT_TRUE(a.ok);
  EXPECT_TRUE(a.at_search_limit);
  const auto b = EstimateOffset(std::vector<double>(100, 1.0), std::vector<double>(100, 1.0), fs);
  EXPECT_FALSE(b.ok);
}

TEST(Noise, WhiteNoiseSdAndFullEffectiveSize) {
  const double fs = 1000.0;
  const auto t = Grid(-20.0, fs, 30000);  // 20000 samples before t = 0
  Rng rng(5);
  std::vector<double> x(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) {
    x[i] = 0.3 * rng.Normal() + 0.01 * t[i] + (t[i] >= 0 ? 50.0 : 0.0);  // drift removed
  }
  const auto n = EstimateNoise(t, x);
  ASSERT_TRUE(n.ok) << n.message;
  EXPECT_EQ(n.n, 20000u);
  EXPECT_NEAR(n.sd, 0.3, 0.3 * 0.02);  // sd of sd = 0.3/sqrt(2n) = 0.5 %
  EXPECT_NEAR(n.rho1, 0.0, 0.03);
  EXPECT_NEAR(n.n_eff_ar1, 20000, 0.1 * 20000);
  EXPECT_NEAR(n.tau_int, 1.0, 0.15);
}

TEST(Noise, Ar1NoiseEffectiveSampleSize) {
  // x_k = phi x_{k-1} + e_k: rho1 = phi, tau_int = (1+phi)/(1-phi) = 9.
  const double fs = 1000.0, phi = 0.8;
  const auto t = Grid(-50.0, fs, 50000);
  Rng rng(9);
  std::vector<double> x(t.size());
  double s = 0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    s = phi * s + rng.Normal();
    x[i] = s;
  }
  const auto n = EstimateNoise(t, x, {.detrend_degree = 0});
  ASSERT_TRUE(n.ok);
  EXPECT_NEAR(n.rho1, phi, 0.02);
  EXPECT_NEAR(n.sd, 1.0 / std::sqrt(1 - phi * phi), 0.05 / std::sqrt(1 - phi * phi));
  EXPECT_NEAR(n.n_eff_ar1, 50000.0 / 9.0, 0.15 * 50000.0 / 9.0);
  EXPECT_NEAR(n.tau_int, 9.0, 0.15 * 9.0);
  EXPECT_NEAR(EffectiveSampleSizeAr1(1000, 0.5), 1000.0 / 3.0, 1e-9);
}

TEST(Noise, TooFewSamplesIsAStatusNotAnException) {
  const auto t = Grid(0.0, 100.0, 100);  // nothing before t = 0
  const auto n = EstimateNoise(t, std::vector<double>(100, 0.0));
  EXPECT_FALSE(n.ok);
  EXPECT_NE(n.message.find("finite samples"), std::string::npos);
}

TEST(Noise, DifferencesGiveTheNoiseUnderALargeSlowModelError) {
  Rng rng(5);
  const double fs = 5000, sigma = 0.3;
  std::vector<double> x(8000);
  for (std::size_t i = 0; i < x.size(); ++i)
    x[i] = 30 * sigma * std::sin(2 * std::numbers::pi * 50 * i / fs) + sigma * rng.Normal();
  x[100] = 1e3;  // a spike (clipped sample, switch-on step) does not matter
  const DifferenceNoise d = EstimateNoiseFromDifferences(x);
  ASSERT_TRUE(d.ok) << d.message;
  EXPECT_NEAR(d.sd, sigma, 0.03 * sigma);
  EXPECT_DOUBLE_EQ(d.factor, 6.0);
  EXPECT_EQ(d.n, x.size() - 2);
  // (n - 3 spikes) / (1 + 2 ((4/6)^2 + (1/6)^2))
  EXPECT_NEAR(d.n_eff, (d.n - 3) / (1 + 2 * (16.0 / 36 + 1.0 / 36)), 1e-9);
  // First differences let the 50 Hz error through (2 sin(pi 50 / 5000) 9 = 0.57 > 0.42):
  // the second order is the default for that reason.
  const DifferenceNoise d1 = EstimateNoiseFromDifferences(x, {}, 1);
  EXPECT_GT(d1.sd, 1.3 * sigma);
}

TEST(Noise, DifferencesOfColouredNoiseNeedItsAutocorrelation) {
  Rng rng(6);
  const double phi = 0.6, sigma = 1.0;
  std::vector<double> x(20000);
  double e = 0;
  for (double& v : x) v = e = phi * e + sigma * std::sqrt(1 - phi * phi) * rng.Normal();
  const DifferenceNoise with = EstimateNoiseFromDifferences(x, {phi, phi * phi});
  EXPECT_NEAR(with.factor, 6 - 8 * phi + 2 * phi * phi, 1e-12);
  EXPECT_NEAR(with.sd, sigma, 0.04);
  const DifferenceNoise white = EstimateNoiseFromDifferences(x);
  EXPECT_LT(white.sd, 0.65 * sigma);  // sqrt(1.92 / 6) = 0.57: white is the wrong assumption
}

TEST(Noise, EncoderSpeedNoiseModelMatchesAQuantisedEncoder) {
  // A crank turning at about 47 rev/s with an 8 % speed ripple, an encoder of 1024
  // counts per revolution sampled at 5 kHz, speed by differentiating over 1 ms.
  const double fs = 5000, dt = 1 / fs, w0 = 2 * std::numbers::pi * 47.31;
  const int counts = 1024;
  const double q = 2 * std::numbers::pi / counts;
  auto theta = [&](double t) { return w0 * t + 0.3 * std::sin(2 * std::numbers::pi * 13 * t); };
  const EncoderSpeedNoise model = EncoderSpeedNoiseModel(counts, 1e-3, dt);
  ASSERT_EQ(model.window_samples, 5);
  EXPECT_NEAR(model.sd, q * std::sqrt(2.0 / 12) / 1e-3, 1e-12);
  ASSERT_EQ(model.rho.size(), 5u);
  EXPECT_DOUBLE_EQ(model.rho[4], -0.5);
  const int n = 10000, h = 2;
  std::vector<double> residual;
  for (int k = h + 1; k + h + 1 < n; ++k) {
    // (theta_{k+M/2} - theta_{k-M/2}) / (M dt) with M = 5: half-sample times.
    const double ta = (k + 2.5) * dt, tb = (k - 2.5) * dt;
    const double meas = (std::floor(theta(ta) / q) - std::floor(theta(tb) / q)) * q / (5 * dt);
    const double truth = (theta(ta) - theta(tb)) / (5 * dt);
    residual.push_back(meas - truth);
  }
  double ss = 0, mean = 0;
  for (double v : residual) mean += v / residual.size();
  for (double v : residual) ss += (v - mean) * (v - mean);
  EXPECT_NEAR(std::sqrt(ss / residual.size()), model.sd, 0.05 * model.sd);
  const DifferenceNoise d = EstimateNoiseFromDifferences(residual, model.rho);
  ASSERT_TRUE(d.ok);
  EXPECT_NEAR(d.sd, model.sd, 0.06 * model.sd);
}

}  // namespace
}  // namespace sprung::validate
