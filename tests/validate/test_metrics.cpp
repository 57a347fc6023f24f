// Metrics against closed forms: NRMSE, peaks, Sprague-Geers, ISO/TS 18571.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "sprung/errors.h"
#include "sprung/validate/metrics.h"
#include "test_helpers.h"

namespace sprung::validate {
namespace {

using testing::Grid;
constexpr double kPi = std::numbers::pi;

std::vector<double> Pulse(const std::vector<double>& t, double t0, double width, double shift = 0) {
  std::vector<double> x(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) {
    const double u = (t[i] - t0 - shift) / width;
    x[i] = std::exp(-u * u) * std::cos(2 * kPi * 8 * (t[i] - shift));
  }
  return x;
}

std::vector<double> Tone(const std::vector<double>& t, double f, double amp, double phase) {
  std::vector<double> x(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) x[i] = amp * std::cos(2 * kPi * f * t[i] + phase);
  return x;
}

const TimeWindow kAll{"all", -1e9, 1e9};

TEST(Metrics, IdenticalSignalsArePerfect) {
  const auto t = Grid(0.0, 1000.0, 1000);
  const auto e = Pulse(t, 0.5, 0.1);
  const auto m = CompareChannel("acc_y_ms2", t, e, e, kAll);
  EXPECT_EQ(m.n_used, 1000u);
  EXPECT_DOUBLE_EQ(m.rmse, 0.0);
  EXPECT_DOUBLE_EQ(m.nrmse_range, 0.0);
  EXPECT_DOUBLE_EQ(m.peak_error_rel, 0.0);
  EXPECT_DOUBLE_EQ(m.peak_time_error_s, 0.0);
  EXPECT_NEAR(m.dominant_error_hz, 0.0, 1e-12);
  EXPECT_NEAR(m.sprague_geers.magnitude, 0.0, 1e-12);
  EXPECT_NEAR(m.sprague_geers.phase, 0.0, 1e-6);
  EXPECT_NEAR(m.sprague_geers.combined, 0.0, 1e-6);
  EXPECT_DOUBLE_EQ(m.iso.corridor, 1.0);
  EXPECT_DOUBLE_EQ(m.iso.phase, 1.0);
  EXPECT_DOUBLE_EQ(m.iso.magnitude, 1.0);
  EXPECT_DOUBLE_EQ(m.iso.slope, 1.0);
  EXPECT_DOUBLE_EQ(m.iso.overall, 1.0);
  EXPECT_TRUE(m.iso.dtw_used);
}

TEST(Metrics, ScaledCopyGivesClosedForms) {
  // 5 Hz, 5 whole periods, 200 samples per period: sampled range 2A, rms A/sqrt(2).
  const double s = 1.3, amp = 2.0;
  const auto t = Grid(0.0, 1000.0, 1000);
  const auto e = Tone(t, 5.0, amp, 0.0);
  std::vector<double> c = e;
  for (double& v : c) v *= s;
  const auto m = CompareChannel("p", t, c, e, kAll);
  EXPECT_NEAR(m.measured_range, 2 * amp, 1e-12);
  EXPECT_NEAR(m.nrmse_range, (s - 1) / (2 * std::sqrt(2.0)), 1e-12);
  EXPECT_NEAR(m.nrmse_rms, s - 1, 1e-12);
  EXPECT_NEAR(m.peak_error_rel, s - 1, 1e-12);
  EXPECT_NEAR(m.sprague_geers.magnitude, s - 1, 1e-12);
  EXPECT_NEAR(m.sprague_geers.phase, 0.0, 1e-6);
  // ISO without DTW: eps_mag = s - 1, eps_slope = s - 1.
  IsoRatingOptions o;
  o.use_dtw = false;
  const auto r = ComputeIsoRating(c, e, o);
  EXPECT_EQ(r.shift_samples, 0);
  EXPECT_NEAR(r.magnitude_error, 0.3, 1e-12);
  EXPECT_NEAR(r.magnitude, (0.5 - 0.3) / 0.5, 1e-12);
  EXPECT_NEAR(r.slope_error, 0.3, 1e-12);
  EXPECT_NEAR(r.slope, (2.0 - 0.3) / 2.0, 1e-12);
}

TEST(Metrics, PhaseShiftedSinusoidGivesSpragueGeersPhase) {
  const auto t = Grid(0.0, 1000.0, 1000);
  for (double phi : {0.2, 0.7, 1.5, 3.0}) {
    const auto e = Tone(t, 5.0, 1.0, 0.0);
    const auto c = Tone(t, 5.0, 1.0, phi);
    const auto sg = ComputeSpragueGeers(c, e);
    EXPECT_NEAR(sg.magnitude, 0.0, 1e-12);
    EXPECT_NEAR(sg.phase, phi / kPi, 1e-12);
    EXPECT_NEAR(sg.combined, phi / kPi, 1e-12);
  }
}

TEST(Metrics, PeakTimeAndDominantFrequencyErrors) {
  const double fs = 1000.0;
  const auto t = Grid(0.0, fs, 2000);
  const auto e = Pulse(t, 0.8, 0.05);
  const auto c = Pulse(t, 0.8, 0.05, 7.0 / fs);  // model 7 samples late
  MetricOptions o;
  o.dominant_frequency = false;
  const auto m = CompareChannel("acc_x_ms2", t, c, e, kAll, o);
  EXPECT_NEAR(m.peak_time_error_s, 7.0 / fs, 1e-12);
  EXPECT_NEAR(m.iso.shift_samples, 7, 0);
  EXPECT_NEAR(m.iso.phase, (0.2 * 2000 - 7) / (0.2 * 2000), 1e-12);
  EXPECT_NEAR(m.iso.magnitude, 1.0, 1e-12);  // the shifted parts coincide
  const auto a = Tone(t, 20.0, 1.0, 0.0), b = Tone(t, 21.5, 1.0, 0.3);
  const auto d = CompareChannel("acc_x_ms2", t, b, a, kAll);
  EXPECT_NEAR(d.dominant_error_hz, 1.5, 0.01);
  EXPECT_NEAR(d.dominant_error_rel, 1.5 / 20.0, 0.01 / 20.0);
}

TEST(IsoRating, ConstantOffsetGivesClosedFormCorridor) {
  // c = e + d, max|e| = 1: every sample between the corridors at distance d:
  // Z = ((b0 - d)/(b0 - a0))^2; correlation 1 at lag 0; slopes identical.
  const auto t = Grid(0.0, 1000.0, 1000);
  std::vector<double> e(t.size()), c(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) {
    const double u = (t[i] - 0.5) / 0.1;
    e[i] = std::exp(-u * u);
    c[i] = e[i] + 0.2;
  }
  IsoRatingOptions o;
  o.use_dtw = false;
  const auto r = ComputeIsoRating(c, e, o);
  const double z = std::pow((0.5 - 0.2) / (0.5 - 0.05), 2);
  EXPECT_NEAR(r.corridor, z, 1e-12);
  EXPECT_EQ(r.shift_samples, 0);
  EXPECT_DOUBLE_EQ(r.phase, 1.0);
  EXPECT_NEAR(r.slope, 1.0, 1e-12);
  double sum_e = 0;
  for (double v : e) sum_e += v;
  const double eps = 0.2 * 1000 / sum_e;
  EXPECT_NEAR(r.magnitude_error, eps, 1e-12);
  EXPECT_NEAR(r.magnitude, std::max(0.0, (0.5 - eps) / 0.5), 1e-12);
  EXPECT_NEAR(r.overall, 0.4 * z + 0.2 + 0.2 * r.magnitude + 0.2, 1e-12);
}

TEST(IsoRating, DtwReducesMagnitudeErrorOfAWarpedCopy) {
  const auto t = Grid(0.0, 1000.0, 1000);
  std::vector<double> e(t.size()), c(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) {
    const double warped = t[i] + 0.01 * std::sin(2 * kPi * t[i]);
    e[i] = std::sin(2 * kPi * 3 * t[i]);
    c[i] = std::sin(2 * kPi * 3 * warped);
  }
  IsoRatingOptions plain;
  plain.use_dtw = false;
  const auto with = ComputeIsoRating(c, e);
  const auto without = ComputeIsoRating(c, e, plain);
  EXPECT_TRUE(with.dtw_used);
  EXPECT_LT(with.magnitude_error, 0.5 * without.magnitude_error);
  EXPECT_GT(with.magnitude, without.magnitude);
}

TEST(Metrics, NanPairsSkippedAndWindowed) {
  const auto t = Grid(0.0, 100.0, 300);
  auto e = Tone(t, 2.0, 1.0, 0.0);
  const auto c = e;
  e[10] = std::nan("");
  const auto m = CompareChannel("acc_z_ms2", t, c, e, {"start", 0.0, 1.0});
  EXPECT_EQ(m.n_used, 99u);
  EXPECT_EQ(m.n_skipped_nan, 1u);
  EXPECT_DOUBLE_EQ(m.rmse, 0.0);
  EXPECT_FALSE(m.notes.empty());
  EXPECT_THROW(CompareChannel("acc_z_ms2", t, c, e, {"late", 10.0, 11.0}), InputError);
  EXPECT_THROW(CompareChannel("acc_z_ms2", t, std::vector<double>(5), e, kAll), InputError);
}

}  // namespace
}  // namespace sprung::validate
