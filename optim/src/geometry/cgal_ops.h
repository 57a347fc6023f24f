// Internal: the only interface to CGAL (implemented in cgal_pmp.cpp and
// cgal_wrap.cpp). Plain types only so no other file includes CGAL.
#pragma once

#include <array>
#include <functional>
#include <string>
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

/// The faces `faces` of `mesh` (indices) with the vertices they use,
/// renumbered in order of first use (labels dropped).
TriMesh FaceSubset(const TriMesh& mesh, const std::vector<int>& faces);

/// The pump-inside-shell check of RequirePumpInsideShell (mesh_check.cpp)
/// with its two parts given: `outside_distance(i)` the signed distance of
/// pump vertex i to the shell (m, >= 0 outside), `surfaces_intersect()` the
/// exact surface test (run only if every vertex is inside). Throws
/// InputError naming both meshes, the count and the worst vertex.
void RequireInside(const TriMesh& pump, const std::string& pump_name, const std::string& shell_name,
                   const std::function<double(std::size_t)>& outside_distance,
                   const std::function<bool()>& surfaces_intersect);

/// Boolean union of two closed meshes with CGAL corefinement.
bool CgalUnion(const TriMesh& a, const TriMesh& b, TriMesh* out);

/// CGAL::alpha_wrap_3 of a triangle soup.
TriMesh AlphaWrap(const std::vector<Eigen::Vector3d>& points,
                  const std::vector<std::array<int, 3>>& faces, double alpha, double offset);

}  // namespace sprung::geometry::internal
