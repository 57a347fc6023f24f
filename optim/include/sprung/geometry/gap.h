// Minimum gap between a moving pump unit and the compressor shell.
//
// Frames: shell frame S (inertial, z up); block frame B fixed to the pump
// unit, coinciding with S in the reference configuration. A pose maps B to S:
// x_S = R x_B + t.
//
// Gap of a pump vertex at a pose: signed distance of the moved vertex to the
// shell surface, positive inside the shell, negative = penetration depth.
// Gap of a shell vertex at a pose: signed distance of R^T (v - t) to the pump
// surface in B, positive outside the pump unit, negative = penetration.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "sprung/geometry/mesh.h"
#include "sprung/simulation.h"

namespace sprung::geometry {

/// Rigid pose of the pump unit: x_S = rotation * x_B + translation.
struct Pose {
  double time_s = 0.0;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();  ///< m
};

struct GapOptions {
  /// true: pose-tree bound (fast path); false: every pose, every vertex.
  bool fast = true;
  /// Fast path only: per-vertex results are certified lower bounds within
  /// `tolerance_m` of the exact minimum (never optimistic). The global
  /// minimum is always refined to the exact value. m, >= 0.
  double tolerance_m = 1e-6;
  /// Fast path only, optional two-tier accuracy (off when <= tolerance_m):
  /// vertices whose min gap is more than `far_band_m` above the global minimum
  /// are resolved to `far_tolerance_m` only (still never optimistic); all
  /// vertices within the band keep `tolerance_m`. m, in [0, 1e-3].
  double far_tolerance_m = 0.0;
  double far_band_m = 3e-3;   ///< m, > 0
  /// Critical region threshold: vertices with min gap <= global min +
  /// region_margin_m form the critical regions. m, > 0.
  double region_margin_m = 1e-3;
  /// Maximum number of critical regions returned per mesh.
  int max_regions = 10;
  /// Find the critical regions (VertexGaps::regions); false: none (what a
  /// study needs: it reads the minima only; the regions' connected
  /// components cost about 1.3 M instructions per household event, 5 % of a
  /// study-mode event).
  bool regions = true;
  /// Compute the shell-vertex side (distance of shell vertices to the pump).
  bool shell_side = true;
  /// Fast path only. true: every vertex is resolved (to tolerance_m, or to
  /// far_tolerance_m outside the band, see above). false ("study" mode:
  /// what a sweep needs): only the vertices that can matter are resolved to
  /// tolerance_m: those whose minimum can lie within far_band_m of the global
  /// minimum and those that can be the minimum of their part (vertex label;
  /// the whole mesh when unlabelled). Every other vertex is discarded by a
  /// cheap bound and gets a certified lower bound instead (reported <= exact,
  /// and reported >= min(exact - tolerance_m, T) with T >= global min +
  /// far_band_m and T >= its part's minimum - tolerance_m; its pose is that of
  /// its best exact evaluation, -1 if none).
  /// So: never optimistic, within tolerance_m for every vertex within
  /// far_band_m of the minimum, every part minimum within tolerance_m, the
  /// global minimum exact. far_tolerance_m is not used in this mode.
  bool all_vertices = true;
  void Validate() const;
};

/// A connected set of vertices (on one mesh) whose min gap is critical.
struct GapRegion {
  std::string name;           ///< part label and/or location of the region centroid, e.g. "cylinder head (side +x, az 0 deg, z 12 mm)"
  double min_gap_m = 0.0;
  int vertex = -1;            ///< vertex with the smallest gap
  int pose = -1;              ///< pose index of that minimum
  double time_s = 0.0;
  int vertex_count = 0;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();  ///< m, in the mesh's own frame
};

/// Per-vertex minima of one mesh.
struct VertexGaps {
  std::vector<double> min_gap_m;   ///< per vertex, m (lower bound within tolerance on the fast path)
  std::vector<int> pose;           ///< pose index where the best evaluated value occurs
  std::vector<double> time_s;      ///< time of that pose, s
  std::vector<GapRegion> regions;  ///< ranked by min gap, smallest first
};

struct GapResult {
  VertexGaps pump;    ///< per pump-unit vertex (distance of moved vertex to the shell)
  VertexGaps shell;   ///< per shell vertex (distance to the moved pump surface); empty if !shell_side
  double min_gap_m = 0.0;           ///< global minimum (exact), m; < 0: penetration depth
  int min_pose = -1;                ///< pose index of the global minimum
  double min_time_s = 0.0;
  Eigen::Vector3d min_point_shell = Eigen::Vector3d::Zero();  ///< on the shell, S frame, m
  Eigen::Vector3d min_point_pump = Eigen::Vector3d::Zero();   ///< on the moved pump, S frame, m
  Eigen::Vector3d min_point_pump_b = Eigen::Vector3d::Zero(); ///< same point in B, m
  bool penetration = false;         ///< min_gap_m < 0
  long long distance_queries = 0;   ///< work (benchmarks): node visits + direct face distances
};

/// What every gap computation of one case shares: the pump and shell meshes,
/// the shell's (and optionally the pump's) distance hierarchy, the centroids,
/// the vertex parts and the exact gap of every vertex in the reference
/// configuration (identity pose), from which the study mode discards most
/// vertices without a query. Building it costs about 20k distance queries.
/// Immutable once built and thread-safe: a study builds it ONCE and shares
/// it read-only between its runs, which pass only their poses. (It also
/// holds a conservative sampled distance field of the shell that the study
/// mode fills on first use, thread-safe and with values independent of who
/// computes them: results do not depend on the order or thread count.)
class GapContext {
 public:
  /// `pump` in B (m), `shell` in S (m), both closed and outward oriented
  /// (the meshes are copied). `shell_side`: also build the pump's hierarchy
  /// (needed by GapOptions::shell_side = true).
  GapContext(const TriMesh& pump, const TriMesh& shell, bool shell_side = true);
  /// The same context with a disk cache of its per-mesh products in
  /// `cache_dir` (GapCacheDir(); empty: none, as above). The products are
  /// the exact reference gaps of the vertices (one query each: most of the
  /// context's build), the meshes' distance hierarchies (MeshDistance::
  /// Serialize) and the nodes of the shell's sampled field that
  /// earlier studies of the same meshes computed; files
  /// `<key>.pump-ref`, `<key>.shell-ref`, `<key>.shell-bvh`, `<key>.pump-bvh`,
  /// `<key>.field` under a key of the
  /// meshes' content (every coordinate, face index and vertex label of
  /// both). Each file is versioned, written atomically, checked on reading
  /// (version, key, size, checksum of its data, and a few of its values
  /// recomputed by exact queries; for a hierarchy every node's box and a
  /// few pseudo-normals) and ignored when anything differs; the
  /// field's file is rewritten when the context is destroyed if its runs
  /// computed new nodes. The values read are those the context would
  /// compute, so every result is identical with or without the cache (and
  /// whatever it holds); only the time differs. An unwritable folder only
  /// costs the time.
  GapContext(const TriMesh& pump, const TriMesh& shell, bool shell_side,
             const std::filesystem::path& cache_dir);
  const TriMesh& pump() const;
  const TriMesh& shell() const;
  bool has_shell_side() const;
  /// The shell's sampled distance field (distance_field.h), sampled lazily
  /// by the study mode: bricks of 8^3 cells allocated and bytes held, exact
  /// queries spent on the sampling so far (one per computed node), cell and
  /// cap, m.
  struct FieldStats {
    long long bricks = 0, bytes = 0, queries = 0;
    double cell_m = 0.0, cap_m = 0.0;
    long long restored = 0;  ///< nodes read from the disk cache
  };
  FieldStats field_stats() const;
  /// What the disk cache gave this context: the vertices' reference gaps
  /// read (pump side; shell side when built with it) instead of computed,
  /// and the distance hierarchies (MeshDistance::Restore) of the shell and
  /// (when built with the shell side) of the pump instead of built.
  struct CacheStats {
    bool pump_reference = false, shell_reference = false;
    bool shell_hierarchy = false, pump_hierarchy = false;
  };
  CacheStats cache_stats() const;

