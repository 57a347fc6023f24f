// Checkpoint of an optimisation run: a JSON file written atomically after
// every new batch of evaluations and every iteration, so that an overnight
// run can be resumed after a crash or a kill. Resuming replays the cached
// evaluations (no model call) so the resumed run follows the same path and
// gives the same result as an uninterrupted one.
//
// Format (format = "sprung.optim.checkpoint", version = 1):
//   problem: {name, solver, variables: [{name, lower, upper, initial, scale}],
//             constraints: [{name, lower, upper}]}
//   iteration, x, f, violation, elapsed_s, n_evaluations
//   best_feasible: {x, f, g, violation} or null
//   evaluations: [{x, f, g, ok, message}]  (in the order of first use)
//   gradients:   [{x, ok, grad_f, jac_g, message}] (user gradients only)
//   history:     [{iteration, n_evaluations, f, violation, elapsed_s}]
// Non-finite numbers are written as the strings "nan", "inf", "-inf";
// finite ones with round-trip precision.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "sprung/optim/evaluator.h"
#include "sprung/optim/problem.h"
#include "sprung/optim/solver.h"

namespace sprung::optim {

struct Checkpoint {
  std::string problem_name;
  std::string solver;                   ///< "ipopt", "nlopt:LD_SLSQP", ...
  std::vector<Variable> variables;      ///< name, bounds, initial, scale (no unit needed)
  std::vector<Constraint> constraints;  ///< name, bounds
  int iteration = 0;
  std::vector<double> x;
  double f = 0.0;
  double violation = 0.0;
  double elapsed_s = 0.0;
  int n_evaluations = 0;
  bool has_best_feasible = false;
  CachedEvaluation best_feasible;
  std::vector<CachedEvaluation> evaluations;
  std::vector<CachedGradient> gradients;
  std::vector<HistoryEntry> history;
};

/// Serialises to JSON text (see format above).
std::string CheckpointToJson(const Checkpoint& cp);
/// Parses JSON text; `source` names the file in error messages. Throws
/// InputError for malformed content (naming the key that is wrong).
Checkpoint CheckpointFromJson(const std::string& text, const std::filesystem::path& source);

/// Atomic write (sprung::WriteFileAtomic). Throws InputError on IO failure.
void WriteCheckpoint(const std::filesystem::path& path, const Checkpoint& cp);
/// Reads and parses a checkpoint file. Throws InputError.
Checkpoint ReadCheckpoint(const std::filesystem::path& path);

/// Throws InputError if `cp` was written for another problem definition or
/// solver (names, bounds, initial point, scales, solver string), saying what
/// differs and what to do (delete the file or choose another path).
void CheckCheckpointMatches(const Checkpoint& cp, const Problem& problem, const std::string& solver,
                            const std::filesystem::path& path);

}  // namespace sprung::optim
