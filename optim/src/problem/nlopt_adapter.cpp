// NLopt back-end through the C API (nlopt.h). No exception crosses the C
// callbacks: everything is caught, stored, nlopt_force_stop is called, and
// the exception is rethrown after nlopt_optimize returns. A failed model
// evaluation returns SolverOptions::failure_penalty for the objective and
// for every constraint (i.e. violated); after max_consecutive_failures in a
// row the run is stopped.
#include <nlopt.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <exception>
#include <string>

#include "adapters.h"
#include "run_context.h"
#include "sprung/errors.h"

namespace sprung::optim::internal {
namespace {

struct Row {
  std::size_t j;
  double sign;  // +1: g - upper <= 0 (or g - target = 0); -1: lower - g <= 0
  double bound;
};

struct Data {
  RunContext* ctx = nullptr;
  nlopt_opt opt = nullptr;
  std::vector<Row> ineq;
  std::vector<Row> eq;
  int iteration = 0;
  std::vector<double> grad;
  std::vector<double> jac;
  std::vector<double> last_objective_y;  // an "iteration" is an objective call at a new point
};

nlopt_algorithm AlgorithmFromName(const std::string& name) {
  return nlopt_algorithm_from_string(name.c_str());
}

bool NeedsLocal(const std::string& name) {
  return name.find("AUGLAG") != std::string::npos || name.find("MLSL") != std::string::npos;
}

bool Stop(Data* d) {
  if (d->ctx->stopping()) {
    nlopt_force_stop(d->opt);
    return true;
  }
  return false;
}

// Evaluates (and, when `want_grad`, differentiates) at solver point y.
// Returns false on a failed evaluation or gradient.
bool EvalAt(Data* d, const double* y, bool want_grad, Evaluation* e) {
  std::vector<double> x = d->ctx->ToUser(y);
  *e = d->ctx->evaluator().Evaluate(x);
  if (!e->ok) return false;
  if (want_grad && !d->ctx->evaluator().Gradient(x, d->grad, d->jac)) return false;
  return true;
}

double Objective(unsigned n, const double* y, double* grad, void* data) {
  auto* d = static_cast<Data*>(data);
  const double penalty = d->ctx->options().failure_penalty;
  try {
    if (grad) std::memset(grad, 0, sizeof(double) * n);
    if (Stop(d)) return penalty;
    Evaluation e;
    const bool ok = EvalAt(d, y, grad != nullptr, &e);
    if (!ok) {
      Stop(d);
      return penalty;
    }
    if (grad) {
      for (unsigned i = 0; i < n; ++i) grad[i] = d->grad[i] * d->ctx->scale()[i];
    }
    if (d->last_objective_y.size() != n || !std::equal(y, y + n, d->last_objective_y.begin())) {
      d->last_objective_y.assign(y, y + n);
      ++d->iteration;
      if (!d->ctx->OnIteration(d->iteration, d->ctx->ToUser(y), e.f,
                               d->ctx->problem().Violation(e.g))) {
        nlopt_force_stop(d->opt);
      }
    }
    return e.f;
  } catch (...) {
    d->ctx->StoreException(std::current_exception());
    nlopt_force_stop(d->opt);
    return penalty;
  }
}

void Constraints(const std::vector<Row>& rows, unsigned m, double* result, unsigned n,
                 const double* y, double* grad, Data* d) {
  const double penalty = d->ctx->options().failure_penalty;
  try {
    for (unsigned k = 0; k < m; ++k) result[k] = penalty;
    if (grad) std::memset(grad, 0, sizeof(double) * m * n);
    if (Stop(d)) return;
    Evaluation e;
    if (!EvalAt(d, y, grad != nullptr, &e)) {
      Stop(d);
      return;
    }
    for (unsigned k = 0; k < m; ++k) {
      const Row& r = rows[k];
      result[k] = r.sign * (e.g[r.j] - r.bound);
      if (grad) {
        for (unsigned i = 0; i < n; ++i) {
          grad[k * n + i] = r.sign * d->jac[r.j * n + i] * d->ctx->scale()[i];
        }
      }
    }
  } catch (...) {
    d->ctx->StoreException(std::current_exception());
    nlopt_force_stop(d->opt);
  }
}

void Inequalities(unsigned m, double* result, unsigned n, const double* y, double* grad,
                  void* data) {
  auto* d = static_cast<Data*>(data);
  Constraints(d->ineq, m, result, n, y, grad, d);
}

void Equalities(unsigned m, double* result, unsigned n, const double* y, double* grad, void* data) {
  auto* d = static_cast<Data*>(data);
  Constraints(d->eq, m, result, n, y, grad, d);
}

Status MapStatus(nlopt_result r, std::string* message) {
  switch (r) {
    case NLOPT_SUCCESS:
      *message = "NLopt: success";
      return Status::kSuccess;
    case NLOPT_STOPVAL_REACHED:
      *message = "NLopt: stop value reached";
      return Status::kSuccess;
    case NLOPT_FTOL_REACHED:
      *message = "NLopt: objective tolerance reached";
      return Status::kSuccess;
    case NLOPT_XTOL_REACHED:
      *message = "NLopt: design tolerance reached";
      return Status::kSuccess;
    case NLOPT_MAXEVAL_REACHED:
      *message = "NLopt: evaluation limit (max_evaluations) reached";
      return Status::kMaxEvaluations;
    case NLOPT_MAXTIME_REACHED:
      *message = "NLopt: time limit reached";
      return Status::kTimeBudgetReached;
    case NLOPT_ROUNDOFF_LIMITED:
      *message = "NLopt: stopped by roundoff errors (result usually still useful)";
      return Status::kAcceptable;
    case NLOPT_FORCED_STOP:
      *message = "NLopt: forced stop";
      return Status::kStoppedByRequest;
    case NLOPT_OUT_OF_MEMORY:
      *message = "NLopt: out of memory";
      return Status::kSolverFailed;
    case NLOPT_INVALID_ARGS:
      *message = "NLopt: invalid arguments (bounds, start point or algorithm settings)";
      return Status::kSolverFailed;
    default:
      *message = "NLopt: generic failure (code " + std::to_string(static_cast<int>(r)) + ")";
      return Status::kSolverFailed;
  }
}

struct OptGuard {
  nlopt_opt opt = nullptr;
  ~OptGuard() {
    if (opt) nlopt_destroy(opt);
  }
};

}  // namespace

bool IsNloptAlgorithm(const std::string& name) {
  const int a = static_cast<int>(AlgorithmFromName(name));
  return a >= 0 && a < static_cast<int>(NLOPT_NUM_ALGORITHMS);
}

Result SolveNlopt(const Problem& problem, const SolverOptions& options) {
  const std::size_t n = problem.n();
  const std::string name = options.algorithm;
  const std::string solver_name =
      NeedsLocal(name) ? "nlopt:" + name + "+" + options.local_algorithm : "nlopt:" + name;
  const nlopt_algorithm alg = AlgorithmFromName(name);
  const bool global = name.size() > 1 && name[0] == 'G';
  if (global) {
    for (const Variable& v : problem.variables()) {
      if (!std::isfinite(v.lower) || !std::isfinite(v.upper)) {
        throw InputError("NLopt global algorithm " + name + " needs finite bounds; variable '" +
                         v.name + "' of problem '" + problem.name() + "' has [" +
                         std::to_string(v.lower) + ", " + std::to_string(v.upper) + "]");
      }
    }
  }

  Data d;
  for (std::size_t j = 0; j < problem.m(); ++j) {
    const Constraint& c = problem.constraints()[j];
    if (c.lower == c.upper) {
      d.eq.push_back({j, 1.0, c.lower});
      continue;
    }
    if (std::isfinite(c.lower)) d.ineq.push_back({j, -1.0, c.lower});
    if (std::isfinite(c.upper)) d.ineq.push_back({j, 1.0, c.upper});
  }

  OptGuard guard;
  guard.opt = nlopt_create(alg, static_cast<unsigned>(n));
  if (!guard.opt) throw InputError("NLopt could not create algorithm " + name);
  d.opt = guard.opt;

  std::vector<double> lb(n), ub(n), y(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Variable& v = problem.variables()[i];
    lb[i] = v.lower / v.scale;
    ub[i] = v.upper / v.scale;
  }
  nlopt_set_lower_bounds(d.opt, lb.data());
  nlopt_set_upper_bounds(d.opt, ub.data());
  if (NeedsLocal(name)) {
    OptGuard local;
    local.opt = nlopt_create(AlgorithmFromName(options.local_algorithm), static_cast<unsigned>(n));
    if (!local.opt)
      throw InputError("NLopt could not create local algorithm " + options.local_algorithm);
    nlopt_set_xtol_rel(local.opt, options.tol);
    nlopt_set_ftol_rel(local.opt, options.tol);
    nlopt_set_local_optimizer(d.opt, local.opt);
  }

  RunContext ctx(problem, options, solver_name);
  d.ctx = &ctx;
  if (nlopt_set_min_objective(d.opt, Objective, &d) != NLOPT_SUCCESS) {
    throw InputError("NLopt algorithm " + name + " rejected the objective");
  }
  if (!d.ineq.empty()) {
    std::vector<double> tol(d.ineq.size(), options.constraint_tol);
    if (nlopt_add_inequality_mconstraint(d.opt, static_cast<unsigned>(d.ineq.size()), Inequalities,
                                         &d, tol.data()) != NLOPT_SUCCESS) {
      throw InputError("NLopt algorithm " + name + " cannot handle the " +
                       std::to_string(d.ineq.size()) + " inequality constraint(s) of problem '" +
                       problem.name() +
                       "'; use LD_SLSQP, LD_MMA, LN_COBYLA, GN_ISRES or AUGLAG with a "
                       "local_algorithm");
    }
  }
  if (!d.eq.empty()) {
    std::vector<double> tol(d.eq.size(), options.constraint_tol);
    if (nlopt_add_equality_mconstraint(d.opt, static_cast<unsigned>(d.eq.size()), Equalities, &d,
                                       tol.data()) != NLOPT_SUCCESS) {
      throw InputError("NLopt algorithm " + name + " cannot handle the " +
                       std::to_string(d.eq.size()) + " equality constraint(s) of problem '" +
                       problem.name() +
                       "'; use LD_SLSQP, LN_COBYLA, GN_ISRES or AUGLAG with a local_algorithm");
    }
  }
  nlopt_set_xtol_rel(d.opt, options.tol);
  nlopt_set_ftol_rel(d.opt, options.tol);
  if (options.max_evaluations > 0) nlopt_set_maxeval(d.opt, options.max_evaluations);
  if (options.time_budget_s > 0.0) nlopt_set_maxtime(d.opt, options.time_budget_s);
  nlopt_srand(options.seed);

  const std::vector<double> x0 = problem.InitialPoint();
  if (std::optional<Result> failed = ctx.EvaluateInitialPoint(x0)) return std::move(*failed);

  ctx.ToSolver(x0, y.data());
  double fmin = 0.0;
  const nlopt_result res = nlopt_optimize(d.opt, y.data(), &fmin);
  std::string message;
  const Status status = MapStatus(res, &message);
  Result r = ctx.Finish(status, message, ctx.ToUser(y.data()), {}, {}, {});
  ctx.RethrowIfAny();
  return r;
}

}  // namespace sprung::optim::internal
