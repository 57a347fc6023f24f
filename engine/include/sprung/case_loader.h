// Building a Model from a case file (TOML with explicit units). The case-file
// reference is docs/case-file.md.
#pragma once

#include <filesystem>
#include <memory>

#include "sprung/case_file.h"
#include "sprung/model.h"
#include "sprung/ode.h"

namespace sprung {

/// Solver settings a case may carry in its [solver] table.
struct CaseSolverSettings {
  IntegratorOptions integrator;
};

/// Builds the immutable model of a parsed case. Throws InputError naming the
/// file, key, line, value and what was expected, for any bad input (unknown or
/// missing keys, wrong units, negative masses, non-positive-definite inertia,
/// zero-length axes, non-monotonic tables, a rod shorter than the crank radius).
std::shared_ptr<const Model> BuildModel(const CaseFile& file,
                                        CaseSolverSettings* solver = nullptr);

/// Loads `path` (a case .toml, or a folder holding case.toml) and builds the model.
std::shared_ptr<const Model> LoadModel(const std::filesystem::path& path,
                                       CaseSolverSettings* solver = nullptr);

/// Resolves a case argument: a .toml file, or a folder with case.toml in it.
std::filesystem::path ResolveCasePath(const std::filesystem::path& path);

}  // namespace sprung
