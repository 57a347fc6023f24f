// Internal: state shared by the Ipopt and NLopt adapters during one Solve:
// evaluator, variable scaling, clock, stop conditions, progress log,
// history, checkpoint writing, stored exceptions and the final Result.
#pragma once

#include <chrono>
#include <exception>
#include <optional>
#include <string>
#include <vector>

#include "sprung/optim/evaluator.h"
#include "sprung/optim/problem.h"
#include "sprung/optim/solver.h"

namespace sprung::optim::internal {

enum class StopReason { kNone, kTimeBudget, kRequest, kFailures, kHookError };

class RunContext {
 public:
  /// Reads and checks the checkpoint when resuming (InputError if it does
  /// not match). Does not call the model.
  RunContext(const Problem& problem, const SolverOptions& options, std::string solver_name);

  const Problem& problem() const { return problem_; }
  const SolverOptions& options() const { return options_; }
  Evaluator& evaluator() { return evaluator_; }
  const std::string& solver_name() const { return solver_name_; }

  /// Solver coordinates y = x / scale.
  std::vector<double> ToUser(const double* y) const;
  void ToSolver(const std::vector<double>& x, double* y) const;
  const std::vector<double>& scale() const { return scale_; }

  double Elapsed() const;
  bool stopping() const { return stop_reason_ != StopReason::kNone; }
  StopReason stop_reason() const { return stop_reason_; }
  void RequestStop(StopReason reason);
  /// Keeps the first exception (from hooks or checkpoint IO) for rethrow.
  void StoreException(std::exception_ptr e);
  void RethrowIfAny();

  /// One iteration done: history, log line, checkpoint, stop checks.
  /// Returns false when the run must stop.
  bool OnIteration(int iteration, const std::vector<double>& x, double f, double violation);
  int iterations() const { return iterations_; }

  /// Evaluates the initial point `x0` (exceptions stored for rethrow). When it
  /// failed or a stop was requested, returns the final Result (status
  /// kEvaluationFailed; rethrows a stored exception); otherwise nothing.
  std::optional<Result> EvaluateInitialPoint(const std::vector<double>& x0);

  /// Builds the Result. `x` is the solver's final design (user units);
  /// `lambda`, `z_lower`, `z_upper` empty when the solver has none.
  Result Finish(Status status, std::string message, const std::vector<double>& x,
                std::vector<double> lambda, std::vector<double> z_lower,
                std::vector<double> z_upper);

 private:
  void AfterNewEvaluations();
  void CheckStop();
  void WriteCheckpointNow();

  const Problem& problem_;
  const SolverOptions& options_;
  std::string solver_name_;
  Evaluator evaluator_;
  std::vector<double> scale_;
  std::chrono::steady_clock::time_point start_;
  StopReason stop_reason_ = StopReason::kNone;
  std::exception_ptr exception_;
  std::vector<HistoryEntry> history_;
  int iterations_ = 0;
  int iteration_ = 0;
  std::vector<double> x_current_;
  double f_current_ = 0.0;
  double violation_current_ = 0.0;
};

}  // namespace sprung::optim::internal
