// Seeded, reproducible samplers of the unit cube [0,1]^d. Map the points to
// factor values with MapDesign (factors.h). References in doe/README.md.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace sprung::doe {

/// A design in unit-cube coordinates: rows[run][dimension], each in [0, 1].
using UnitDesign = std::vector<std::vector<double>>;

// ---------------------------------------------------------------------------
// Latin hypercube

struct LhsOptions {
  std::size_t runs = 0;  ///< n >= 1
  std::size_t dims = 0;  ///< d >= 1
  std::uint64_t seed = 1;
  /// kRandom: independent random permutations. kMaximin: the permutations are
  /// optimised by simulated annealing on column-wise swaps (Morris & Mitchell
  /// 1995): the chain minimises phi_p = (sum_{i<j} dist_ij^-p)^(1/p) on the
  /// integer levels; half of the moves involve a point of the closest pair
  /// ("critical points"). The best state visited is kept by the exact maximin
  /// criterion (largest minimum distance, then smallest phi_p) for n <= 200,
  /// by phi_p above. `restarts` independent chains; the best chain wins.
  /// A small p (default 5) gives a smoother landscape; the exact selection
  /// keeps the maximin goal.
  enum class Criterion { kRandom, kMaximin } criterion = Criterion::kMaximin;
  /// true: points at stratum centres (i + 0.5)/n; false: uniform jitter in
  /// each stratum (i + U)/n.
  bool centered = false;
  std::size_t iterations = 0;  ///< swaps per chain; 0 = auto max(2e4, min(100 n d, 2e7 / n))
  std::size_t restarts = 4;    ///< chains (>= 1)
  double p = 5.0;              ///< exponent of phi_p (> 0)
  std::size_t max_runs_maximin = 2000;  ///< kMaximin refused above (n^2 doubles of memory)
  void Validate() const;
};

/// Latin hypercube levels: levels[run][dim] is a permutation of 0..n-1 per
/// column (the stratum of each run). Deterministic in the seed.
std::vector<std::vector<std::size_t>> LatinHypercubeLevels(const LhsOptions& options);
/// Latin hypercube in [0,1)^d: exactly one point in each of the n strata
/// [i/n, (i+1)/n) of every column.
UnitDesign LatinHypercube(const LhsOptions& options);
/// Smallest squared Euclidean distance between two rows of integer levels
/// (the maximin criterion on the level grid). Precondition: >= 2 rows.
std::uint64_t MinSquaredDistance(const std::vector<std::vector<std::size_t>>& levels);

// ---------------------------------------------------------------------------
// Sobol'

/// Number of dimensions with built-in direction numbers (Joe & Kuo 2008,
/// new-joe-kuo-6.21201, dimension 1 = van der Corput).
std::size_t SobolMaxDims();
/// The 32 direction numbers v_1..v_32 (as 32-bit integers, v_k = m_k 2^(32-k))
/// of Sobol' dimension `dim` (0-based). Precondition: dim < SobolMaxDims().
std::array<std::uint32_t, 32> SobolDirections(std::size_t dim);

struct SobolOptions {
  std::size_t runs = 0;  ///< 1 <= n <= 2^32 (powers of 2 keep the net balanced)
  std::size_t dims = 0;  ///< 1 <= d <= SobolMaxDims()
  /// Points skipped at the start of the sequence (in Gray-code order).
  std::uint64_t skip = 0;
  /// kNone: the plain sequence (first point 0). kLinearMatrixShift: random
  /// lower-triangular linear matrix scrambling plus a random digital shift
  /// (Matousek 1998), per dimension, from the seed.
  enum class Scramble { kNone, kLinearMatrixShift } scramble = Scramble::kNone;
  std::uint64_t seed = 1;
  void Validate() const;
};

/// Sobol' points in Gray-code order (Antonov & Saleev), x_i * 2^-32, in [0,1).
UnitDesign Sobol(const SobolOptions& options);

// ---------------------------------------------------------------------------
// Full factorial and central composite

/// Full factorial: all combinations of levels[j] levels of each factor, the
/// first factor varying fastest. Level l of L maps to u = l/(L-1) (u = 0.5 if
/// L = 1), so MapUnit gives low..high inclusive and, for a discrete factor
/// with L = number of levels, each level once. Throws InputError if a level
/// count is 0 or the design exceeds 10^8 runs.
UnitDesign FullFactorial(const std::vector<std::size_t>& levels);

struct CcdOptions {
  std::size_t dims = 0;  ///< 1 <= d <= 20
  /// kFaceCentred: axial points on the faces (alpha = 1), corners at 0/1.
  /// kCircumscribed: rotatable alpha = (2^d)^(1/4); axial points at 0/1 and
  /// corners at (1 -+ 1/alpha)/2.
  enum class Type { kFaceCentred, kCircumscribed } type = Type::kFaceCentred;
  std::size_t center_points = 1;
  void Validate() const;
};

/// Central composite design scaled to [0,1]: 2^d corners (standard order,
/// first factor fastest), then 2d axial points (factor 1 low, factor 1 high,
/// factor 2 low...), then the centre points. 2^d + 2d + n_c runs.
UnitDesign CentralComposite(const CcdOptions& options);

// ---------------------------------------------------------------------------
// Saltelli (Sobol' indices) and Morris (elementary effects)

struct SaltelliOptions {
  std::size_t dims = 0;       ///< d >= 1, 2d <= SobolMaxDims()
  std::size_t base_runs = 0;  ///< N >= 2 (a power of 2 is best)
  /// true: scrambled Sobol' base (linear matrix + shift); false: plain Sobol'
  /// skipping the first point (0).
  bool scrambled = true;
  std::uint64_t seed = 1;
  void Validate() const;
};

/// Saltelli design: a 2d-dimensional Sobol' sample of N points gives A (first
/// d columns) and B (last d). Ordering in blocks of N rows: rows [0, N) = A,
/// [N, 2N) = B, then for i = 0..d-1 rows [(2+i)N, (3+i)N) = AB_i (A with
/// column i taken from B). N (d + 2) runs in total.
UnitDesign Saltelli(const SaltelliOptions& options);

struct MorrisOptions {
  std::size_t dims = 0;          ///< d >= 1
  std::size_t trajectories = 0;  ///< r >= 1
  std::size_t levels = 4;        ///< p >= 2 and even; grid {0, 1/(p-1), ..., 1}
  std::uint64_t seed = 1;
  void Validate() const;
};

/// Morris (1991) trajectories: r trajectories of d+1 points each, rows
/// [t(d+1), (t+1)(d+1)) for trajectory t. Each step changes one factor (in a
/// random order) by +-Delta, Delta = p / (2(p-1)), from a random base point of
/// the grid. r (d + 1) runs.
UnitDesign Morris(const MorrisOptions& options);

}  // namespace sprung::doe
