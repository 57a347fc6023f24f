#include "run_context.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "sprung/errors.h"
#include "sprung/optim/checkpoint.h"

namespace sprung::optim::internal {
namespace {

std::string Fmt(double v, int precision = 6) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*g", precision, v);
  return buf;
}

std::string UnitOr(const std::string& unit, const std::string& fallback) {
  return unit.empty() ? fallback : unit;
}

std::string WithUnit(double v, const std::string& unit) {
  return unit.empty() ? Fmt(v) : Fmt(v) + " " + unit;
}

bool Near(double value, double bound, double tol) {
  return std::isfinite(bound) && std::abs(value - bound) <= tol * (1.0 + std::abs(bound));
}

}  // namespace

RunContext::RunContext(const Problem& problem, const SolverOptions& options,
                       std::string solver_name)
    : problem_(problem),
      options_(options),
      solver_name_(std::move(solver_name)),
      evaluator_(problem, options.constraint_tol),
      start_(std::chrono::steady_clock::now()) {
  scale_.resize(problem.n());
  for (std::size_t i = 0; i < problem.n(); ++i) scale_[i] = problem.variables()[i].scale;
  x_current_ = problem.InitialPoint();
  if (!options.checkpoint_path.empty() && options.resume &&
      std::filesystem::exists(options.checkpoint_path)) {
    Checkpoint cp = ReadCheckpoint(options.checkpoint_path);
    CheckCheckpointMatches(cp, problem, solver_name_, options.checkpoint_path);
    if (options.log) {
      options.log("[" + solver_name_ + "] resuming from checkpoint " +
                  options.checkpoint_path.string() + ": " + std::to_string(cp.evaluations.size()) +
                  " cached evaluations, iteration " + std::to_string(cp.iteration) +
                  " reached before");
    }
    evaluator_.Preload(std::move(cp.evaluations), std::move(cp.gradients));
  }
  evaluator_.SetOnNewEvaluations([this] { AfterNewEvaluations(); });
}

std::vector<double> RunContext::ToUser(const double* y) const {
  std::vector<double> x(scale_.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    x[i] = y[i] * scale_[i];
    // Keep the design inside the user's bounds despite rounding of y * s.
    x[i] = std::clamp(x[i], problem_.variables()[i].lower, problem_.variables()[i].upper);
  }
  return x;
}

void RunContext::ToSolver(const std::vector<double>& x, double* y) const {
  for (std::size_t i = 0; i < x.size(); ++i) y[i] = x[i] / scale_[i];
}

double RunContext::Elapsed() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void RunContext::RequestStop(StopReason reason) {
  if (stop_reason_ == StopReason::kNone) stop_reason_ = reason;
}

void RunContext::StoreException(std::exception_ptr e) {
  if (!exception_) exception_ = e;
  RequestStop(StopReason::kHookError);
}

void RunContext::RethrowIfAny() {
  if (exception_) {
    std::exception_ptr e = exception_;
    exception_ = nullptr;
    std::rethrow_exception(e);
  }
}

void RunContext::CheckStop() {
  if (stopping()) return;
  if (options_.time_budget_s > 0.0 && Elapsed() >= options_.time_budget_s) {
    RequestStop(StopReason::kTimeBudget);
    return;
  }
  if (evaluator_.consecutive_failures() >= options_.max_consecutive_failures) {
    RequestStop(StopReason::kFailures);
    return;
  }
  if (options_.should_stop) {
    Progress p{iteration_, evaluator_.n_evaluations(), f_current_, violation_current_, Elapsed()};
    if (options_.should_stop(p)) RequestStop(StopReason::kRequest);
  }
}

void RunContext::AfterNewEvaluations() {
  WriteCheckpointNow();
  CheckStop();
}

