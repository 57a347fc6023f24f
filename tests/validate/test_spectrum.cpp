// Spectra, dominant frequency, band energy and crank-order analysis.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "sprung/errors.h"
#include "sprung/random.h"
#include "sprung/validate/spectrum.h"
#include "sprung/constants.h"
#include "test_helpers.h"

namespace sprung::validate {
namespace {

using testing::Grid;
using sprung::kPi;

TEST(AmplitudeSpectrum, ToneOnBinHasItsAmplitude) {
  const double fs = 1000.0;
  const auto t = Grid(0.0, fs, 1000);
  std::vector<double> x(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) x[i] = 0.7 + 2.5 * std::cos(2 * kPi * 40 * t[i] + 1.0);
  for (auto w : {Window::kHann, Window::kRectangular}) {
    const auto s = AmplitudeSpectrum(x, fs, w);
    EXPECT_DOUBLE_EQ(s.bin_width_hz, 1.0);
    EXPECT_NEAR(s.amplitude[40], 2.5, 1e-12);
    EXPECT_NEAR(s.amplitude[0], 0.0, 1e-12);  // mean removed
  }
}

TEST(DominantFrequency, PureToneBetweenBinsBelowFiveHundredthsOfABin) {
  const double fs = 1000.0;
  const auto t = Grid(0.0, fs, 1000);  // bin = 1 Hz
  for (double delta : {0.0, 0.1, 0.25, 0.37, 0.5, 0.61, 0.73, 0.99}) {
    const double f = 50.0 + delta;
    std::vector<double> x(t.size());
    for (std::size_t i = 0; i < t.size(); ++i) x[i] = std::sin(2 * kPi * f * t[i] + 0.4);
    const auto d = FindDominantFrequency(x, fs);
    ASSERT_TRUE(d.found);
    EXPECT_LT(std::abs(d.frequency_hz - f), 0.005) << "delta " << delta;  // bins = Hz here
  }
}

TEST(DominantFrequency, NoisyToneStillWithinAssignmentTolerance) {
  const double fs = 500.0;
  const auto t = Grid(0.0, fs, 1500);  // bin 1/3 Hz
  Rng rng(3);
  const double f = 13.0 + 0.41 / 3.0;
  std::vector<double> x(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) x[i] = std::cos(2 * kPi * f * t[i]) + 0.1 * rng.Normal();
  const auto d = FindDominantFrequency(x, fs, 5.0, 50.0);
  ASSERT_TRUE(d.found);
  EXPECT_LT(std::abs(d.frequency_hz - f) * 3.0, 0.05);  // in bins
}

TEST(BandEnergy, TwoTonesSplitAsTheirSquaredAmplitudes) {
  const double fs = 1000.0;
  const auto t = Grid(0.0, fs, 2000);
  std::vector<double> x(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) {
    x[i] = std::cos(2 * kPi * 10 * t[i]) + 2.0 * std::sin(2 * kPi * 100 * t[i]);
  }
  const std::vector<Band> bands = {{"low", 5, 20}, {"high", 50, 200}, {"empty", 300, 400}};
  const auto e = ComputeBandEnergy(x, fs, bands);
  EXPECT_NEAR(e.total_power, (1.0 + 4.0) / 2.0, 1e-9);  // mean square of the signal
  EXPECT_NEAR(e.fraction[0], 0.2, 1e-9);
  EXPECT_NEAR(e.fraction[1], 0.8, 1e-9);
  EXPECT_NEAR(e.fraction[2], 0.0, 1e-9);
}

TEST(Bands, OctaveAndAroundModes) {
  const auto b = OctaveBands(1.0, 500.0);
  ASSERT_EQ(b.size(), 10u);  // 1, 2, 4, ... 512 Hz centres
  EXPECT_NEAR(b[0].lo_hz, 1.0 / std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(b[0].hi_hz, std::sqrt(2.0), 1e-12);
  EXPECT_EQ(b[4].name, "octave 16 Hz");
  const auto m = BandsAround({11.2, 20.0}, {"yaw", "roll"}, 0.1);
  EXPECT_NEAR(m[0].lo_hz, 10.08, 1e-12);
  EXPECT_NEAR(m[1].hi_hz, 22.0, 1e-12);
  EXPECT_THROW(BandsAround({1.0}, {"a", "b"}, 0.1), InputError);
}

TEST(OrderSpectrum, AcceleratingCrankOrdersRecovered) {
  // theta = 2 pi (20 t + 10 t^2): 20 -> 60 rev/s over 2 s (80 revolutions).
  const double fs = 10000.0;
  const auto t = Grid(0.0, fs, 20001);
  std::vector<double> th(t.size()), x(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) {
    th[i] = 2 * kPi * (20 * t[i] + 10 * t[i] * t[i]);
    x[i] = 1.5 * std::cos(3 * th[i]) + 0.5 * std::cos(th[i] + 0.2);
  }
  const auto s = ComputeOrderSpectrum(t, th, x, 64);
  EXPECT_EQ(s.revolutions, 80);
  EXPECT_NEAR(s.order_resolution, 1.0 / 80, 1e-12);
  EXPECT_NEAR(s.order[240], 3.0, 1e-12);
  EXPECT_NEAR(s.amplitude[240], 1.5, 0.01 * 1.5);
  EXPECT_NEAR(s.amplitude[80], 0.5, 0.01 * 0.5);
  EXPECT_LT(s.amplitude[160], 0.01);
  EXPECT_NEAR(s.mean_speed_rad_s, 2 * kPi * 80 / 2.0, 1e-6);
}

TEST(OrderSpectrum, RefusesCrankRockingBack) {
  const auto t = Grid(0.0, 100.0, 100);
  std::vector<double> th(100), x(100, 0.0);
  for (std::size_t i = 0; i < 100; ++i) th[i] = 0.3 * static_cast<double>(i);
  th[60] = th[59];
  EXPECT_THROW(ComputeOrderSpectrum(t, th, x), InputError);
}

TEST(OrderMap, AmplitudeStepVisibleInFrames) {
  // 25 rev/s for 4 s, order-2 amplitude 1 before t = 2 s and 3 after.
  const double fs = 5000.0;
  const auto t = Grid(0.0, fs, 20000);
  std::vector<double> th(t.size()), x(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) {
    th[i] = 2 * kPi * 25 * t[i];
    x[i] = (t[i] < 2.0 ? 1.0 : 3.0) * std::cos(2 * th[i]);
  }
  const auto map = ComputeOrderMap(t, th, x, 8, 4, 64);
  ASSERT_GE(map.time_s.size(), 20u);
  const std::size_t k2 = 16;  // order 2 with 8 revolutions per frame
  EXPECT_NEAR(map.order[k2], 2.0, 1e-12);
  EXPECT_NEAR(map.amplitude.front()[k2], 1.0, 1e-3);
  EXPECT_NEAR(map.amplitude.back()[k2], 3.0, 1e-3);
  EXPECT_NEAR(map.speed_rad_s.front(), 2 * kPi * 25, 1e-6);
  EXPECT_NEAR(map.time_s.front(), 0.16, 1e-9);  // centre of the first 8 revolutions
}

}  // namespace
}  // namespace sprung::validate
