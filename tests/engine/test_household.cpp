// The reference household case end to end: a start, a steady run, a stop that
// ends at rest, and the convergence criterion of model.md section 8.6.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "rig.h"
#include "sprung/dynamics.h"
#include "sprung/equilibrium.h"
#include "sprung/simulation.h"
#include "sprung/state.h"
#include "sprung/constants.h"

namespace sprung {
namespace {

using sprung::kPi;

TEST(Household, StartRunStop) {
  const auto model = LoadModel(test::HouseholdCase());
  SimulationOptions opt;
  const SimulationResult r = Simulate(*model, opt);
  ASSERT_TRUE(r.ok) << r.message;
  // Steady speed below synchronous (3000 rpm) at the slip the load demands.
  const double n = r.Get("crank_speed_steady_rpm");
  EXPECT_GT(n, 2700.0);
  EXPECT_LT(n, 3000.0);
  // Kloss: the mean load torque (friction + gas) sets the slip:
  // T = 2 T_b s s_b / (s^2 + s_b^2) with T_b = 1 N m, s_b = 0.3.
  EXPECT_GT(r.Get("t95_s"), 0.01);
  EXPECT_LT(r.Get("t95_s"), 0.5);
  EXPECT_NEAR(r.Get("p_cyl_max_bar"), 7.6, 1e-6);  // the map's discharge plateau
  // The start shakes the unit harder than steady running.
  EXPECT_GT(r.Get("sensor_start_steady_ratio_x"), 1.5);
  EXPECT_GT(r.Get("sensor_start_steady_ratio_y"), 1.5);
  // The crank rocks backwards after the stop (gas re-expansion).
  EXPECT_LT(r.Get("crank_speed_min_after_stop_rpm"), 0.0) << "the crank rocks backwards";
  // Spring force about a quarter of the weight, plus dynamics.
  EXPECT_GT(r.Get("spring_force_max_N"), 45.18 / 4);
  EXPECT_LT(r.Get("spring_force_max_N"), 45.18);
  EXPECT_GT(r.Get("shell_force_rms_N"), 0.0);
  // Peak displacements of a household unit: below a few mm.
  EXPECT_GT(r.Get("sensor_start_pp_y_mm"), 0.1);
  EXPECT_LT(r.Get("sensor_start_pp_y_mm"), 5.0);
}

// A sweep's run takes the responses as values alone
// (SimulationOptions::name_responses = false): the named run's values in its
// order, bit for bit, and no names.
TEST(Household, ResponseValuesAloneAreTheNamedResponsesInOrder) {
  const auto model = LoadModel(test::HouseholdCase());
  const SimulationResult named = Simulate(*model, SimulationOptions{});
  SimulationOptions values_only;
  values_only.name_responses = false;
  const SimulationResult r = Simulate(*model, values_only);
  ASSERT_TRUE(named.ok && r.ok) << named.message << r.message;
  EXPECT_TRUE(named.response_values.empty());
  EXPECT_TRUE(r.responses.empty());
  ASSERT_EQ(named.responses.size(), 87u);  // 21 per point (sensor and two listed), 24 more
  ASSERT_EQ(r.response_values.size(), named.responses.size());
  for (std::size_t i = 0; i < r.response_values.size(); ++i) {
    const double a = named.responses[i].value, b = r.response_values[i];
    EXPECT_TRUE(a == b || (std::isnan(a) && std::isnan(b))) << named.responses[i].name << ": " << a << " vs " << b;
    EXPECT_FALSE(named.responses[i].description.empty()) << named.responses[i].name;
  }
  EXPECT_EQ(r.stats.steps, named.stats.steps);
  EXPECT_TRUE(named.responses[0].name.ends_with("_start_pp_x_mm")) << named.responses[0].name;
  EXPECT_EQ(named.responses.back().name, "shell_force_rms_z_N");
}

// The pressure map's corners (model.md section 6 map, linear between knots
// every 0.5 deg) are found from the map itself and become soft breakpoints of
// the dp5 integrator: steps end on them and fewer are rejected.
class WithoutCorners final : public OdeSystem {
 public:
  explicit WithoutCorners(OdeSystem& ode) : ode_(ode) {}
  int Size() const override { return ode_.Size(); }
  void Rhs(double t, const double* y, double* ydot) override { ode_.Rhs(t, y, ydot); }
  void TypicalScale(double* s) const override { ode_.TypicalScale(s); }