void RunContext::WriteCheckpointNow() {
  if (options_.checkpoint_path.empty()) return;
  Checkpoint cp;
  cp.problem_name = problem_.name();
  cp.solver = solver_name_;
  cp.variables = problem_.variables();
  cp.constraints = problem_.constraints();
  cp.iteration = iteration_;
  cp.x = x_current_;
  cp.f = f_current_;
  cp.violation = violation_current_;
  cp.elapsed_s = Elapsed();
  cp.n_evaluations = evaluator_.n_evaluations();
  cp.has_best_feasible = evaluator_.has_best_feasible();
  if (cp.has_best_feasible) cp.best_feasible = evaluator_.best_feasible();
  cp.evaluations = evaluator_.entries();
  cp.gradients = evaluator_.gradient_entries();
  cp.history = history_;
  WriteCheckpoint(options_.checkpoint_path, cp);
}

bool RunContext::OnIteration(int iteration, const std::vector<double>& x, double f,
                             double violation) {
  iteration_ = iteration;
  iterations_ = std::max(iterations_, iteration);
  x_current_ = x;
  f_current_ = f;
  violation_current_ = violation;
  const double elapsed = Elapsed();
  history_.push_back({iteration, evaluator_.n_evaluations(), f, violation, elapsed});
  if (options_.log && options_.log_every > 0 && iteration % options_.log_every == 0) {
    std::ostringstream line;
    line << "[" << solver_name_ << "] iter " << iteration << ": " << problem_.objective_name()
         << " = " << WithUnit(f, problem_.objective_unit()) << ", violation " << Fmt(violation, 3)
         << ", evaluations " << evaluator_.n_evaluations();
    if (evaluator_.n_replayed() > 0) line << " (" << evaluator_.n_replayed() << " replayed)";
    if (evaluator_.n_failed() > 0) line << ", failed " << evaluator_.n_failed();
    line << ", elapsed " << Fmt(elapsed, 3) << " s";
    if (options_.time_budget_s > 0.0) {
      line << ", budget left " << Fmt(std::max(0.0, options_.time_budget_s - elapsed), 3)
           << " s of " << Fmt(options_.time_budget_s, 3) << " s";
    }
    if (iteration > 0) {
      const double per_iter = elapsed / iteration;
      const double to_limit = per_iter * std::max(0, options_.max_iterations - iteration);
      line << ", est. remaining at most "
           << Fmt(options_.time_budget_s > 0.0
                      ? std::min(to_limit, std::max(0.0, options_.time_budget_s - elapsed))
                      : to_limit,
                  3)
           << " s (" << Fmt(per_iter, 3) << " s/iter)";
    }
    options_.log(line.str());
  }
  WriteCheckpointNow();
  CheckStop();
  return !stopping();
}

std::optional<Result> RunContext::EvaluateInitialPoint(const std::vector<double>& x0) {
  Evaluation e0;
  try {
    e0 = evaluator_.Evaluate(x0);
  } catch (...) {
    StoreException(std::current_exception());
  }
  if (e0.ok && !stopping()) return std::nullopt;
  Result r = Finish(Status::kEvaluationFailed,
                    "the evaluation at the initial point failed: " + e0.message, x0, {}, {}, {});
  RethrowIfAny();
  return r;
}

