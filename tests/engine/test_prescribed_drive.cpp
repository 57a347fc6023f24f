// Prescribed drive mode ([drive] mode = "prescribed", issue 7): the crank angle
// from a test-bench file, only the block integrated.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <sstream>
#include <string>

#include "rig.h"
#include "sprung/errors.h"
#include "sprung/prescribed_drive.h"
#include "sprung/simulation.h"
#include "sprung/constants.h"

namespace sprung {
namespace {

using sprung::kPi;

// Per-process names: other build trees may run this test at the same time.
std::string TempPath(const std::string& name) {
  return testing::TempDir() + "/sprung_" + std::to_string(::getpid()) + "_" + name;
}

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
}

// Writes a model.md section 9 file with time_s and crank_angle_deg.
void WriteDriveFile(const std::string& path, const std::vector<double>& t,
                    const std::vector<double>& theta_deg, double t_on) {
  std::ofstream f(path);
  f.precision(17);
  f << "# test bench: emulated from a free simulation\n# sample_rate_hz: 5000\n"
       "time_s,crank_angle_deg,crank_speed_rpm\n";
  for (std::size_t i = 0; i < t.size(); ++i) f << t[i] - t_on << "," << theta_deg[i] << ",nan\n";
}

std::string DriveError(const std::string& file_text, const std::string& extra_keys = "") {
  const std::string path = TempPath("bad_drive.csv");
  WriteText(path, file_text);
  CaseFile file = CaseFile::Load(test::HouseholdCase());
  file.SetString("drive.mode", "prescribed", true);
  file.SetString("drive.file", path, true);
  if (!extra_keys.empty()) file.SetString("drive.smoothing", extra_keys, true);
  try {
    BuildModel(file);
  } catch (const InputError& e) {
    std::filesystem::remove(path);
    return e.what();
  }
  std::filesystem::remove(path);
  ADD_FAILURE() << "no InputError for\n" << file_text.substr(0, 200);
  return "";
}

// On a smooth analytic motion the smoothed angle, speed and acceleration match
// the derivatives, and the interpolant is C2 across samples.
TEST(PrescribedDrive, SmoothedAngleAndDerivativesMatchAnAnalyticMotion) {
  auto th = [](double t) { return -kPi + 150 * t * t + 0.05 * std::sin(2 * kPi * 30 * t); };
  auto w = [](double t) { return 300 * t + 0.05 * 2 * kPi * 30 * std::cos(2 * kPi * 30 * t); };
  auto a = [](double t) {
    return 300 - 0.05 * std::pow(2 * kPi * 30, 2) * std::sin(2 * kPi * 30 * t);
  };
  std::vector<double> ts, ths;
  for (int i = 0; i <= 5000; ++i) {
    ts.push_back(i / 5000.0);
    ths.push_back(th(i / 5000.0));
  }
  PrescribedDriveOptions o;
  o.smoothing = 0.002;
  const PrescribedDrive d(ts, ths, o, "analytic");
  double e_th = 0, e_w = 0, e_a = 0;
  for (double t = 0.01; t < 0.99; t += 0.000731) {
    const DriveSample s = d.Eval(t);
    e_th = std::max(e_th, std::abs(s.theta - th(t)));
    e_w = std::max(e_w, std::abs(s.omega - w(t)));
    e_a = std::max(e_a, std::abs(s.alpha - a(t)));
  }
  // Bias of a local cubic over +-2 ms on a 30 Hz wave of 1776 rad/s^2: < 1 %.
  EXPECT_LT(e_th, 3e-6);
  EXPECT_LT(e_w, 3e-3);
  EXPECT_LT(e_a, 0.015 * 0.05 * std::pow(2 * kPi * 30, 2));
  // C2 at a sample: left and right limits agree.
  const double tk = ts[2345], eps = 1e-9;
  const DriveSample l = d.Eval(tk - eps), r = d.Eval(tk + eps);
  EXPECT_NEAR(l.alpha, r.alpha, 1e-3);
  EXPECT_NEAR(l.omega, r.omega, 1e-6);
  // Held ends.
  EXPECT_EQ(d.Eval(-1.0).omega, 0.0);
  EXPECT_EQ(d.Eval(2.0).theta, d.Eval(1.0).theta);
  std::printf(
      "prescribed drive on an analytic motion: |dtheta| %.1e rad, |domega| %.1e rad/s, "
      "|dalpha| %.3f rad/s^2 (of 1776)\n",
      e_th, e_w, e_a);
}

// The free simulation's own crank angle (5 kHz, no noise) prescribed: the
// block moves as in the free simulation, and the torque the drive has to add
// to the elements' torques is nil (the free motion already satisfies the
// crank equation).
TEST(PrescribedDrive, FreeSimulationsOwnCrankAngleReproducesTheBlockMotion) {
  CaseFile file = CaseFile::Load(test::HouseholdCase());
  SimulationOptions so;
  so.time_series = true;
  so.output_rate_hz = 5000.0;
  const auto free_model = BuildModel(file);
  const SimulationResult f = Simulate(*free_model, so);
  ASSERT_TRUE(f.ok) << f.message;
  const std::string path = TempPath("free_theta.csv");
  WriteDriveFile(path, f.series["t_s"], f.series["theta_deg"], free_model->simulation().t_on);

  file.SetString("drive.mode", "prescribed", true);
  file.SetString("drive.file", path, true);
  const auto model = BuildModel(file);
  ASSERT_NE(model->drive(), nullptr);
  EXPECT_EQ(model->drive()->skipped_rows(), 0u);
  EXPECT_NEAR(model->simulation().theta0, -kPi, 1e-6);  // smoothed start angle
  const SimulationResult p = Simulate(*model, so);
  // The internal torques on the crank (gas, friction, motor) do no work on the
  // block coordinates once the crank's motion relative to the block is given:
  // without them the block moves exactly the same.
  file.Set("gas.enabled", "false", true);
  file.Set("friction.enabled", "false", true);
  file.SetString("motor.torque_scale", "0.5");
  const SimulationResult p_internal = Simulate(*BuildModel(file), so);
  std::filesystem::remove(path);
  ASSERT_TRUE(p.ok) << p.message;
  ASSERT_TRUE(p_internal.ok) << p_internal.message;
  double internal_diff = 0.0, internal_peak = 0.0;
  for (const char* ax : {"x", "y", "z"}) {
    const auto& a = p.series[std::string("sensor_d_") + ax + "_mm"];
    const auto& b = p_internal.series[std::string("sensor_d_") + ax + "_mm"];
    for (std::size_t i = 0; i < a.size(); ++i) {
      internal_diff = std::max(internal_diff, std::abs(a[i] - b[i]));
      internal_peak = std::max(internal_peak, std::abs(a[i]));
    }
  }
  EXPECT_LT(internal_diff, 1e-9 * internal_peak);

  // Peak-to-peak sensor (and other points') displacements per window and axis.
  double worst = 0.0;
  std::string worst_name;
  for (const char* pt : {"sensor", "head", "stator_bottom"})
    for (const char* w : {"start", "steady", "stop"}) {
      double scale = 0.0;
      for (const char* ax : {"x", "y", "z"})
        scale = std::max(scale, f.Get(std::string(pt) + "_" + w + "_pp_" + ax + "_mm"));
      for (const char* ax : {"x", "y", "z"}) {
        const std::string n = std::string(pt) + "_" + w + "_pp_" + ax + "_mm";
        // Relative to the axis' own value, or 10 % of the largest axis for a small one.
        const double err = std::abs(p.Get(n) - f.Get(n)) / std::max(f.Get(n), 0.1 * scale);
        if (err > worst) worst = err, worst_name = n;
      }
    }
  EXPECT_LT(worst, 0.01) << worst_name << ": " << f.Get(worst_name) << " mm free vs "
                         << p.Get(worst_name) << " mm prescribed";
  // Time series of the sensor displacement, relative to its peak.
  double dmax = 0.0, dpeak = 0.0;
  for (const char* ax : {"x", "y", "z"}) {
    const auto& a = f.series[std::string("sensor_d_") + ax + "_mm"];
    const auto& b = p.series[std::string("sensor_d_") + ax + "_mm"];
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
      dmax = std::max(dmax, std::abs(a[i] - b[i]));
      dpeak = std::max(dpeak, std::abs(a[i]));
    }
  }
  EXPECT_LT(dmax, 0.01 * dpeak);
  // The crank follows the file; the drive adds (almost) no torque.
  const auto& th_f = f.series["theta_deg"];
  const auto& th_p = p.series["theta_deg"];
  double dth = 0.0;
  for (std::size_t i = 0; i < th_f.size(); ++i) dth = std::max(dth, std::abs(th_f[i] - th_p[i]));
  EXPECT_LT(dth, 0.01);  // deg (smoothing bias where the acceleration jumps)
  const auto& tq = p.series["drive_torque_Nm"];
  const auto& tm = f.series["motor.torque_Nm"];
  double tq_rms = 0.0, tm_peak = 0.0;
  for (std::size_t i = 0; i < tq.size(); ++i) {
    tq_rms += tq[i] * tq[i];
    tm_peak = std::max(tm_peak, std::abs(tm[i]));
  }
  tq_rms = std::sqrt(tq_rms / tq.size());
  // What is left is the smoothing's bias on theta_ddot times the crank's
  // inertia (the sharp gas-torque peaks and the switch-on/off jumps).
  EXPECT_LT(tq_rms, 0.05 * tm_peak);
  std::printf(
      "prescribed vs free: worst pp error %.3f %% (%s), sensor displacement max diff %.3f %% "
      "of peak %.3f mm, theta diff %.1e deg, drive torque RMS %.4f N m (motor peak %.3f N m)\n"
      "cost: free %ld rhs / %ld steps / %.3f s wall; prescribed %ld rhs / %ld steps / %.3f s "
      "wall\n",
      worst * 100, worst_name.c_str(), 100 * dmax / dpeak, dpeak, dth, tq_rms, tm_peak,
      f.stats.rhs_evals, f.stats.steps, f.wall_time_s, p.stats.rhs_evals, p.stats.steps,
      p.wall_time_s);
}

