// A conservative sampled distance field of a mesh: a lower bound of the
// unsigned point-mesh distance that costs a few nanoseconds per query (the
// gap's study mode uses one of the shell, held by its GapContext).
//
// Why hand-written: CGAL has AABB trees (exact queries, what MeshDistance
// does) but no sampled distance field, and the grid generators found
// (SDFGen / Bridson's fast sweeping, CubbyFlow's TriangleMeshToSDF,
// OpenVDB's level sets, not packaged here) approximate the distance without a
// bound on their error. This one is certified: it never exceeds the true
// distance.
//
// The bound: the squared distance d^2 to ANY closed set S is semiconcave,
// d^2(x) - |x|^2 = min_{s in S} (|s|^2 - 2 x.s) is a minimum of affine
// functions, hence concave. Trilinear interpolation I of a concave function
// at p is <= its value at p (Jensen: the weights w_i are >= 0, sum to 1 and
// sum_i w_i c_i = p), and I[|x|^2](p) - |p|^2 = sum_i w_i |c_i - p|^2 =
// h^2 sum_a t_a (1 - t_a) (t_a: p's fractional cell coordinates, h the cell
// size). Hence, for node values v_i <= d^2(c_i),
//     d(p)^2 >= sum_i w_i v_i - h^2 sum_a t_a (1 - t_a),
// whatever the shape of the mesh (no smoothness, no convexity). The error is
// at most 3 h^2 / 4 in d^2, i.e. about 3 h^2 / (8 d) in d: 0.14 mm at
// d = 11 mm for h = 2 mm, small where it matters (far from the surface, where
// a 1-Lipschitz bound from the nearest node loses h sqrt(3) / 2 = 1.7 mm).
//
// Storage: bricks of 8^3 cells (9^3 float nodes, 2.9 kB, allocated on
// first use: neighbouring nodes share cache lines), each node the squared
// distance rounded down, computed on first use by one exact query clamped at
// `cap` (min(d, cap)^2 <= d^2 keeps the bound valid and is cheaper far from
// the surface). Only the nodes of the cells actually queried are computed
// (the gap's study mode touches a thin layer around the pump's points near
// the shell). Nodes are atomics: two threads may compute the same node and
// store the same value, so the values, and every bound, do not depend on
// the thread count or the order of the queries. Points outside the grid get
// 0 (a valid lower bound).
#pragma once

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "sprung/geometry/distance.h"
#include "sprung/geometry/mesh.h"

namespace sprung::geometry {

/// Frees a block of restored field nodes (LowerDistanceField's own use).
struct FieldBlockFree {
  std::size_t count = 0;
  void operator()(std::atomic<float>* p) const;
};

class LowerDistanceField {
 public:
  /// `dist`: the mesh's exact distance structure (must outlive the field).
  /// The grid covers `box` (m) plus one cell; `cell_m` > 0 the cell size,
  /// `cap_m` > 0 the clamp of the stored distances (m).
  LowerDistanceField(const MeshDistance* dist, const Box3& box, double cell_m, double cap_m);
  LowerDistanceField(const LowerDistanceField&) = delete;
  LowerDistanceField& operator=(const LowerDistanceField&) = delete;

  /// Certified lower bound of the unsigned distance from `p` (m) to the
  /// mesh, m: never above it, at most cap_m. Computes the nodes of p's cell
  /// on first use (thread-safe).
  double LowerBound(const Eigen::Vector3d& p) const;
  /// The smallest LowerBound(c)^2 (m^2) over the 8 corners c of the box
  /// o +- half (m), corners k = i + 2 j + 4 l (bit set: at +half on x, y,
  /// z), each value exactly LowerBound(c) squared. The corner `first`
  /// (0..7) is evaluated alone first: when its value is below `need` (m^2)
  /// it is returned (< need, possibly 0; only its cell is loaded), else the
  /// minimum over all 8. So the result is the minimum whenever it is >=
  /// need, whatever `first` (a caller that expects the box to fail puts the
  /// corner nearest the surface first), and < need otherwise. Cheaper than
  /// 8 LowerBound calls: the corners' coordinates are computed per axis,
  /// corners in one cell share its node loads, the 8 corners' values are
  /// computed in vector lanes.
  double MinSquaredAtCorners(const Eigen::Vector3d& o, const Eigen::Vector3d& half, double need,
                             int first = 0) const;

  double cell_m() const { return h_; }
  double cap_m() const { return cap_; }
  /// Bricks allocated so far, bytes held, exact queries spent on the
  /// sampling so far (one per computed node).
  long long bricks() const { return bricks_used_.load(); }
  long long memory_bytes() const;
  long long sampling_queries() const { return queries_.load(); }

  /// The nodes computed so far with the grid's parameters, as bytes (a
  /// disk cache of a study's products, GapContext): every allocated brick.
  /// Call while no other thread computes nodes.
  std::string Serialize() const;
  /// Restores the nodes of Serialize()'s bytes. Only before the field's
  /// first use, and once (a second call returns false). Returns false and changes nothing when the bytes are not
  /// those of a field with the same grid (origin, cell, cap, cells per
  /// axis: compared exactly) or are malformed (a brick out of range, a
  /// value that is not a squared distance up to cap^2 or "not computed"),
  /// or when one of `verify` computed nodes taken evenly through the data,
  /// recomputed by an exact query, differs from its stored value by more
  /// than the float rounding (a stored value above the exact squared
  /// distance is never accepted). Restored values are what the field would
  /// compute (the same query, rounded down), so every bound is the same.
  /// With `in_place` (the owner of WRITABLE memory that `bytes` views, e.g.
  /// a copy-on-write mapping of the record, kept by the field), the
  /// restored bricks are that memory: no copy into fresh pages (0.5 MB for
  /// a household sweep's field); a node computed later in a restored brick
  /// is written there (the system copies that page for this process).
  bool Restore(std::string_view bytes, int verify, std::shared_ptr<void> in_place = nullptr);
  /// Nodes restored by Restore (computed ones among them).
  long long restored_nodes() const { return restored_; }

