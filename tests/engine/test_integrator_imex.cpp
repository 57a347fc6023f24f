// The IMEX integrator (integrator_imex.cpp, method "imex"): fifth order on a
// partitioned linear system with a closed-form solution, stability far beyond
// any explicit step on a stiff relaxation, and on the household thermo case
// the responses of a tight dp5 run at a fraction of dp5's steps.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include "sprung/case_loader.h"
#include "sprung/ode.h"
#include "sprung/simulation.h"

namespace sprung {
namespace {

// x'' = -w^2 x as (x, v), and u' = -lambda (u - x): u relaxes towards the
// oscillator with rate lambda (1/s). Stiff component: u. With x(0) = 1,
// v(0) = 0, u(0) = 0:
//   x = cos(w t),  u = A cos(w t) + B sin(w t) - A exp(-lambda t),
//   A = lambda^2 / (w^2 + lambda^2),  B = lambda w / (w^2 + lambda^2).
class Relaxation final : public OdeSystem {
 public:
  Relaxation(double w, double lambda) : w_(w), lambda_(lambda) {}
  int Size() const override { return 3; }
  void Rhs(double, const double* y, double* ydot) override {
    ++calls;
    ydot[0] = y[1];
    ydot[1] = -w_ * w_ * y[0];
    ydot[2] = -lambda_ * (y[2] - y[0]);
  }
  void TypicalScale(double* s) const override { s[0] = s[1] = s[2] = 1.0; }
  std::vector<int> StiffComponents() const override { return {2}; }
  void StiffRhs(double, const double* y, double* ydot_stiff, bool) override {
    ++stiff_calls;
    ydot_stiff[0] = -lambda_ * (y[2] - y[0]);
  }
  double U(double t) const {
    const double d = w_ * w_ + lambda_ * lambda_;
    const double a = lambda_ * lambda_ / d, b = lambda_ * w_ / d;
    return a * std::cos(w_ * t) + b * std::sin(w_ * t) - a * std::exp(-lambda_ * t);
  }
  long calls = 0, stiff_calls = 0;

