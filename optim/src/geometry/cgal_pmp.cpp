// CGAL Polygon Mesh Processing: self-intersection, surface intersection,
// corefinement union. Kept in one translation unit (CGAL headers are heavy).
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/corefinement.h>
#include <CGAL/Polygon_mesh_processing/intersection.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Surface_mesh.h>

#include <iterator>
#include <map>
#include <utility>

#include "cgal_ops.h"

namespace sprung::geometry::internal {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using SurfaceMesh = CGAL::Surface_mesh<Point>;
namespace PMP = CGAL::Polygon_mesh_processing;

template <class Mesh>
bool BuildSurfaceMesh(const TriMesh& in, Mesh* out) {
  using P = typename Mesh::Point;
  std::vector<typename Mesh::Vertex_index> v;
  v.reserve(in.vertices.size());
  for (const auto& p : in.vertices) v.push_back(out->add_vertex(P(p.x(), p.y(), p.z())));
  for (const auto& f : in.faces) {
    for (int k = 0; k < 3; ++k) {
      if (f[k] < 0 || f[k] >= static_cast<int>(v.size())) return false;
    }
    if (f[0] == f[1] || f[1] == f[2] || f[0] == f[2]) return false;
    if (out->add_face(v[f[0]], v[f[1]], v[f[2]]) == Mesh::null_face()) return false;
  }
  return true;
}

template <class Mesh>
TriMesh ToTriMesh(const Mesh& sm) {
  TriMesh out;
  std::map<typename Mesh::Vertex_index, int> index;
  for (auto v : sm.vertices()) {
    const auto& p = sm.point(v);
    index[v] = static_cast<int>(out.vertices.size());
    out.vertices.emplace_back(CGAL::to_double(p.x()), CGAL::to_double(p.y()),
                              CGAL::to_double(p.z()));
  }
  for (auto f : sm.faces()) {
    std::array<int, 3> tri{};
    int k = 0;
    for (auto v : CGAL::vertices_around_face(sm.halfedge(f), sm)) {
      if (k < 3) tri[k] = index[v];
      ++k;
    }
    if (k == 3) out.faces.push_back(tri);
  }
  return out;
}

}  // namespace

int CountSelfIntersections(const TriMesh& mesh) {
  SurfaceMesh sm;
  if (!BuildSurfaceMesh(mesh, &sm)) return -1;
  std::vector<std::pair<SurfaceMesh::Face_index, SurfaceMesh::Face_index>> pairs;
  PMP::self_intersections(sm, std::back_inserter(pairs));
  return static_cast<int>(pairs.size());
}

int SurfacesIntersect(const TriMesh& a, const TriMesh& b) {
  SurfaceMesh sa, sb;
  if (!BuildSurfaceMesh(a, &sa) || !BuildSurfaceMesh(b, &sb)) return -1;
  return PMP::do_intersect(sa, sb) ? 1 : 0;
}

bool CgalUnion(const TriMesh& a, const TriMesh& b, TriMesh* out) {
  // Exact constructions: intersection points are exact until the final
  // rounding to double, which avoids the slivers/self-intersections that
  // rounded constructions (Epick) produce on the pump-unit unions.
  using ExactMesh = CGAL::Surface_mesh<CGAL::Exact_predicates_exact_constructions_kernel::Point_3>;
  ExactMesh sa, sb, result;
  if (!BuildSurfaceMesh(a, &sa) || !BuildSurfaceMesh(b, &sb)) return false;
  bool ok = false;
  try {
    ok = PMP::corefine_and_compute_union(sa, sb, result);
  } catch (const std::exception&) {
    ok = false;
  }
  if (!ok) return false;
  *out = ToTriMesh(result);
  return true;
}

}  // namespace sprung::geometry::internal