// The paper's calibration mode: measured crank angle and cylinder pressure as
// inputs, no motor in the model. The torque the drive must add is then the
// motor's air-gap torque (inverse dynamics of the crank), here compared with
// the motor torque of the free simulation the "measurement" came from.
TEST(PrescribedDrive, MeasuredAngleAndPressureGiveTheMotorTorque) {
  CaseFile file = CaseFile::Load(test::HouseholdCase());
  SimulationOptions so;
  so.time_series = true;
  so.output_rate_hz = 5000.0;
  const SimulationResult f = Simulate(*BuildModel(file), so);
  ASSERT_TRUE(f.ok) << f.message;
  const auto& t = f.series["t_s"];
  const auto& th = f.series["theta_deg"];
  const auto& pc = f.series["gas.p_cyl_bar"];
  std::ostringstream text;
  text.precision(17);
  text << "# sample_rate_hz: 5000\ntime_s,crank_angle_deg,cylinder_pressure_bar\n";
  for (std::size_t i = 0; i < t.size(); ++i) text << t[i] << "," << th[i] << "," << pc[i] << "\n";
  const std::string path = TempPath("measured_theta_p.csv");
  WriteText(path, text.str());
  file.SetString("drive.mode", "prescribed", true);
  file.SetString("drive.file", path, true);
  file.SetString("gas.mode", "measured");  // p_cyl(t) from the [drive] file
  file.Set("motor.enabled", "false", true);
  const auto model = BuildModel(file);
  const SimulationResult p = Simulate(*model, so);
  std::filesystem::remove(path);
  ASSERT_TRUE(p.ok) << p.message;
  EXPECT_EQ(model->FindElementByType("motor"), nullptr);
  const auto& tq = p.series["drive_torque_Nm"];
  const auto& tm = f.series["motor.torque_Nm"];
  const auto& pp = p.series["gas.p_cyl_bar"];
  double err2 = 0.0, peak = 0.0, dp = 0.0, pmax = 0.0;
  for (std::size_t i = 0; i < tq.size(); ++i) {
    err2 += (tq[i] - tm[i]) * (tq[i] - tm[i]);
    peak = std::max(peak, std::abs(tm[i]));
    dp = std::max(dp, std::abs(pp[i] - pc[i]));
    pmax = std::max(pmax, pc[i]);
  }
  const double rms = std::sqrt(err2 / tq.size());
  EXPECT_LT(rms, 0.05 * peak) << "drive torque against the motor torque";
  EXPECT_LT(dp, 1e-9 * pmax);  // the pressure is the measured one at the samples
  // Mean torque over the steady window: the load the motor carries.
  double m_drive = 0.0, m_motor = 0.0;
  int n = 0;
  for (std::size_t i = 0; i < tq.size(); ++i)
    if (t[i] >= 0.8 && t[i] <= 1.0) m_drive += tq[i], m_motor += tm[i], ++n;
  EXPECT_NEAR(m_drive / n, m_motor / n, 0.01 * std::abs(m_motor / n));
  std::printf(
      "inverse-dynamics motor torque from measured angle and pressure: RMS error %.4f N m "
      "(peak %.3f N m); steady mean %.5f vs %.5f N m\n",
      rms, peak, m_drive / n, m_motor / n);
}