  struct Impl;
  const Impl& impl() const { return *impl_; }

 private:
  std::shared_ptr<const Impl> impl_;
};

/// Folder of the gap contexts' disk cache: $SPRUNG_CACHE_DIR/gap-context
/// (SPRUNG_CACHE_DIR empty or "off": none), else
/// $XDG_CACHE_HOME/sprung/gap-context, else $HOME/.cache/sprung/gap-context;
/// empty path = no cache (as MeshCheckCacheDir, mesh.h).
std::filesystem::path GapCacheDir();

/// RequirePumpInsideShell (mesh.h) from a context: the same checks, the
/// same InputError, with the context's reference-configuration gaps for the
/// vertices and CGAL's exact surface test only for the pump faces that the
/// gaps (1-Lipschitz bounds) and one query per face cannot certify clear of
/// the shell (none on the shipped household meshes).
void RequirePumpInsideShell(const GapContext& context, const std::string& pump_name,
                            const std::string& shell_name);

/// ComputeGap with a prebuilt context (see the overload below); throws
/// InputError if options.shell_side and the context was built without it.
GapResult ComputeGap(const GapContext& context, const std::vector<Pose>& poses,
                     const GapOptions& options = {});

/// Computes per-vertex and global minimum gaps over all poses.
/// `pump` in B (m), `shell` in S (m), both closed and outward oriented.
/// Deterministic for any thread count (TBB over vertices).
/// Throws InputError if poses is empty or options are invalid.
GapResult ComputeGap(const TriMesh& pump, const TriMesh& shell,
                     const std::vector<Pose>& poses, const GapOptions& options = {});

/// Block poses of a simulation (SimulationOptions::record_poses) as geometry
/// poses: x_S = R x_B + r, time kept.
std::vector<Pose> ToGeometryPoses(const std::vector<::sprung::Pose>& poses);
/// The same into `out` (its elements replaced, its capacity kept: a caller
/// that converts every run's poses keeps one vector instead of a fresh
/// block per run).
void ToGeometryPoses(const std::vector<::sprung::Pose>& poses, std::vector<Pose>* out);

/// Bound on the displacement of any point at distance <= radius (m) from
/// `centre` (B frame) between poses a and b: |dT| + ||Ra - Rb||_2 * radius.
double PoseDisplacementBound(const Pose& a, const Pose& b, const Eigen::Vector3d& centre,
                             double radius);

/// Synthetic start/stop event for tests and benchmarks: `count` poses over
/// `duration_s`, a damped 6-DOF oscillation (translation amplitude
/// `amplitude_m`, rotation amplitude `amplitude_rad`, about 25 Hz rocking)
/// plus a seeded random walk. Deterministic for a seed.
std::vector<Pose> SyntheticEventPoses(int count, double duration_s, double amplitude_m,
                                      double amplitude_rad, unsigned long long seed);

/// Labels connected regions of `selected` vertices (edge-connected on the
/// mesh); returns a region id per vertex (-1 unselected) and the count.
std::vector<int> ConnectedVertexRegions(const TriMesh& mesh, const std::vector<char>& selected,
                                        int* count);

/// Location name in the shell frame, e.g. "side +x (az 5 deg, z -40 mm)",
/// "top", "bottom". Point in m.
std::string LocationName(const Eigen::Vector3d& p, const Box3& box);

}  // namespace sprung::geometry
