// Measurement-chain elements of the bench emulator (synth.h): speed from a
// quantised encoder angle and from a tachometer, 1/f drift, sensor tilt,
// holes in the record, and the chain's header lines.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

#include "sprung/errors.h"
#include "sprung/validate/measurement.h"
#include "sprung/random.h"
#include "sprung/validate/spectrum.h"
#include "sprung/validate/synth.h"
#include "sprung/constants.h"
#include "test_helpers.h"

namespace sprung::validate {
namespace {

using testing::Grid;
using sprung::kPi;

// A crank at rest until t = 0, then turning at omega (rad/s) until t_stop, then at rest.
struct SynthCrank {
  std::vector<double> t, theta, speed;
};

SynthCrank MakeCrank(double omega, double t_stop = 10.0) {
  SynthCrank c;
  c.t = Grid(-0.5, 20000.0, 30001);  // -0.5 .. 1.0 s at 20 kHz
  for (double t : c.t) {
    const double run = std::clamp(t, 0.0, t_stop);
    c.theta.push_back(-kPi + omega * run);
    c.speed.push_back(t > 0 && t < t_stop ? omega : 0.0);
  }
  return c;
}

BenchOptions Options(double fs) {
  BenchOptions o;
  o.sample_rate_hz = fs;
  o.t_start_s = -0.2;
  o.t_end_s = 0.9;
  return o;
}

TEST(SpeedChain, EncoderSpeedComesInStepsOfOneCountPerWindowAndIsZeroAtRest) {
  const double omega = 301.7;  // rad/s, not a round number of counts per sample
  const SynthCrank c = MakeCrank(omega);
  BenchOptions o = Options(5000);
  o.speed.source = SpeedSensor::kEncoder;
  o.speed.encoder_counts_per_rev = 1024;
  o.speed.smoothing_s = 2e-3;  // h = 5 samples either side, window 2 ms
  const auto m = EmulateBench(
      c.t, {{.name = "crank_angle_deg", .values_si = c.theta}, {.name = "crank_speed_rpm", .values_si = c.speed}}, o);
  const double q = 2 * kPi / 1024;
  const double step = q / 2e-3;  // one count over the window, rad/s
  const auto& th = m.Channel("crank_angle_deg");
  const auto& v = m.Channel("crank_speed_rpm");
  double sum_err2 = 0;
  std::size_t n_moving = 0;
  const std::size_t h = 5;
  for (std::size_t i = 0; i < m.size(); ++i) {
    EXPECT_NEAR(th[i] / q, std::round(th[i] / q), 1e-6) << "angle not on a count at " << m.t[i];
    if (i >= h && i + h < m.size()) {  // full window (one-sided at the ends)
      EXPECT_NEAR(v[i] / step, std::round(v[i] / step), 1e-6) << "speed not a whole count step";
    }
    if (m.t[i] < -2e-3) {
      EXPECT_EQ(v[i], 0.0) << "the crank stands still: no speed noise";
    }
    if (m.t[i] > 0.01 && m.t[i] < 0.89) {
      // One count of angle error either end: the error stays within one step.
      EXPECT_LE(std::abs(v[i] - omega), step + 1e-9);
      sum_err2 += (v[i] - omega) * (v[i] - omega);
      ++n_moving;
    }
  }
  // At constant speed the window advances by a fixed D = omega 2 ms / q counts:
  // the count difference is floor(D) or floor(D) + 1, with probabilities 1 - f
  // and f (f = frac D), so the error RMS is step sqrt(f (1 - f)).
  const double d = omega * 2e-3 / q, f = d - std::floor(d);
  const double rms = std::sqrt(sum_err2 / static_cast<double>(n_moving));
  EXPECT_NEAR(rms, step * std::sqrt(f * (1 - f)), 0.03 * step);
  EXPECT_EQ(m.header.at("speed_source"), "encoder");
  EXPECT_EQ(m.header.at("encoder_counts_per_rev"), "1024");
  EXPECT_EQ(std::stod(m.header.at("speed_smoothing_s")), 2e-3);
}

TEST(SpeedChain, EncoderWithoutHeaderAndRoundTripThroughTheFile) {
  const SynthCrank c = MakeCrank(250.0);
  BenchOptions o = Options(2000);
  o.speed.source = SpeedSensor::kEncoder;
  o.speed.smoothing_s = 2.2e-3;  // h = round(2.2) = 2 samples either side: a 2 ms window
  const std::vector<BenchChannel> ch = {{.name = "crank_angle_deg", .values_si = c.theta},
                                        {.name = "crank_speed_rpm", .values_si = c.speed}};
  const auto with = EmulateBench(c.t, ch, o);
  // The reader keeps the chain's header lines (and says they are not used by it).
  const auto r = ParseMeasurement(FormatMeasurement(with), "bench.csv");
  EXPECT_EQ(r.header.at("speed_source"), "encoder");
  EXPECT_EQ(r.header.at("encoder_counts_per_rev"), "4096");
  EXPECT_EQ(std::stod(r.header.at("speed_smoothing_s")), 2e-3);  // the window used
  o.speed.write_header = false;  // a bench that does not say
  const auto without = EmulateBench(c.t, ch, o);
  EXPECT_EQ(without.header.count("speed_source"), 0u);
  EXPECT_EQ(without.Channel("crank_speed_rpm"), with.Channel("crank_speed_rpm"));
  // Without the angle channel there is nothing to differentiate.
  EXPECT_THROW(EmulateBench(c.t, {ch[1]}, o), InputError);
}

TEST(SpeedChain, TachometerHoldsPulsePeriodAndTimesOut) {
  const double omega = 2 * kPi * 40;  // 40 rev/s
  const SynthCrank c = MakeCrank(omega, /*t_stop=*/0.5);
  BenchOptions o = Options(5000);
  o.speed.source = SpeedSensor::kTachometer;
  o.speed.tacho_pulses_per_rev = 2;
  o.speed.tacho_timeout_s = 0.05;
  const auto m = EmulateBench(
      c.t, {{.name = "crank_angle_deg", .values_si = c.theta}, {.name = "crank_speed_rpm", .values_si = c.speed}}, o);
  const auto& v = m.Channel("crank_speed_rpm");
  // Pulses at theta = k pi: the first at t = 0 (theta starts at -pi... next multiple: 0 rad
  // at t = pi / omega), the second half a revolution later.
  const double t_second = 2 * kPi / omega;
  for (std::size_t i = 0; i < m.size(); ++i) {
    const double t = m.t[i];
    if (t < t_second - 1e-4) {
      EXPECT_EQ(v[i], 0.0) << t;
    } else if (t > t_second + 1e-4 && t < 0.5) {
      EXPECT_NEAR(v[i], omega, 1e-6 * omega) << t;
    } else if (t > 0.5 + 0.05 + 1e-4) {
      EXPECT_EQ(v[i], 0.0) << "no pulse for longer than the timeout";
    }
  }
  EXPECT_EQ(m.header.at("speed_source"), "tachometer");
  EXPECT_EQ(m.header.at("tacho_pulses_per_rev"), "2");
}

// Least-squares slope of log10 PSD against log10 f over [f0, f1], the PSD
// averaged over `segments` non-overlapping Hann periodograms.
double PsdSlope(const std::vector<double>& x, double fs, int segments, double f0, double f1) {
  const std::size_t len = x.size() / static_cast<std::size_t>(segments);
  std::vector<double> psd(len / 2 + 1, 0.0);
  for (int s = 0; s < segments; ++s) {
    std::vector<double> seg(x.begin() + static_cast<long>(s * len),
                            x.begin() + static_cast<long>((s + 1) * len));
    const Spectrum sp = AmplitudeSpectrum(seg, fs, Window::kHann, true);
    for (std::size_t k = 0; k < psd.size(); ++k) psd[k] += sp.amplitude[k] * sp.amplitude[k];
  }
  double sx = 0, sy = 0, sxx = 0, sxy = 0, n = 0;
  for (std::size_t k = 1; k < psd.size(); ++k) {
    const double f = static_cast<double>(k) * fs / static_cast<double>(len);
    if (f < f0 || f > f1) continue;
    const double lx = std::log10(f), ly = std::log10(psd[k]);
    sx += lx, sy += ly, sxx += lx * lx, sxy += lx * ly, n += 1;
  }
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

TEST(PinkNoise, SpectrumFallsAsOneOverFAndRmsIsAsAsked) {
  Rng rng(5);
  const auto x = PinkNoise(1 << 17, 1000.0, 0.02, rng);
  double ss = 0, mean = 0;
  for (double v : x) ss += v * v, mean += v;
  EXPECT_NEAR(std::sqrt(ss / static_cast<double>(x.size())), 0.02, 1e-12);
  EXPECT_NEAR(mean / static_cast<double>(x.size()), 0.0, 1e-12);
  // 1/f: slope -1 in log-log (white noise would give 0, a random walk -2).
  EXPECT_NEAR(PsdSlope(x, 1000.0, 16, 1.0, 400.0), -1.0, 0.08);
  Rng white_rng(5);
  std::vector<double> w(1 << 17);
  for (double& v : w) v = white_rng.Normal();
  EXPECT_NEAR(PsdSlope(w, 1000.0, 16, 1.0, 400.0), 0.0, 0.08);
  EXPECT_THROW(PinkNoise(2, 1000.0, 1.0, rng), InputError);
}

TEST(PinkNoise, EmulatedChannelCarriesTheDriftOnItsOwnStream) {
  const SynthCrank c = MakeCrank(100.0);
  std::vector<double> zero(c.t.size(), 0.0);
  BenchOptions o = Options(5000);
  o.accelerometer_highpass_hz = 0;
  BenchChannel acc{.name = "acc_y_ms2", .values_si = zero, .noise_sd_si = 0.05};
  const auto white = EmulateBench(c.t, {acc}, o);
  acc.pink_sd_si = 0.03;
  const auto both = EmulateBench(c.t, {acc}, o);
  // Same white noise (own stream) plus the 1/f part of exactly the stated RMS.
  double ss = 0;
  for (std::size_t i = 0; i < both.size(); ++i) {
    const double d = both.Channel("acc_y_ms2")[i] - white.Channel("acc_y_ms2")[i];
    ss += d * d;
  }
  EXPECT_NEAR(std::sqrt(ss / static_cast<double>(both.size())), 0.03, 1e-9);
}

TEST(SensorTilt, RotatesTheRestGravityReadingByTheTiltAngle) {
  const SynthCrank c = MakeCrank(100.0);
  const std::size_t n = c.t.size();
  // At rest the sensor reads the specific force -g = (0, 0, +9.81) m/s^2 in B.
  const std::vector<double> fx(n, 0.0), fy(n, 0.0), fz(n, 9.81);
  BenchOptions o = Options(1000);
  o.accelerometer_highpass_hz = 0;  // DC coupled: the static reading stays
  for (const auto& [axis, deg] : std::vector<std::pair<std::array<double, 3>, double>>{
           {{1, 0, 0}, 2.0}, {{0.6, -0.8, 0}, 0.5}, {{0, 1, 0}, 5.0}}) {
    const double a = deg * kPi / 180;
    o.accelerometer_tilt_rad = {axis[0] * a, axis[1] * a, axis[2] * a};
    const auto m = EmulateBench(c.t,
                                {{.name = "acc_x_ms2", .values_si = fx},
                                 {.name = "acc_y_ms2", .values_si = fy},
                                 {.name = "acc_z_ms2", .values_si = fz}},
                                o);
    const double x = m.Channel("acc_x_ms2")[10], y = m.Channel("acc_y_ms2")[10],
                 z = m.Channel("acc_z_ms2")[10];
    EXPECT_NEAR(std::sqrt(x * x + y * y + z * z), 9.81, 1e-12);  // a rotation
    EXPECT_NEAR(std::acos(z / 9.81) * 180 / kPi, deg, 1e-6);   // tilt axis normal to g
    // The sensor's axes are the block's turned by +a: gravity turns by -a in them.
    const double expected_x = -9.81 * std::sin(a) * axis[1], expected_y = 9.81 * std::sin(a) * axis[0];
    EXPECT_NEAR(x, expected_x, 1e-9);
    EXPECT_NEAR(y, expected_y, 1e-9);
  }
  o.accelerometer_tilt_rad = {0.01, 0, 0};  // a tilt needs all three axes
  EXPECT_THROW(EmulateBench(c.t, {{.name = "acc_x_ms2", .values_si = fx}}, o), InputError);
}

TEST(Holes, RemovedRunsAreReportedAsGapsByTheReader) {
  const SynthCrank c = MakeCrank(100.0);
  BenchOptions o = Options(1000);
  o.holes = 2;
  o.hole_length_s = 0.05;
  o.dropped_samples = 3;
  o.seed = 11;
  const auto m = EmulateBench(c.t, {{.name = "crank_speed_rpm", .values_si = c.speed}}, o);
  EXPECT_EQ(m.size(), 1101u - 100u - 3u);
  EXPECT_EQ(m.missing_samples, 103u);
  const auto r = ParseMeasurement(FormatMeasurement(m), "holes.csv");
  EXPECT_EQ(r.missing_samples, 103u);
  int runs = 0;
  for (std::size_t i = 1; i < r.size(); ++i)
    if (r.t[i] - r.t[i - 1] > 0.045) ++runs;  // a 50-sample hole: a step of 51 ms
  EXPECT_EQ(runs, 2);
  o.holes = 20;
  o.hole_length_s = 0.05;  // 20 x 52 samples > half the record
  EXPECT_THROW(EmulateBench(c.t, {{.name = "crank_speed_rpm", .values_si = c.speed}}, o), InputError);
}

}  // namespace
}  // namespace sprung::validate
