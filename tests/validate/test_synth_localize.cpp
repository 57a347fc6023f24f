// Bench emulator (determinism, noise, ADC, drift, offset, drops) and residual
// localisation (a sinusoid placed in one channel/window is found).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>

#include "sprung/errors.h"
#include "sprung/validate/align.h"
#include "sprung/validate/localize.h"
#include "sprung/validate/noise.h"
#include "sprung/random.h"
#include "sprung/validate/signals.h"
#include "sprung/validate/synth.h"
#include "sprung/constants.h"
#include "test_helpers.h"

namespace sprung::validate {
namespace {

using testing::Grid;
using sprung::kPi;

double Speed(double t) { return t < 0 ? 0.0 : 314.0 * std::tanh(t / 0.3); }  // rad/s

struct Model {
  std::vector<double> t, speed, acc_z, acc_y;
};

Model MakeModel() {
  Model m;
  m.t = Grid(-1.0, 20000.0, 60001);  // -1 .. 2 s at 20 kHz
  for (double t : m.t) {
    m.speed.push_back(Speed(t));
    m.acc_z.push_back(9.81 + (t > 0 ? 2.0 * std::sin(2 * kPi * 13 * t) : 0.0));
    m.acc_y.push_back(t > 0 ? std::sin(2 * kPi * 50 * t) : 0.0);
  }
  return m;
}

TEST(EmulateBench, DeterministicBySeed) {
  const Model model = MakeModel();
  BenchOptions o;
  o.t_start_s = -0.5;
  o.t_end_s = 1.5;
  o.seed = 17;
  o.dropped_samples = 3;
  o.nan_cells = 2;
  const std::vector<BenchChannel> ch = {{.name = "acc_z_ms2", .values_si = model.acc_z, .noise_sd_si = 0.05}};
  const auto a = EmulateBench(model.t, ch, o);
  const auto b = EmulateBench(model.t, ch, o);
  o.seed = 18;
  const auto c = EmulateBench(model.t, ch, o);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(a.size(), 2001u - 3u);
  EXPECT_EQ(a.t, b.t);
  const auto& va = a.Channel("acc_z_ms2");
  const auto& vb = b.Channel("acc_z_ms2");
  for (std::size_t i = 0; i < va.size(); ++i) {
    if (std::isnan(va[i])) {
      EXPECT_TRUE(std::isnan(vb[i]));
    } else {
      EXPECT_EQ(va[i], vb[i]);
    }
  }
  EXPECT_NE(a.Channel("acc_z_ms2")[10], c.Channel("acc_z_ms2")[10]);
}

TEST(EmulateBench, NoiseSensorHighPassAndPreStartNoise) {
  const Model model = MakeModel();
  BenchOptions o;
  o.t_start_s = -0.9;
  o.t_end_s = 1.0;
  const auto m = EmulateBench(model.t, {{.name = "acc_z_ms2", .values_si = model.acc_z, .noise_sd_si = 0.05}}, o);
  // The IEPE high-pass removes gravity at rest: pre-start samples are noise only.
  const auto n = EstimateNoise(m.t, m.Channel("acc_z_ms2"));
  ASSERT_TRUE(n.ok);
  EXPECT_EQ(n.n, 900u);
  EXPECT_NEAR(n.sd, 0.05, 0.05 * 0.08);  // sd of sd 2.4 %: 3.3 sigma
  EXPECT_NEAR(n.mean, 0.0, 0.01);
  const auto all = EstimateNoiseAll(m);
  ASSERT_EQ(all.count("acc_z_ms2"), 1u);
  EXPECT_DOUBLE_EQ(all.at("acc_z_ms2").sd, n.sd);
}

TEST(EmulateBench, QuantisationDriftAndClipping) {
  const Model model = MakeModel();
  BenchOptions o;
  o.t_start_s = 0.0;
  o.t_end_s = 1.0;
  BenchChannel speed{.name = "crank_speed_rpm", .values_si = model.speed, .adc_bits = 12,
                     .adc_min_si = 0.0, .adc_max_si = 400.0};
  const auto m = EmulateBench(model.t, {speed}, o);
  const double q = 400.0 / 4096.0;
  const auto& v = m.Channel("crank_speed_rpm");
  for (std::size_t i = 0; i < m.size(); ++i) {
    EXPECT_LE(std::abs(v[i] - Speed(m.t[i])), 0.5 * q + 1e-9);
    const double code = v[i] / q;
    EXPECT_NEAR(code, std::round(code), 1e-6);
  }
  speed.adc_bits = 0;
  speed.drift_rate_si_per_s = 0.5;
  const auto d = EmulateBench(model.t, {speed}, o);
  EXPECT_NEAR(d.Channel("crank_speed_rpm")[1000] - Speed(1.0), 0.5, 1e-9);
  speed.drift_rate_si_per_s = 0;
  speed.adc_bits = 8;
  speed.adc_max_si = 100.0;  // the run-up exceeds the range: clipped and noted
  const auto c = EmulateBench(model.t, {speed}, o);
  bool noted = false;
  for (const auto& note : c.notes) noted |= note.find("clipped") != std::string::npos;
  EXPECT_TRUE(noted);
  BenchOptions late = o;
  late.t_end_s = 5.0;  // beyond the model run
  EXPECT_THROW(EmulateBench(model.t, {speed}, late), InputError);
}

TEST(EmulateBench, TriggerOffsetRecoveredAndDropsReportedAfterWriting) {
  const Model model = MakeModel();
  BenchOptions o;
  o.t_start_s = -0.2;
  o.t_end_s = 1.5;
  o.trigger_offset_s = 0.01234;
  o.dropped_samples = 3;
  o.seed = 99;
  BenchChannel speed{.name = "crank_speed_rpm", .values_si = model.speed, .noise_sd_si = 0.5};
  const auto m = EmulateBench(model.t, {speed}, o);
  const auto path = std::filesystem::temp_directory_path() / "sprung_validate_bench.csv";
  WriteMeasurement(path, m);
  const auto r = ReadMeasurement(path);
  std::filesystem::remove(path);
  EXPECT_EQ(r.missing_samples, 3u);
  MeasurementReadOptions fill;
  fill.fill_gaps = true;
  WriteMeasurement(path, m);
  const auto f = ReadMeasurement(path, fill);
  std::filesystem::remove(path);
  ASSERT_EQ(f.size(), 1701u);
  // Reference: the model on the measurement grid.
  const auto ref = ResampleLinear(model.t, model.speed, f.t);
  const auto a = EstimateOffset(ref, f.Channel("crank_speed_rpm"), f.sample_rate_hz);
  ASSERT_TRUE(a.ok) << a.message;
  EXPECT_NEAR(a.offset_s, 0.01234, 0.1 / 1000.0) << a.message;
}

TEST(Localize, SinusoidInOneChannelAndWindowIsFound) {
  const double fs = 1000.0;
  const auto t = Grid(0.0, fs, 5000);  // 0..5 s
  Rng rng(21);
  std::vector<ResidualChannel> res = {{"acc_x_ms2", {}, 1.0}, {"acc_y_ms2", {}, 1.0},
                                      {"acc_z_ms2", {}, 1.0}};
  for (auto& r : res) {
    r.values.resize(t.size());
    for (double& v : r.values) v = 0.01 * rng.Normal();
  }
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (t[i] < 1.0) res[1].values[i] += std::sin(2 * kPi * 13.0 * t[i]);
  }
  const std::vector<TimeWindow> windows = {{"start", 0, 1}, {"steady", 1, 4}, {"stop", 4, 5}};
  const std::vector<ModelMode> modes = {{"vertical", 8.0}, {"yaw", 11.2}, {"roll", 20.0}};
  const auto loc = LocalizeResiduals(t, res, windows, modes, nullptr);
  ASSERT_FALSE(loc.findings.empty());
  const Finding& top = loc.findings.front();
  EXPECT_EQ(top.channel, "acc_y_ms2");
  EXPECT_EQ(top.window, "start");
  EXPECT_NEAR(top.frequency_hz, 13.0, 0.05);
  EXPECT_EQ(top.nearest_mode, "yaw");
  EXPECT_GT(top.share_in_window, 0.95);
  EXPECT_GT(top.share_of_channel, 0.95);
  EXPECT_GT(top.share_of_all, 0.9);
  EXPECT_NE(top.sentence.find("residual in acc_y_ms2 is concentrated near 13.0 Hz in the start window"),
            std::string::npos)
      << top.sentence;
  EXPECT_NE(top.sentence.find("the nearest model mode is yaw at 11.2 Hz"), std::string::npos)
      << top.sentence;
  EXPECT_EQ(loc.cells.size(), 9u);
  // Band split: the 16 Hz octave band [11.3, 22.6) holds the tone.
  const ResidualCell& cell = loc.cells[3];  // acc_y, start
  ASSERT_EQ(cell.channel, "acc_y_ms2");
  for (std::size_t b = 0; b < loc.bands.size(); ++b) {
    if (loc.bands[b].name == "octave 16 Hz") {
      EXPECT_GT(cell.band_share[b], 0.95);
    }
  }
}

TEST(Localize, CrankOrderOfResidualFound) {
  const double fs = 2000.0;
  const auto t = Grid(0.0, fs, 10000);  // 5 s
  std::vector<double> theta(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) theta[i] = 2 * kPi * 50.0 * t[i];  // 3000 rpm
  ResidualChannel r{"acc_y_ms2", std::vector<double>(t.size(), 0.0), 2.0};
  Rng rng(4);
  for (std::size_t i = 0; i < t.size(); ++i) {
    r.values[i] = 0.02 * rng.Normal() + (t[i] >= 1 && t[i] < 4 ? 1.0 : 0.0) * std::cos(2 * theta[i]);
  }
  const auto loc = LocalizeResiduals(t, {r}, {{"start", 0, 1}, {"steady", 1, 4}, {"stop", 4, 5}},
                                     {}, &theta);
  ASSERT_FALSE(loc.findings.empty());
  const Finding& top = loc.findings.front();
  EXPECT_EQ(top.window, "steady");
  EXPECT_EQ(top.top_order, 2);
  EXPECT_GT(top.top_order_share, 0.95);
  EXPECT_NEAR(top.frequency_hz, 100.0, 0.1);
  EXPECT_NE(top.sentence.find("at crank order 2"), std::string::npos) << top.sentence;
  EXPECT_NE(loc.Summary().find("steady"), std::string::npos);
}

TEST(Localize, RefusesMismatchedInputs) {
  const auto t = Grid(0.0, 100.0, 100);
  EXPECT_THROW(LocalizeResiduals(t, {{"a", std::vector<double>(99), 1.0}}, {{"w", 0, 1}}, {}, nullptr),
               InputError);
  EXPECT_THROW(LocalizeResiduals(t, {{"a", std::vector<double>(100), 0.0}}, {{"w", 0, 1}}, {}, nullptr),
               InputError);
  EXPECT_THROW(LocalizeResiduals(t, {}, {}, {}, nullptr), InputError);
}

}  // namespace
}  // namespace sprung::validate

namespace sprung::validate {
namespace {

TEST(Localize, ConstantOffsetNamedAsOffset) {
  const auto t = testing::Grid(0.0, 100.0, 1000);
  ResidualChannel r{"cylinder_pressure_bar", std::vector<double>(t.size(), 2e4), 1e5};
  for (std::size_t i = 0; i < t.size(); ++i) r.values[i] += 100.0 * std::sin(3.0 * t[i]);
  const auto loc = LocalizeResiduals(t, {r}, {{"all", 0, 10}}, {}, nullptr);
  ASSERT_EQ(loc.findings.size(), 1u);
  EXPECT_NEAR(loc.cells[0].mean, 2e4, 50.0);
  EXPECT_GT(loc.cells[0].offset_share, 0.99);
  EXPECT_NE(loc.findings[0].sentence.find("is mostly a constant offset in the all window"),
            std::string::npos)
      << loc.findings[0].sentence;
}

}  // namespace
}  // namespace sprung::validate
