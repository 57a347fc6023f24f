// Metrics against closed forms: NRMSE, peaks, Sprague-Geers, ISO/TS 18571.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "sprung/errors.h"
#include "sprung/validate/metrics.h"
#include "sprung/constants.h"
#include "test_helpers.h"

namespace sprung::validate {
namespace {

using testing::Grid;
using sprung::kPi;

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
  EXPECT_DOUBLE_EQ(m.covered_fraction, 1.0);
  EXPECT_TRUE(m.holes.empty());
  // A window the record does not reach is a result that says so, not an error.
  const auto late = CompareChannel("acc_z_ms2", t, c, e, {"late", 10.0, 11.0});
  EXPECT_FALSE(late.covered);
  EXPECT_EQ(late.n_used, 0u);
  EXPECT_TRUE(std::isnan(late.nrmse_range));
  EXPECT_TRUE(std::isnan(late.iso.overall));
  ASSERT_FALSE(late.notes.empty());
  EXPECT_NE(late.notes[0].find("not covered"), std::string::npos) << late.notes[0];
  EXPECT_THROW(CompareChannel("acc_z_ms2", t, std::vector<double>(5), e, kAll), InputError);
}

TEST(Metrics, PartlyCoveredWindowAndHoleLeftOut) {
  // 100 Hz record from 0 to 3 s with a 0.4 s hole at [1.2, 1.6) s: the window
  // [0, 4) s is covered 2.6 s / 4 s; the hole enters no metric (a model that
  // is wrong only inside the hole scores perfectly), and the spectral parts
  // run on the longest hole-free run (1.6 to 3 s).
  std::vector<double> t;
  for (int i = 0; i < 300; ++i) {
    const double ti = i * 0.01;
    if (ti >= 1.2 - 1e-9 && ti < 1.6 - 1e-9) continue;
    t.push_back(ti);
  }
  const auto e = Tone(t, 5.0, 1.0, 0.0);
  const auto m = CompareChannel("acc_z_ms2", t, e, e, {"all", 0.0, 4.0});
  EXPECT_TRUE(m.covered);
  EXPECT_EQ(m.n_used, 260u);
  EXPECT_NEAR(m.covered_fraction, 2.6 / 4.0, 1e-9);
  ASSERT_EQ(m.holes.size(), 1u);
  EXPECT_NEAR(m.holes[0].first, 1.19, 1e-9);
  EXPECT_NEAR(m.holes[0].second, 1.6, 1e-9);
  EXPECT_DOUBLE_EQ(m.rmse, 0.0);
  EXPECT_NEAR(m.dominant_measured_hz, 5.0, 1.0);
  EXPECT_NEAR(m.iso.overall, 1.0, 1e-12);
  bool noted_hole = false, noted_run = false;
  for (const auto& n : m.notes) {
    noted_hole |= n.find("hole of 0.41 s after t = 1.19 s") != std::string::npos;
    noted_run |= n.find("longest hole-free run, 1.6 to 2.99 s") != std::string::npos;
  }
  EXPECT_TRUE(noted_hole && noted_run) << ::testing::PrintToString(m.notes);
  // A window inside the hole is not covered.
  EXPECT_FALSE(CompareChannel("acc_z_ms2", t, e, e, {"hole", 1.25, 1.55}).covered);
  // Two dropped samples are not a hole: no split.
  std::vector<double> t2;
  for (int i = 0; i < 300; ++i)
    if (i != 100 && i != 101) t2.push_back(i * 0.01);
  const auto e2 = Tone(t2, 5.0, 1.0, 0.0);
  EXPECT_TRUE(CompareChannel("acc_z_ms2", t2, e2, e2, {"all", 0.0, 3.0}).holes.empty());
}

}  // namespace
}  // namespace sprung::validate
