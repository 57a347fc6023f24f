// The integrators behind Integrate() (ode.h) on ODEs with closed-form
// solutions: accuracy of steps and dense output, fifth order, breakpoints,
// observers and failures, for dp5 (Boost.Odeint stepper) and the SUNDIALS ones.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "sprung/ode.h"

namespace sprung {
namespace {

using Method = IntegratorOptions::Method;

// y'' = -w^2 y as (y, y'), y(0) = 1, y'(0) = 0: y = cos(w t). w in rad/s.
class Oscillator final : public OdeSystem {
 public:
  explicit Oscillator(double w) : w_(w) {}
  int Size() const override { return 2; }
  void Rhs(double, const double* y, double* ydot) override {
    ++calls;
    ydot[0] = y[1];
    ydot[1] = -w_ * w_ * y[0];
  }
  void TypicalScale(double* s) const override { s[0] = s[1] = 1.0; }
  long calls = 0;

 private:
  double w_;
};

// y' = 1 for t < t_b, 0 from t_b on (a motor switched off): y(t) = min(t, t_b).
class Switch final : public OdeSystem {
 public:
  explicit Switch(double t_b) : t_b_(t_b) {}
  int Size() const override { return 1; }
  void Rhs(double t, const double*, double* ydot) override { ydot[0] = t < t_b_ ? 1.0 : 0.0; }
  void TypicalScale(double* s) const override { s[0] = 1.0; }

 private:
  double t_b_;
};

TEST(Integrator, Dp5OscillatorStepsAndDenseOutputAreAccurate) {
  const double w = 2.0 * std::numbers::pi * 5.0;  // 5 Hz, 10 periods in 2 s
  for (Method m : {Method::kDp5, Method::kArkodeDp5, Method::kImex}) {
    Oscillator osc(w);
    IntegratorOptions o;
    o.method = m;
    o.rtol = 1e-9;
    o.atol_scale = 1e-9;
    std::vector<double> y = {1.0, 0.0};
    double worst_step = 0.0, worst_out = 0.0;
    long steps = 0;
    std::vector<double> out_times;
    for (int i = 0; i <= 2000; ++i) out_times.push_back(i / 1000.0);
    long outputs = 0;
    const auto r = Integrate(
        osc, 0.0, 2.0, y, {}, o,
        [&](double t, const double* yy) {
          ++steps;
          worst_step = std::max(worst_step, std::abs(yy[0] - std::cos(w * t)));
          return true;
        },
        out_times,
        [&](double t, const double* yy) {
          ++outputs;
          worst_out = std::max(worst_out, std::abs(yy[0] - std::cos(w * t)));
        });
    ASSERT_TRUE(r.ok) << r.message;
    EXPECT_EQ(r.t_reached, 2.0);
    EXPECT_EQ(outputs, 2001) << "every output time, including t0 and t_end";
    EXPECT_EQ(r.stats.steps, steps);
    EXPECT_LT(worst_step, 1e-7) << ToString(m);
    // Dense output is 4th order: a few times the step error, far below rtol 1e-5.
    EXPECT_LT(worst_out, 1e-6) << ToString(m);
    EXPECT_NEAR(y[0], std::cos(w * 2.0), 1e-7);
    EXPECT_NEAR(y[1], -w * std::sin(w * 2.0), 1e-7 * w);
  }
}

TEST(Integrator, Dp5ErrorFallsWithTheFifthPowerOfTheStep) {
  // Fixed steps through initial_step = max_step (the controller accepts
  // them all at a loose tolerance): halving h divides the error by ~32.
  const double w = 2.0 * std::numbers::pi;
  double err[2];
  for (int k = 0; k < 2; ++k) {
    Oscillator osc(w);
    IntegratorOptions o;
    o.rtol = 1e-3;
    o.atol_scale = 1e-3;
    o.initial_step = o.max_step = 0.02 / (1 << k);
    std::vector<double> y = {1.0, 0.0};
    const auto r = Integrate(osc, 0.0, 1.0, y, {}, o, {});
    ASSERT_TRUE(r.ok) << r.message;
    EXPECT_EQ(r.stats.error_test_fails, 0);
    EXPECT_EQ(r.stats.steps, 50 << k);
    err[k] = std::abs(y[0] - 1.0);
  }
  const double order = std::log2(err[0] / err[1]);
  EXPECT_GT(order, 4.6);
  EXPECT_LT(order, 5.4);
}

TEST(Integrator, BreakpointsAreNeverSteppedAcross) {
  for (Method m : {Method::kDp5, Method::kArkodeDp5, Method::kCvodeAdams, Method::kImex}) {
    Switch sw(0.37);
    IntegratorOptions o;
    o.method = m;
    std::vector<double> y = {0.0};
    bool hit = false;
    const auto r = Integrate(sw, 0.0, 1.0, y, {0.37}, o, [&](double t, const double*) {
      hit |= t == 0.37;
      return true;
    });
    ASSERT_TRUE(r.ok) << r.message;
    EXPECT_TRUE(hit) << ToString(m) << ": an accepted step ends exactly at the breakpoint";
    EXPECT_EQ(r.stats.restarts, 1);
    EXPECT_NEAR(y[0], 0.37, 1e-9) << ToString(m);
  }
}

// A forced oscillator whose forcing has corners in a state, as the crank
// angle of a pressure map: phi' = W (rad/s), x'' = -w^2 x + |wrap(phi)| (a
// triangle wave in phi, corners at phi = 0 and pi). With `soft` the corners
// are soft breakpoints (LimitStep ends a step on the next one).
class CornerForcing final : public OdeSystem {
 public:
  // `named`: LimitStep names the corner it ends a step on (dp5 then starts
  // the step after it at the step taken there the last time).
  explicit CornerForcing(bool soft, bool named = true) : soft_(soft), named_(named) {}
  static constexpr double kW = 40.0, kOmega = 25.0;  // rad/s
  int Size() const override { return 3; }
  void Rhs(double, const double* y, double* ydot) override {
    const double p = y[0] + std::numbers::pi;
    const double wrapped =
        p - 2.0 * std::numbers::pi * std::floor(p / (2.0 * std::numbers::pi)) - std::numbers::pi;
    ydot[0] = kW;
    ydot[1] = y[2];
    ydot[2] = -kOmega * kOmega * y[1] + std::abs(wrapped);
  }
  void TypicalScale(double* s) const override { s[0] = s[1] = s[2] = 1.0; }
  double LimitStep(double, const double* y, const double* f, double h,
                   int* corner) const override {
    *corner = -1;
    if (!soft_) return h;
    // Next multiple of pi beyond phi (phi rises at f[0]): corner 0 at even
    // multiples, 1 at odd ones.
    const double n = std::floor(y[0] / std::numbers::pi + 1e-9) + 1.0;
    const double s = (std::numbers::pi * n - y[0]) / f[0];
    if (!(s < h)) return h;
    if (named_) *corner = std::fmod(n, 2.0) == 0.0 ? 0 : 1;
    return s;
  }

