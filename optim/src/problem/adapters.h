// Internal: the solver back-ends behind sprung::optim::Solve.
#pragma once

#include "sprung/optim/problem.h"
#include "sprung/optim/solver.h"

namespace sprung::optim::internal {

/// Both expect a validated problem and options.
Result SolveIpopt(const Problem& problem, const SolverOptions& options);
Result SolveNlopt(const Problem& problem, const SolverOptions& options);

/// True if the NLopt algorithm name is known (e.g. "LD_SLSQP").
bool IsNloptAlgorithm(const std::string& name);

}  // namespace sprung::optim::internal
