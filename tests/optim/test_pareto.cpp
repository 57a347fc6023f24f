// Non-dominated filter and epsilon-constraint sweep.
#include <gtest/gtest.h>

#include <cmath>

#include "sprung/errors.h"
#include "sprung/optim/pareto.h"
#include "sprung/optim/reference_problems.h"

namespace sprung::optim {
namespace {

TEST(NonDominated, TwoObjectivesKnownFront) {
  // f1 = x^2, f2 = (x - 2)^2 on a grid of x in [-1, 3]: front is x in [0, 2].
  std::vector<std::vector<double>> pts;
  std::vector<double> xs;
  for (int k = 0; k <= 40; ++k) {
    const double x = -1.0 + 0.1 * k;
    xs.push_back(x);
    pts.push_back({x * x, (x - 2) * (x - 2)});
  }
  auto front = NonDominated(pts, {Sense::kMinimize, Sense::kMinimize});
  ASSERT_EQ(front.size(), 21u);
  for (std::size_t k : front) {
    EXPECT_GE(xs[k], -1e-12);
    EXPECT_LE(xs[k], 2.0 + 1e-12);
  }
  // Same through the general O(n^2 m) path (3rd objective constant).
  for (auto& p : pts) p.push_back(1.0);
  auto front3 = NonDominated(pts, {Sense::kMinimize, Sense::kMinimize, Sense::kMinimize});
  EXPECT_EQ(front3, front);
}

TEST(NonDominated, TiesNanAndMaximize) {
  const double nan = std::nan("");
  std::vector<std::vector<double>> pts = {
      {1, 5},    // 0 front
      {1, 5},    // 1 duplicate of 0: kept
      {1, 6},    // 2 dominated by 0 (same f1, worse f2)
      {2, 5},    // 3 dominated by 0 (worse f1, same f2)
      {nan, 0},  // 4 NaN: never on the front
      {3, 1},    // 5 front
      {0.5, 9},  // 6 front
  };
  auto f = NonDominated(pts, {Sense::kMinimize, Sense::kMinimize});
  EXPECT_EQ(f, (std::vector<std::size_t>{0, 1, 5, 6}));
  auto g = NonDominated(pts, {
                                 Sense::kMinimize,
                                 Sense::kMinimize,
                             });
  EXPECT_EQ(g, f);
  // Maximise the second: points with larger f2 win.
  auto h = NonDominated(pts, {Sense::kMinimize, Sense::kMaximize});
  EXPECT_EQ(h, (std::vector<std::size_t>{6}));  // (0.5, 9) beats all
  // General path gives the same with ties and NaN.
  std::vector<std::vector<double>> p3;
  for (auto p : pts) {
    p.push_back(0.0);
    p3.push_back(p);
  }
  EXPECT_EQ(NonDominated(p3, {Sense::kMinimize, Sense::kMinimize, Sense::kMinimize}), f);
  EXPECT_THROW(NonDominated({{1.0}}, {Sense::kMinimize, Sense::kMinimize}), InputError);
}

TEST(EpsilonSweep, PointsLieOnTheConstraintAndTheFront) {
  Problem p = EpsilonDemoProblem(4.0, true);
  EpsilonSweepOptions o;
  o.constraint = 0;
  o.eps_values = {0.25, 0.5, 1.0, 1.5, 2.25, 3.0};
  o.solver.tol = 1e-10;
  o.solver.constraint_tol = 1e-9;
  EpsilonSweepResult r = EpsilonConstraintSweep(p, o);
  ASSERT_EQ(r.points.size(), o.eps_values.size());
  EXPECT_EQ(r.front.size(), o.eps_values.size());
  for (const SweepPoint& pt : r.points) {
    ASSERT_EQ(pt.result.status, Status::kSuccess) << pt.result.message;
    EXPECT_TRUE(pt.on_front);
    EXPECT_NEAR(pt.objectives[1], pt.eps, 1e-7);  // f2 = eps exactly (active)
    const double xs = 2.0 - std::sqrt(pt.eps);
    EXPECT_NEAR(pt.result.x[0], xs, 1e-7);
    EXPECT_NEAR(pt.objectives[0], xs * xs, 1e-7);
    EXPECT_GE(pt.result.x[0], 0.0);
    EXPECT_LE(pt.result.x[0], 2.0);
  }
}

TEST(EpsilonSweep, InfeasibleEpsIsNotOnTheFront) {
  // (x - 2)^2 <= eps with x restricted to [-10, 1.5]: eps = 0.1 is infeasible.
  Problem base = EpsilonDemoProblem(4.0, true);
  Problem p("eps_bounded");
  p.AddVariable({"x", "", -10.0, 1.5, 0.0, 1.0});
  p.AddConstraint(base.constraints()[0]);
  p.SetEvaluate(base.evaluate());
  p.SetGradient(base.gradient());
  EpsilonSweepOptions o;
  o.eps_values = {0.1, 1.0};
  o.solver.max_iterations = 200;
  EpsilonSweepResult r = EpsilonConstraintSweep(p, o);
  ASSERT_EQ(r.points.size(), 2u);
  EXPECT_FALSE(r.points[0].on_front);
  EXPECT_FALSE(Converged(r.points[0].result.status) && r.points[0].result.feasible);
  EXPECT_TRUE(r.points[1].on_front) << r.points[1].result.message;
  EXPECT_EQ(r.front, (std::vector<std::size_t>{1}));
  EXPECT_NEAR(r.points[1].result.x[0], 1.0, 1e-6);
}

TEST(EpsilonSweep, RejectsBadOptions) {
  Problem p = EpsilonDemoProblem(4.0, true);
  EpsilonSweepOptions o;
  EXPECT_THROW(EpsilonConstraintSweep(p, o), InputError);  // no eps
  o.eps_values = {1.0};
  o.constraint = 3;
  EXPECT_THROW(EpsilonConstraintSweep(p, o), InputError);
}

}  // namespace
}  // namespace sprung::optim