 private:
  OdeSystem& ode_;
};

TEST(Household, PressureMapCornersAreSoftBreakpoints) {
  const auto model = LoadModel(test::HouseholdCase());
  // Discharge valve opens between the knots -30.5 and -30 deg, the flat
  // discharge ends at TDC (0, 0.5 deg: re-expansion), the suction valve opens
  // between 50.5 and 51 deg.
  const std::vector<double> kinks = model->CrankAngleKinks();
  const std::vector<double> expected_deg = {-30.5, -30.0, 0.0, 0.5, 50.5, 51.0};
  ASSERT_EQ(kinks.size(), expected_deg.size());
  for (std::size_t i = 0; i < kinks.size(); ++i)
    EXPECT_NEAR(kinks[i] * 180.0 / kPi, expected_deg[i], 1e-9);

  const Equilibrium eq = SolveEquilibrium(*model);
  ASSERT_TRUE(eq.ok) << eq.message;
  DynamicsWorkspace ws(*model);
  ModelOde ode(*model, ws);
  WithoutCorners plain(ode);
  IntegrationResult r[2];
  int ends_on_corner = 0, crossings = 0;
  double theta_prev = eq.y[state::kTheta];
  for (int soft = 0; soft < 2; ++soft) {
    std::vector<double> y = eq.y;
    OdeSystem& sys = soft ? static_cast<OdeSystem&>(ode) : plain;
    r[soft] = Integrate(sys, 0.0, 0.5, y, {}, IntegratorOptions{}, [&](double, const double* yy) {
      if (soft == 0) return true;
      const double th = yy[state::kTheta];
      for (double k : kinks) {
        // Corners in (theta_prev, theta] (crossed by this step), and steps
        // ending on one (within 0.05 deg: the landing is predicted from Omega
        // and dOmega/dt at the step's start).
        crossings += static_cast<int>(std::floor((th - k) / (2 * kPi)) -
                                      std::floor((theta_prev - k) / (2 * kPi)));
        const double d = th - k - 2 * kPi * std::round((th - k) / (2 * kPi));
        ends_on_corner += std::abs(d) < 0.05 * kPi / 180;
      }
      theta_prev = th;
      return true;
    });
    ASSERT_TRUE(r[soft].ok) << r[soft].message;
  }
  EXPECT_GT(crossings, 100);
  EXPECT_GT(ends_on_corner, 0.9 * crossings) << ends_on_corner << " of " << crossings;
  // Without them a step across a corner is rejected several times in a row.
  EXPECT_LT(r[1].stats.error_test_fails, 0.6 * r[0].stats.error_test_fails);
  EXPECT_LT(r[1].stats.rhs_evals, 0.95 * r[0].stats.rhs_evals);
}

// A stop ends at rest: given time after the motor is switched off, the crank
// stops and the block settles back to its static equilibrium.
TEST(Household, StopEndsAtRest) {
  CaseFile file = CaseFile::Load(test::HouseholdCase());
  file.Set("simulation.t_end", "\"4.0 s\"");
  const auto model = BuildModel(file);
  const SimulationResult r = Simulate(*model, SimulationOptions{});
  ASSERT_TRUE(r.ok) << r.message;
  const auto& y = r.final_state;
  // The regularised Coulomb friction (tanh, Omega_eps = 1 rad/s) lets the crank
  // creep slowly under residual torques: "at rest" is below 0.1 rad/s (1 rpm).
  EXPECT_LT(std::abs(y[state::kOmegaCrank]), 0.1) << "crank speed at t_end, rad/s";
  // Block: velocities and the pose back at equilibrium, relative to the motion seen.
  double v = 0;
  for (int i = 0; i < 3; ++i) v = std::max(v, std::abs(y[state::kV + i]));
  // Suspension damping ratios are 2-6 %: after 3 s the block's speed has decayed
  // to a few per cent of the ~0.03 m/s seen at the stop.
  EXPECT_LT(v, 1e-3) << "block speed at t_end, m/s";
  const auto& eq = r.equilibrium.y;
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(y[state::kR + i], eq[state::kR + i], 5e-5);
}

// model.md 8.6: peak displacements change by less than 0.1 % when the
// tolerances are tightened tenfold (at the defaults).
TEST(Household, PeaksConvergeWhenTolerancesAreTightened) {
  const auto model = LoadModel(test::HouseholdCase());
  SimulationOptions def;
  SimulationOptions tight = def;
  tight.integrator.rtol /= 10;
  tight.integrator.atol_scale /= 10;
  const SimulationResult a = Simulate(*model, def), b = Simulate(*model, tight);
  ASSERT_TRUE(a.ok && b.ok);
  int checked = 0;
  for (const auto& x : b.responses) {
    if (x.name.find("_pp_") == std::string::npos && x.name.find("_max_") == std::string::npos)
      continue;
    if (x.name.find("_mm") == std::string::npos && x.name.find("_mrad") == std::string::npos)
      continue;
    const double va = a.Get(x.name), vb = x.value;
    EXPECT_LT(std::abs(va - vb), 1e-3 * std::abs(vb)) << x.name << ": " << va << " vs " << vb;
    ++checked;
  }
  EXPECT_GT(checked, 50);
}

TEST(Household, SolversAgree) {
  const auto model = LoadModel(test::HouseholdCase());
  SimulationOptions dp5, adams;
  adams.integrator.method = IntegratorOptions::Method::kCvodeAdams;
  const SimulationResult a = Simulate(*model, dp5), b = Simulate(*model, adams);
  ASSERT_TRUE(a.ok && b.ok);
  for (const char* name : {"sensor_start_pp_x_mm", "sensor_steady_pp_z_mm", "sensor_stop_pp_y_mm",
                           "head_start_pp_y_mm", "rot_start_pp_yaw_mrad"})
    EXPECT_NEAR(a.Get(name), b.Get(name), 2e-3 * std::abs(b.Get(name))) << name;
}

}  // namespace
}  // namespace sprung
