// Equations of motion: mass matrix, energy (model.md 8.3), momentum (8.4),
// and point accelerations.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <random>

#include "elements/linear_forces.h"
#include "rig.h"
#include "sprung/dynamics.h"
#include "sprung/equilibrium.h"
#include "sprung/simulation.h"
#include "sprung/state.h"

namespace sprung {
namespace {

using test::ModelFromToml;
using test::RigOptions;
using test::RigToml;

std::vector<double> RandomState(const Model& model, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<double> y(model.NumStates(), 0.0);
  for (int i = 0; i < 3; ++i) y[state::kR + i] = 0.01 * u(rng);
  Eigen::Quaterniond q(1.0, 0.3 * u(rng), 0.3 * u(rng), 0.3 * u(rng));
  q.normalize();
  y[state::kQuat] = q.w();
  y[state::kQuat + 1] = q.x();
  y[state::kQuat + 2] = q.y();
  y[state::kQuat + 3] = q.z();
  y[state::kTheta] = 4 * u(rng);
  for (int i = 0; i < 3; ++i) y[state::kV + i] = 0.2 * u(rng);
  for (int i = 0; i < 3; ++i) y[state::kOmegaBlock + i] = 3 * u(rng);
  y[state::kOmegaCrank] = 300 * u(rng);
  return y;
}

TEST(Dynamics, FastMassMatrixEqualsReferenceDerivation) {
  RigOptions o;
  o.unbalance = 2e-4;
  o.pin_offset = 0.002;
  const auto model = ModelFromToml(RigToml(o));
  const auto household = LoadModel(test::HouseholdCase());
  std::mt19937 rng(42);
  for (const Model* m : {model.get(), household.get()}) {
    DynamicsWorkspace ws(*m);
    for (int trial = 0; trial < 50; ++trial) {
      const std::vector<double> y = RandomState(*m, rng);
      Kinematics k;
      ComputeKinematics(*m, 0.0, y.data(), k);
      Matrix7d M1, M2;
      Vector7d h1, h2;
      ws.MassMatrixAndBias(k, M1, h1);
      MassMatrixAndBiasReference(*m, k, M2, h2);
      EXPECT_LT((M1 - M2).cwiseAbs().maxCoeff(), 1e-14 * M2.cwiseAbs().maxCoeff());
      EXPECT_LT((h1 - h2).cwiseAbs().maxCoeff(), 1e-12 * (1 + h2.cwiseAbs().maxCoeff()));
      EXPECT_LT((M1 - M1.transpose()).cwiseAbs().maxCoeff(), 1e-15);
      Eigen::SelfAdjointEigenSolver<Matrix7d> es(M1);
      EXPECT_GT(es.eigenvalues().minCoeff(), 0.0);
    }
  }
}

// The free-crank right-hand side solves the equations reduced to the system
// CG (dynamics.cpp SolveFreeCrank: the inertia about the CG from constants of
// the model, gravity as the CG's acceleration): its accelerations equal the
// reference mass matrix' solve M^-1 (Q - h) with the elements' forces and
// gravity, at random states of the household case, of a rig with every
// offset the reduction folds (block CG and products of inertia, crank axis
// point, CG height and unbalance angle, pin offset and height, motor and
// friction torques), and of that rig without gravity.
TEST(Dynamics, RhsMatchesReferenceEquations) {
  RigOptions o;
  o.unbalance = 3e-4;
  o.pin_offset = 0.002;
  o.motor = true;
  o.friction = true;
  o.tube = true;
  std::string toml = RigToml(o);
  const auto replace = [&](const std::string& from, const std::string& to) {
    const std::size_t at = toml.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    toml.replace(at, from.size(), to);
  };
  replace("cg = \"[0, 0, 0] m\"", "cg = \"[0.012, -0.004, -0.045] m\"");
  replace("[[0.011, 0, 0], [0, 0.013, 0], [0, 0, 0.010]]",
          "[[0.011, 0.0003, 0.0005], [0.0003, 0.013, -0.0002], [0.0005, -0.0002, 0.010]]");
  replace("cg_height = \"0 m\"", "cg_height = \"-0.04 m\"\naxis_point = \"[0.004, -0.003, 0.01] m\"");
  replace("unbalance_angle = \"180 deg\"", "unbalance_angle = \"150 deg\"");
  replace("bore = ", "pin_height = \"0.003 m\"\nbore = ");
  const auto rig = ModelFromToml(toml);
  o.gravity = false;
  std::string toml_no_g = toml;
  toml_no_g.replace(toml_no_g.find("enabled = true"), 14, "enabled = false");
  const auto rig_no_g = ModelFromToml(toml_no_g);
  const auto household = LoadModel(test::HouseholdCase());
  std::mt19937 rng(11);
  for (const Model* m : {household.get(), rig.get(), rig_no_g.get()}) {
    DynamicsWorkspace ws(*m), ref_ws(*m);
    for (int trial = 0; trial < 40; ++trial) {
      const std::vector<double> y = RandomState(*m, rng);
      const double t = 0.3;
      std::vector<double> ydot(m->NumStates());
      ws.Rhs(t, y.data(), ydot.data());
      Kinematics k;
      ComputeKinematics(*m, t, y.data(), k);
      Matrix7d M;
      Vector7d h;
      MassMatrixAndBiasReference(*m, k, M, h);
      ForceAccumulator f;
      ref_ws.GeneralisedForces(k, y.data(), f, nullptr);
      const Vector7d udot = M.ldlt().solve(f.Q() - h);
      const double scale = udot.cwiseAbs().maxCoeff();
      ASSERT_GT(scale, 1.0);
      for (int i = 0; i < state::kNumSpeeds; ++i)
        EXPECT_NEAR(ydot[state::kV + i], udot(i), 1e-11 * scale) << "trial " << trial << " i " << i;
      EXPECT_LT((ws.accelerations() - udot).cwiseAbs().maxCoeff(), 1e-11 * scale);
    }
  }
}

// The right-hand side evaluates the linear springs in closed form from sums
// built once per workspace (elements/linear_forces.h, grouped by axis), not
// through the elements: its generalised forces and suspension force equal the
// elements' own AddForces at random states, for two axes (one tilted), an
// installed compression, damping and a nonlinear spring beside them (which
// stays an element); the household's isotropic discharge tube is compiled
// with them (an anisotropic one stays an element).
TEST(Dynamics, LinearSpringTableEqualsElementForces) {
  RigOptions o;
  o.springs = false;
  o.unbalance = 2e-4;
  o.extra = R"(
[[spring]]
point = "[60, 55, -85] mm"
axis = [0.2, -0.1, 1]
installed_compression = "3 mm"
axial = { type = "linear", k = "5000 N/m" }
lateral = { type = "linear", k = "3500 N/m" }
axial_damping = "5 N s/m"
lateral_damping = "4 N s/m"
[[spring]]
point = "[-60, 55, -85] mm"
axis = [1, 0, 0]
installed_compression = "-1 mm"
axial = { type = "linear", k = "2000 N/m" }
lateral = { type = "linear", k = "7000 N/m" }
axial_damping = "1 N s/m"
[[spring]]
point = "[0, -55, -85] mm"
axis = [0, 0, 1]
installed_compression = "2 mm"
axial = { type = "exponential", k0 = "4000 N/m", kB = "8000 N/m", xB = "5 mm" }
lateral = { type = "linear", k = "3500 N/m" }
[discharge_tube]
point = "[-20, 50, 0] mm"
k_translational = "[1500, 1200, 1800] N/m"
c_translational = "1 N s/m"
k_rotational = "0.5 N m/rad"
c_rotational = "0.001 N m s/rad"
)";
  const auto model = ModelFromToml(RigToml(o));
  const auto household = LoadModel(test::HouseholdCase());
  std::mt19937 rng(7);
  for (const Model* m : {model.get(), household.get()}) {
    int n_linear = 0, n_tube = 0;
    std::vector<detail::LinearSpring> springs;
    double k_rot = 0.0, c_rot = 0.0;
    for (const auto& e : m->elements()) {
      if (detail::LinearSpringOf(*e, springs)) ++n_linear;
      if (detail::LinearTubeOf(*e, springs, k_rot, c_rot)) ++n_tube;
    }
    EXPECT_EQ(n_linear, m == model.get() ? 2 : 4);
    // The household's isotropic discharge tube is compiled with the springs
    // (its translational part as a spring with k_axial = k_lateral, its
    // rotational part beside them); the rig's anisotropic one stays an element.
    EXPECT_EQ(n_tube, m == model.get() ? 0 : 1);
    if (m == household.get()) {
      EXPECT_EQ(k_rot, 0.5);    // N m/rad, the case's k_rotational
      EXPECT_EQ(c_rot, 0.001);  // N m s/rad
      // Its Kloss motor and bearing friction are compiled too (their torques
      // are in the comparison below: the motor is on at t = 0.5 s).
      int n_motor = 0, n_friction = 0;
      for (const auto& e : m->elements()) {
        detail::KlossMotorLaw motor;
        detail::BearingFrictionLaw friction;
        if (detail::KlossMotorOf(*e, motor)) {
          ++n_motor;
          EXPECT_EQ(motor.t_b, 1.0);  // N m, the case's breakdown_torque
          EXPECT_EQ(motor.s_b, 0.3);
        }
        if (detail::BearingFrictionOf(*e, friction)) {
          ++n_friction;
          EXPECT_EQ(friction.t_c, 0.01);  // N m, the case's coulomb
        }
      }
      EXPECT_EQ(n_motor, 1);
      EXPECT_EQ(n_friction, 1);
    }
    DynamicsWorkspace ws(*m);
    for (int trial = 0; trial < 20; ++trial) {
      const std::vector<double> y = RandomState(*m, rng);
      Kinematics k;
      ComputeKinematics(*m, 0.5, y.data(), k);
      ForceAccumulator table, direct;
      ws.GeneralisedForces(k, y.data(), table, nullptr);
      direct.Reset();
      const ElementContext ctx{*m, k};
      for (std::size_t i = 0; i < m->elements().size(); ++i) {
        const auto& e = m->elements()[i];
        std::vector<double> xdot(e->NumStates());
        e->AddForces(ctx, std::span<const double>(y.data() + m->StateOffset(i), e->NumStates()),
                     direct, xdot);
      }
      const double scale = 1.0 + direct.Q().cwiseAbs().maxCoeff();
      EXPECT_LT((table.Q() - direct.Q()).cwiseAbs().maxCoeff(), 1e-12 * scale);
      EXPECT_LT((table.SuspensionForce() - direct.SuspensionForce()).cwiseAbs().maxCoeff(),
                1e-12 * scale);
      EXPECT_GT(direct.SuspensionForce().norm(), 1.0);  // the springs are loaded
    }
  }
}

// model.md 8.3: no damping, no motor, no gas, no friction; crank spinning
// freely; block released off equilibrium: kinetic + spring + gravity energy
// constant to better than 1e-6 relative over 2 s.
TEST(Dynamics, EnergyIsConservedWithoutDissipation) {
  RigOptions o;
  o.unbalance = 2e-4;   // an unbalanced crank shakes the block
  o.spring_z = -0.085;  // springs below the CG: couples tilt and translation
  const auto model = ModelFromToml(RigToml(o));
  Equilibrium eq = SolveEquilibrium(*model);
  ASSERT_TRUE(eq.ok) << eq.message;
  std::vector<double> y = eq.y;
  y[state::kR + 0] += 0.002;
  y[state::kR + 2] += 0.003;
  const Eigen::Quaterniond q =
      Eigen::Quaterniond(y[3], y[4], y[5], y[6]) * RotationVectorToQuaternion({0.01, -0.02, 0.03});
  y[3] = q.w(), y[4] = q.x(), y[5] = q.y(), y[6] = q.z();
  y[state::kOmegaCrank] = 300.0;
  y[state::kOmegaBlock + 2] = 0.5;

  DynamicsWorkspace ws(*model);
  ModelOde ode(*model, ws);
  const double e0 = ws.KineticEnergy(0, y.data()) + ws.PotentialEnergy(0, y.data());
  const double scale = ws.KineticEnergy(0, y.data());
  IntegratorOptions io;
  io.method = IntegratorOptions::Method::kArkodeDp5;
  io.rtol = 1e-11;
  io.atol_scale = 1e-11;
  double worst = 0.0;
  DynamicsWorkspace probe(*model);
  const auto r = Integrate(ode, 0.0, 2.0, y, {}, io, [&](double t, const double* yy) {
    const double e = probe.KineticEnergy(t, yy) + probe.PotentialEnergy(t, yy);
    worst = std::max(worst, std::abs(e - e0) / scale);
    return true;
  });
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_LT(worst, 1e-6) << "relative energy drift over 2 s";
  // The block really moved and the crank really turned.
  EXPECT_GT(y[state::kTheta] - eq.y[state::kTheta], 500.0);
}

// model.md 8.4: springs, tube and gravity off: linear momentum and angular
// momentum about the system CG stay constant while the crank spins.
TEST(Dynamics, MomentumIsConservedWithoutExternalForces) {
  RigOptions o;
  o.springs = false;
  o.gravity = false;
  o.unbalance = 3e-4;
  o.pin_offset = 0.002;
  o.motor = true;     // internal torques (motor, friction) do not change momentum
  o.friction = true;
  o.t_end = 0.5;
  const auto model = ModelFromToml(RigToml(o));
  DynamicsWorkspace ws(*model);
  ModelOde ode(*model, ws);
  std::vector<double> y(model->NumStates(), 0.0);
  y[state::kQuat] = 1.0;
  y[state::kTheta] = -3.0;
  y[state::kOmegaCrank] = 100.0;
  y[state::kV + 1] = 0.01;
  y[state::kOmegaBlock + 0] = 0.2;
  Eigen::Vector3d p0, l0;
  ws.Momentum(0.0, y.data(), p0, l0);
  IntegratorOptions io;
  io.rtol = 1e-11;
  io.atol_scale = 1e-11;
  double dp = 0, dl = 0;
  DynamicsWorkspace probe(*model);
  const auto r = Integrate(ode, 0.0, 0.5, y, model->DiscontinuityTimes(), io,
                           [&](double t, const double* yy) {
                             Eigen::Vector3d p, l;
                             probe.Momentum(t, yy, p, l);
                             dp = std::max(dp, (p - p0).norm());
                             dl = std::max(dl, (l - l0).norm());
                             return true;
                           });
  ASSERT_TRUE(r.ok) << r.message;
  // Scales: p ~ m_c u_c/m_c * Omega ~ 0.03 kg m/s; L ~ I_cp Omega ~ 0.025 kg m^2/s.
  EXPECT_LT(dp, 1e-9);
  EXPECT_LT(dl, 1e-9);
  // The motor accelerated the crank (so something happened).
  EXPECT_GT(y[state::kOmegaCrank], 150.0);
}

// The sensor point's acceleration against the second difference of its position.
TEST(Dynamics, PointAccelerationMatchesSecondDifferenceOfPosition) {
  CaseFile file = CaseFile::Load(test::HouseholdCase());
  file.Set("simulation.t_end", "\"0.3 s\"");
  file.Set("motor.t_off", "\"0.25 s\"");
  file.Set("responses.steady_window", "\"0.05 s\"");
  const auto model = BuildModel(file);
  SimulationOptions opt;
  opt.integrator.rtol = 1e-10;
  opt.integrator.atol_scale = 1e-10;
  opt.time_series = true;
  opt.output_rate_hz = 10000.0;
  const SimulationResult r = Simulate(*model, opt);
  ASSERT_TRUE(r.ok) << r.message;
  const double h = 1e-4;
  for (char ax : {'x', 'y', 'z'}) {
    const auto& d = r.series[std::string("sensor_d_") + ax + "_mm"];
    const auto& a = r.series[std::string("sensor_a_") + ax + "_m_s2"];
    double amax = 0, err = 0;
    const auto& t = r.series["t_s"];
    for (std::size_t i = 1; i + 1 < d.size(); ++i) {
      // The motor switches at t_on and t_off: the acceleration jumps there.
      bool near_jump = false;
      for (double tj : {model->simulation().t_on, model->simulation().t_off})
        near_jump |= std::abs(t[i] - tj) < 1.5 * h;
      if (near_jump) continue;
      const double fd = (d[i + 1] - 2 * d[i] + d[i - 1]) * 1e-3 / (h * h);
      amax = std::max(amax, std::abs(a[i]));
      err = std::max(err, std::abs(fd - a[i]));
    }
    // Truncation (h w)^2/12 of the highest crank harmonics: ~1 % of the peak.
    EXPECT_LT(err, 0.02 * amax) << "axis " << ax << " peak " << amax;
    EXPECT_GT(amax, 0.1);
  }
}

}  // namespace
}  // namespace sprung