 private:
  static constexpr int kCells = 8;           // cells per brick edge
  static constexpr int kNodes = kCells + 1;  // nodes per brick edge
  std::atomic<float>* Brick(int brick) const;
  // Computes the cell's nodes not computed yet (n[k] < 0), stores them and
  // sets n[k]; `c`: the cell's integer coordinates.
  void ComputeNodes(std::atomic<float>* cell, const int* c, float* n) const;
  // The node values n[8] of cell `c` (integer coordinates), computing
  // those not computed yet.
  void LoadCell(const int* c, float* n) const;
  // The bound at fractional coordinates t of a cell of node values n.
  double CellBound(const float* n, const double* t) const;

  const MeshDistance* dist_;
  Eigen::Vector3d origin_;
  double h_, inv_h_, cap_;
  int cells_[3];   // cells per axis
  int bricks_[3];  // bricks per axis
  std::unique_ptr<std::once_flag[]> once_;
  // Per brick its node array once allocated (published after call_once), so
  // that a lookup of an existing brick is one acquire load.
  std::unique_ptr<std::atomic<std::atomic<float>*>[]> ready_;
  // Per brick kNodes^3 squared distances (m^2), < 0: not computed yet.
  mutable std::vector<std::unique_ptr<std::atomic<float>[]>> nodes_;
  // The bricks Restore filled: one block of count x kNodes^3 nodes
  // (populated memory), published in ready_ like the allocated ones.
  std::unique_ptr<std::atomic<float>[], FieldBlockFree> restored_block_;
  std::shared_ptr<void> restored_in_place_;  // or the memory restored in place
  mutable std::atomic<long long> bricks_used_{0}, queries_{0};
  long long restored_ = 0;
};

// (Both helpers forced inline: called out of line they cost LowerBound
// and MinSquaredAtCorners more than the loads they share saved, callgrind.)
[[gnu::always_inline]] inline void LowerDistanceField::LoadCell(const int* c, float* n) const {
  static_assert(kCells == 8, "brick coordinates below are shifts by 3");
  const int bi = c[0] >> 3, bj = c[1] >> 3, bk = c[2] >> 3;
  const int brick_id = (bk * bricks_[1] + bj) * bricks_[0] + bi;
  // The brick exists (after its first use): one acquire load.
  std::atomic<float>* brick = ready_[brick_id].load(std::memory_order_acquire);
  if (brick == nullptr) brick = Brick(brick_id);
  constexpr int sj = kNodes, sk = kNodes * kNodes;
  const int li = c[0] & 7, lj = c[1] & 7, lk = c[2] & 7;
  std::atomic<float>* cell = brick + lk * sk + lj * sj + li;
  // The cell's corners k = i + 2 j + 4 l at offsets i + j sj + l sk
  // (written out: a loop here was not unrolled).
  // A node not computed yet holds -1: the sign bits of the 8 values OR-ed
  // (a computed value is >= +0; a -0 restored from a file only costs a
  // ComputeNodes call that computes nothing: it skips values >= 0), in the
  // integer registers the atomic loads use, instead of a float minimum.
  std::uint32_t sign = 0;
  const auto load = [cell, &sign](int offset) {
    const float v = cell[offset].load(std::memory_order_relaxed);
    sign |= std::bit_cast<std::uint32_t>(v);
    return v;
  };
  n[0] = load(0);
  n[1] = load(1);
  n[2] = load(sj);
  n[3] = load(sj + 1);
  n[4] = load(sk);
  n[5] = load(sk + 1);
  n[6] = load(sk + sj);
  n[7] = load(sk + sj + 1);
  if (sign >> 31) ComputeNodes(cell, c, n);  // first use of some of the cell's nodes
}

[[gnu::always_inline]] inline double LowerDistanceField::CellBound(const float* n, const double* t) const {
  const double x0 = 1.0 - t[0], x1 = t[0], y0 = 1.0 - t[1], y1 = t[1];
  const double e00 = x0 * n[0] + x1 * n[1], e10 = x0 * n[2] + x1 * n[3];
  const double e01 = x0 * n[4] + x1 * n[5], e11 = x0 * n[6] + x1 * n[7];
  const double interp = (1.0 - t[2]) * (y0 * e00 + y1 * e10) + t[2] * (y0 * e01 + y1 * e11);
  const double curv = h_ * h_ * (t[0] * x0 + t[1] * y0 + t[2] * (1.0 - t[2]));
  const double s = interp - curv;
  if (!(s > 0.0)) return 0.0;
  // Margin for the rounding of the interpolation (relative 1e-9, far above
  // double rounding, far below any tolerance).
  return std::sqrt(s) * (1.0 - 1e-9) - 1e-12;
}

// Inline (issue 15, session 12): the field walks make ~6k lookups per
// household event; the call and its register saves were ~8 % of a lookup's
// ~170 instructions.
[[gnu::always_inline]] inline double LowerDistanceField::LowerBound(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d u = (p - origin_) * inv_h_;
  int c[3];
  double t[3];
  for (int a = 0; a < 3; ++a) {
    // u >= 0: truncation is the floor (outside the grid, or NaN: 0).
    if (!(u[a] >= 0.0) || u[a] >= cells_[a]) return 0.0;
    c[a] = static_cast<int>(u[a]);
    t[a] = u[a] - c[a];
  }
  float n[8];
  LoadCell(c, n);
  return CellBound(n, t);
}

}  // namespace sprung::geometry
