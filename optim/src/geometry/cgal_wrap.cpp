// CGAL 3D alpha wrapping (one translation unit).
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/alpha_wrap_3.h>

#include <map>

#include "cgal_ops.h"

namespace sprung::geometry::internal {

TriMesh AlphaWrap(const std::vector<Eigen::Vector3d>& points,
                  const std::vector<std::array<int, 3>>& faces, double alpha, double offset) {
  using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
  using Point = Kernel::Point_3;
  using SurfaceMesh = CGAL::Surface_mesh<Point>;
  std::vector<Point> pts;
  pts.reserve(points.size());
  for (const auto& p : points) pts.emplace_back(p.x(), p.y(), p.z());
  std::vector<std::array<std::size_t, 3>> tris;
  tris.reserve(faces.size());
  for (const auto& f : faces) {
    tris.push_back({static_cast<std::size_t>(f[0]), static_cast<std::size_t>(f[1]),
                    static_cast<std::size_t>(f[2])});
  }
  SurfaceMesh wrap;
  CGAL::alpha_wrap_3(pts, tris, alpha, offset, wrap);
  TriMesh out;
  std::map<SurfaceMesh::Vertex_index, int> index;
  for (auto v : wrap.vertices()) {
    const Point& p = wrap.point(v);
    index[v] = static_cast<int>(out.vertices.size());
    out.vertices.emplace_back(p.x(), p.y(), p.z());
  }
  for (auto f : wrap.faces()) {
    std::array<int, 3> tri{};
    int k = 0;
    for (auto v : CGAL::vertices_around_face(wrap.halfedge(f), wrap)) {
      if (k < 3) tri[k] = index[v];
      ++k;
    }
    if (k == 3) out.faces.push_back(tri);
  }
  return out;
}

}  // namespace sprung::geometry::internal
