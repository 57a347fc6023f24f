// Internal: the only interface to CGAL (implemented in cgal_pmp.cpp and
// cgal_wrap.cpp). Plain types only so no other file includes CGAL.
#pragma once

#include <array>
#include <vector>

#include <Eigen/Core>

#include "sprung/geometry/mesh.h"

namespace sprung::geometry::internal {

/// Number of pairs of intersecting faces (exact predicates; faces sharing a
/// vertex or edge intersect only if they overlap beyond it). -1 if the mesh
/// is not a manifold Surface_mesh (could not be built).
int CountSelfIntersections(const TriMesh& mesh);

/// True if the two surfaces intersect (exact predicates). -1 if not buildable.
int SurfacesIntersect(const TriMesh& a, const TriMesh& b);

/// Boolean union of two closed meshes with CGAL corefinement.
bool CgalUnion(const TriMesh& a, const TriMesh& b, TriMesh* out);

/// CGAL::alpha_wrap_3 of a triangle soup.
TriMesh AlphaWrap(const std::vector<Eigen::Vector3d>& points,
                  const std::vector<std::array<int, 3>>& faces, double alpha, double offset);

}  // namespace sprung::geometry::internal
