// Ipopt adapter on problems with known answers.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <stdexcept>
#include <thread>

#include "sprung/errors.h"
#include "sprung/optim/reference_problems.h"
#include "sprung/optim/solver.h"
#include "hs071.h"

namespace sprung::optim {
namespace {

using test::kHs71F;
using test::kHs71X;

SolverOptions IpoptOptions() {
  SolverOptions o;
  o.solver = SolverOptions::Solver::kIpopt;
  o.tol = 1e-10;
  o.constraint_tol = 1e-9;
  return o;
}

TEST(Ipopt, Hs071ExactGradients) {
  Result r = Solve(Hs071Problem(true), IpoptOptions());
  ASSERT_EQ(r.status, Status::kSuccess) << r.message;
  EXPECT_NEAR(r.f, kHs71F, 1e-6 * kHs71F);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(r.x[i], kHs71X[i], 1e-6 * kHs71X[i]) << i;
  EXPECT_TRUE(r.feasible);
  EXPECT_LT(r.violation, 1e-8);
  // Multipliers of HS071 (Ipopt convention): lambda = (-0.552294, 0.161469).
  ASSERT_EQ(r.lambda.size(), 2u);
  EXPECT_NEAR(r.lambda[0], -0.55229366, 1e-5);
  EXPECT_NEAR(r.lambda[1], 0.16146856, 1e-5);
  // x1 sits on its lower bound with z = 1.0879.
  EXPECT_NEAR(r.z_lower[0], 1.08787121, 1e-5);
  EXPECT_GT(r.n_iterations, 3);
  EXPECT_GT(r.n_evaluations, 3);
  EXPECT_EQ(r.n_failed_evaluations, 0);
  // Active set: product >= 25, the equality, and x1 = 1.
  ASSERT_EQ(r.active.size(), 3u);
  EXPECT_EQ(r.active[0].name, "product");
  EXPECT_TRUE(r.active[0].at_lower);
  EXPECT_NE(r.active[0].sentence.find("constraint 'product' is active"), std::string::npos)
      << r.active[0].sentence;
  EXPECT_NE(r.active[0].sentence.find("0.552"), std::string::npos) << r.active[0].sentence;
  EXPECT_EQ(r.active[1].name, "sum_of_squares");
  EXPECT_NE(r.active[1].sentence.find("equality constraint"), std::string::npos);
  EXPECT_EQ(r.active[2].name, "x1");
  EXPECT_TRUE(r.active[2].is_variable_bound);
  EXPECT_FALSE(r.history.empty());
}

TEST(Ipopt, Hs071FiniteDifferenceGradients) {
  Result r = Solve(Hs071Problem(false), IpoptOptions());
  ASSERT_TRUE(Converged(r.status)) << r.message;
  EXPECT_NEAR(r.f, kHs71F, 1e-5 * kHs71F);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(r.x[i], kHs71X[i], 1e-5 * kHs71X[i]) << i;
}

TEST(Ipopt, ScaledVariablesGiveTheSameAnswer) {
  // Same HS071 in units 1000 times smaller: x' = x / 1000, scale 1e-3.
  Problem base = Hs071Problem(true);
  Problem p("hs071_scaled");
  for (const Variable& v : base.variables()) {
    p.AddVariable({v.name, "km", v.lower * 1e-3, v.upper * 1e-3, v.initial * 1e-3, 1e-3});
  }
  for (const Constraint& c : base.constraints()) p.AddConstraint(c);
  p.SetEvaluate([f = base.evaluate()](const std::vector<double>& x) {
    std::vector<double> y(4);
    for (int i = 0; i < 4; ++i) y[i] = x[i] * 1e3;
    return f(y);
  });
  p.SetGradient([gr = base.gradient()](const std::vector<double>& x, std::vector<double>& gf,
                                       std::vector<double>& jac) {
    std::vector<double> y(4);
    for (int i = 0; i < 4; ++i) y[i] = x[i] * 1e3;
    if (!gr(y, gf, jac)) return false;
    for (auto& v : gf) v *= 1e3;
    for (auto& v : jac) v *= 1e3;
    return true;
  });
  Result r = Solve(p, IpoptOptions());
  ASSERT_EQ(r.status, Status::kSuccess) << r.message;
  EXPECT_NEAR(r.f, kHs71F, 1e-6 * kHs71F);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(r.x[i] * 1e3, kHs71X[i], 1e-6 * kHs71X[i]) << i;
  EXPECT_NEAR(r.z_lower[0], 1.08787121e3, 1e-2);  // per km
}

TEST(Ipopt, EpsilonProblemClosedForm) {
  for (double eps : {0.25, 1.0, 2.25}) {
    Result r = Solve(EpsilonDemoProblem(eps, true), IpoptOptions());
    ASSERT_EQ(r.status, Status::kSuccess) << r.message;
    const double xs = 2.0 - std::sqrt(eps);
    EXPECT_NEAR(r.x[0], xs, 1e-7) << "eps " << eps;
    EXPECT_NEAR(r.f, xs * xs, 1e-7);
    ASSERT_EQ(r.lambda.size(), 1u);
    EXPECT_NEAR(r.lambda[0], xs / (2.0 - xs), 1e-6) << "eps " << eps;
    ASSERT_EQ(r.active.size(), 1u);
    EXPECT_FALSE(r.active[0].at_lower);
    EXPECT_NE(r.active[0].sentence.find("upper bound"), std::string::npos);
  }
}

TEST(Ipopt, ThrowingCallbackIsHandled) {
  Problem p("throws");
  p.AddVariable({"x", "m", 0.0, 5.0, 1.0, 1.0});
  p.SetObjective("cost", "kg");
  p.SetEvaluate([](const std::vector<double>& x) -> Evaluation {
    if (x[0] > 2.5) throw std::runtime_error("simulation diverged for x > 2.5 m");
    return {(x[0] - 3.0) * (x[0] - 3.0), {}, true, ""};
  });
  SolverOptions o = IpoptOptions();
  o.max_iterations = 200;
  Result r = Solve(p, o);
  EXPECT_FALSE(Converged(r.status)) << r.message;
  EXPECT_GT(r.n_failed_evaluations, 0);
  EXPECT_NE(r.message.find("simulation diverged for x > 2.5 m"), std::string::npos) << r.message;
  ASSERT_FALSE(r.failures.empty());
  EXPECT_LE(r.x[0], 2.5);
  EXPECT_TRUE(std::isfinite(r.f));
}

TEST(Ipopt, FailureAtStartIsReported) {
  Problem p("always_fails");
  p.AddVariable({"x", "", 0.0, 1.0, 0.5, 1.0});
  p.SetEvaluate([](const std::vector<double>&) -> Evaluation {
    return {0.0, {}, false, "CVODES: too much work at t = 0.1 s"};
  });
  Result r = Solve(p, IpoptOptions());
  EXPECT_EQ(r.status, Status::kEvaluationFailed);
  EXPECT_NE(r.message.find("initial point"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("too much work"), std::string::npos) << r.message;
}

TEST(Ipopt, TimeBudgetReturnsBestFeasible) {
  Problem p = EpsilonDemoProblem(1.0, false);
  p.SetInitial({2.0});  // feasible start, f = 4
  const auto base = p.evaluate();
  p.SetEvaluate([base](const std::vector<double>& x) {
    std::this_thread::sleep_for(std::chrono::milliseconds(40));
    return base(x);
  });
  FiniteDifferenceOptions fd;
  fd.parallel = false;
  p.SetFiniteDifference(fd);
  SolverOptions o = IpoptOptions();
  o.time_budget_s = 0.15;
  Result r = Solve(p, o);
  EXPECT_EQ(r.status, Status::kTimeBudgetReached) << r.message;
  EXPECT_NE(r.message.find("time budget reached"), std::string::npos);
  EXPECT_TRUE(r.feasible);
  EXPECT_LE(r.f, 4.0);
}

TEST(Ipopt, LogLinesAreWritten) {
  std::vector<std::string> lines;
  SolverOptions o = IpoptOptions();
  o.log = [&lines](const std::string& s) { lines.push_back(s); };
  o.time_budget_s = 1000;
  Result r = Solve(Hs071Problem(true), o);
  ASSERT_TRUE(Converged(r.status));
  ASSERT_GE(lines.size(), 3u);
  EXPECT_NE(lines[2].find("[ipopt] iter 2"), std::string::npos) << lines[2];
  EXPECT_NE(lines[2].find("budget left"), std::string::npos) << lines[2];
  EXPECT_NE(lines[2].find("violation"), std::string::npos) << lines[2];
}

TEST(Ipopt, HookExceptionIsRethrownAfterTheSolve) {
  SolverOptions o = IpoptOptions();
  int calls = 0;
  o.should_stop = [&calls](const Progress& p) -> bool {
    if (++calls == 4) throw std::logic_error("progress hook broke at call 4");
    return false;
  };
  try {
    Solve(Hs071Problem(true), o);
    FAIL() << "expected the hook's exception";
  } catch (const std::logic_error& e) {
    EXPECT_STREQ(e.what(), "progress hook broke at call 4");
  }
  EXPECT_EQ(calls, 4);  // the run stopped at the failing hook
}

TEST(Ipopt, BadOptionsThrowInputError) {
  SolverOptions o;
  o.tol = -1;
  EXPECT_THROW(Solve(Hs071Problem(true), o), InputError);
  o = SolverOptions{};
  o.hessian_approximation = "exact";
  EXPECT_THROW(Solve(Hs071Problem(true), o), InputError);
}

}  // namespace
}  // namespace sprung::optim
