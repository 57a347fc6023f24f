// NLopt adapter on problems with known answers.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "sprung/errors.h"
#include "sprung/optim/reference_problems.h"
#include "sprung/optim/solver.h"
#include "hs071.h"

namespace sprung::optim {
namespace {

using test::kHs71F;
using test::kHs71X;

SolverOptions NloptOptions(const std::string& algorithm) {
  SolverOptions o;
  o.solver = SolverOptions::Solver::kNlopt;
  o.algorithm = algorithm;
  o.tol = 1e-10;
  o.constraint_tol = 1e-9;
  o.max_evaluations = 5000;
  return o;
}

TEST(Nlopt, Hs071SlsqpExactGradients) {
  Result r = Solve(Hs071Problem(true), NloptOptions("LD_SLSQP"));
  ASSERT_EQ(r.status, Status::kSuccess) << r.message;
  EXPECT_NEAR(r.f, kHs71F, 1e-6 * kHs71F);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(r.x[i], kHs71X[i], 1e-6 * kHs71X[i]) << i;
  EXPECT_TRUE(r.feasible);
  EXPECT_EQ(r.solver, "nlopt:LD_SLSQP");
  // Least-squares multiplier estimate agrees with Ipopt's values.
  ASSERT_EQ(r.lambda.size(), 2u);
  EXPECT_NEAR(r.lambda[0], -0.55229366, 1e-4);
  EXPECT_NEAR(r.lambda[1], 0.16146856, 1e-4);
  EXPECT_NEAR(r.z_lower[0], 1.08787121, 1e-4);
}

TEST(Nlopt, EpsilonProblemSlsqpClosedForm) {
  for (double eps : {0.25, 1.0, 2.25}) {
    Result r = Solve(EpsilonDemoProblem(eps, true), NloptOptions("LD_SLSQP"));
    ASSERT_EQ(r.status, Status::kSuccess) << r.message;
    const double xs = 2.0 - std::sqrt(eps);
    EXPECT_NEAR(r.x[0], xs, 1e-7);
    ASSERT_EQ(r.lambda.size(), 1u);
    EXPECT_NEAR(r.lambda[0], xs / (2.0 - xs), 1e-5);
  }
}

TEST(Nlopt, EpsilonProblemCobylaDerivativeFree) {
  for (double eps : {0.25, 1.0, 2.25}) {
    SolverOptions o = NloptOptions("LN_COBYLA");
    o.tol = 1e-12;
    Result r = Solve(EpsilonDemoProblem(eps, false), o);
    ASSERT_TRUE(Converged(r.status)) << r.message;
    const double xs = 2.0 - std::sqrt(eps);
    EXPECT_NEAR(r.x[0], xs, 1e-6) << "eps " << eps;
    EXPECT_NEAR(r.f, xs * xs, 1e-6);
  }
}

TEST(Nlopt, AuglagWithLocalOptimizer) {
  SolverOptions o = NloptOptions("AUGLAG");
  o.local_algorithm = "LD_LBFGS";
  o.tol = 1e-10;
  o.constraint_tol = 1e-8;
  Result r = Solve(Hs071Problem(true), o);
  ASSERT_TRUE(Converged(r.status)) << r.message;
  EXPECT_EQ(r.solver, "nlopt:AUGLAG+LD_LBFGS");
  EXPECT_NEAR(r.f, kHs71F, 1e-5 * kHs71F);
}

TEST(Nlopt, BoundOnlyAlgorithm) {
  // BOBYQA on a bound-constrained problem works ...
  Problem p("bowl");
  p.AddVariable({"a", "m", 0.0, 3.0, 2.5, 1.0});
  p.AddVariable({"b", "m", 0.0, 3.0, 0.5, 1.0});
  p.SetEvaluate([](const std::vector<double>& x) -> Evaluation {
    return {(x[0] - 1.0) * (x[0] - 1.0) + 10.0 * (x[1] - 2.0) * (x[1] - 2.0), {}, true, ""};
  });
  Result r = Solve(p, NloptOptions("LN_BOBYQA"));
  ASSERT_TRUE(Converged(r.status)) << r.message;
  EXPECT_NEAR(r.x[0], 1.0, 1e-6);
  EXPECT_NEAR(r.x[1], 2.0, 1e-6);
  // ... but refuses constraints with a clear message.
  try {
    Solve(Hs071Problem(false), NloptOptions("LN_BOBYQA"));
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("LN_BOBYQA cannot handle"), std::string::npos) << e.what();
  }
}

TEST(Nlopt, GlobalDirectNeedsFiniteBoundsAndRuns) {
  Problem p("bowl");
  p.AddVariable({"a", "", -2.0, 2.0, 1.5, 1.0});
  p.SetEvaluate([](const std::vector<double>& x) -> Evaluation {
    return {(x[0] - 0.3) * (x[0] - 0.3), {}, true, ""};
  });
  SolverOptions o = NloptOptions("GN_DIRECT_L");
  o.max_evaluations = 200;
  o.tol = 1e-6;
  Result r = Solve(p, o);
  EXPECT_NEAR(r.x[0], 0.3, 1e-3) << r.message;
  Problem q("open");
  q.AddVariable({"a", "", -kInf, 2.0, 1.5, 1.0});
  q.SetEvaluate(p.evaluate());
  EXPECT_THROW(Solve(q, o), InputError);
}

TEST(Nlopt, IsresIsReproducibleWithSeed) {
  SolverOptions o = NloptOptions("GN_ISRES");
  o.max_evaluations = 3000;
  o.seed = 42;
  o.constraint_tol = 1e-4;
  Result a = Solve(EpsilonDemoProblem(1.0, false), o);
  Result b = Solve(EpsilonDemoProblem(1.0, false), o);
  EXPECT_EQ(a.x, b.x);
  EXPECT_NEAR(a.x[0], 1.0, 2e-2) << a.message;
}

TEST(Nlopt, ThrowingCallbackIsHandled) {
  Problem p("throws");
  p.AddVariable({"x", "m", 0.0, 5.0, 1.0, 1.0});
  p.SetEvaluate([](const std::vector<double>& x) -> Evaluation {
    if (x[0] > 2.5) throw std::runtime_error("simulation diverged for x > 2.5 m");
    return {(x[0] - 3.0) * (x[0] - 3.0), {}, true, ""};
  });
  SolverOptions o = NloptOptions("LD_SLSQP");
  o.max_evaluations = 300;
  Result r = Solve(p, o);
  EXPECT_GT(r.n_failed_evaluations, 0);
  EXPECT_NE(r.message.find("simulation diverged for x > 2.5 m"), std::string::npos) << r.message;
  EXPECT_LE(r.x[0], 2.5);
  EXPECT_TRUE(std::isfinite(r.f));
}

TEST(Nlopt, RepeatedFailuresForceStop) {
  Problem p("mostly_fails");
  p.AddVariable({"x", "", 0.0, 1.0, 0.5, 1.0});
  p.SetEvaluate([](const std::vector<double>& x) -> Evaluation {
    if (x[0] == 0.5) return {1.0, {}, true, ""};
    return {0.0, {}, false, "contact solver did not converge"};
  });
  SolverOptions o = NloptOptions("LN_COBYLA");
  o.max_consecutive_failures = 5;
  Result r = Solve(p, o);
  EXPECT_EQ(r.status, Status::kEvaluationFailed) << r.message;
  EXPECT_NE(r.message.find("5 evaluations failed in a row"), std::string::npos) << r.message;
  EXPECT_DOUBLE_EQ(r.x[0], 0.5);  // the only successful design
  EXPECT_DOUBLE_EQ(r.f, 1.0);
}

TEST(Nlopt, HookExceptionIsRethrownAfterTheSolve) {
  SolverOptions o = NloptOptions("LD_SLSQP");
  int lines = 0;
  o.log = [&lines](const std::string&) {
    if (++lines == 3) throw std::runtime_error("log sink closed");
  };
  EXPECT_THROW(Solve(Hs071Problem(true), o), std::runtime_error);
  EXPECT_EQ(lines, 3);
}

TEST(Nlopt, UnknownAlgorithmIsInputError) {
  EXPECT_THROW(Solve(Hs071Problem(true), NloptOptions("LD_NOPE")), InputError);
}

}  // namespace
}  // namespace sprung::optim
