// Spring force laws (model.md section 4) against hand-computed values.
#include <gtest/gtest.h>

#include <cmath>

#include "elements/force_law.h"
#include "sprung/case_file.h"

namespace sprung {
namespace {

detail::ForceLaw Law(const std::string& inline_table) {
  const CaseFile f = CaseFile::Parse("law = " + inline_table + "\n", "law.toml");
  return detail::ReadForceLaw(f.Root().Table("law"));
}

TEST(ForceLaw, ExponentialMatchesHandValues) {
  // k(x) = k0 (kB/k0)^|x/xB|; k0 = 5 N/mm, kB = 8 N/mm, xB = 10 mm.
  const auto law = Law(
      "{ type = \"exponential\", k0 = \"5 N/mm\", kB = \"8 N/mm\", xB = \"10 mm\", d0 = \"5 N s/m\", dB = \"9 N s/m\" }");
  // x = 5 mm: k = 5000 * 1.6^0.5 = 6324.5553 N/m; f = 31.622777 N.
  EXPECT_NEAR(law.Force(0.005), 31.6227766, 1e-6);
  // x = 10 mm: k = kB: f = 80 N. x = 20 mm: k = 5000*1.6^2 = 12800 N/m, f = 256 N.
  EXPECT_NEAR(law.Force(0.010), 80.0, 1e-9);
  EXPECT_NEAR(law.Force(0.020), 256.0, 1e-9);
  // Odd in x.
  EXPECT_NEAR(law.Force(-0.005), -31.6227766, 1e-6);
  // Damping d(x) = d0 (dB/d0)^|x/xB|: at 10 mm 9 N s/m, at 5 mm 5*1.8^0.5.
  EXPECT_NEAR(law.Damping(0.010, 0.0), 9.0, 1e-12);
  EXPECT_NEAR(law.Damping(0.005, 0.0), 5.0 * std::sqrt(1.8), 1e-12);
  // Energy is the integral of the force (Simpson with many panels).
  const int n = 2000;
  double integral = 0;
  for (int i = 0; i < n; ++i) {
    const double a = 0.02 * i / n, b = 0.02 * (i + 1) / n;
    integral += (b - a) / 6 * (law.Force(a) + 4 * law.Force(0.5 * (a + b)) + law.Force(b));
  }
  EXPECT_NEAR(law.Energy(0.02), integral, 1e-9 * integral);
  EXPECT_NEAR(law.Energy(-0.02), integral, 1e-9 * integral);
}

TEST(ForceLaw, LinearAndUnitConversion) {
  const auto law = Law("{ type = \"linear\", k = \"6 N/mm\" }");
  EXPECT_NEAR(law.Force(0.002), 12.0, 1e-12);
  EXPECT_NEAR(law.Energy(0.002), 0.012, 1e-15);
  EXPECT_EQ(law.Damping(0.1, 3.0), 3.0);
}

TEST(ForceLaw, UnknownKeyInLawIsAnError) {
  EXPECT_THROW(Law("{ type = \"linear\", k = \"6 N/mm\", kk = \"1 N/m\" }"), std::exception);
  EXPECT_THROW(Law("{ type = \"cubic\", k = \"6 N/mm\" }"), std::exception);
}

}  // namespace
}  // namespace sprung
