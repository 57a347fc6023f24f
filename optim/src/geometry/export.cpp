// VTK legacy PolyData export and the (azimuth, height) shell gap map.
#include "sprung/geometry/export.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <ostream>

#include "sprung/atomic_file.h"
#include "sprung/errors.h"

namespace sprung::geometry {
namespace {

std::string VtkNum(double v) {
  if (!std::isfinite(v)) return "nan";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

}  // namespace

void WriteVtkPolyData(const std::filesystem::path& path, const TriMesh& mesh,
                      const std::vector<PointArray>& arrays, double scale) {
  for (const auto& a : arrays) {
    if (a.values.size() != mesh.vertices.size()) {
      throw InputError("vtk '" + path.string() + "': array '" + a.name + "' has " +
                       std::to_string(a.values.size()) + " values for " +
                       std::to_string(mesh.vertices.size()) + " vertices");
    }
  }
  WriteFileAtomic(path, [&](std::ostream& os) {
    os << "# vtk DataFile Version 3.0\nsprung geometry (coordinates in "
       << (scale == 1e3 ? "mm" : VtkNum(1.0 / scale) + " m") << ")\nASCII\nDATASET POLYDATA\nPOINTS "
       << mesh.vertices.size() << " double\n";
    for (const auto& v : mesh.vertices) {
      os << VtkNum(v.x() * scale) << ' ' << VtkNum(v.y() * scale) << ' ' << VtkNum(v.z() * scale) << '\n';
    }
    os << "POLYGONS " << mesh.faces.size() << ' ' << 4 * mesh.faces.size() << '\n';
    for (const auto& f : mesh.faces) os << "3 " << f[0] << ' ' << f[1] << ' ' << f[2] << '\n';
    const bool labels = mesh.HasLabels() && mesh.vertex_labels.size() == mesh.vertices.size();
    if (arrays.empty() && !labels) return;
    os << "POINT_DATA " << mesh.vertices.size() << '\n';
    for (const auto& a : arrays) {
      os << "SCALARS " << a.name << " double 1\nLOOKUP_TABLE default\n";
      for (double v : a.values) os << VtkNum(v) << '\n';
    }
    if (labels) {
      os << "SCALARS part_label int 1\nLOOKUP_TABLE default\n";
      for (int l : mesh.vertex_labels) os << l << '\n';
    }
  });
}

void WriteGapVtk(const std::filesystem::path& path, const TriMesh& mesh, const VertexGaps& gaps) {
  PointArray g{"min_gap_mm", {}}, t{"time_of_min_gap_s", gaps.time_s};
  for (double v : gaps.min_gap_m) g.values.push_back(v * 1e3);
  WriteVtkPolyData(path, mesh, {g, t});
}

GapMap ShellGapMap(const TriMesh& shell, const std::vector<double>& gap_m, int n_azimuth,
                   int n_height, const Eigen::Vector2d& axis_xy_m) {
  if (n_azimuth < 2 || n_height < 2) throw InputError("gap map: need at least 2 x 2 grid points");
  if (gap_m.size() != shell.vertices.size()) {
    throw InputError("gap map: " + std::to_string(gap_m.size()) + " gap values for " +
                     std::to_string(shell.vertices.size()) + " shell vertices");
  }
  GapMap map;
  const Box3 box = BoundingBox(shell);
  const double z0 = box.min.z() * 1e3, z1 = box.max.z() * 1e3;
  for (int i = 0; i < n_azimuth; ++i) map.azimuth_deg.push_back(-180.0 + (i + 0.5) * 360.0 / n_azimuth);
  for (int j = 0; j < n_height; ++j) map.height_mm.push_back(z0 + (j + 0.5) * (z1 - z0) / n_height);
  map.gap_mm.assign(static_cast<size_t>(n_azimuth) * n_height, std::numeric_limits<double>::quiet_NaN());
  const double size = (box.max - box.min).norm();
  std::vector<double> az(shell.vertices.size());
  std::vector<char> pole(shell.vertices.size());
  for (size_t i = 0; i < shell.vertices.size(); ++i) {
    const Eigen::Vector2d d = shell.vertices[i].head<2>() - axis_xy_m;
    pole[i] = d.norm() < 1e-9 * size;
    az[i] = std::atan2(d.y(), d.x()) * 180.0 / M_PI;
  }
  const double daz = 360.0 / n_azimuth, dz = (z1 - z0) / n_height;
  // Rasterise one triangle in (azimuth, z) space with linear interpolation.
  auto raster = [&](const double (&u)[3], const double (&w)[3], const double (&g)[3]) {
    for (double shift : {-360.0, 0.0, 360.0}) {
      const double umin = std::min({u[0], u[1], u[2]}) + shift, umax = std::max({u[0], u[1], u[2]}) + shift;
      const double wmin = std::min({w[0], w[1], w[2]}), wmax = std::max({w[0], w[1], w[2]});
      if (umax < -180.0 || umin > 180.0) continue;
      const int i0 = std::max(0, static_cast<int>(std::floor((umin + 180.0) / daz - 0.5)));
      const int i1 = std::min(n_azimuth - 1, static_cast<int>(std::ceil((umax + 180.0) / daz - 0.5)));
      const int j0 = std::max(0, static_cast<int>(std::floor((wmin - z0) / dz - 0.5)));
      const int j1 = std::min(n_height - 1, static_cast<int>(std::ceil((wmax - z0) / dz - 0.5)));
      const double det = (u[1] - u[0]) * (w[2] - w[0]) - (u[2] - u[0]) * (w[1] - w[0]);
      if (std::abs(det) < 1e-300) continue;
      for (int j = j0; j <= j1; ++j) {
        for (int i = i0; i <= i1; ++i) {
          const double pu = map.azimuth_deg[i] - shift, pw = map.height_mm[j];
          const double l1 = ((pu - u[0]) * (w[2] - w[0]) - (u[2] - u[0]) * (pw - w[0])) / det;
          const double l2 = ((u[1] - u[0]) * (pw - w[0]) - (pu - u[0]) * (w[1] - w[0])) / det;
          const double l0 = 1.0 - l1 - l2;
          const double eps = -1e-9;
          if (l0 < eps || l1 < eps || l2 < eps) continue;
          const double v = l0 * g[0] + l1 * g[1] + l2 * g[2];
          double& cell = map.gap_mm[static_cast<size_t>(j) * n_azimuth + i];
          if (std::isnan(cell) || v < cell) cell = v;
        }
      }
    }
  };
  for (const auto& f : shell.faces) {
    int np = pole[f[0]] + pole[f[1]] + pole[f[2]];
    if (np > 1) continue;
    double u[3], w[3], g[3];
    int p = -1;
    for (int k = 0; k < 3; ++k) {
      w[k] = shell.vertices[f[k]].z() * 1e3;
      g[k] = gap_m[f[k]] * 1e3;
      if (pole[f[k]]) p = k;
    }
    // Unwrap azimuths around the first non-pole vertex.
    int ref = p == 0 ? 1 : 0;
    for (int k = 0; k < 3; ++k) {
      if (k == p) continue;
      double a = az[f[k]];
      while (a - az[f[ref]] > 180.0) a -= 360.0;
      while (a - az[f[ref]] < -180.0) a += 360.0;
      u[k] = a;
    }
    if (p < 0) {
      raster(u, w, g);
      continue;
    }
    // Pole triangle: the pole spans the azimuth interval of the other two.
    const int a = (p + 1) % 3, b = (p + 2) % 3;
    double u1[3] = {u[a], u[b], u[a]}, w1[3] = {w[a], w[b], w[p]}, g1[3] = {g[a], g[b], g[p]};
    double u2[3] = {u[b], u[b], u[a]}, w2[3] = {w[b], w[p], w[p]}, g2[3] = {g[b], g[p], g[p]};
    raster(u1, w1, g1);
    raster(u2, w2, g2);
  }
  return map;
}

void WriteGapMapCsv(const std::filesystem::path& path, const GapMap& map) {
  WriteFileAtomic(path, [&](std::ostream& os) {
    os << "azimuth_deg,height_mm,gap_mm\n";
    for (size_t j = 0; j < map.height_mm.size(); ++j) {
      for (size_t i = 0; i < map.azimuth_deg.size(); ++i) {
        os << VtkNum(map.azimuth_deg[i]) << ',' << VtkNum(map.height_mm[j]) << ','
           << VtkNum(map.gap_mm[j * map.azimuth_deg.size() + i]) << '\n';
      }
    }
  });
}

}  // namespace sprung::geometry
