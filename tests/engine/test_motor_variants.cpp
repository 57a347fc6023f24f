// Motor variants: Kloss steady slip against its closed form, named curves,
// single-phase start/run switch-over, and the motor effects (pulsating torque
// at twice the line frequency, torque build-up at switch-on).
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstdio>
#include <numbers>
#include <sstream>

#include "rig.h"
#include "sprung/errors.h"
#include "sprung/simulation.h"
#include "sprung/constants.h"

namespace sprung {
namespace {

using sprung::kPi;

// A rig with a constant load torque: Coulomb friction with a tiny Omega_eps is
// T_c at any forward speed.
std::string MotorRig(const std::string& motor, double load, const std::string& extra = "",
                     double t_end = 1.0) {
  test::RigOptions o;
  o.t_end = t_end;
  std::ostringstream s;
  s << "[motor]\nline_frequency = \"50 Hz\"\npole_pairs = 1\nt_on = \"0 s\"\nt_off = \"" << t_end / 2
    << " s\"\n"
    << motor << "[friction]\ncoulomb = \"" << load << " N m\"\nomega_eps = \"0.01 rad/s\"\n" << extra;
  o.extra = s.str();
  return test::RigToml(o);
}

// Steady slip of T_load = 2 T_b s s_b / (s^2 + s_b^2), the small root.
double KlossSlip(double T, double Tb, double sb) {
  return (2 * Tb * sb - std::sqrt(4 * Tb * Tb * sb * sb - 4 * T * T * sb * sb)) / (2 * T);
}

TEST(MotorVariants, KlossSteadySlipAndNamedCurves) {
  const std::string curves =
      "curve = \"nominal\"\n"
      "[motor.curves.nominal]\ntype = \"kloss\"\nbreakdown_torque = \"1 N m\"\nbreakdown_slip = 0.3\n"
      "[motor.curves.low_voltage]\ntype = \"kloss\"\nbreakdown_torque = \"0.64 N m\"\nbreakdown_slip = 0.3\n";
  const double load = 0.2;
  CaseFile file = CaseFile::Parse(MotorRig(curves, load, "", 2.0), "./rig.toml");
  for (const auto& [name, Tb] : {std::pair<std::string, double>{"nominal", 1.0}, {"low_voltage", 0.64}}) {
    file.Set("motor.curve", "\"" + name + "\"");
    const auto model = BuildModel(file);
    const SimulationResult r = Simulate(*model, SimulationOptions{});
    ASSERT_TRUE(r.ok) << r.message;
    const double slip = 1.0 - r.Get("crank_speed_steady_rpm") / 3000.0;
    const double expected = KlossSlip(load, Tb, 0.3);
    std::printf("Kloss curve '%s': steady slip %.6f, closed form %.6f\n", name.c_str(), slip, expected);
    // The crank-speed ripple from the rig's piston and block motion averages out
    // to well below 0.5 % of the slip.
    EXPECT_NEAR(slip, expected, 5e-3 * expected) << name;
  }
  file.Set("motor.curve", "\"high_voltage\"");
  try {
    BuildModel(file);
    ADD_FAILURE() << "an unknown curve name must be an input error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("low_voltage"), std::string::npos) << e.what();
  }
}

TEST(MotorVariants, SinglePhaseStartSwitchesCurves) {
  const std::string curves =
      "curve = \"run\"\nstart_curve = \"start\"\nswitch = \"time\"\nswitch_time = \"0.1 s\"\n"
      "[motor.curves.run]\ntype = \"kloss\"\nbreakdown_torque = \"0.6 N m\"\nbreakdown_slip = 0.2\n"
      "[motor.curves.start]\ntype = \"kloss\"\nbreakdown_torque = \"1.5 N m\"\nbreakdown_slip = 0.6\n";
  SimulationOptions opt;
  opt.time_series = true;
  const auto model = test::ModelFromToml(MotorRig(curves, 0.1));
  const SimulationResult r = Simulate(*model, opt);
  ASSERT_TRUE(r.ok) << r.message;
  const auto& t = r.series["t_s"];
  const auto& T = r.series["motor.torque_Nm"];
  const auto& n = r.series["crank_speed_rpm"];
  // At standstill (s = 1) the start curve: 2 T_b s_b / (1 + s_b^2).
  EXPECT_NEAR(T[0], 2 * 1.5 * 0.6 / (1 + 0.36), 1e-9);
  // After the switch the run curve at the speed reached.
  for (std::size_t i = 0; i < t.size(); ++i)
    if (t[i] > 0.1 + 1e-9 && t[i] < 0.5) {
      const double s = 1 - n[i] / 3000.0;
      ASSERT_NEAR(T[i], 2 * 0.6 * s * 0.2 / (s * s + 0.04), 1e-6) << "t = " << t[i];
    }
  // The speed switch (current relay) runs as well and starts faster than the run curve alone.
  const std::string txt = MotorRig(
      "curve = \"run\"\nstart_curve = \"start\"\nswitch = \"speed\"\nswitch_speed = \"2400 rpm\"\n"
      "[motor.curves.run]\ntype = \"kloss\"\nbreakdown_torque = \"0.6 N m\"\nbreakdown_slip = 0.2\n"
      "[motor.curves.start]\ntype = \"kloss\"\nbreakdown_torque = \"1.5 N m\"\nbreakdown_slip = 0.6\n",
      0.1, "", 2.0);
  const SimulationResult rs = Simulate(*test::ModelFromToml(txt), SimulationOptions{});
  const SimulationResult rr = Simulate(
      *test::ModelFromToml(MotorRig(
          "type = \"kloss\"\nbreakdown_torque = \"0.6 N m\"\nbreakdown_slip = 0.2\n", 0.1)),
      SimulationOptions{});
  ASSERT_TRUE(rs.ok && rr.ok);
  std::printf("single-phase start: t95 with start winding (relay) %.4f s, run curve only %.4f s\n",
              rs.Get("t95_s"), rr.Get("t95_s"));
  EXPECT_LT(rs.Get("t95_s"), rr.Get("t95_s"));
  // Past the switch speed only the run curve acts: its Kloss slip.
  const double slip = 1 - rs.Get("crank_speed_steady_rpm") / 3000.0, expected = KlossSlip(0.1, 0.6, 0.2);
  std::printf("single-phase start (relay): steady slip %.6f, run-curve closed form %.6f\n", slip, expected);
  EXPECT_NEAR(slip, expected, 5e-3 * expected);
}

// Amplitude at frequency f of x(t) over [t0, t1) (uniform samples), Hann-windowed DFT.
double DftAmplitude(const std::vector<double>& t, const std::vector<double>& x, double t0,
                    double t1, double f) {
  std::complex<double> acc = 0;
  double mean = 0, wsum = 0;
  int n = 0;
  for (std::size_t i = 0; i < t.size(); ++i)
    if (t[i] >= t0 && t[i] < t1) {
      mean += x[i];
      ++n;
    }
  mean /= n;
  for (std::size_t i = 0; i < t.size(); ++i)
    if (t[i] >= t0 && t[i] < t1) {
      const double w = 0.5 * (1 - std::cos(2 * kPi * (t[i] - t0) / (t1 - t0)));
      acc += w * (x[i] - mean) * std::exp(std::complex<double>(0, -2 * kPi * f * t[i]));
      wsum += w;
    }
  return 2.0 * std::abs(acc) / wsum;
}

// The effect adds a crank-speed component at exactly 2 f_line = 100 Hz and
// nothing at f_line or 3 f_line. The rig's own ripple (reciprocating inertia at
// 2 f_rot ~ 97 Hz, unbalance at f_rot ~ 48.5 Hz) is the same with and without
// the effect, so the difference of the spectra shows the effect alone.
TEST(MotorVariants, PulsatingTorqueAtTwiceLineFrequency) {
  const std::string kloss = "type = \"kloss\"\nbreakdown_torque = \"1 N m\"\nbreakdown_slip = 0.3\n";
  SimulationOptions opt;
  opt.time_series = true;
  const double t_end = 3.0;  // steady window [0.5, 1.5) s: 1 Hz resolution
  const SimulationResult on = Simulate(
      *test::ModelFromToml(MotorRig(kloss, 0.2, "[motor_pulsation]\namplitude = 0.5\n", t_end)), opt);
  const SimulationResult off = Simulate(*test::ModelFromToml(MotorRig(kloss, 0.2, "", t_end)), opt);
  ASSERT_TRUE(on.ok && off.ok);
  auto amp = [&](const SimulationResult& r, double f) {
    return DftAmplitude(r.series["t_s"], r.series["crank_speed_rpm"], 0.5, 1.5, f);
  };
  std::printf("crank speed spectrum (rpm), with / without pulsation:");
  double d[5];
  const double fs[5] = {50, 90, 100, 110, 150};
  for (int i = 0; i < 5; ++i) {
    d[i] = std::abs(amp(on, fs[i]) - amp(off, fs[i]));
    std::printf(" %.0f Hz %.4f / %.4f;", fs[i], amp(on, fs[i]), amp(off, fs[i]));
  }
  std::printf("\n");
  // Expected 100 Hz ripple: T_p / (J_eff 2 pi 100 Hz), T_p = 0.5 x 0.2 N m,
  // J_eff ~ 0.00025 + m_r e^2 / 2 = 2.51e-4 kg m^2 -> 0.63 rad/s = 6.0 rpm.
  EXPECT_NEAR(amp(on, 100), 6.0, 1.5);
  for (int i : {0, 1, 3, 4}) EXPECT_LT(d[i], 0.05 * d[2]) << fs[i] << " Hz";
}

TEST(MotorVariants, TorqueBuildUpAtSwitchOn) {
  const std::string kloss = "type = \"kloss\"\nbreakdown_torque = \"1 N m\"\nbreakdown_slip = 0.3\n";
  SimulationOptions opt;
  opt.time_series = true;
  const SimulationResult r = Simulate(
      *test::ModelFromToml(MotorRig(kloss, 0.05, "[motor_buildup]\ntime_constant = \"20 ms\"\n")), opt);
  ASSERT_TRUE(r.ok) << r.message;
  const auto& t = r.series["t_s"];
  const auto& Tm = r.series["motor.torque_Nm"];
  const auto& dT = r.series["motor_buildup.torque_Nm"];
  for (std::size_t i = 0; i < t.size(); ++i)
    if (t[i] < 0.5) {
      ASSERT_NEAR(Tm[i] + dT[i], Tm[i] * (1 - std::exp(-t[i] / 0.02)), 1e-12);
    }
  const SimulationResult r0 = Simulate(*test::ModelFromToml(MotorRig(kloss, 0.05)), SimulationOptions{});
  std::printf("build-up: t95 %.4f s with tau = 20 ms, %.4f s without\n", r.Get("t95_s"), r0.Get("t95_s"));
  EXPECT_GT(r.Get("t95_s"), r0.Get("t95_s") + 0.01);
}

}  // namespace
}  // namespace sprung