 private:
  double w_, lambda_;
};

TEST(IntegratorImex, FifthOrderOnAPartitionedLinearSystem) {
  // Fixed steps (initial_step = max_step, loose tolerance): halving h divides
  // the error of both partitions by ~32. lambda = 20 1/s keeps the stiff
  // part resolved so that the classical order shows.
  const double w = 2.0 * std::numbers::pi;
  double ex[2], eu[2];
  for (int k = 0; k < 2; ++k) {
    Relaxation sys(w, 20.0);
    IntegratorOptions o;
    o.method = IntegratorOptions::Method::kImex;
    o.rtol = 5e-3;
    o.atol_scale = 5e-3;
    o.initial_step = o.max_step = 0.04 / (1 << k);
    std::vector<double> y = {1.0, 0.0, 0.0};
    const auto r = Integrate(sys, 0.0, 1.0, y, {}, o, {});
    ASSERT_TRUE(r.ok) << r.message;
    EXPECT_EQ(r.stats.error_test_fails, 0);
    EXPECT_EQ(r.stats.steps, 25 << k);
    EXPECT_GT(r.stats.stiff_rhs_evals, 0);
    EXPECT_EQ(r.stats.stiff_rhs_evals, sys.stiff_calls);
    ex[k] = std::abs(y[0] - std::cos(w));
    eu[k] = std::abs(y[2] - sys.U(1.0));
  }
  std::printf("imex fixed steps h, h/2: |x err| %.3e %.3e, |u err| %.3e %.3e\n", ex[0], ex[1],
              eu[0], eu[1]);
  EXPECT_GT(std::log2(ex[0] / ex[1]), 4.5);
  EXPECT_LT(std::log2(ex[0] / ex[1]), 5.5);
  EXPECT_GT(std::log2(eu[0] / eu[1]), 4.5);
}

TEST(IntegratorImex, StiffRelaxationTakesStepsOfTheSlowMotion) {
  // lambda = 1e7 1/s: an explicit method is stable only for h < ~3.3e-7 s,
  // i.e. > 6e6 steps over 2 s; the implicit treatment follows the 1 Hz motion.
  const double w = 2.0 * std::numbers::pi;
  Relaxation sys(w, 1e7);
  IntegratorOptions o;
  o.method = IntegratorOptions::Method::kImex;
  o.rtol = 1e-8;
  o.atol_scale = 1e-8;
  std::vector<double> y = {1.0, 0.0, 0.0};
  // The stiff component at h lambda >> 1 shows the order reduction of a
  // stage-order-2 ESDIRK (its error ~ h^3, not h^5, and the filtered
  // estimate does not see all of it): 5.0e-6 here, against 6e-7 of the
  // quasi-steady lag x'/lambda itself; the oscillator keeps its accuracy.
  double worst = 0.0;
  const auto r = Integrate(sys, 0.0, 2.0, y, {0.7}, o, [&](double t, const double* yy) {
    worst = std::max(worst, std::abs(yy[2] - sys.U(t)));
    return true;
  });
  ASSERT_TRUE(r.ok) << r.message;
  std::printf("imex stiff relaxation: %ld steps, %ld rhs, %ld stiff rhs, %ld error-test fails, "
              "worst |u err| %.2e\n",
              r.stats.steps, r.stats.rhs_evals, r.stats.stiff_rhs_evals,
              r.stats.error_test_fails, worst);
  EXPECT_LT(r.stats.steps, 2000);
  EXPECT_EQ(r.stats.restarts, 1);
  EXPECT_LT(worst, 1e-5);
  EXPECT_NEAR(y[0], std::cos(2.0 * w), 1e-7);
  EXPECT_NEAR(y[2], sys.U(2.0), 1e-5);
}

// Largest |a - b| / |b| over the peak-to-peak responses (as bench_engine's pp dev).
double WorstPpDeviation(const SimulationResult& a, const SimulationResult& ref, std::string* which) {
  double worst = 0.0;
  for (const auto& resp : ref.responses) {
    if (resp.name.find("_pp_") == std::string::npos || !std::isfinite(resp.value)) continue;
    const double d = std::abs(a.Get(resp.name) - resp.value) / (std::abs(resp.value) + 1e-9);
    if (d > worst) {
      worst = d;
      *which = resp.name;
    }
  }
  return worst;
}

TEST(IntegratorImex, ThermoCaseMatchesTightDp5) {
  const auto model = LoadModel(std::string(SPRUNG_SOURCE_DIR) + "/cases/household-r600a-thermo");
  SimulationOptions ref_opt;
  ref_opt.integrator.rtol = ref_opt.integrator.atol_scale = 1e-8;
  const SimulationResult ref = Simulate(*model, ref_opt);
  ASSERT_TRUE(ref.ok) << ref.message;
  SimulationOptions dp5_opt;  // the default dp5 at rtol 1e-6
  const SimulationResult dp5 = Simulate(*model, dp5_opt);
  ASSERT_TRUE(dp5.ok) << dp5.message;
  SimulationOptions opt;
  opt.integrator.method = IntegratorOptions::Method::kImex;
  const SimulationResult r = Simulate(*model, opt);
  ASSERT_TRUE(r.ok) << r.message;
  std::string which;
  const double dev = WorstPpDeviation(r, ref, &which);
  std::printf("thermo imex 1e-6: %ld steps (dp5 %ld, dp5 1e-8 %ld), %ld rhs, %ld stiff rhs; "
              "worst pp deviation from dp5 1e-8 %.4f %% (%s); p_cyl_max %.4f bar (ref %.4f)\n",
              r.stats.steps, dp5.stats.steps, ref.stats.steps, r.rhs_evals_total,
              r.stats.stiff_rhs_evals, 100 * dev, which.c_str(), r.Get("p_cyl_max_bar"),
              ref.Get("p_cyl_max_bar"));
  EXPECT_LT(dev, 0.005) << "issue 16: within 0.5 % of peak-to-peak";
  EXPECT_NEAR(r.Get("p_cyl_max_bar"), ref.Get("p_cyl_max_bar"), 0.005 * ref.Get("p_cyl_max_bar"));
  EXPECT_NEAR(r.Get("crank_speed_steady_rpm"), ref.Get("crank_speed_steady_rpm"),
              1e-3 * ref.Get("crank_speed_steady_rpm"));
  EXPECT_LT(2 * r.stats.steps, dp5.stats.steps) << "the valves no longer limit the step";
}

}  // namespace
}  // namespace sprung
