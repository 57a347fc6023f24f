// VTK legacy PolyData export and the (azimuth, height) shell gap map.
#include "sprung/geometry/export.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <ostream>
#include <string>

#include "sprung/atomic_file.h"
#include "sprung/errors.h"

namespace sprung::geometry {
namespace {

// Text of the VTK and CSV files: `%.9g` ("nan" for a non-finite value).
// std::to_chars with chars_format::general and precision 9 is specified as
// printf's conversion with that precision in the "C" locale, so the files
// are the same bytes as with snprintf (test
// GeometryExport.NumbersAreThoseOfPrintf); it is 10-20x cheaper (issue 15,
// session 12: snprintf was 0.57 G of the 2.75 G instructions of `sprung
// gap cases/household-r600a`), and the file is built in one string and
// written once instead of through an ostream per number.
class ExportText {
 public:
  void Num(double v) {
    if (!std::isfinite(v)) {
      s_ += "nan";
      return;
    }
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 9);
    s_.append(buf, r.ptr);
  }
  void Int(long long v) {
    char buf[24];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);
    s_.append(buf, r.ptr);
  }
  void Char(char c) { s_ += c; }
  void Str(std::string_view t) { s_ += t; }
  void Reserve(std::size_t n) { s_.reserve(n); }
  const std::string& text() const { return s_; }

 private:
  std::string s_;
};

std::string VtkNum(double v) {
  ExportText t;
  t.Num(v);
  return t.text();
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
  ExportText t;
  t.Reserve(mesh.vertices.size() * (48 + 16 * arrays.size()) + mesh.faces.size() * 24 + 256);
  t.Str("# vtk DataFile Version 3.0\nsprung geometry (coordinates in ");
  t.Str(scale == 1e3 ? "mm" : VtkNum(1.0 / scale) + " m");
  t.Str(")\nASCII\nDATASET POLYDATA\nPOINTS ");
  t.Int(static_cast<long long>(mesh.vertices.size()));
  t.Str(" double\n");
  for (const auto& v : mesh.vertices) {
    t.Num(v.x() * scale);
    t.Char(' ');
    t.Num(v.y() * scale);
    t.Char(' ');
    t.Num(v.z() * scale);
    t.Char('\n');
  }
  t.Str("POLYGONS ");
  t.Int(static_cast<long long>(mesh.faces.size()));
  t.Char(' ');
  t.Int(4 * static_cast<long long>(mesh.faces.size()));
  t.Char('\n');
  for (const auto& f : mesh.faces) {
    t.Str("3 ");
    t.Int(f[0]);
    t.Char(' ');
    t.Int(f[1]);
    t.Char(' ');
    t.Int(f[2]);
    t.Char('\n');
  }
  const bool labels = mesh.HasLabels() && mesh.vertex_labels.size() == mesh.vertices.size();
  if (!arrays.empty() || labels) {
    t.Str("POINT_DATA ");
    t.Int(static_cast<long long>(mesh.vertices.size()));
    t.Char('\n');
    for (const auto& a : arrays) {
      t.Str("SCALARS ");
      t.Str(a.name);
      t.Str(" double 1\nLOOKUP_TABLE default\n");
      for (double v : a.values) {
        t.Num(v);
        t.Char('\n');
      }
    }
    if (labels) {
      t.Str("SCALARS part_label int 1\nLOOKUP_TABLE default\n");
      for (int l : mesh.vertex_labels) {
        t.Int(l);
        t.Char('\n');
      }
    }
  }
  WriteFileAtomic(path, t.text());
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
  ExportText t;
  t.Reserve(map.gap_mm.size() * 32 + 64);
  t.Str("azimuth_deg,height_mm,gap_mm\n");
  for (size_t j = 0; j < map.height_mm.size(); ++j) {
    for (size_t i = 0; i < map.azimuth_deg.size(); ++i) {
      t.Num(map.azimuth_deg[i]);
      t.Char(',');
      t.Num(map.height_mm[j]);
      t.Char(',');
      t.Num(map.gap_mm[j * map.azimuth_deg.size() + i]);
      t.Char('\n');
    }
  }
  WriteFileAtomic(path, t.text());
}

}  // namespace sprung::geometry
