// The example effect of docs/adding-an-effect.md: viscous oil damping of the block.
#include <gtest/gtest.h>

#include <cmath>

#include "rig.h"
#include "sprung/equilibrium.h"

namespace sprung {
namespace {

TEST(OilDamping, VerticalDampingRatioMatchesClosedForm) {
  test::RigOptions o;  // springs undamped, in the CG plane
  o.extra = "[oil_damping]\npoint = \"[" + std::to_string(test::RigCgX(o)) +
            ", 0, 0] m\"\nc = \"20 N s/m\"\n";
  const auto model = test::ModelFromToml(test::RigToml(o));
  const Equilibrium eq = SolveEquilibrium(*model);
  ASSERT_TRUE(eq.ok);
  const ModalResult modal = ModalAnalysis(*model, eq);
  ASSERT_TRUE(modal.ok);
  const double m = 3.8 + 0.75 + 0.055;
  const double zeta = 20.0 / (2.0 * std::sqrt(4 * o.spring_k_axial * m));
  bool found = false;
  for (const auto& mode : modal.modes)
    if (mode.label == "vertical z") {
      found = true;
      EXPECT_NEAR(mode.damping_ratio, zeta, 1e-6);
      // The damped system keeps the undamped frequency in the undamped eigenproblem.
      EXPECT_NEAR(mode.frequency_hz, std::sqrt(4 * o.spring_k_axial / m) / (2 * M_PI), 1e-6);
    }
  EXPECT_TRUE(found);
}

TEST(OilDamping, DisabledSectionAddsNothing) {
  test::RigOptions o;
  o.extra = "[oil_damping]\nenabled = false\npoint = \"[0, 0, 0] m\"\nc = \"20 N s/m\"\n";
  const auto model = test::ModelFromToml(test::RigToml(o));
  EXPECT_EQ(model->FindElementByType("oil_damping"), nullptr);
}

}  // namespace
}  // namespace sprung