Result RunContext::Finish(Status status, std::string message, const std::vector<double>& x,
                          std::vector<double> lambda, std::vector<double> z_lower,
                          std::vector<double> z_upper) {
  const std::size_t n = problem_.n();
  const std::size_t m = problem_.m();
  Result r;
  r.solver = solver_name_;
  switch (stop_reason_) {
    case StopReason::kTimeBudget:
      status = Status::kTimeBudgetReached;
      message = "time budget reached: " + Fmt(options_.time_budget_s, 4) +
                " s budget, stopped after " + Fmt(Elapsed(), 4) + " s";
      break;
    case StopReason::kRequest:
      status = Status::kStoppedByRequest;
      message =
          "stopped on request after " + std::to_string(evaluator_.n_evaluations()) + " evaluations";
      break;
    case StopReason::kFailures:
      status = Status::kEvaluationFailed;
      message = std::to_string(evaluator_.consecutive_failures()) +
                " evaluations failed in a row (limit max_consecutive_failures = " +
                std::to_string(options_.max_consecutive_failures) + ")";
      break;
    case StopReason::kHookError:
      status = Status::kSolverFailed;
      message = "stopped because a progress hook or the checkpoint write threw";
      break;
    case StopReason::kNone:
      break;
  }

  // The design: the solver's point, or the best feasible one if the run did
  // not converge and the solver's point is worse or infeasible.
  Evaluation at_x;
  bool have_x = !x.empty() && x.size() == n;
  if (have_x) {
    have_x = stopping() ? evaluator_.Cached(x, &at_x) : (at_x = evaluator_.Evaluate(x), true);
  }
  std::vector<double> design = x;
  bool x_ok = have_x && at_x.ok;
  if (!Converged(status) && evaluator_.has_best_feasible()) {
    const CachedEvaluation& best = evaluator_.best_feasible();
    const bool x_feasible = x_ok && problem_.Violation(at_x.g) <= options_.constraint_tol;
    if (!x_feasible || best.evaluation.f < at_x.f) {
      design = best.x;
      at_x = best.evaluation;
      x_ok = true;
      r.x_is_best_feasible = true;
      lambda.clear();
      z_lower.clear();
      z_upper.clear();
      message += "; returning the best feasible design found";
    }
  }
  r.x = design;
  if (x_ok) {
    r.f = at_x.f;
    r.g = at_x.g;
    r.violation = problem_.Violation(at_x.g);
    r.feasible = r.violation <= options_.constraint_tol;
  } else {
    r.f = std::nan("");
    r.g.assign(m, std::nan(""));
    r.violation = kInf;
    r.feasible = false;
    if (r.x.size() != n) r.x = x_current_;
    message += "; no successful evaluation at the returned design";
  }
  if (Converged(status) && !r.feasible) {
    status = Status::kInfeasible;
    message += "; but the design violates the constraints by " + Fmt(r.violation, 3);
  }

  // Active set.
  const double tol = options_.active_tol;
  struct Act {
    bool var;
    std::size_t index;
    bool lower;
  };
  std::vector<Act> acts;
  if (x_ok) {
    for (std::size_t j = 0; j < m; ++j) {
      const Constraint& c = problem_.constraints()[j];
      if (Near(r.g[j], c.lower, tol)) {
        acts.push_back({false, j, true});
      } else if (Near(r.g[j], c.upper, tol)) {
        acts.push_back({false, j, false});
      }
    }
    for (std::size_t i = 0; i < n; ++i) {
      const Variable& v = problem_.variables()[i];
      if (v.lower == v.upper) continue;
      if (Near(r.x[i], v.lower, tol)) {
        acts.push_back({true, i, true});
      } else if (Near(r.x[i], v.upper, tol)) {
        acts.push_back({true, i, false});
      }
    }
  }

  // NLopt gives no multipliers: least-squares estimate from the gradients
  // (grad f + J_A^T lambda_A - z_L + z_U = 0) at a converged design.
  if (lambda.empty() && Converged(status) && x_ok && !stopping()) {
    if (acts.empty()) {
      lambda.assign(m, 0.0);
      z_lower.assign(n, 0.0);
      z_upper.assign(n, 0.0);
    } else {
      std::vector<double> gf;
      std::vector<double> jac;
      if (evaluator_.Gradient(r.x, gf, jac)) {
        Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n, acts.size());
        for (std::size_t k = 0; k < acts.size(); ++k) {
          if (acts[k].var) {
            a(acts[k].index, k) = acts[k].lower ? -1.0 : 1.0;
          } else {
            for (std::size_t i = 0; i < n; ++i) a(i, k) = jac[acts[k].index * n + i];
          }
        }
        Eigen::VectorXd b(n);
        for (std::size_t i = 0; i < n; ++i) b(i) = -gf[i];
        const Eigen::VectorXd mult = a.completeOrthogonalDecomposition().solve(b);
        lambda.assign(m, 0.0);
        z_lower.assign(n, 0.0);
        z_upper.assign(n, 0.0);
        for (std::size_t k = 0; k < acts.size(); ++k) {
          if (acts[k].var) {
            (acts[k].lower ? z_lower : z_upper)[acts[k].index] = mult(k);
          } else {
            lambda[acts[k].index] = mult(k);
          }
        }
      }
    }
  }
  r.lambda = lambda;
  r.z_lower = z_lower;
  r.z_upper = z_upper;
  const bool have_mult = lambda.size() == m && z_lower.size() == n && z_upper.size() == n;

  const std::string obj_unit = UnitOr(problem_.objective_unit(), "objective units");
  for (const Act& a : acts) {
    ActiveConstraint ac;
    ac.is_variable_bound = a.var;
    ac.index = a.index;
    ac.at_lower = a.lower;
    std::ostringstream s;
    if (a.var) {
      const Variable& v = problem_.variables()[a.index];
      ac.name = v.name;
      ac.value = r.x[a.index];
      ac.bound = a.lower ? v.lower : v.upper;
      const double z = have_mult ? (a.lower ? z_lower[a.index] : z_upper[a.index]) : 0.0;
      ac.multiplier = std::abs(z);
      s << "variable '" << v.name << "' is at its " << (a.lower ? "lower" : "upper") << " bound ("
        << WithUnit(ac.value, v.unit) << " at " << WithUnit(ac.bound, v.unit) << ")";
      if (have_mult) {
        s << "; multiplier " << Fmt(ac.multiplier, 3) << " means moving the bound by one "
          << UnitOr(v.unit, "unit") << (a.lower ? " down" : " up")
          << " lowers the objective by about " << Fmt(ac.multiplier, 3) << " " << obj_unit;
      }
    } else {
      const Constraint& c = problem_.constraints()[a.index];
      ac.name = c.name;
      ac.value = r.g[a.index];
      ac.bound = a.lower ? c.lower : c.upper;
      const double lam = have_mult ? lambda[a.index] : 0.0;
      ac.multiplier = std::abs(lam);
      if (c.lower == c.upper) {
        s << "equality constraint '" << c.name << "' holds (g = " << WithUnit(ac.value, c.unit)
          << " at its target " << WithUnit(ac.bound, c.unit) << ")";
        if (have_mult) {
          s << "; multiplier " << Fmt(lam, 3) << " means raising the target by one "
            << UnitOr(c.unit, "unit") << " changes the objective by about " << Fmt(-lam, 3) << " "
            << obj_unit;
        }
      } else {
        s << "constraint '" << c.name << "' is active (g = " << WithUnit(ac.value, c.unit)
          << " at its " << (a.lower ? "lower" : "upper") << " bound " << WithUnit(ac.bound, c.unit)
          << ")";
        if (have_mult) {
          s << "; multiplier " << Fmt(ac.multiplier, 3) << " means relaxing it by one "
            << UnitOr(c.unit, "unit") << " lowers the objective by about " << Fmt(ac.multiplier, 3)
            << " " << obj_unit;
        }
      }
    }
    if (!have_mult) s << "; no multiplier available";
    ac.sentence = s.str();
    r.active.push_back(std::move(ac));
  }

  r.n_evaluations = evaluator_.n_evaluations();
  r.n_model_calls = evaluator_.n_model_calls();
  r.n_replayed = evaluator_.n_replayed();
  r.n_failed_evaluations = evaluator_.n_failed();
  r.failures = evaluator_.failure_messages();
  if (r.n_failed_evaluations > 0 && !r.failures.empty()) {
    message += "; " + std::to_string(r.n_failed_evaluations) +
               " evaluation(s) failed, first: " + r.failures.front();
  }
  r.n_iterations = iterations_;
  r.history = history_;
  r.status = status;
  r.message = message;
  if (!x_current_.empty() && x_ok) {
    x_current_ = r.x;
    f_current_ = r.f;
    violation_current_ = r.violation;
  }
  try {
    WriteCheckpointNow();
  } catch (...) {
    StoreException(std::current_exception());
  }
  r.elapsed_s = Elapsed();
  return r;
}

}  // namespace sprung::optim::internal
