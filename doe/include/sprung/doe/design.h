// A unit design by sampler name: the samplers of samplers.h behind one
// options struct, as `sprung sweep --sampler NAME -n RUNS --levels L --seed S`
// chooses them.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "sprung/doe/samplers.h"

namespace sprung::doe {

struct DesignOptions {
  /// lhs, maximin (Latin hypercube, random or maximin; maximin falls back to
  /// random above LhsOptions::max_runs_maximin), sobol (scrambled), factorial,
  /// ccd, saltelli, morris.
  std::string sampler = "maximin";
  std::size_t runs = 0;    ///< runs (lhs, maximin, sobol), base runs (saltelli), trajectories (morris)
  std::size_t levels = 3;  ///< factorial levels per factor; morris grid levels (even, else 4)
  std::uint64_t seed = 1;
  /// Throws InputError for an unknown sampler or missing runs.
  void Validate() const;
};

/// The unit design of `dims` factors. Throws InputError (see Validate).
UnitDesign MakeUnitDesign(const DesignOptions& options, std::size_t dims);

}  // namespace sprung::doe
