// model.md sections 8.1 (static sag) and 8.2 (suspension modes) against
// closed forms; plausibility of the household case.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "rig.h"
#include "sprung/equilibrium.h"
#include "sprung/constants.h"

namespace sprung {
namespace {

using test::ModelFromToml;
using test::RigOptions;
using test::RigToml;
using sprung::kPi;
constexpr double kMass = 3.8 + 0.75 + 0.055;

TEST(Equilibrium, LinearSpringSagEqualsClosedForm) {
  for (double k : {2000.0, 5000.0, 12000.0}) {
    RigOptions o;
    o.spring_k_axial = k;
    const auto model = ModelFromToml(RigToml(o));
    const Equilibrium eq = SolveEquilibrium(*model);
    ASSERT_TRUE(eq.ok) << eq.message;
    const double sag = kMass * 9.81 / (4 * k);
    // Springs in the CG plane and symmetric about the CG: pure translation.
    EXPECT_NEAR(eq.r.z(), -sag, 1e-12) << "k = " << k;
    EXPECT_NEAR(eq.cg_displacement.z(), -sag, 1e-12);
    EXPECT_NEAR(eq.r.x(), 0.0, 1e-12);
    EXPECT_NEAR(eq.r.y(), 0.0, 1e-12);
    EXPECT_LT(eq.phi.norm(), 1e-10);
  }
}

TEST(Equilibrium, SuspensionModesMatchClosedForms) {
  RigOptions o;
  o.spring_k_axial = 5000.0;
  o.spring_k_lateral = 3500.0;
  const auto model = ModelFromToml(RigToml(o));
  const Equilibrium eq = SolveEquilibrium(*model);
  ASSERT_TRUE(eq.ok);
  const ModalResult modal = ModalAnalysis(*model, eq);
  ASSERT_TRUE(modal.ok) << modal.message;
  ASSERT_EQ(modal.modes.size(), 6u);

  // Whole-unit inertia about the system CG (all CGs on the x axis of B).
  const double s = test::RigPistonS(o), cx = test::RigCgX(o);
  const double It = 0.0004, Ip = 0.00025;
  const double mx2 = 3.8 * cx * cx + 0.75 * cx * cx + 0.055 * (s - cx) * (s - cx);
  const double Jxx = 0.011 + It, Jyy = 0.013 + It + mx2, Jzz = 0.010 + Ip + mx2;
  const double a = o.spring_a, b = o.spring_b, ka = o.spring_k_axial, kl = o.spring_k_lateral;
  auto f = [](double k_over_m) { return std::sqrt(k_over_m) / (2 * kPi); };
  std::vector<double> expected = {f(4 * ka / kMass), f(4 * kl / kMass), f(4 * kl / kMass),
                                  f(4 * kl * (a * a + b * b) / Jzz), f(4 * ka * b * b / Jxx),
                                  f(4 * ka * a * a / Jyy)};
  std::sort(expected.begin(), expected.end());
  for (int i = 0; i < 6; ++i)
    EXPECT_NEAR(modal.modes[i].frequency_hz, expected[i], 1e-6 * expected[i]) << "mode " << i;
  // Undamped rig: zero damping ratios.
  for (const auto& m : modal.modes) EXPECT_NEAR(m.damping_ratio, 0.0, 1e-9);
}

TEST(Equilibrium, HouseholdSagAndModesArePlausible) {
  const auto model = LoadModel(test::HouseholdCase());
  const Equilibrium eq = SolveEquilibrium(*model);
  ASSERT_TRUE(eq.ok) << eq.message;
  const double sag_mm = -eq.cg_displacement.z() * 1e3;
  EXPECT_GT(sag_mm, 2.0);
  EXPECT_LT(sag_mm, 6.0);
  // Four springs 5 kN/m plus the tube 1.5 kN/m carry 45.2 N: about 2.1-2.3 mm.
  EXPECT_NEAR(sag_mm, kMass * 9.81 / (4 * 5000.0 + 1500.0) * 1e3, 0.2);
  const ModalResult modal = ModalAnalysis(*model, eq);
  ASSERT_TRUE(modal.ok);
  for (const auto& m : modal.modes) {
    EXPECT_GT(m.frequency_hz, 5.0) << m.label;
    EXPECT_LT(m.frequency_hz, 25.0) << m.label;
    EXPECT_GT(m.damping_ratio, 0.0);
    EXPECT_LT(m.damping_ratio, 0.2);
  }
  EXPECT_LT(eq.residual, 1e-9);
}

}  // namespace
}  // namespace sprung