 private:
  bool soft_, named_;
};

// The state at t_end of CornerForcing (corners soft) at rtol 1e-11, from
// the tests' start state: the reference of the corner tests (tight: rtol 1e-11).
void CornerForcingReference(const IntegratorOptions& o, double t_end, std::vector<double>* y_ref) {
  CornerForcing ref_sys(true);
  IntegratorOptions tight = o;
  tight.rtol = tight.atol_scale = 1e-11;
  *y_ref = {0.1, 0.0, 0.0};
  ASSERT_TRUE(Integrate(ref_sys, 0.0, t_end, *y_ref, {}, tight, {}).ok);
}

TEST(Integrator, Dp5EndsStepsOnSoftBreakpoints) {
  IntegratorOptions o;
  o.rtol = 1e-6;
  o.atol_scale = 1e-6;
  const double t_end = 2.0;  // 80 rad of phi: 25 corners
  IntegrationResult r[2];
  std::vector<double> y_end[2];
  for (int soft = 0; soft < 2; ++soft) {
    CornerForcing sys(soft == 1);
    std::vector<double> y = {0.1, 0.0, 0.0};
    int on_corner = 0;
    r[soft] = Integrate(sys, 0.0, t_end, y, {}, o, [&](double, const double* yy) {
      const double k = yy[0] / std::numbers::pi;
      on_corner += std::abs(k - std::round(k)) < 1e-9;
      return true;
    });
    ASSERT_TRUE(r[soft].ok) << r[soft].message;
    y_end[soft] = y;
    if (soft == 1) {
      EXPECT_EQ(on_corner, 25) << "a step ends on every corner";
    }
  }
  std::vector<double> y_ref;
  ASSERT_NO_FATAL_FAILURE(CornerForcingReference(o, t_end, &y_ref));
  std::printf("corner forcing, rtol 1e-6: |x error| at t_end %.3g (corners hard) %.3g (soft); "
              "%ld / %ld rhs, %ld / %ld error-test failures\n",
              std::abs(y_end[0][1] - y_ref[1]), std::abs(y_end[1][1] - y_ref[1]),
              r[0].stats.rhs_evals, r[1].stats.rhs_evals, r[0].stats.error_test_fails,
              r[1].stats.error_test_fails);
  // Soft corners: within the tolerance (measured 1.4e-7). Steps across the
  // corners (hard): a global error of a few tolerances, which depends on
  // where the steps happen to straddle the corners (measured 2.0e-6 with
  // dp5's error bias 1, 1.5 before the sixth pass of issue 16, when it was
  // within 1e-6; 6.5e-6 after the seventh pass's rounding-level change of
  // the step-size factor, pow -> exp/log, while the soft corners' 1.35e-7
  // did not move); the soft corners are the more accurate, and the cheaper.
  EXPECT_NEAR(y_end[1][1], y_ref[1], 1e-6);
  EXPECT_NEAR(y_end[0][1], y_ref[1], 1e-5);
  EXPECT_LT(std::abs(y_end[1][1] - y_ref[1]), std::abs(y_end[0][1] - y_ref[1]));
  // Across a corner the error estimate is of low order: without the soft
  // breakpoints most of the rejected steps are there.
  EXPECT_LT(2 * r[1].stats.error_test_fails, r[0].stats.error_test_fails);
  EXPECT_LT(r[1].stats.rhs_evals, r[0].stats.rhs_evals);
}

// The step after a named corner starts at the step the solution took after
// it the last time: fewer rejections than the same soft corners unnamed (the
// proposal carried over the corner), at the same accuracy.
TEST(Integrator, Dp5RemembersTheStepAfterEachCorner) {
  IntegratorOptions o;
  o.rtol = 1e-6;
  o.atol_scale = 1e-6;
  const double t_end = 2.0;
  IntegrationResult r[2];
  double x_end[2];
  for (int named = 0; named < 2; ++named) {
    CornerForcing sys(true, named == 1);
    std::vector<double> y = {0.1, 0.0, 0.0};
    r[named] = Integrate(sys, 0.0, t_end, y, {}, o, {});
    ASSERT_TRUE(r[named].ok) << r[named].message;
    x_end[named] = y[1];
  }
  std::vector<double> y_ref;
  ASSERT_NO_FATAL_FAILURE(CornerForcingReference(o, t_end, &y_ref));
  std::printf("corner forcing, soft corners unnamed / named: %ld / %ld error-test failures, "
              "%ld / %ld rhs, |x error| %.3g / %.3g\n",
              r[0].stats.error_test_fails, r[1].stats.error_test_fails, r[0].stats.rhs_evals,
              r[1].stats.rhs_evals, std::abs(x_end[0] - y_ref[1]), std::abs(x_end[1] - y_ref[1]));
  EXPECT_LT(r[1].stats.error_test_fails, r[0].stats.error_test_fails);
  EXPECT_LE(r[1].stats.rhs_evals, r[0].stats.rhs_evals);
  for (int named = 0; named < 2; ++named) EXPECT_NEAR(x_end[named], y_ref[1], 1e-6);
}

TEST(Integrator, ObserverStopsAndRhsExceptionIsAResult) {
  Oscillator osc(10.0);
  std::vector<double> y = {1.0, 0.0};
  const auto stopped =
      Integrate(osc, 0.0, 5.0, y, {}, IntegratorOptions{}, [](double t, const double*) {
        return t < 0.5;
      });
  EXPECT_TRUE(stopped.ok);
  EXPECT_EQ(stopped.message, "stopped by observer");
  EXPECT_GE(stopped.t_reached, 0.5);
  EXPECT_LT(stopped.t_reached, 5.0);

  class Throws final : public OdeSystem {
   public:
    int Size() const override { return 1; }
    void Rhs(double t, const double*, double* ydot) override {
      if (t > 0.25) throw std::runtime_error("table lookup out of range");
      ydot[0] = 1.0;
    }
    void TypicalScale(double* s) const override { s[0] = 1.0; }
  } bad;
  std::vector<double> z = {0.0};
  const auto failed = Integrate(bad, 0.0, 1.0, z, {}, IntegratorOptions{}, {});
  EXPECT_FALSE(failed.ok);
  EXPECT_NE(failed.message.find("table lookup out of range"), std::string::npos) << failed.message;
  EXPECT_LE(failed.t_reached, 0.25);
  EXPECT_NEAR(z[0], failed.t_reached, 1e-9) << "the state at the last time reached";
}

TEST(Integrator, MethodNamesRoundTrip) {
  for (Method m : {Method::kDp5, Method::kArkodeDp5, Method::kCvodeAdams, Method::kCvodeBdf})
    EXPECT_EQ(ParseIntegratorMethod(ToString(m)), m);
  EXPECT_EQ(IntegratorOptions{}.method, Method::kDp5);
}

}  // namespace
}  // namespace sprung
