// Pareto tools: non-dominated filtering and an epsilon-constraint sweep.
#pragma once

#include <cstddef>
#include <vector>

#include "sprung/optim/problem.h"
#include "sprung/optim/solver.h"

namespace sprung::optim {

enum class Sense { kMinimize, kMaximize };

/// Indices (ascending) of the non-dominated points. points[k] holds the m
/// objective values of point k (any units, all rows of size m =
/// senses.size()). A point dominates another when it is no worse in every
/// objective and strictly better in one. Identical points do not dominate
/// each other (both are kept). A point with a NaN objective is never on the
/// front and never dominates. O(n log n) for m = 2, O(n^2 m) otherwise.
/// Throws InputError when a row has the wrong size or senses is empty.
std::vector<std::size_t> NonDominated(const std::vector<std::vector<double>>& points,
                                      const std::vector<Sense>& senses);

struct EpsilonSweepOptions {
  /// Index of the constraint g_eps that becomes the second objective.
  std::size_t constraint = 0;
  /// true: g_eps <= eps (g_eps is minimised as second objective);
  /// false: g_eps >= eps (maximised). The other bound is kept as defined.
  bool upper = true;
  std::vector<double> eps_values;  ///< in the constraint's unit, solved in this order
  bool warm_start = true;          ///< start each solve from the previous solution
  SolverOptions solver;            ///< checkpoint_path, when set, gets suffix ".eps<k>"

  /// Throws InputError (empty list, NaN eps, index out of range for `problem`).
  void Validate(const Problem& problem) const;
};

struct SweepPoint {
  double eps = 0.0;
  Result result;
  /// {f1, g_eps} at the solution (objective units, constraint unit).
  std::vector<double> objectives;
  bool on_front = false;  ///< feasible, converged and non-dominated
};

struct EpsilonSweepResult {
  std::vector<SweepPoint> points;  ///< one per eps value, in order
  std::vector<std::size_t> front;  ///< indices into points of the front, ascending
};

/// Solves min f1 subject to the problem's constraints with g_eps bounded by
/// each eps in turn. The front keeps converged feasible points that are not
/// dominated (f1 min; g_eps min when `upper`, else max). Each point has its
/// own Result (status, message). Throws only InputError for bad input.
EpsilonSweepResult EpsilonConstraintSweep(const Problem& problem,
                                          const EpsilonSweepOptions& options);

}  // namespace sprung::optim
