// Section 9 measurement files: reading, SI conversion, notes, refusals, writer.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>
#include <string>

#include "sprung/errors.h"
#include "sprung/validate/measurement.h"
#include "sprung/constants.h"

namespace sprung::validate {
namespace {

using sprung::kPi;

bool AnyNoteContains(const Measurement& m, const std::string& text) {
  for (const auto& n : m.notes) {
    if (n.find(text) != std::string::npos) return true;
  }
  return false;
}

std::string ErrorOf(const std::string& text, const MeasurementReadOptions& o = {}) {
  try {
    ParseMeasurement(text, "bench.csv", o);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Measurement, ReadsExampleFileInSi) {
  const auto m = ReadMeasurement(std::filesystem::path(SPRUNG_TEST_DATA_DIR) / "validate" /
                                 "bench_example.csv");
  ASSERT_EQ(m.size(), 6u);
  EXPECT_DOUBLE_EQ(m.t[4], 0.005);
  EXPECT_NEAR(m.Channel("crank_angle_deg")[0], -kPi, 1e-15);
  EXPECT_NEAR(m.Channel("crank_speed_rpm")[1], 60.0 * 2 * kPi / 60.0, 1e-12);  // rad/s
  EXPECT_NEAR(m.Channel("cylinder_pressure_bar")[2], 1.02e5, 1e-9);           // Pa
  EXPECT_DOUBLE_EQ(m.Channel("acc_y_ms2")[0], 0.10);
  EXPECT_TRUE(std::isnan(m.Channel("acc_x_ms2")[2]));
  EXPECT_EQ(Measurement::SiUnit("crank_speed_rpm"), "rad/s");
  ASSERT_TRUE(m.accelerometer_position_m.has_value());
  EXPECT_NEAR((*m.accelerometer_position_m)[2], -0.085, 1e-15);
  EXPECT_DOUBLE_EQ(m.accelerometer_highpass_hz, 0.5);
  EXPECT_TRUE(m.highpass_from_header);
  EXPECT_NEAR(m.sample_rate_hz, 1000.0, 1e-6);
  EXPECT_EQ(m.line_of_sample[0], 7);
  // Notes: NaN cell with its line, the gap between 0.003 and 0.005 s, unused header key.
  EXPECT_TRUE(AnyNoteContains(m, "acc_x_ms2: 1 empty/NaN cells (first on line 9)"));
  EXPECT_TRUE(AnyNoteContains(m, "1 sample missing"));
  EXPECT_TRUE(AnyNoteContains(m, "line 10"));
  EXPECT_TRUE(AnyNoteContains(m, "header key 'operator'"));
  EXPECT_EQ(m.missing_samples, 1u);
}

TEST(Measurement, MissingColumnsListedAndChannelAccessorNamesPresent) {
  const auto m = ParseMeasurement("time_s,acc_z_ms2\n0,1\n0.001,2\n0.002,3\n", "b.csv");
  EXPECT_TRUE(AnyNoteContains(m, "columns present: time_s, acc_z_ms2; not in the file: "
                                 "crank_angle_deg, crank_speed_rpm, cylinder_pressure_bar, "
                                 "acc_x_ms2, acc_y_ms2"));
  EXPECT_TRUE(AnyNoteContains(m, "default 0.5 Hz"));
  try {
    m.Channel("acc_x_ms2");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("acc_z_ms2"), std::string::npos) << e.what();
  }
  const std::string err = ErrorOf("t,acc_z_ms2\n0,1\n1,2\n");
  EXPECT_NE(err.find("time_s"), std::string::npos) << err;
  EXPECT_NE(err.find("acc_z_ms2"), std::string::npos) << err;  // what the file has
}

TEST(Measurement, RefusesNonMonotonicTimeWithLine) {
  const std::string err = ErrorOf("# sample_rate_hz: 1000\ntime_s,acc_x_ms2\n0,1\n0.001,2\n0.001,3\n");
  EXPECT_NE(err.find("bench.csv:5"), std::string::npos) << err;
  EXPECT_NE(err.find("strictly increasing"), std::string::npos) << err;
}

TEST(Measurement, RefusesWrongUnitSuffixes) {
  std::string err = ErrorOf("time_s,crank_speed_rads\n0,1\n1,2\n");
  EXPECT_NE(err.find("'crank_speed_rads'"), std::string::npos) << err;
  EXPECT_NE(err.find("expected 'crank_speed_rpm' in rpm"), std::string::npos) << err;
  err = ErrorOf("time_s,cylinder_pressure_pa\n0,1\n1,2\n");
  EXPECT_NE(err.find("cylinder_pressure_bar"), std::string::npos) << err;
  err = ErrorOf("time_s,ACC_X_MS2\n0,1\n1,2\n");
  EXPECT_NE(err.find("case-sensitive"), std::string::npos) << err;
}

TEST(Measurement, PressureInPaRefusedOrWarned) {
  const std::string text =
      "time_s,cylinder_pressure_bar\n0,62000\n0.001,63000\n0.002,64000\n";
  const std::string err = ErrorOf(text);
  EXPECT_NE(err.find("cylinder_pressure_bar' has a median of 63000: did you write Pa?"),
            std::string::npos)
      << err;
  MeasurementReadOptions lenient;
  lenient.unit_checks_are_errors = false;
  const auto m = ParseMeasurement(text, "b.csv", lenient);
  EXPECT_TRUE(AnyNoteContains(m, "did you write Pa?"));
}

TEST(Measurement, SpeedInRadPerSecondDetectedFromAngle) {
  // 50 rev/s: angle 18000 deg/s; speed column written as 314.16 (rad/s) instead of 3000 rpm.
  std::string text = "time_s,crank_angle_deg,crank_speed_rpm\n";
  for (int i = 0; i < 50; ++i) {
    const double t = 0.001 * i;
    text += std::to_string(t) + "," + std::to_string(18000.0 * t) + ",314.159\n";
  }
  const std::string err = ErrorOf(text);
  EXPECT_NE(err.find("looks like rad/s"), std::string::npos) << err;
  // Consistent units pass.
  std::string good = "time_s,crank_angle_deg,crank_speed_rpm\n";
  for (int i = 0; i < 50; ++i) {
    const double t = 0.001 * i;
    good += std::to_string(t) + "," + std::to_string(18000.0 * t) + ",3000\n";
  }
  EXPECT_NO_THROW(ParseMeasurement(good, "b.csv"));
}

TEST(Measurement, GapsReportedAndFilledOnlyOnRequest) {
  const std::string text =
      "# sample_rate_hz: 500\ntime_s,acc_y_ms2\n0,0\n0.001,1\n0.002,2\n0.005,5\n0.006,6\n0.007,7\n";
  const auto m = ParseMeasurement(text, "b.csv");
  EXPECT_EQ(m.size(), 6u);
  EXPECT_EQ(m.missing_samples, 2u);
  EXPECT_TRUE(AnyNoteContains(m, "after t = 0.002 s (line 5): 2 missing"));
  EXPECT_TRUE(AnyNoteContains(m, "not filled"));
  EXPECT_TRUE(AnyNoteContains(m, "header sample_rate_hz 500 Hz disagrees"));
  MeasurementReadOptions fill;
  fill.fill_gaps = true;
  const auto f = ParseMeasurement(text, "b.csv", fill);
  ASSERT_EQ(f.size(), 8u);
  EXPECT_NEAR(f.t[3], 0.003, 1e-12);
  EXPECT_NEAR(f.Channel("acc_y_ms2")[4], 4.0, 1e-9);
  EXPECT_EQ(f.filled[3], 1);
  EXPECT_EQ(f.filled[5], 0);
  EXPECT_TRUE(AnyNoteContains(f, "filled 2 missing samples in 1 time gap by linear interpolation"));
}

TEST(Measurement, UnknownColumnsKeptAndWarned) {
  const auto m = ParseMeasurement("time_s,strain_ue\n0,1\n0.001,2\n", "b.csv");
  EXPECT_EQ(m.unknown_columns.count("strain_ue"), 1u);
  EXPECT_TRUE(AnyNoteContains(m, "unknown column 'strain_ue'"));
}

TEST(Measurement, BadHeaderValuesRefused) {
  EXPECT_NE(ErrorOf("# accelerometer_position_mm: 1, 2\ntime_s\n0\n1\n").find("three numbers"),
            std::string::npos);
  EXPECT_NE(ErrorOf("# accelerometer_highpass_hz: -1\ntime_s\n0\n1\n").find(">= 0"),
            std::string::npos);
}

TEST(Measurement, SpeedSourceHeaderKeysInEitherForm) {
  const auto m = ParseMeasurement(
      "# speed_source = encoder\n# encoder_counts_per_rev: 1024\n# speed_smoothing_s = 0.001\n"
      "time_s,crank_speed_rpm\n0,0\n0.001,1\n",
      "enc.csv");
  EXPECT_EQ(m.speed_source.kind, "encoder");
  EXPECT_EQ(m.speed_source.encoder_counts_per_rev, 1024);
  EXPECT_DOUBLE_EQ(m.speed_source.smoothing_s, 0.001);
  EXPECT_FALSE(AnyNoteContains(m, "is not used"));
  const auto plain = ParseMeasurement("time_s,crank_speed_rpm\n0,0\n0.001,1\n", "p.csv");
  EXPECT_EQ(plain.speed_source.kind, "");
  EXPECT_NE(ErrorOf("# encoder_counts_per_rev: 10.5\ntime_s\n0\n1\n").find("whole number"),
            std::string::npos);
  EXPECT_NE(ErrorOf("# speed_smoothing_s = -1\ntime_s\n0\n1\n").find("0..1 in s"),
            std::string::npos);
}

TEST(Measurement, WriterRoundTrips) {
  Measurement m;
  m.t = {-0.002, -0.001, 0.0, 0.001};
  m.channels_si["crank_speed_rpm"] = {0.0, 1.0, 2.0, 314.159};
  m.channels_si["cylinder_pressure_bar"] = {1e5, 1.5e5, std::nan(""), 2e5};
  m.accelerometer_position_m = std::array<double, 3>{0.06, 0.055, -0.085};
  m.accelerometer_highpass_hz = 0.4;
  m.sample_rate_hz = 1000;
  m.header["source"] = "unit test";
  const std::string text = FormatMeasurement(m);
  EXPECT_NE(text.find("# accelerometer_position_mm: 60, 55, -85\n"), std::string::npos) << text;
  const auto r = ParseMeasurement(text, "rt.csv");
  ASSERT_EQ(r.size(), 4u);
  EXPECT_NEAR(r.Channel("crank_speed_rpm")[3], 314.159, 1e-9 * 314.159);
  EXPECT_TRUE(std::isnan(r.Channel("cylinder_pressure_bar")[2]));
  EXPECT_NEAR(r.Channel("cylinder_pressure_bar")[1], 1.5e5, 1e-6);
  EXPECT_DOUBLE_EQ(r.accelerometer_highpass_hz, 0.4);
  EXPECT_NEAR((*r.accelerometer_position_m)[1], 0.055, 1e-15);
  EXPECT_EQ(r.header.at("source"), "unit test");
  Measurement no_rate = m;
  no_rate.sample_rate_hz = 0;  // taken from the time column
  const auto r2 = ParseMeasurement(FormatMeasurement(no_rate), "rt2.csv");
  ASSERT_TRUE(r2.header_sample_rate_hz.has_value());
  EXPECT_NEAR(*r2.header_sample_rate_hz, 1000.0, 1e-6);
  const auto path = std::filesystem::temp_directory_path() / "sprung_validate_rt.csv";
  WriteMeasurement(path, m);
  const auto f = ReadMeasurement(path);
  EXPECT_EQ(f.size(), 4u);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace sprung::validate
