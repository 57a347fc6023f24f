// Force elements against their defining equations (model.md sections 3-6),
// evaluated through the generalised forces at chosen states.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>

#include "rig.h"
#include "sprung/dynamics.h"
#include "sprung/state.h"
#include "sprung/constants.h"

namespace sprung {
namespace {

using sprung::kPi;

struct Probe {
  std::shared_ptr<const Model> model;
  std::vector<double> y;
  Vector7d Q(double t = 0.5) {
    DynamicsWorkspace ws(*model);
    Kinematics k;
    ComputeKinematics(*model, t, y.data(), k);
    ForceAccumulator f;
    ws.GeneralisedForces(k, y.data(), f, nullptr);
    return f.Q();
  }
};

Probe MakeProbe(const std::string& extra, const std::string& dir = ".") {
  test::RigOptions o;
  o.springs = false;
  o.gravity = false;
  o.extra = extra;
  Probe p;
  p.model = test::ModelFromToml(test::RigToml(o), dir);
  p.y.assign(p.model->NumStates(), 0.0);
  p.y[state::kQuat] = 1.0;
  return p;
}

std::string MapPath() {
  return std::string(SPRUNG_SOURCE_DIR) + "/cases/household-r600a/pmap_household.csv";
}

TEST(Elements, KlossTorqueAtCharacteristicSlips) {
  Probe p = MakeProbe(
      "[motor]\ntype = \"kloss\"\nline_frequency = \"50 Hz\"\npole_pairs = 1\n"
      "breakdown_torque = \"1.2 N m\"\nbreakdown_slip = 0.25\nt_on = \"0.1 s\"\nt_off = \"1 s\"\n");
  const double ws = 2 * kPi * 50, Tb = 1.2, sb = 0.25;
  auto T = [&](double Omega, double t = 0.5) {
    p.y[state::kOmegaCrank] = Omega;
    return p.Q(t)(6);
  };
  EXPECT_NEAR(T(0.0), 2 * Tb * sb / (1 + sb * sb), 1e-12);         // standstill, s = 1
  EXPECT_NEAR(T(ws * (1 - sb)), Tb, 1e-12);                         // breakdown
  EXPECT_NEAR(T(ws), 0.0, 1e-12);                                   // synchronous
  EXPECT_NEAR(T(-50.0), 2 * Tb * (1 + 50 / ws) * sb / (std::pow(1 + 50 / ws, 2) + sb * sb),
              1e-12);                                               // backwards, s > 1
  EXPECT_LT(T(1.1 * ws), 0.0);                                      // generating
  EXPECT_EQ(T(100.0, 0.05), 0.0);                                   // before t_on
  EXPECT_EQ(T(100.0, 1.0), 0.0);                                    // from t_off on
  EXPECT_EQ(p.model->DiscontinuityTimes(), (std::vector<double>{0.1, 1.0}));
}

TEST(Elements, MotorScaleFactors) {
  Probe p = MakeProbe(
      "[motor]\ntype = \"kloss\"\nline_frequency = \"50 Hz\"\npole_pairs = 1\n"
      "breakdown_torque = \"1 N m\"\nbreakdown_slip = 0.3\ntorque_scale = 1.5\n"
      "speed_scale = 0.9\nt_on = \"0 s\"\nt_off = \"1 s\"\n");
  // T(Omega) = 1.5 T0(Omega / 0.9): the breakdown moves to 0.9 * 0.7 * Omega_sync.
  p.y[state::kOmegaCrank] = 0.9 * 0.7 * 2 * kPi * 50;
  EXPECT_NEAR(p.Q()(6), 1.5, 1e-12);
}

TEST(Elements, TabulatedMotorBySpeed) {
  const auto dir = std::filesystem::temp_directory_path() / "sprung_test_elements";
  std::filesystem::create_directories(dir);
  {
    std::ofstream f(dir / "curve.csv");
    f << "speed_rpm,torque_Nm\n0,0.5\n1500,0.8\n3000,0\n";
  }
  Probe p = MakeProbe(
      "[motor]\ntype = \"table\"\nfile = \"curve.csv\"\nline_frequency = \"50 Hz\"\n"
      "pole_pairs = 1\nt_on = \"0 s\"\nt_off = \"1 s\"\n",
      dir.string());
  p.y[state::kOmegaCrank] = 750 * kPi / 30;  // halfway between 0 and 1500 rpm
  EXPECT_NEAR(p.Q()(6), 0.65, 1e-12);
  p.y[state::kOmegaCrank] = 3300 * kPi / 30;  // linear extrapolation beyond the end
  EXPECT_NEAR(p.Q()(6), -0.16, 1e-12);
}

TEST(Elements, BearingFriction) {
  Probe p = MakeProbe("[friction]\nviscous = \"0.001 N m s/rad\"\ncoulomb = \"0.02 N m\"\n"
                      "omega_eps = \"2 rad/s\"\n");
  for (double w : {-300.0, -1.0, 0.0, 0.5, 250.0}) {
    p.y[state::kOmegaCrank] = w;
    EXPECT_NEAR(p.Q()(6), -(0.001 * w + 0.02 * std::tanh(w / 2)), 1e-15);
  }
}

// [friction_ripple] (docs/adding-an-effect.md): the second-order Coulomb
// ripple -T_2 cos(2 theta + phase) tanh(Omega / omega_eps) on the crank, with
// period pi in the crank angle and the sign of the crank speed.
TEST(Elements, FrictionRippleSecondOrder) {
  Probe p = MakeProbe("[friction_ripple]\ntorque_amplitude = \"0.02 N m\"\nphase = \"30 deg\"\n"
                      "omega_eps = \"2 rad/s\"\n");
  const double phase = kPi / 6;
  for (double theta : {0.0, 0.4, 2.0, -1.3}) {
    for (double w : {-300.0, 0.5, 250.0}) {
      p.y[state::kTheta] = theta;
      p.y[state::kOmegaCrank] = w;
      const double q = p.Q()(6);
      EXPECT_NEAR(q, -0.02 * std::cos(2 * theta + phase) * std::tanh(w / 2), 1e-15);
      p.y[state::kTheta] = theta + kPi;  // second order: period pi
      EXPECT_NEAR(p.Q()(6), q, 1e-15);
    }
  }
  // At theta = -phase / 2 the ripple is the full amplitude, opposing the motion.
  p.y[state::kTheta] = -phase / 2;
  p.y[state::kOmegaCrank] = 300.0;
  EXPECT_NEAR(p.Q()(6), -0.02 * std::tanh(150.0), 1e-15);
  // No other generalised force: the block coordinates see only the reaction
  // implied by the internal torque.
  for (int i = 0; i < 6; ++i) EXPECT_EQ(p.Q()(i), 0.0);
}

TEST(Elements, MapPressureForwardBackwardAndRamp) {
  Probe p = MakeProbe("[gas]\nmode = \"map\"\np_case = \"0.63 bar\"\nmap = \"" + MapPath() +
                      "\"\nn_ramp = 5\n");
  const double area = kPi * 0.025 * 0.025 / 4;
  auto gas_torque = [&](double theta, double Omega) {
    p.y[state::kTheta] = theta;
    p.y[state::kOmegaCrank] = Omega;
    return p.Q()(6);
  };
  auto ds = [](double th) { SliderCrankGeometry g; g.eccentricity = 0.00725; g.rod_length = 0.035;
                            return EvalSliderCrank(g, th).ds; };
  // Before theta0 (-pi) the ramp factor is 0: no gas force.
  EXPECT_EQ(gas_torque(-kPi - 1.0, 300.0), 0.0);
  // After n_ramp revolutions, forward running: the plain map.
  const double th = -kPi + 5 * 2 * kPi + (-0.3 + kPi);  // phi = -0.3 rad (compression, near TDC)
  const double p_fwd = 0.63e5 + gas_torque(th, 300.0) / (-area * ds(th));
  // Pressure from the map at -0.3 rad = -17.19 deg (interpolated by hand from the file).
  std::ifstream in(MapPath());
  std::string line;
  std::getline(in, line);
  std::vector<std::pair<double, double>> rows;
  double a, b;
  char comma;
  while (in >> a >> comma >> b) rows.push_back({a, b});
  auto map_at = [&](double deg) {
    for (std::size_t i = 0; i + 1 < rows.size(); ++i)
      if (deg >= rows[i].first && deg <= rows[i + 1].first)
        return rows[i].second + (rows[i + 1].second - rows[i].second) * (deg - rows[i].first) /
                                    (rows[i + 1].first - rows[i].first);
    return -1.0;
  };
  EXPECT_NEAR(p_fwd, map_at(-0.3 * 180 / kPi), 1e-6 * p_fwd);
  // Backwards at the same angle: the piston moves away from the head, so the
  // re-expansion branch p_map(+0.3 rad) applies.
  const double p_bwd = 0.63e5 + gas_torque(th, -300.0) / (-area * ds(th));
  EXPECT_NEAR(p_bwd, map_at(0.3 * 180 / kPi), 1e-6 * p_bwd);
  EXPECT_GT(p_fwd, p_bwd);
  // During the ramp: p_case + (p_b - p_case) N / n_ramp, N = (theta - theta0) / 2 pi.
  const double th_r = -kPi + 2 * 2 * kPi + (-0.3 + kPi);  // phi = -0.3 rad again
  const double ramp = (th_r + kPi) / (2 * kPi) / 5;
  const double p_r = 0.63e5 + gas_torque(th_r, 300.0) / (-area * ds(th_r));
  EXPECT_NEAR(p_r, 0.63e5 + ramp * (map_at(-0.3 * 180 / kPi) - 0.63e5), 1e-6 * p_r);
}

TEST(Elements, PrescribedPressure) {
  const auto dir = std::filesystem::temp_directory_path() / "sprung_test_elements";
  std::filesystem::create_directories(dir);
  {
    std::ofstream f(dir / "p.csv");
    f << "time_s,pressure_bar\n0,0.63\n1,4.63\n";
  }
  Probe p = MakeProbe("[gas]\nmode = \"prescribed\"\np_case = \"0.63 bar\"\nfile = \"p.csv\"\n",
                      dir.string());
  p.y[state::kTheta] = -1.0;
  SliderCrankGeometry g;
  g.eccentricity = 0.00725;
  g.rod_length = 0.035;
  const double area = kPi * 0.025 * 0.025 / 4;
  // At t = 0.5 s: 2 bar above p_case.
  EXPECT_NEAR(p.Q(0.5)(6), -2e5 * area * EvalSliderCrank(g, -1.0).ds, 1e-9);
  // The gas force is internal: no force or moment on the block coordinates.
  EXPECT_NEAR(p.Q(0.5).head<6>().norm(), 0.0, 1e-15);
}

TEST(Elements, SpringAxialAndLateralForces) {
  Probe p = MakeProbe(
      "[[spring]]\npoint = \"[0, 0, 0] m\"\ninstalled_compression = \"2 mm\"\n"
      "axial = { type = \"linear\", k = \"5 N/mm\" }\nlateral = { type = \"linear\", k = \"3 N/mm\" }\n"
      "axial_damping = \"10 N s/m\"\n");
  p.y[state::kR + 0] = 0.001;   // lateral 1 mm in x
  p.y[state::kR + 2] = -0.001;  // 1 mm further compressed
  p.y[state::kV + 2] = -0.1;    // compressing at 0.1 m/s
  const Vector7d Q = p.Q();
  EXPECT_NEAR(Q(0), -3.0, 1e-12);             // -k_l d_l
  EXPECT_NEAR(Q(2), 5000 * 0.003 + 1.0, 1e-12);  // +f_a(c) n - c_a (n.v) n
}

TEST(Elements, TableSpringLawExtrapolatesLinearly) {
  const auto dir = std::filesystem::temp_directory_path() / "sprung_test_elements";
  std::filesystem::create_directories(dir);
  {
    std::ofstream f(dir / "law.csv");
    f << "deflection_mm,force_N\n-10,-60\n0,0\n10,50\n20,120\n";
  }
  Probe p = MakeProbe(
      "[[spring]]\npoint = \"[0, 0, 0] m\"\naxial = { type = \"table\", file = \"law.csv\" }\n"
      "lateral = { type = \"linear\", k = \"1 N/mm\" }\n",
      dir.string());
  p.y[state::kR + 2] = -0.015;  // 15 mm compression: 85 N
  EXPECT_NEAR(p.Q()(2), 85.0, 1e-9);
  p.y[state::kR + 2] = -0.025;  // beyond the table: slope 7 N/mm
  EXPECT_NEAR(p.Q()(2), 155.0, 1e-9);
}

TEST(Elements, StopperHuntCrossley) {
  Probe p = MakeProbe("[[stopper]]\ntype = \"planar\"\npoint = \"[0, 0, 0] m\"\nnormal = [0, 0, -1]\n"
                      "clearance = \"1 mm\"\nstiffness = \"1e8 N/m^1.5\"\nhunt_crossley_alpha = \"0.5 s/m\"\n");
  p.y[state::kR + 2] = -0.0005;
  EXPECT_EQ(p.Q()(2), 0.0);  // inside the clearance
  p.y[state::kR + 2] = -0.0015;  // 0.5 mm penetration
  p.y[state::kV + 2] = -0.2;     // approaching at 0.2 m/s
  const double x = 0.0005, f = 1e8 * std::pow(x, 1.5) * (1 + 1.5 * 0.5 * 0.2);
  EXPECT_NEAR(p.Q()(2), f, 1e-9 * f);  // pushes the block back up
}

}  // namespace
}  // namespace sprung
