// The steps of `sprung optimize` around the solve (optimize_problem.h holds
// the problem itself): the exact mesh gap of a design, the optimised case
// document, the constraints that hold a design that did not converge, and
// the epsilon-constraint Pareto sweep (gap margin or transmitted force
// against the shell size).
#pragma once

#include <cstddef>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "sprung/case_file.h"
#include "sprung/geometry/gap.h"
#include "sprung/geometry/mesh.h"
#include "sprung/optim/problem.h"
#include "sprung/optim/solver.h"
#include "sprung/study/optimize_problem.h"

namespace sprung::study {

/// Exact gap of a design: its event simulated with poses, the shell meshed,
/// geometry::ComputeGap over every pose (0.01 mm near the minimum, 0.2 mm
/// elsewhere, never optimistic; the global minimum exact).
struct ExactGap {
  bool ok = false;
  std::string message;  ///< why not ok (the simulation failed)
  geometry::TriMesh shell;  ///< the design's shell, S frame, m
  geometry::GapResult gap;
};
ExactGap ComputeExactGap(const OptimizeModel& model, const std::vector<double>& x);

/// The smallest smooth sector gap of a design, mm (NaN if none).
double MinGap(const DesignReport& design);

/// The case with the design keys of x set, the data-file paths that exist
/// relative to the case made absolute, and [meshes] shell replaced by
/// `shell_mesh_name` (written in mm).
CaseFile OptimisedCase(const OptimizeModel& model, const std::vector<double>& x,
                       const std::string& shell_mesh_name);

/// For a result without multipliers (time budget, iteration limit): adds to
/// result->active every constraint within 1 % of one of its bounds, with a
/// sentence that says so. Does nothing if result->active is not empty.
void AddConstraintsAtBounds(const optim::Problem& problem, optim::Result* result);

struct ParetoOptions {
  std::string kind;  ///< "gap" (gap margin, mm) or "force" (shell_force_rms_N, N)
  int points = 5;    ///< 2..50
  /// eps range (mm for gap, N for force); default: gap 0.5..2x the margin,
  /// force 0.7..1x the optimum's force.
  std::optional<std::pair<double, double>> range;
  bool resume = false;  ///< keep the checkpoints of the points
  std::function<void(const std::string&)> progress;  ///< one line per point; may be empty
  void Validate() const;  ///< throws InputError
};

/// One design of the sweep (or the base and the optimum, for the tables).
struct ParetoDesign {
  std::string label;  ///< "P<k>", with '*' on the front
  std::vector<double> x;
  DesignReport rep;
  optim::Result result;
  double eps = std::numeric_limits<double>::quiet_NaN();
};

struct ParetoSweep {
  std::vector<ParetoDesign> designs;  ///< in eps order (force: from the loose limit down)
  std::vector<std::size_t> front;     ///< indices of the non-dominated designs
  double eps_low = 0, eps_high = 0;
};

/// The epsilon-constraint sweep from the optimum (warm starts): each point is
/// the smallest shell with every gap constraint >= eps, or the transmitted
/// force <= eps. Checkpoints: solver.checkpoint_path + ".pareto<k>". Throws
/// InputError for bad options or a force sweep without the force response.
ParetoSweep RunParetoSweep(const OptimizeModel& model, const optim::Problem& problem,
                           const optim::SolverOptions& solver, const optim::Result& optimum,
                           const DesignReport& best, const ParetoOptions& options);

}  // namespace sprung::study
