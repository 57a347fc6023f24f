// Candidate effects for `sprung diagnose` (issue 7): [crank_unbalance] (an
// extra static unbalance rigidly on the crank), and the non-physical placebos
// [placebo_force] and [placebo_drift].
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

#include "rig.h"
#include "sprung/dynamics.h"
#include "sprung/equilibrium.h"
#include "sprung/errors.h"
#include "sprung/simulation.h"
#include "sprung/state.h"
#include "sprung/constants.h"

namespace sprung {
namespace {

using sprung::kPi;
using test::ModelFromToml;
using test::RigOptions;
using test::RigToml;

// A state with the block at rest in the reference pose, crank at theta with speed W.
std::vector<double> BlockAtRest(const Model& model, double theta, double W) {
  std::vector<double> y(model.NumStates(), 0.0);
  y[state::kQuat] = 1.0;
  y[state::kTheta] = theta;
  y[state::kOmegaCrank] = W;
  return y;
}

std::string ExpectInputError(const std::string& toml) {
  try {
    ModelFromToml(toml);
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError for the case";
  return "";
}

TEST(CrankUnbalance, AddsVectoriallyToTheCrankUnbalance) {
  RigOptions o;
  o.unbalance = 2e-4;  // at 180 deg (counterweight side)
  o.extra = "[crank_unbalance]\nmass_radius = \"100 g mm\"\nphase = \"90 deg\"\n";
  const auto model = ModelFromToml(RigToml(o));
  const CrankPart& c = model->parts().crank;
  EXPECT_NEAR(c.unbalance, std::hypot(2e-4, 1e-4), 1e-15);
  EXPECT_NEAR(c.unbalance_angle, std::atan2(1e-4, -2e-4), 1e-12);
  // Mass and inertia of the crank are unchanged (mass redistribution).
  EXPECT_EQ(c.mass, 0.75);
  EXPECT_EQ(c.inertia_polar, 0.00025);

  // Off unless present / enabled.
  o.extra = "[crank_unbalance]\nenabled = false\nmass_radius = \"100 g mm\"\n";
  EXPECT_EQ(ModelFromToml(RigToml(o))->parts().crank.unbalance, 2e-4);
}

// With the block held fixed and the crank at constant speed W, the force the
// crank bearing must take is the inertial reaction of the unbalance: the
// crank pushes the block with m e W^2 outwards along theta + phase, and the
// moment about the block origin is that force applied on the crank axis at
// the crank CG height. The crank equation gets nothing (constant speed).
TEST(CrankUnbalance, RotatingForceOnAFixedBlockIsMeOmegaSquared) {
  CaseFile base = CaseFile::Load(test::HouseholdCase());
  CaseFile with = base;
  const double me = 3.5e-4, phase = 0.7;  // kg m, rad
  with.SetString("crank_unbalance.mass_radius", "350 g mm", /*create=*/true);
  with.SetString("crank_unbalance.phase", std::to_string(phase) + " rad", true);
  const auto m0 = BuildModel(base);
  const auto m1 = BuildModel(with);
  DynamicsWorkspace ws0(*m0), ws1(*m1);
  const CrankPart& c = m1->parts().crank;
  double worst_force = 0.0, worst_moment = 0.0, worst_crank = 0.0;
  for (double W : {50.0, 300.0}) {
    for (double theta : {-3.0, -1.0, 0.0, 0.4, 2.5, 9.0}) {
      const std::vector<double> y = BlockAtRest(*m1, theta, W);
      Kinematics k0, k1;
      ComputeKinematics(*m0, 0.0, y.data(), k0);
      ComputeKinematics(*m1, 0.0, y.data(), k1);
      Matrix7d M0, M1;
      Vector7d h0, h1;
      ws0.MassMatrixAndBias(k0, M0, h0);
      ws1.MassMatrixAndBias(k1, M1, h1);
      // Held fixed (udot = 0): the supports supply Q = h, so the crank exerts -h.
      const Vector7d on_block = -(h1 - h0);
      const Eigen::Vector3d F =
          me * W * W * Eigen::Vector3d(std::cos(theta + phase), std::sin(theta + phase), 0.0);
      const Eigen::Vector3d lever = c.axis_point + Eigen::Vector3d(0, 0, c.cg_height);
      worst_force = std::max(worst_force, (on_block.head<3>() - F).norm() / F.norm());
      worst_moment = std::max(worst_moment, (on_block.segment<3>(3) - lever.cross(F)).norm() /
                                                (lever.norm() * F.norm()));
      worst_crank = std::max(worst_crank, std::abs(on_block(6)) / (F.norm() * 1e-3));
      // The mass matrix stays symmetric positive definite.
      EXPECT_LT((M1 - M1.transpose()).cwiseAbs().maxCoeff(), 1e-15);
    }
  }
  EXPECT_LT(worst_force, 1e-9) << "rotating force against m e Omega^2";
  EXPECT_LT(worst_moment, 1e-9);
  EXPECT_LT(worst_crank, 1e-9);
  std::printf("crank_unbalance: rotating force rel. error %.2e, moment %.2e\n", worst_force,
              worst_moment);
}

// The same force in motion: a block on stiff lateral springs (no gravity, no
// piston mass, everything in the springs' plane through the crank axis)
// released on its steady orbit circles with radius X = m e W^2 / (K - M W^2)
// (M = m_b + m_c, K = 4 k_l) and the springs carry K X; the crank keeps its
// speed exactly.
TEST(CrankUnbalance, SteadyOrbitOnStiffSpringsMatchesClosedForm) {
  const double kl = 1e5, W = 150.0, me = 3e-4, phase = 0.3, theta0 = 0.5;
  std::string toml =
      "[block]\nmass = \"3.8 kg\"\ncg = \"[0, 0, 0] m\"\n"
      "inertia = \"[[0.011, 0, 0], [0, 0.013, 0], [0, 0, 0.010]] kg m^2\"\n"
      "[crank]\nmass = \"0.75 kg\"\ncg_height = \"0 m\"\n"
      "inertia_transverse = \"0.0004 kg m^2\"\ninertia_polar = \"0.00025 kg m^2\"\n"
      "[slider_crank]\neccentricity = \"7.25 mm\"\nrod_length = \"35 mm\"\nbore = \"25 mm\"\n"
      "reciprocating_mass = \"0 kg\"\n"
      "[simulation]\nt_end = \"0.2 s\"\n[gravity]\nenabled = false\n"
      "[spring_law]\naxial = { type = \"linear\", k = \"1e5 N/m\" }\n"
      "lateral = { type = \"linear\", k = \"1e5 N/m\" }\n"
      "[crank_unbalance]\nmass_radius = \"3e-4 kg m\"\nphase = \"0.3 rad\"\n";
  for (int i = 0; i < 4; ++i)
    toml += "[[spring]]\npoint = \"[" + std::to_string(i % 3 == 0 ? 0.06 : -0.06) + ", " +
            std::to_string(i < 2 ? 0.055 : -0.055) + ", 0] m\"\n";
  const auto model = ModelFromToml(toml);
  const double M = 3.8 + 0.75, K = 4 * kl;
  const double X = me * W * W / (K - M * W * W);
  std::vector<double> y = BlockAtRest(*model, theta0, W);
  const double a0 = theta0 + phase;
  y[state::kR] = X * std::cos(a0);
  y[state::kR + 1] = X * std::sin(a0);
  y[state::kV] = -X * W * std::sin(a0);
  y[state::kV + 1] = X * W * std::cos(a0);
  DynamicsWorkspace ws(*model), probe(*model);
  ModelOde ode(*model, ws);
  IntegratorOptions io;
  io.rtol = 1e-10;
  io.atol_scale = 1e-10;
  double worst_r = 0.0, worst_f = 0.0, worst_w = 0.0;
  const auto r = Integrate(ode, 0.0, 0.2, y, {}, io, [&](double t, const double* yy) {
    Kinematics k;
    ComputeKinematics(*model, t, yy, k);
    ForceAccumulator f;
    probe.GeneralisedForces(k, yy, f, nullptr);
    worst_r = std::max(worst_r, std::abs(std::hypot(k.r.x(), k.r.y()) - X) / X);
    worst_f = std::max(worst_f, std::abs(f.SuspensionForce().norm() - K * X) / (K * X));
    worst_w = std::max(worst_w, std::abs(k.Omega - W) / W);
    return true;
  });
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_LT(worst_r, 1e-5) << "orbit radius against m e W^2 / (K - M W^2)";
  EXPECT_LT(worst_f, 1e-5) << "spring force against K X";
  EXPECT_LT(worst_w, 1e-7);
  EXPECT_GT(y[state::kTheta] - theta0, 29.0);  // 0.2 s at 150 rad/s
  std::printf("crank_unbalance orbit: X = %.4g um, radius err %.2e, force err %.2e\n", X * 1e6,
              worst_r, worst_f);
}

// model.md 8.3 with the candidate on: energy still conserved.
TEST(CrankUnbalance, EnergyIsConservedWithoutDissipation) {
  RigOptions o;
  o.spring_z = -0.085;  // couples tilt and translation
  o.extra = "[crank_unbalance]\nmass_radius = \"300 g mm\"\nphase = \"45 deg\"\n";
  const auto model = ModelFromToml(RigToml(o));
  const Equilibrium eq = SolveEquilibrium(*model);
  ASSERT_TRUE(eq.ok) << eq.message;
  std::vector<double> y = eq.y;
  y[state::kR + 0] += 0.002;
  y[state::kR + 2] += 0.003;
  y[state::kOmegaCrank] = 300.0;
  y[state::kOmegaBlock + 2] = 0.5;
  DynamicsWorkspace ws(*model), probe(*model);
  ModelOde ode(*model, ws);
  const double e0 = ws.KineticEnergy(0, y.data()) + ws.PotentialEnergy(0, y.data());
  const double scale = ws.KineticEnergy(0, y.data());
  IntegratorOptions io;
  io.rtol = 1e-11;
  io.atol_scale = 1e-11;
  double worst = 0.0, rmax = 0.0;
  const auto r = Integrate(ode, 0.0, 2.0, y, {}, io, [&](double t, const double* yy) {
    const double e = probe.KineticEnergy(t, yy) + probe.PotentialEnergy(t, yy);
    worst = std::max(worst, std::abs(e - e0) / scale);
    rmax = std::max(rmax, std::abs(yy[state::kR + 1] - eq.y[state::kR + 1]));
    return true;
  });
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_LT(worst, 1e-6) << "relative energy drift over 2 s";
  EXPECT_GT(rmax, 1e-5);  // the unbalance shook the block sideways
  std::printf("crank_unbalance: relative energy drift over 2 s %.2e\n", worst);
}

TEST(CrankUnbalance, BadInputsAreRefusedWithTheKey) {
  RigOptions o;
  o.extra = "[crank_unbalance]\nmass_radius = \"-1 g mm\"\n";
  EXPECT_NE(ExpectInputError(RigToml(o)).find("crank_unbalance.mass_radius"), std::string::npos);
  o.extra = "[crank_unbalance]\nmass_radius = \"1 g\"\n";
  EXPECT_NE(ExpectInputError(RigToml(o)).find("mass_radius"), std::string::npos);
  o.extra = "[crank_unbalance]\nmass_radius = \"1 g mm\"\nphase = 30\n";
  EXPECT_NE(ExpectInputError(RigToml(o)).find("phase"), std::string::npos);
  o.extra = "[crank_unbalance]\nmass_radius = \"1 g mm\"\nphaze = \"30 deg\"\n";
  EXPECT_NE(ExpectInputError(RigToml(o)).find("phaze"), std::string::npos);
  o.extra = "[crank_unbalance]\nphase = \"30 deg\"\n";
  EXPECT_NE(ExpectInputError(RigToml(o)).find("mass_radius"), std::string::npos);
}

// Evaluates an element's generalised forces and its first output at a state.
struct ElementEval {
  Vector7d Q;
  double out0 = 0.0;
};
ElementEval Evaluate(const Model& model, const ForceElement& e, double t,
                     const std::vector<double>& y) {
  Kinematics k;
  ComputeKinematics(model, t, y.data(), k);
  ForceAccumulator f;
  const ElementContext ctx{model, k};
  e.AddForces(ctx, {}, f, {});
  double out[1] = {0.0};
  e.Outputs(ctx, {}, out);
  return {f.Q(), out[0]};
}

std::vector<double> TiltedState(const Model& model) {
  std::vector<double> y(model.NumStates(), 0.0);
  const Eigen::Quaterniond q = RotationVectorToQuaternion({0.05, -0.02, 0.1});
  y[state::kQuat] = q.w(), y[state::kQuat + 1] = q.x(), y[state::kQuat + 2] = q.y(),
  y[state::kQuat + 3] = q.z();
  y[state::kR] = 0.001;
  return y;
}

TEST(PlaceboForce, SeededUnitRmsForceAtTheBlockCgAlongAFixedDirection) {
  CaseFile file = CaseFile::Load(test::HouseholdCase());
  file.SetString("placebo_force.amplitude", "2.5 N", true);
  file.Set("placebo_force.direction", "[1, 0, 1]", true);
  file.Set("placebo_force.seed", "7", true);
  const auto model = BuildModel(file);
  const ForceElement* e = model->FindElementByType("placebo_force");
  ASSERT_NE(e, nullptr);
  const std::vector<double> y = TiltedState(*model);
  Kinematics k;
  ComputeKinematics(*model, 0.0, y.data(), k);
  const Eigen::Vector3d n = Eigen::Vector3d(1, 0, 1).normalized();
  const Eigen::Vector3d cgS = k.A * model->parts().block.cg;  // lever in S
  // Zero at t = 0 (equilibrium untouched); then force a s(t) n at the CG.
  EXPECT_EQ(Evaluate(*model, *e, 0.0, y).Q.norm(), 0.0);
  double sum2 = 0.0, peak = 0.0;
  const int n_samples = 200000;
  const double dt = 5e-4;  // 100 s at 2 kHz
  for (int i = 0; i < n_samples; ++i) {
    const double t = i * dt;
    const ElementEval ev = Evaluate(*model, *e, t, y);
    const double s = ev.out0 / 2.5;
    sum2 += s * s;
    peak = std::max(peak, std::abs(s));
    if (i % 997 == 0) {
      EXPECT_LT((ev.Q.head<3>() - ev.out0 * n).norm(), 1e-12 * (1 + std::abs(ev.out0)));
      // Moment in B axes of the force at the CG: A^T (A c_b x F).
      EXPECT_LT((ev.Q.segment<3>(3) - k.A.transpose() * cgS.cross(ev.out0 * n)).norm(), 1e-12);
      EXPECT_EQ(ev.Q(6), 0.0);
    }
  }
  const double rms = std::sqrt(sum2 / n_samples);
  EXPECT_NEAR(rms, 1.0, 0.05) << "unit RMS over 100 s";
  EXPECT_GT(peak, 1.5);  // a random-looking signal, not a constant
  // Deterministic for a seed, different for another.
  const auto same = BuildModel(file);
  file.Set("placebo_force.seed", "8");
  const auto other = BuildModel(file);
  const ForceElement* e1 = same->FindElementByType("placebo_force");
  const ForceElement* e2 = other->FindElementByType("placebo_force");
  double diff_same = 0.0, diff_other = 0.0;
  for (double t = 0.1; t < 1.0; t += 0.01) {
    const double f0 = Evaluate(*model, *e, t, y).out0;
    diff_same = std::max(diff_same, std::abs(Evaluate(*same, *e1, t, y).out0 - f0));
    diff_other = std::max(diff_other, std::abs(Evaluate(*other, *e2, t, y).out0 - f0));
  }
  EXPECT_EQ(diff_same, 0.0);
  EXPECT_GT(diff_other, 0.5);
  // Band limit: the power above 40 Hz is nil. Check it through the smoothness
  // of the signal: |ds/dt| <= 2 pi 40 Hz sum |a_i| = 2 pi 40 * 20/sqrt(10).
  double dmax = 0.0;
  for (double t = 0.2; t < 5.0; t += 1e-4)
    dmax = std::max(dmax, std::abs(Evaluate(*model, *e, t + 1e-6, y).out0 -
                                   Evaluate(*model, *e, t - 1e-6, y).out0) /
                              (2e-6 * 2.5));
  EXPECT_LT(dmax, 2 * kPi * 40 * 20 / std::sqrt(10.0));
  std::printf("placebo_force: RMS over 100 s %.4f, peak %.3f\n", rms, peak);
}

TEST(PlaceboForce, EquilibriumIsUnchangedAndASimulationRuns) {
  RigOptions o;
  o.t_end = 0.3;
  o.extra = "[sensor]\npoint = \"[0, 0, 0] m\"\n";
  const auto m0 = ModelFromToml(RigToml(o));
  o.extra += "[placebo_force]\namplitude = \"3 N\"\nseed = 3\n";
  const auto m1 = ModelFromToml(RigToml(o));
  const Equilibrium e0 = SolveEquilibrium(*m0), e1 = SolveEquilibrium(*m1);
  ASSERT_TRUE(e0.ok && e1.ok);
  EXPECT_LT((e0.r - e1.r).norm(), 1e-12);
  SimulationOptions so;
  const SimulationResult r0 = Simulate(*m0, so), r1 = Simulate(*m1, so);
  ASSERT_TRUE(r0.ok && r1.ok) << r1.message;
  // The default direction is y: the block now moves sideways.
  EXPECT_LT(r0.Get("sensor_start_pp_y_mm"), 1e-6);
  EXPECT_GT(r1.Get("sensor_start_pp_y_mm"), 0.05);
  std::printf("placebo_force 3 N RMS: sensor y peak-to-peak %.4f mm (without: %.2e mm)\n",
              r1.Get("sensor_start_pp_y_mm"), r0.Get("sensor_start_pp_y_mm"));
}

TEST(PlaceboDrift, ForceGrowsLinearlyInTime) {
  RigOptions o;
  o.extra = "[placebo_drift]\namplitude = \"0.8 N/s\"\ndirection = [0, 0, -2]\n";
  const auto model = ModelFromToml(RigToml(o));
  const ForceElement* e = model->FindElementByType("placebo_drift");
  ASSERT_NE(e, nullptr);
  const std::vector<double> y = TiltedState(*model);
  for (double t : {0.0, 0.3, 1.7}) {
    const ElementEval ev = Evaluate(*model, *e, t, y);
    EXPECT_LT((ev.Q.head<3>() - Eigen::Vector3d(0, 0, -0.8 * t)).norm(), 1e-15);
    EXPECT_NEAR(ev.out0, 0.8 * t, 1e-15);
  }
  // F(0) = 0: the static equilibrium is that of the case without the placebo.
  RigOptions o0;
  const Equilibrium e0 = SolveEquilibrium(*ModelFromToml(RigToml(o0)));
  const Equilibrium e1 = SolveEquilibrium(*model);
  ASSERT_TRUE(e0.ok && e1.ok);
  EXPECT_LT((e0.r - e1.r).norm(), 1e-12);
}

TEST(Placebos, BadInputsAreRefusedWithTheKey) {
  RigOptions o;
  o.extra = "[placebo_force]\namplitude = \"3 N\"\ndirection = [0, 0, 0]\n";
  EXPECT_NE(ExpectInputError(RigToml(o)).find("direction"), std::string::npos);
  o.extra = "[placebo_force]\namplitude = \"3 N\"\nseed = -1\n";
  EXPECT_NE(ExpectInputError(RigToml(o)).find("seed"), std::string::npos);
  o.extra = "[placebo_force]\namplitude = \"3 N\"\nseed = 1.5\n";
  EXPECT_NE(ExpectInputError(RigToml(o)).find("seed"), std::string::npos);
  o.extra = "[placebo_force]\namplitude = \"3 N/s\"\n";
  EXPECT_NE(ExpectInputError(RigToml(o)).find("amplitude"), std::string::npos);
  o.extra = "[placebo_drift]\namplitude = \"3 N\"\n";
  EXPECT_NE(ExpectInputError(RigToml(o)).find("amplitude"), std::string::npos);
  o.extra = "[placebo_drift]\namplitude = \"3 N/s\"\nfrequency = \"3 Hz\"\n";
  EXPECT_NE(ExpectInputError(RigToml(o)).find("frequency"), std::string::npos);
}

}  // namespace
}  // namespace sprung
