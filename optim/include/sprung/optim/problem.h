// The optimisation problem concept of sprung (pagmo-style): named design
// variables with bounds, one objective and two-sided constraints, all computed
// by ONE evaluation callback (a simulation returns the objective and every
// constraint together). Gradients are optional; without them a finite-
// difference gradient is built from cached evaluations.
//
// Units: the problem works in whatever consistent units the callback uses
// (SI inside sprung); the `unit` strings are only used in reports and in the
// sentences of Result::active. Bounds and values are in those same units.
#pragma once

#include <cstddef>
#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace sprung::optim {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

/// One design variable.
struct Variable {
  std::string name;      ///< unique, used in reports and checkpoints
  std::string unit;      ///< for reports only, e.g. "m", "N/m"
  double lower = -kInf;  ///< lower bound, in `unit`
  double upper = kInf;   ///< upper bound, in `unit` (lower == upper fixes the variable)
  double initial = 0.0;  ///< start value, in `unit`, lower <= initial <= upper
  /// Typical magnitude, in `unit` (> 0). The solvers see x / scale, and the
  /// finite-difference step is relative to max(|x|, scale).
  double scale = 1.0;
};

/// One constraint lower <= g(x) <= upper (equality when lower == upper;
/// -kInf / kInf for a one-sided constraint).
struct Constraint {
  std::string name;
  std::string unit;  ///< unit of g, for reports only
  double lower = -kInf;
  double upper = kInf;
};

/// What one evaluation of the model returns: the objective and all
/// constraints at once. ok = false marks a failed evaluation (e.g. the
/// simulation did not converge); `message` then says why in words.
struct Evaluation {
  double f = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> g;
  bool ok = true;
  std::string message;
};

/// Evaluates objective and constraints at x (size n, in the variables'
/// units). May throw: an exception is caught and counted as a failed
/// evaluation whose message is the exception's what(). Must be
/// deterministic (same x gives the same result) and, when finite differences
/// run in parallel, thread-safe.
using EvaluateFn = std::function<Evaluation(const std::vector<double>& x)>;

/// Optional exact gradients at x: grad_f (size n, objective units per
/// variable unit) and the dense constraint Jacobian jac_g (row-major m x n,
/// jac_g[j * n + i] = dg_j/dx_i). Both vectors arrive already sized.
/// Returns false (or throws) when the gradient cannot be computed.
using GradientFn = std::function<bool(const std::vector<double>& x, std::vector<double>& grad_f,
                                      std::vector<double>& jac_g)>;

/// Runs body(i) for every i in [0, count), possibly concurrently, and
/// returns when all are done (each body writes only its own result). The
/// study layer passes the sweeps' runner (doe::ParallelFor with `-j`
/// threads), so sweeps and optimisations share one thread pool option.
using BatchRunner =
    std::function<void(std::size_t count, const std::function<void(std::size_t)>& body)>;

/// Finite-difference gradient settings (used when no GradientFn is set).
struct FiniteDifferenceOptions {
  enum class Scheme { kForward, kCentral };
  Scheme scheme = Scheme::kCentral;
  /// Step h_i = relative_step * max(|x_i|, scale_i), at least min_step.
  /// Defaults: about eps^(1/3) for central differences. Use ~1.5e-8 for
  /// forward differences.
  double relative_step = 6e-6;
  double min_step = 1e-12;  ///< absolute floor of h, in the variable's unit
  /// Evaluate the perturbed points in parallel (TBB). The callback must then
  /// be thread-safe. The result does not depend on the thread count.
  bool parallel = true;
  /// With `parallel`: how the batch of perturbed points runs. Empty: TBB's
  /// parallel_for in the calling thread's arena (all cores).
  BatchRunner runner;

  /// Throws InputError for out-of-range values.
  void Validate() const;
};

/// The problem: variables, objective, constraints and the model callbacks.
class Problem {
 public:
  Problem() = default;
  explicit Problem(std::string name) : name_(std::move(name)) {}

  /// Adds a design variable and returns its index. Throws InputError for an
  /// empty or duplicate name, lower > upper, initial outside [lower, upper],
  /// a non-finite initial value or scale <= 0.
  std::size_t AddVariable(const Variable& v);
  /// Adds a constraint and returns its index. Throws InputError for an empty
  /// or duplicate name, lower > upper, NaN bounds or both bounds infinite.
  std::size_t AddConstraint(const Constraint& c);

  /// Name and unit of the objective (for reports). Always minimised.
  void SetObjective(std::string name, std::string unit);
  void SetEvaluate(EvaluateFn fn) { evaluate_ = std::move(fn); }
  void SetGradient(GradientFn fn) { gradient_ = std::move(fn); }
  void SetFiniteDifference(const FiniteDifferenceOptions& fd);

  /// Replaces the initial point (e.g. to warm-start). Values are clamped to
  /// the bounds. Throws InputError if the size is not n().
  void SetInitial(const std::vector<double>& x);
  /// Replaces the bounds of constraint j (same checks as AddConstraint).
  void SetConstraintBounds(std::size_t j, double lower, double upper);

  /// Checks the whole problem (at least one variable, an evaluate callback).
  /// Throws InputError naming the problem and what is missing.
  void Validate() const;

  const std::string& name() const { return name_; }
  std::size_t n() const { return variables_.size(); }
  std::size_t m() const { return constraints_.size(); }
  const std::vector<Variable>& variables() const { return variables_; }
  const std::vector<Constraint>& constraints() const { return constraints_; }
  const std::string& objective_name() const { return objective_name_; }
  const std::string& objective_unit() const { return objective_unit_; }
  const EvaluateFn& evaluate() const { return evaluate_; }
  const GradientFn& gradient() const { return gradient_; }
  bool has_gradient() const { return static_cast<bool>(gradient_); }
  const FiniteDifferenceOptions& finite_difference() const { return fd_; }
  std::vector<double> InitialPoint() const;
  /// Index of the variable / constraint with that name, or -1.
  int VariableIndex(const std::string& name) const;
  int ConstraintIndex(const std::string& name) const;

  /// Maximum bound violation of constraint values g (size m), in the
  /// constraints' own units (0 when feasible; +inf if any value is NaN).
  double Violation(const std::vector<double>& g) const;

 private:
  std::string name_ = "problem";
  std::vector<Variable> variables_;
  std::vector<Constraint> constraints_;
  std::string objective_name_ = "objective";
  std::string objective_unit_;
  EvaluateFn evaluate_;
  GradientFn gradient_;
  FiniteDifferenceOptions fd_;
};

}  // namespace sprung::optim
