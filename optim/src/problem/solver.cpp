#include "sprung/optim/solver.h"

#include <cmath>

#include "adapters.h"
#include "sprung/errors.h"

namespace sprung::optim {
namespace {

std::string Num6(double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.6g", v);
  return buf;
}

}  // namespace

const char* StatusName(Status s) {
  switch (s) {
    case Status::kSuccess:
      return "success";
    case Status::kAcceptable:
      return "converged to acceptable level";
    case Status::kMaxIterations:
      return "iteration limit reached";
    case Status::kMaxEvaluations:
      return "evaluation limit reached";
    case Status::kTimeBudgetReached:
      return "time budget reached";
    case Status::kStoppedByRequest:
      return "stopped on request";
    case Status::kInfeasible:
      return "infeasible";
    case Status::kEvaluationFailed:
      return "evaluation failed";
    case Status::kSolverFailed:
      return "solver failed";
  }
  return "unknown";
}

void SolverOptions::Validate() const {
  auto bad = [](const std::string& key, const std::string& value, const std::string& expected) {
    throw InputError("solver option '" + key + "' = " + value + "; expected " + expected);
  };
  if (!(tol > 0.0) || !std::isfinite(tol)) bad("tol", Num6(tol), "a positive tolerance, e.g. 1e-8");
  if (!(constraint_tol > 0.0) || !std::isfinite(constraint_tol)) {
    bad("constraint_tol", Num6(constraint_tol), "a positive tolerance in constraint units");
  }
  if (max_iterations < 1) bad("max_iterations", std::to_string(max_iterations), "at least 1");
  if (max_evaluations < 0)
    bad("max_evaluations", std::to_string(max_evaluations), ">= 0 (0: unlimited)");
  if (!(max_cpu_time_s > 0.0)) bad("max_cpu_time_s", Num6(max_cpu_time_s), "a positive time in s");
  if (!(time_budget_s >= 0.0) || !std::isfinite(time_budget_s)) {
    bad("time_budget_s", Num6(time_budget_s), "a time in s >= 0 (0: no budget)");
  }
  if (print_level < 0 || print_level > 12) {
    bad("print_level", std::to_string(print_level), "0..12");
  }
  if (hessian_approximation != "limited-memory") {
    bad("hessian_approximation", "'" + hessian_approximation + "'",
        "'limited-memory' (no exact Hessian is available from the problem)");
  }
  if (max_consecutive_failures < 1) {
    bad("max_consecutive_failures", std::to_string(max_consecutive_failures), "at least 1");
  }
  if (!(failure_penalty > 0.0)) {
    bad("failure_penalty", Num6(failure_penalty), "a large positive value, e.g. 1e30 or HUGE_VAL");
  }
  if (!(active_tol > 0.0) || !(active_tol < 1.0))
    bad("active_tol", Num6(active_tol), "0 < active_tol < 1");
  if (log_every < 1) bad("log_every", std::to_string(log_every), "at least 1");
  if (solver == Solver::kNlopt) {
    if (!internal::IsNloptAlgorithm(algorithm)) {
      bad("algorithm", "'" + algorithm + "'",
          "an NLopt algorithm name such as LD_SLSQP, LD_MMA, LN_COBYLA, LN_BOBYQA, GN_ISRES, "
          "GN_DIRECT_L, AUGLAG");
    }
    if (!internal::IsNloptAlgorithm(local_algorithm)) {
      bad("local_algorithm", "'" + local_algorithm + "'",
          "an NLopt algorithm name such as LD_SLSQP");
    }
  }
}

Result Solve(const Problem& problem, const SolverOptions& options) {
  problem.Validate();
  options.Validate();
  if (options.solver == SolverOptions::Solver::kIpopt)
    return internal::SolveIpopt(problem, options);
  return internal::SolveNlopt(problem, options);
}

}  // namespace sprung::optim
