// Detection of the crank-speed chain from the data of a bench file that does
// not state it (speed_chain.h: DetectSpeedChain), on files written by the
// bench emulator with each chain, read back through the file format (so the
// detection sees the file's rounding), with and without the header lines.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

#include "sprung/validate/measurement.h"
#include "sprung/validate/speed_chain.h"
#include "sprung/validate/synth.h"
#include "sprung/constants.h"
#include "test_helpers.h"

namespace sprung::validate {
namespace {

using testing::Grid;
using sprung::kPi;

// A crank at rest until t = 0, running up as 300 (1 - exp(-t / 0.1)) rad/s,
// decelerating linearly to rest between 0.6 and 0.7 s, at rest after: the
// pulse intervals and the encoder's count steps change all the time.
struct SpeedChainCrank {
  std::vector<double> t, theta, speed;
};

SpeedChainCrank RunUp() {
  SpeedChainCrank c;
  c.t = Grid(-0.5, 20000.0, 30001);  // -0.5 .. 1.0 s at 20 kHz
  const double w_max = 300.0, tau = 0.1;
  const double w_off = w_max * (1 - std::exp(-0.6 / tau));
  double theta = -kPi;
  for (std::size_t i = 0; i < c.t.size(); ++i) {
    const double t = c.t[i];
    double w = 0;
    if (t > 0 && t <= 0.6) w = w_max * (1 - std::exp(-t / tau));
    if (t > 0.6 && t < 0.7) w = w_off * (0.7 - t) / 0.1;
    if (i > 0) theta += 0.5 * (w + c.speed.back()) * (t - c.t[i - 1]);
    c.theta.push_back(theta);
    c.speed.push_back(w);
  }
  return c;
}

// The household event's crank: up to 300 rad/s within 0.1 s, on for 1 s,
// coasting to rest by 1.5 s; the file runs to 1.6 s, so the angle reaches
// about 20 000 deg and its ~10 significant digits in the file are 1e-5 deg.
SpeedChainCrank HouseholdRun() {
  SpeedChainCrank c;
  c.t = Grid(-0.2, 20000.0, 36001);  // -0.2 .. 1.6 s at 20 kHz
  const double w_max = 300.0, tau = 0.03;
  const double w_off = w_max * (1 - std::exp(-1.0 / tau));
  double theta = -kPi;
  for (std::size_t i = 0; i < c.t.size(); ++i) {
    const double t = c.t[i];
    double w = 0;
    if (t > 0 && t <= 1.0) w = w_max * (1 - std::exp(-t / tau));
    if (t > 1.0 && t < 1.5) w = w_off * (1.5 - t) / 0.5;
    if (i > 0) theta += 0.5 * (w + c.speed.back()) * (t - c.t[i - 1]);
    c.theta.push_back(theta);
    c.speed.push_back(w);
  }
  return c;
}

// The emulated bench file, written and read back.
Measurement BenchFile(const SpeedChain& chain, bool header, double speed_noise_si = 0,
                      std::size_t dropped = 0, bool household = false) {
  const SpeedChainCrank c = household ? HouseholdRun() : RunUp();
  BenchOptions o;
  o.sample_rate_hz = 5000;
  o.t_start_s = household ? -0.1 : -0.2;
  o.t_end_s = household ? 1.6 : 0.9;
  o.speed = chain;
  o.speed.write_header = header;
  o.dropped_samples = dropped;
  o.seed = 7;
  const Measurement m = EmulateBench(c.t,
                                     {{.name = "crank_angle_deg", .values_si = c.theta},
                                      {.name = "crank_speed_rpm",
                                       .values_si = c.speed,
                                       .noise_sd_si = speed_noise_si}},
                                     o);
  return ParseMeasurement(FormatMeasurement(m), "bench.csv");
}

SpeedChain Encoder(int counts, double smoothing_s) {
  SpeedChain s;
  s.source = SpeedSensor::kEncoder;
  s.encoder_counts_per_rev = counts;
  s.smoothing_s = smoothing_s;
  return s;
}

SpeedChain Tachometer(int pulses, double timeout_s) {
  SpeedChain s;
  s.source = SpeedSensor::kTachometer;
  s.tacho_pulses_per_rev = pulses;
  s.tacho_timeout_s = timeout_s;
  return s;
}

TEST(SpeedChainDetection, EncoderCountsAndWindowAreFoundWithoutTheHeader) {
  for (const auto& [counts, smoothing] : {std::pair{1024, 2e-3}, std::pair{8192, 4e-3},
                                          std::pair{2048, 1e-3}}) {
    // With the header the reader has the chain ...
    const Measurement with = BenchFile(Encoder(counts, smoothing), true);
    EXPECT_EQ(with.speed_source.kind, "encoder");
    EXPECT_EQ(with.speed_source.encoder_counts_per_rev, counts);
    // ... without it (and with dropped samples) the data give the same.
    const Measurement m = BenchFile(Encoder(counts, smoothing), false, 0.0, 10);
    EXPECT_TRUE(m.speed_source.kind.empty());
    const DetectedSpeedChain d = DetectSpeedChain(m);
    EXPECT_EQ(d.kind, "encoder") << d.note;
    EXPECT_EQ(d.encoder_counts_per_rev, counts) << d.note;
    EXPECT_NEAR(d.smoothing_s, with.speed_source.smoothing_s, 1e-12) << d.note;
    EXPECT_NE(d.note.find(std::to_string(counts) + " counts/rev"), std::string::npos) << d.note;
  }
}

// Session-8 blind files (null s1021, motor_torque_lag s1021): on the
// household event the file's rounding of a large angle moves the angle's
// centred difference by ~3e-4 rpm, beyond 1e-6 of a low speed; the window
// went unseen on 11 % of the samples, the model speed was left unsmoothed
// against the bench's 3-5 ms window, and a null file gave a false alarm.
TEST(SpeedChainDetection, EncoderWindowIsFoundOnTheWholeHouseholdEvent) {
  for (const auto& [counts, smoothing] : {std::pair{8192, 5e-3}, std::pair{1024, 3e-3},
                                          std::pair{4096, 1e-3}}) {
    const Measurement with = BenchFile(Encoder(counts, smoothing), true, 0.0, 0, true);
    const Measurement m = BenchFile(Encoder(counts, smoothing), false, 0.0, 3, true);
    const DetectedSpeedChain d = DetectSpeedChain(m);
    ASSERT_EQ(d.kind, "encoder") << d.note;
    EXPECT_EQ(d.encoder_counts_per_rev, counts) << d.note;
    EXPECT_NEAR(d.smoothing_s, with.speed_source.smoothing_s, 1e-12) << d.note;
    EXPECT_NE(d.note.find("differentiated over"), std::string::npos) << d.note;
  }
}

TEST(SpeedChainDetection, TachometerPulsesAndTimeoutAreFoundWithoutTheHeader) {
  for (int pulses : {1, 2, 4, 60}) {
    const Measurement with = BenchFile(Tachometer(pulses, 0.05), true);
    EXPECT_EQ(with.speed_source.kind, "tachometer");
    EXPECT_EQ(with.speed_source.tacho_pulses_per_rev, pulses);
    EXPECT_DOUBLE_EQ(with.speed_source.tacho_timeout_s, 0.05);
    const Measurement m = BenchFile(Tachometer(pulses, 0.05), false, 0.0, 10);
    const DetectedSpeedChain d = DetectSpeedChain(m);
    EXPECT_EQ(d.kind, "tachometer") << pulses << ": " << d.note;
    EXPECT_EQ(d.tacho_pulses_per_rev, pulses) << d.note;
    // The drop to 0 comes on the first sample more than the timeout after the
    // last pulse, known to within a sample.
    EXPECT_NEAR(d.tacho_timeout_s, 0.05, 2.0 / 5000) << d.note;
  }
}

TEST(SpeedChainDetection, TachometerOfTheModelAngleReproducesTheBenchSpeed) {
  // One implementation for the bench and the fit: the tachometer applied to
  // the true angle at the bench's sample times is the file's speed.
  const SpeedChainCrank c = RunUp();
  const Measurement m = BenchFile(Tachometer(4, 0.05), true);
  const std::vector<double> v = TachometerSpeed(c.t, c.theta, 4, 0.05, m.t);
  const auto& y = m.Channel("crank_speed_rpm");
  for (std::size_t i = 0; i < m.size(); ++i) EXPECT_NEAR(v[i], y[i], 1e-8 * (1 + y[i])) << m.t[i];
}

TEST(SpeedChainDetection, DirectNoisySpeedIsDirectAndAMissingSpeedIsNothing) {
  const Measurement m = BenchFile(SpeedChain{}, false, 0.5);
  const DetectedSpeedChain d = DetectSpeedChain(m);
  EXPECT_EQ(d.kind, "direct") << d.note;
  Measurement none = m;
  none.channels_si.erase("crank_speed_rpm");
  EXPECT_EQ(DetectSpeedChain(none).kind, "");
}

}  // namespace
}  // namespace sprung::validate
