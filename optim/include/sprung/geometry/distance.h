// Exact point-to-mesh distance with a bounding volume hierarchy (own code, no
// CGAL), signed with angle-weighted pseudo-normals (Baerentzen & Aanaes 2005):
// exact for closed, consistently oriented manifold meshes.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "sprung/geometry/mesh.h"

namespace sprung::geometry {

/// Result of a distance query.
struct ClosestPoint {
  double distance = 0.0;        ///< m; signed: > 0 outside the mesh, < 0 inside
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  ///< closest point on the surface, m
  int face = -1;                ///< face of the closest point, -1 if none within cutoff
};

/// One face near a query point (see MeshDistance::FacesWithin).
struct FaceDistance {
  double distance = 0.0;                            ///< unsigned, m
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  ///< closest point on the face, m
  int face = -1;
};

/// Immutable distance structure over a mesh; thread-safe queries.
class MeshDistance {
 public:
  MeshDistance() = default;
  /// Builds the hierarchy (O(n log n)); the mesh is copied.
  explicit MeshDistance(const TriMesh& mesh);

  /// Signed distance of `p` (m) to the surface: > 0 outside, < 0 inside.
  ClosestPoint Signed(const Eigen::Vector3d& p) const;
  /// Unsigned distance if it is < cutoff (face >= 0, point set); otherwise
  /// face = -1 and distance = cutoff, a lower bound of the true distance.
  ClosestPoint UnsignedWithin(const Eigen::Vector3d& p, double cutoff) const;
  /// Signed distance if |distance| < cutoff; otherwise face = -1 and
  /// distance = +-cutoff is not set (0): the caller knows |d| >= cutoff only.
  ClosestPoint SignedWithin(const Eigen::Vector3d& p, double cutoff) const;
  /// Same queries with a warm start: `hint_face` (e.g. the previous result's
  /// face for a nearby point) is tested first, which tightens the search.
  /// Results are identical to the queries without hint.
  ClosestPoint SignedHint(const Eigen::Vector3d& p, int hint_face) const;
  ClosestPoint UnsignedWithinHint(const Eigen::Vector3d& p, double cutoff, int hint_face) const;

  /// Every face whose unsigned distance to `p` is < `radius` (m), appended
  /// to `out` (cleared first) in an unspecified but deterministic order.
  void FacesWithin(const Eigen::Vector3d& p, double radius, std::vector<FaceDistance>* out) const;

  /// Unsigned distance from `p` to face `face` (m) and the closest point.
  FaceDistance DistanceToFace(const Eigen::Vector3d& p, int face) const;

  /// The hierarchy and the vertex and edge pseudo-normals as bytes (native
  /// endian; a disk cache of the gap context stores them with a key of the
  /// mesh and a checksum): what the constructor computes beyond the mesh,
  /// the face normals and triangles included. About 5.1 MB for the
  /// household shell (20.4k faces). Empty if empty().
  std::string Serialize() const;
  /// The MeshDistance of `mesh` from the bytes Serialize() gave for the same
  /// mesh: every query then gives the same values, faces and points as a
  /// newly built one, at a fraction of the build's cost (no sort, no
  /// surface-area splits, no angles). nullopt when the bytes are not those
  /// of a hierarchy of this version and build parameters with the mesh's
  /// vertex and face counts, when the tree is malformed (a node reached
  /// twice or never, a child before its parent, leaves not covering the
  /// triangles in order, a face order that is not a permutation), when a
  /// node's box is not exactly the box of its triangles (checked for every
  /// node: the queries are exact whatever the bytes held), or when one of 8
  /// vertex and 8 edge pseudo-normals taken evenly, recomputed as the
  /// constructor computes them, differs in a bit, or when a face normal, a
  /// triangle (its corners, face, normal and plane offset) or the face ->
  /// triangle index is not bit for bit what the constructor computes from
  /// the mesh and the face order (every one checked). With `backing` (an
  /// owner of the memory `bytes` views, e.g. a disk-cache record's
  /// mapping), every array is read in place from `bytes` for as long as the
  /// MeshDistance lives (it keeps `backing`; no copy into fresh pages: 5 MB
  /// for the household shell), so `bytes` must not change while `backing`
  /// lives; without it, copied.
  static std::optional<MeshDistance> Restore(const TriMesh& mesh, std::string_view bytes,
                                             std::shared_ptr<const void> backing = nullptr);

  const TriMesh& mesh() const;
  bool empty() const { return impl_ == nullptr; }

 private:
  struct Impl;
  std::shared_ptr<const Impl> impl_;
};

}  // namespace sprung::geometry