// Noisy, quantised encoder (0.088 deg steps, 0.02 deg noise), a few missing
// samples: with 3 ms smoothing the block peaks stay within a few per cent.
TEST(PrescribedDrive, NoisyQuantisedEncoderStillGivesTheBlockMotion) {
  CaseFile file = CaseFile::Load(test::HouseholdCase());
  SimulationOptions so;
  so.time_series = true;
  so.output_rate_hz = 5000.0;
  const SimulationResult f = Simulate(*BuildModel(file), so);
  ASSERT_TRUE(f.ok) << f.message;
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 0.02);
  const double q = 360.0 / 4096;
  const auto& t = f.series["t_s"];
  const auto& th = f.series["theta_deg"];
  std::ostringstream text;
  text.precision(12);
  text << "# key: value\ntime_s,crank_angle_deg\n";
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (i % 997 == 500) {
      text << t[i] << ",\n";  // a missing sample
      continue;
    }
    text << t[i] << "," << q * std::round((th[i] + noise(rng)) / q) << "\n";
  }
  const std::string path = TempPath("noisy_theta.csv");
  WriteText(path, text.str());
  file.SetString("drive.mode", "prescribed", true);
  file.SetString("drive.file", path, true);
  file.SetString("drive.smoothing", "3 ms", true);
  const auto model = BuildModel(file);
  EXPECT_GT(model->drive()->skipped_rows(), 5u);
  std::filesystem::remove(path);
  const SimulationResult p = Simulate(*model, so);
  ASSERT_TRUE(p.ok) << p.message;
  double worst = 0.0;
  for (const char* w : {"start", "steady"})
    for (const char* ax : {"x", "y", "z"}) {
      const std::string n = std::string("sensor_") + w + "_pp_" + ax + "_mm";
      worst = std::max(worst, std::abs(p.Get(n) - f.Get(n)) / f.Get(n));
    }
  EXPECT_LT(worst, 0.05);
  std::printf("prescribed from a noisy quantised encoder: worst sensor pp error %.2f %%\n",
              100 * worst);
}

