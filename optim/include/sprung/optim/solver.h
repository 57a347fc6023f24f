// One interface to the optimisers: Solve(problem, options) -> Result, with
// Ipopt (interior point, TNLP) or any NLopt algorithm by name. Failures of
// the model or of the solver come back as a Result status and message (tier
// 3); only bad options / problem definitions throw InputError.
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "sprung/optim/problem.h"

namespace sprung::optim {

enum class Status {
  kSuccess,            ///< converged to the requested tolerances
  kAcceptable,         ///< converged to a looser ("acceptable") level
  kMaxIterations,      ///< iteration limit reached
  kMaxEvaluations,     ///< evaluation limit reached
  kTimeBudgetReached,  ///< wall-time budget reached; x is the best feasible so far
  kStoppedByRequest,   ///< SolverOptions::should_stop returned true
  kInfeasible,         ///< no feasible point found / solver converged to an infeasible point
  kEvaluationFailed,   ///< the model failed at the start or too often in a row
  kSolverFailed,       ///< the solver gave up (restoration failure, tiny steps, ...)
};

/// "success", "time budget reached", ...
const char* StatusName(Status s);
/// True for kSuccess and kAcceptable.
inline bool Converged(Status s) { return s == Status::kSuccess || s == Status::kAcceptable; }

/// Snapshot given to the progress hooks.
struct Progress {
  int iteration = 0;       ///< Ipopt iteration; NLopt: objective evaluations
  int n_evaluations = 0;   ///< distinct points evaluated so far (incl. replayed)
  double f = 0.0;          ///< objective at the current iterate
  double violation = 0.0;  ///< max constraint violation at the current iterate
  double elapsed_s = 0.0;  ///< wall time since Solve started, s
};

/// One line of the history (one per Ipopt iteration / NLopt objective call).
struct HistoryEntry {
  int iteration = 0;
  int n_evaluations = 0;
  double f = 0.0;
  double violation = 0.0;
  double elapsed_s = 0.0;
};

/// An active constraint or variable bound at the returned design.
struct ActiveConstraint {
  bool is_variable_bound = false;  ///< true: variable bound, false: constraint
  std::size_t index = 0;           ///< variable or constraint index
  std::string name;
  bool at_lower = false;
  double value = 0.0;       ///< g_j (or x_i) at the design
  double bound = 0.0;       ///< the bound it sits on
  double multiplier = 0.0;  ///< |multiplier|: objective decrease per unit relaxation
  std::string sentence;     ///< the same in words
};

struct SolverOptions {
  enum class Solver { kIpopt, kNlopt };
  Solver solver = Solver::kIpopt;
  /// NLopt algorithm by its NLopt name without prefix "NLOPT_", e.g.
  /// "LD_SLSQP", "LD_MMA", "LN_COBYLA", "LN_BOBYQA", "GN_ISRES",
  /// "GN_DIRECT_L", "AUGLAG", "LD_AUGLAG".
  std::string algorithm = "LD_SLSQP";
  /// Local optimiser for AUGLAG / MLSL variants (NLopt name).
  std::string local_algorithm = "LD_SLSQP";

  double tol = 1e-8;  ///< Ipopt "tol"; NLopt relative x and f tolerance
  /// Allowed constraint violation (constraint units): Ipopt
  /// constr_viol_tol, NLopt constraint tolerances, and the feasibility test
  /// of the result / best-feasible tracking.
  double constraint_tol = 1e-7;
  int max_iterations = 3000;    ///< Ipopt max_iter
  int max_evaluations = 0;      ///< NLopt maxeval; 0: unlimited (NLopt), not used by Ipopt
  double max_cpu_time_s = 1e6;  ///< Ipopt max_cpu_time, s
  /// Wall-time budget of this run, s (0: none). When reached the run stops
  /// cleanly with status kTimeBudgetReached and the best feasible design.
  double time_budget_s = 0.0;
  int print_level = 0;  ///< Ipopt print_level (0..12); 0 silences Ipopt
  std::string hessian_approximation = "limited-memory";  ///< or "exact" (not supported here)
  /// Failed evaluations in a row after which the run stops
  /// (kEvaluationFailed). Ipopt backtracks on each failure meanwhile.
  int max_consecutive_failures = 25;
  /// NLopt value returned for the objective (and for each constraint as a
  /// violation) at a failed evaluation.
  double failure_penalty = 1e30;
  /// |g - bound| <= active_tol * (1 + |bound|) counts as active.
  double active_tol = 1e-5;
  unsigned long seed = 0;  ///< NLopt random seed (stochastic algorithms)

  /// Checkpoint file (JSON, written atomically after every new batch of
  /// evaluations and every iteration); empty: none. If the file exists and
  /// `resume` is true, its evaluations are replayed instead of recomputed.
  std::filesystem::path checkpoint_path;
  bool resume = true;

  /// Progress log sink (one line per iteration), e.g. to stderr; null: none.
  std::function<void(const std::string&)> log;
  int log_every = 1;  ///< log every k-th iteration
  /// Asked after every new evaluation batch and every iteration; returning
  /// true stops the run cleanly (kStoppedByRequest).
  std::function<bool(const Progress&)> should_stop;

  /// Throws InputError for out-of-range values or an unknown algorithm name.
  void Validate() const;
};

struct Result {
  Status status = Status::kSolverFailed;
  std::string message;              ///< the status in words, incl. solver and failure details
  std::vector<double> x;            ///< the design returned (variable units)
  double f = 0.0;                   ///< objective at x
  std::vector<double> g;            ///< constraints at x
  double violation = 0.0;           ///< max constraint violation at x
  bool feasible = false;            ///< violation <= constraint_tol
  bool x_is_best_feasible = false;  ///< x is the best feasible design, not the last iterate
  /// Constraint multipliers, Ipopt convention: grad f + sum lambda_j grad g_j
  /// - z_lower + z_upper = 0; lambda_j > 0 at an upper bound, < 0 at a lower
  /// bound. NLopt: least-squares estimate from the gradients at x (empty when
  /// the gradient is unavailable).
  std::vector<double> lambda;
  std::vector<double> z_lower;  ///< bound multipliers (>= 0), objective units per variable unit
  std::vector<double> z_upper;
  int n_evaluations = 0;  ///< distinct points evaluated (model calls + replayed)
  int n_model_calls = 0;  ///< model calls in this run
  int n_replayed = 0;     ///< evaluations taken from the checkpoint
  int n_failed_evaluations = 0;
  std::vector<std::string> failures;  ///< first failure messages
  int n_iterations = 0;
  double elapsed_s = 0.0;
  std::vector<ActiveConstraint> active;
  std::vector<HistoryEntry> history;
  std::string solver;  ///< "ipopt" or "nlopt:LD_SLSQP"
};

/// Solves `problem` with the chosen solver. Validates problem and options
/// (InputError); every other failure is reported in the Result. Exceptions
/// thrown by the log / should_stop hooks or by checkpoint writing are
/// rethrown after the solver has returned.
Result Solve(const Problem& problem, const SolverOptions& options);

}  // namespace sprung::optim
