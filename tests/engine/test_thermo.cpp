// The thermo cylinder-pressure mode (docs/thermo.md): refrigerant data, a
// closed cylinder (isentropic gas spring), the ideal cycle with large valves
// against closed forms, and the household start-up.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "elements/refrigerant.h"
#include "rig.h"
#include "sprung/dynamics.h"
#include "sprung/errors.h"
#include "sprung/simulation.h"
#include "sprung/state.h"
#include "sprung/constants.h"

namespace sprung {
namespace {

using sprung::kPi;

std::string ThermoCaseDir() { return std::string(SPRUNG_SOURCE_DIR) + "/cases/household-r600a-thermo"; }

// Saturation pressures against the reference equations' own tables and the
// ASHRAE LBP point.
TEST(ThermoRefrigerant, SaturationPressure) {
  const auto* r600a = refrigerant::Find("R600a");
  ASSERT_NE(r600a, nullptr);
  EXPECT_EQ(refrigerant::Find("isobutane"), r600a);
  // Buecker & Wagner (2006) Table 46: 300 K 0.37000 MPa, 400 K 3.1856 MPa.
  EXPECT_NEAR(r600a->SaturationPressure(300.0), 0.37000e6, 0.001 * 0.37e6);
  EXPECT_NEAR(r600a->SaturationPressure(400.0), 3.1856e6, 0.001 * 3.1856e6);
  // ASHRAE LBP: -23.3 degC ~ 0.63 bar, 54.4 degC ~ 7.6 bar.
  EXPECT_NEAR(r600a->SaturationPressure(273.15 - 23.3), 0.629e5, 0.005e5);
  EXPECT_NEAR(r600a->SaturationPressure(273.15 + 54.4), 7.62e5, 0.05e5);
  EXPECT_NEAR(r600a->SaturationTemperature(r600a->SaturationPressure(260.0)), 260.0, 1e-6);
  EXPECT_NEAR(r600a->GasConstant(), 143.05, 0.05);
  // R134a at 0 degC: 0.29280 MPa (Tillner-Roth & Baehr 1994); R290 at 0 degC: 0.4745 MPa.
  EXPECT_NEAR(refrigerant::Find("R134a")->SaturationPressure(273.15), 2.928e5, 0.003e5);
  EXPECT_NEAR(refrigerant::Find("propane")->SaturationPressure(273.15), 4.745e5, 0.005e5);
  EXPECT_EQ(refrigerant::Find("R22"), nullptr);
}

std::string GasSection(const std::string& extra) {
  return "[gas]\nmode = \"thermo\"\nrefrigerant = \"R600a\"\np_suction = \"0.63 bar\"\n"
         "p_discharge = \"7.6 bar\"\nsuction_temperature = \"305 K\"\nclearance_fraction = 0.025\n" +
         extra;
}

// Valves shut, no heat transfer: the cylinder is an isentropic gas spring,
// p V^gamma constant and the mass constant (exactly: dm/dt = 0).
TEST(ThermoCylinder, ClosedCylinderIsIsentropic) {
  test::RigOptions o;
  o.springs = false;
  o.gravity = false;
  o.t_end = 0.3;
  o.extra = GasSection("suction_valve_area = \"0 mm^2\"\ndischarge_valve_area = \"0 mm^2\"\n"
                       "plenum_volume = \"0 m^3\"\n");
  const auto model = test::ModelFromToml(test::RigToml(o));
  const ForceElement* gas = model->FindElementByType("gas");
  ASSERT_NE(gas, nullptr);
  std::size_t gi = 0;
  while (model->elements()[gi].get() != gas) ++gi;
  const int off = model->StateOffset(gi);

  std::vector<double> y(model->NumStates(), 0.0);
  y[state::kQuat] = 1.0;
  y[state::kTheta] = -kPi;
  y[state::kOmegaCrank] = 300.0;  // rad/s
  gas->InitialStates(*model, std::span<double>(y.data() + off, gas->NumStates()));

  const double gamma = 96.7 / (96.7 - 8.3145);
  std::vector<double> out(gas->OutputChannels().size());
  auto eval = [&](double t, const double* yy) {
    Kinematics k;
    ComputeKinematics(*model, t, yy, k);
    gas->Outputs({*model, k}, std::span<const double>(yy + off, gas->NumStates()), out);
    return std::array<double, 3>{out[0], out[6], out[8]};  // p, V, m
  };
  const auto a0 = eval(0.0, y.data());
  EXPECT_NEAR(a0[0], 0.63e5, 1e-6 * 0.63e5) << "starts at the suction pressure";
  const double inv0 = a0[0] * std::pow(a0[1], gamma);
  double worst_inv = 0.0, worst_m = 0.0, p_max = 0.0, theta_end = 0.0;
  DynamicsWorkspace ws(*model);
  ModelOde ode(*model, ws);
  IntegratorOptions io;
  io.rtol = 1e-9;
  io.atol_scale = 1e-9;
  const IntegrationResult r =
      Integrate(ode, 0.0, o.t_end, y, {}, io, [&](double t, const double* yy) {
        const auto a = eval(t, yy);
        worst_inv = std::max(worst_inv, std::abs(a[0] * std::pow(a[1], gamma) / inv0 - 1.0));
        worst_m = std::max(worst_m, std::abs(a[2] / a0[2] - 1.0));
        p_max = std::max(p_max, a[0]);
        theta_end = yy[state::kTheta];
        return true;
      });
  ASSERT_TRUE(r.ok) << r.message;
  const double revs = (theta_end + kPi) / (2 * kPi);
  std::printf("closed cylinder: %.1f revolutions, p_max %.3f bar, |pV^g drift| %.2e, |dm/m| %.2e\n",
              revs, p_max * 1e-5, worst_inv, worst_m);
  EXPECT_GT(revs, 5.0);
  // Compression to TDC: p_max = p_s ((1 + c) / c)^gamma with c = 0.025.
  EXPECT_NEAR(p_max, 0.63e5 * std::pow(1.025 / 0.025, gamma), 2e-3 * p_max);
  EXPECT_LT(worst_inv, 1e-6);
  EXPECT_EQ(worst_m, 0.0);
}

struct CycleNumbers {
  double work = 0, mass_in = 0, mass_out = 0, revs = 0, speed = 0;
  double mass_swing = 0;  // mean over the cycles of max(m) - min(m), kg
};

// Whole revolutions (BDC to BDC) of the series within [t0, t1].
CycleNumbers PerCycle(const TimeSeries& s, double t0, double t1) {
  const auto& t = s["t_s"];
  const auto& th = s["theta_deg"];
  const auto& p = s["gas.p_cyl_bar"];
  const auto& V = s["gas.volume_m3"];
  const auto& ms = s["gas.mdot_suction_kg_s"];
  const auto& md = s["gas.mdot_discharge_kg_s"];
  const auto& mass = s["gas.mass_kg"];
  std::vector<std::size_t> bdc;
  for (std::size_t i = 1; i < t.size(); ++i) {
    if (t[i] < t0 || t[i] > t1) continue;
    const double a = std::floor((th[i - 1] + 180.0) / 360.0), b = std::floor((th[i] + 180.0) / 360.0);
    if (b > a) bdc.push_back(i);
  }
  CycleNumbers c;
  if (bdc.size() < 2) return c;
  for (std::size_t i = bdc.front() + 1; i <= bdc.back(); ++i) {
    const double dt = t[i] - t[i - 1];
    c.work += 0.5 * (p[i] + p[i - 1]) * 1e5 * (V[i] - V[i - 1]);
    c.mass_in += 0.5 * (ms[i] + ms[i - 1]) * dt;
    c.mass_out += 0.5 * (md[i] + md[i - 1]) * dt;
  }
  c.revs = static_cast<double>(bdc.size() - 1);
  for (std::size_t k = 0; k + 1 < bdc.size(); ++k) {
    double lo = 1e300, hi = 0;
    for (std::size_t i = bdc[k]; i <= bdc[k + 1]; ++i) {
      lo = std::min(lo, mass[i]);
      hi = std::max(hi, mass[i]);
    }
    c.mass_swing += (hi - lo) / c.revs;
  }
  c.work = -c.work / c.revs;  // work done on the gas per cycle, J
  c.mass_in /= c.revs;
  c.mass_out /= c.revs;
  c.speed = (th[bdc.back()] - th[bdc.front()]) / 360.0 / (t[bdc.back()] - t[bdc.front()]);
  return c;
}

// Large valves and a fixed discharge pressure: the cycle approaches the ideal
// one (isentropic compression and re-expansion, clearance c):
//   eta_v = 1 - c ((p_d/p_s)^(1/gamma) - 1),
//   W = gamma/(gamma-1) p_s V_s eta_v ((p_d/p_s)^((gamma-1)/gamma) - 1).
TEST(ThermoCylinder, IdealCycleMatchesClosedForm) {
  test::RigOptions o;
  o.motor = true;
  o.t_end = 0.6;
  o.extra = GasSection("suction_valve_area = \"100 mm^2\"\ndischarge_valve_area = \"100 mm^2\"\n"
                       "suction_valve_opening_dp = \"0.005 bar\"\n"
                       "discharge_valve_opening_dp = \"0.005 bar\"\nplenum_volume = \"0 m^3\"\n");
  const auto model = test::ModelFromToml(test::RigToml(o));
  SimulationOptions opt;
  opt.time_series = true;
  opt.output_rate_hz = 2e5;
  const SimulationResult r = Simulate(*model, opt);
  ASSERT_TRUE(r.ok) << r.message;
  const CycleNumbers c = PerCycle(r.series, 0.15, 0.3);
  const double g = 96.7 / (96.7 - 8.3145), ps = 0.63e5, pd = 7.6e5, rr = pd / ps;
  const double Vs = kPi * 0.025 * 0.025 / 4 * 2 * 0.00725, cl = 0.025, R = 8.314462618 / 58.1222e-3;
  const double eta_v = 1 - cl * (std::pow(rr, 1 / g) - 1);
  const double W = g / (g - 1) * ps * Vs * eta_v * (std::pow(rr, (g - 1) / g) - 1);
  const double m = ps * Vs / (R * 305.0) * eta_v;
  std::printf("ideal cycle: %.0f revs at %.1f Hz: W %.4f J (closed form %.4f), m_in %.4e kg, "
              "m_out %.4e kg, max-min of m %.4e kg (closed form %.4e, eta_v %.4f), steps %ld\n",
              c.revs, c.speed, c.work, W, c.mass_in, c.mass_out, c.mass_swing, m, eta_v,
              r.stats.steps);
  ASSERT_GE(c.revs, 5.0);
  EXPECT_NEAR(c.work, W, 0.03 * W);
  // Inducted mass per cycle = swing of the cylinder mass (BDC minus suction-valve opening).
  EXPECT_NEAR(c.mass_swing, m, 0.02 * m);
  EXPECT_NEAR(c.mass_in, c.mass_out, 0.02 * m) << "steady: what comes in goes out";
}

// The household thermo case: the pressure builds up by itself within 3-10
// revolutions, the mean gas torque is that of a household R600a compressor,
// and the state stays physical while the crank rocks after the stop.
TEST(ThermoHousehold, StartUpBuildsPressure) {
  const auto model = LoadModel(ThermoCaseDir());
  SimulationOptions opt;
  opt.time_series = true;
  const auto t0 = std::chrono::steady_clock::now();
  const SimulationResult r = Simulate(*model, opt);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(r.ok) << r.message;
  const auto& s = r.series;
  const auto& t = s["t_s"];
  const auto& th = s["theta_deg"];
  const auto& p = s["gas.p_cyl_bar"];
  const auto& ppl = s["gas.p_plenum_bar"];
  const auto& T = s["gas.T_cyl_K"];
  const auto& mass = s["gas.mass_kg"];
  const auto& tq = s["gas.torque_Nm"];
  const double t_off = model->simulation().t_off;
  // Peak cylinder pressure per revolution (from BDC at theta0).
  std::vector<double> peak;
  for (std::size_t i = 0; i < t.size() && t[i] <= t_off; ++i) {
    const int rev = static_cast<int>(std::floor((th[i] + 180.0) / 360.0));
    if (rev < 0) continue;
    if (rev >= static_cast<int>(peak.size())) peak.resize(rev + 1, 0.0);
    peak[rev] = std::max(peak[rev], p[i]);
  }
  ASSERT_GT(peak.size(), 20u);
  double ref = 0;
  for (std::size_t k = peak.size() - 6; k < peak.size() - 1; ++k) ref += peak[k] / 5;
  std::size_t settled = peak.size();
  for (std::size_t k = peak.size() - 1; k-- > 0;) {
    if (std::abs(peak[k] - ref) > 0.03 * ref) break;
    settled = k;
  }
  std::printf("thermo household: peak p_cyl per revolution:");
  for (std::size_t k = 0; k < std::min<std::size_t>(12, peak.size()); ++k) std::printf(" %.2f", peak[k]);
  std::printf(" ... steady %.2f bar; within 3 %% from revolution %zu\n", ref, settled + 1);
  EXPECT_GE(settled + 1, 3u);
  EXPECT_LE(settled + 1, 10u);
  // Mean gas torque over whole revolutions of the steady window.
  const double ts0 = t_off - model->responses().steady_window;
  double sum = 0, dur = 0;
  for (std::size_t i = 1; i < t.size(); ++i)
    if (t[i - 1] >= ts0 && t[i] <= t_off) {
      sum += 0.5 * (tq[i] + tq[i - 1]) * (t[i] - t[i - 1]);
      dur += t[i] - t[i - 1];
    }
  const double mean_torque = -sum / dur;
  double p_min = 1e300, T_min = 1e300, m_min = 1e300, ppl_max = 0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    p_min = std::min(p_min, p[i]);
    T_min = std::min(T_min, T[i]);
    m_min = std::min(m_min, mass[i]);
    ppl_max = std::max(ppl_max, ppl[i]);
  }
  std::printf("thermo household: mean gas load torque %.3f N m, steady speed %.0f rpm, "
              "p_cyl_max %.2f bar, plenum max %.2f bar, min p %.3f bar, min T %.1f K, min m %.3e kg, "
              "min speed after stop %.0f rpm\n",
              mean_torque, r.Get("crank_speed_steady_rpm"), r.Get("p_cyl_max_bar"), ppl_max, p_min,
              T_min, m_min, r.Get("crank_speed_min_after_stop_rpm"));
  std::printf("thermo household: dp5 %ld steps, %ld rhs, wall %.2f s (%.2f events/s)\n", r.stats.steps,
              r.stats.rhs_evals, wall, 1.0 / wall);
  EXPECT_GT(mean_torque, 0.1);
  EXPECT_LT(mean_torque, 0.3);
  EXPECT_GT(p_min, 0.3);
  EXPECT_GT(T_min, 200.0);
  EXPECT_GT(m_min, 0.0);
}

// Bad input names the key and what is expected.
TEST(ThermoCylinder, InputErrors) {
  test::RigOptions o;
  auto message = [&](const std::string& gas) -> std::string {
    o.extra = gas;
    try {
      test::ModelFromToml(test::RigToml(o));
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  };
  const std::string valves = "suction_valve_area = \"20 mm^2\"\ndischarge_valve_area = \"10 mm^2\"\n"
                             "plenum_volume = \"3 cm^3\"\nline_conductance = \"2e-8 kg/(s Pa)\"\n";
  EXPECT_NE(message("[gas]\nmode = \"thermo\"\nrefrigerant = \"R22\"\n").find("R600a, R290, R134a"),
            std::string::npos);
  EXPECT_NE(message(GasSection(valves + "p_case = \"0.63 bar\"\n")).find("p_case"), std::string::npos);
  EXPECT_NE(message("[gas]\nmode = \"thermo\"\np_suction = \"0.63 bar\"\n" + valves)
                .find("condensing_temperature"),
            std::string::npos);
  EXPECT_EQ(message(GasSection(valves)), "");
}

// Not a timed assertion: prints the cost of the household thermo event with
// the default DP5 and with BDF.
TEST(ThermoHousehold, SolverCost) {
  const auto model = LoadModel(ThermoCaseDir());
  for (auto method : {IntegratorOptions::Method::kArkodeDp5, IntegratorOptions::Method::kCvodeBdf}) {
    SimulationOptions opt;
    opt.integrator.method = method;
    const auto t0 = std::chrono::steady_clock::now();
    const SimulationResult r = Simulate(*model, opt);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ASSERT_TRUE(r.ok) << r.message;
    std::printf("thermo household %s: %ld steps, %ld rhs, %ld error-test fails, wall %.2f s "
                "(%.2f events/s), p_cyl_max %.3f bar, steady %.1f rpm\n",
                ToString(method).c_str(), r.stats.steps, r.stats.rhs_evals, r.stats.error_test_fails,
                wall, 1.0 / wall, r.Get("p_cyl_max_bar"), r.Get("crank_speed_steady_rpm"));
  }
  const SimulationResult m = Simulate(*LoadModel(test::HouseholdCase()), SimulationOptions{});
  ASSERT_TRUE(m.ok) << m.message;
  std::printf("household map case dp5 for comparison: %ld steps, %ld rhs, %ld error-test fails\n",
              m.stats.steps, m.stats.rhs_evals, m.stats.error_test_fails);
}

}  // namespace
}  // namespace sprung