TEST(PrescribedDrive, BadFilesAreRefusedWithClearMessages) {
  std::string ok_rows;
  for (int i = 0; i < 50; ++i)
    ok_rows += std::to_string(i * 2e-4) + "," + std::to_string(-180.0 + i * 0.5) + "\n";
  // Missing angle column.
  std::string m = DriveError("# bench\ntime_s,crank_speed_rpm\n0,0\n0.001,1\n");
  EXPECT_NE(m.find("crank_angle"), std::string::npos) << m;
  EXPECT_NE(m.find("crank_speed_rpm"), std::string::npos) << m;  // lists what it has
  // Missing time column.
  m = DriveError("crank_angle_deg,acc_x_ms2\n0,0\n1,1\n");
  EXPECT_NE(m.find("time_s"), std::string::npos) << m;
  // Non-monotonic time, with the line.
  m = DriveError("# c\ntime_s,crank_angle_deg\n" + ok_rows + "0.005,-150\n0.004,-149\n");
  EXPECT_NE(m.find("strictly increasing"), std::string::npos) << m;
  EXPECT_NE(m.find("bad_drive.csv:53:"), std::string::npos) << m;
  // A wrapped angle.
  m = DriveError("time_s,crank_angle_deg\n" + ok_rows + "0.0102,179\n0.0104,-179.5\n");
  EXPECT_NE(m.find("unwrapped"), std::string::npos) << m;
  // Too few samples.
  m = DriveError("time_s,crank_angle_deg\n0,0\n0.001,1\n0.002,2\n");
  EXPECT_NE(m.find("at least 8"), std::string::npos) << m;
  // Wrong unit in the angle column.
  m = DriveError("time_s,crank_angle_mm\n" + ok_rows);
  EXPECT_NE(m.find("crank_angle_mm"), std::string::npos) << m;
  // A smoothing window too narrow for the sampling.
  m = DriveError("time_s,crank_angle_deg\n" + ok_rows, "0.3 ms");
  EXPECT_NE(m.find("smoothing"), std::string::npos) << m;
  // A case-file key error names the key.
  CaseFile file = CaseFile::Load(test::HouseholdCase());
  file.SetString("drive.mode", "prescibed", true);
  try {
    BuildModel(file);
    ADD_FAILURE() << "bad mode accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("drive.mode"), std::string::npos) << e.what();
  }
  file.SetString("drive.mode", "prescribed");
  file.SetString("drive.file", TempPath("does_not_exist.csv"), true);
  try {
    BuildModel(file);
    ADD_FAILURE() << "missing file accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not found"), std::string::npos) << e.what();
  }
  // Free mode (the default) ignores the prescribed-mode keys.
  file.SetString("drive.mode", "free");
  EXPECT_EQ(BuildModel(file)->drive(), nullptr);
}

}  // namespace
}  // namespace sprung
