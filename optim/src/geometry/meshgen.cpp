// Parametric pump-unit and shell meshes, test primitives.
#include "sprung/geometry/meshgen.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

#include "cgal_ops.h"
#include "sprung/errors.h"

namespace sprung::geometry {
namespace {

// Welds vertices by exact coordinates and orients triangles outward.
class Builder {
 public:
  int V(const Eigen::Vector3d& p) {
    auto [it, inserted] = index_.emplace(std::array<double, 3>{p.x(), p.y(), p.z()},
                                         static_cast<int>(mesh_.vertices.size()));
    if (inserted) mesh_.vertices.push_back(p);
    return it->second;
  }
  // Adds triangle, flipped if its normal points against `outward`.
  void T(int a, int b, int c, const Eigen::Vector3d& outward) {
    if (a == b || b == c || a == c) return;
    const auto& V = mesh_.vertices;
    const Eigen::Vector3d n = (V[b] - V[a]).cross(V[c] - V[a]);
    if (n.dot(outward) < 0) std::swap(b, c);
    mesh_.faces.push_back({a, b, c});
  }
  void Q(int a, int b, int c, int d, const Eigen::Vector3d& outward) {  // quad a-b-c-d
    T(a, b, c, outward);
    T(a, c, d, outward);
  }
  TriMesh Take() { return std::move(mesh_); }
  const TriMesh& mesh() const { return mesh_; }

 private:
  TriMesh mesh_;
  std::map<std::array<double, 3>, int> index_;
};

double SignedPow(double w, double e) { return std::copysign(std::pow(std::abs(w), e), w); }

int Divisions(double length, double max_edge) {
  return std::max(1, static_cast<int>(std::ceil(length / max_edge - 1e-9)));
}

TriMesh Labelled(TriMesh m, const std::string& label) {
  m.label_names = {label};
  m.vertex_labels.assign(m.vertices.size(), 0);
  return m;
}

// Analytic shapes used for labelling the union's vertices.
struct Part {
  std::string label;
  int kind;  // 0 box, 1 cylinder
  Eigen::Vector3d a, b;  // box min/max; cylinder base and (axis, length, radius)
  double Sdf(const Eigen::Vector3d& p) const {
    if (kind == 0) {
      Eigen::Vector3d c = 0.5 * (a + b), h = 0.5 * (b - a);
      Eigen::Vector3d q = (p - c).cwiseAbs() - h;
      return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
    }
    const int axis = static_cast<int>(b[0]);
    const double len = b[1], r = b[2];
    Eigen::Vector3d d = p - a;
    const double s = d[axis];
    d[axis] = 0.0;
    const double dr = d.norm() - r, da = std::max(-s, s - len);
    return Eigen::Vector2d(std::max(dr, 0.0), std::max(da, 0.0)).norm() + std::min(std::max(dr, da), 0.0);
  }
};

}  // namespace

TriMesh MakeBox(const Eigen::Vector3d& min, const Eigen::Vector3d& max, double max_edge_m) {
  Builder bld;
  int n[3];
  for (int k = 0; k < 3; ++k) n[k] = Divisions(max[k] - min[k], max_edge_m);
  auto coord = [&](int axis, int i) {
    return i == n[axis] ? max[axis] : min[axis] + (max[axis] - min[axis]) * i / n[axis];
  };
  for (int axis = 0; axis < 3; ++axis) {
    const int u = (axis + 1) % 3, v = (axis + 2) % 3;
    for (int side = 0; side < 2; ++side) {
      Eigen::Vector3d out = Eigen::Vector3d::Zero();
      out[axis] = side ? 1.0 : -1.0;
      for (int i = 0; i < n[u]; ++i) {
        for (int j = 0; j < n[v]; ++j) {
          int id[4];
          const int di[4] = {0, 1, 1, 0}, dj[4] = {0, 0, 1, 1};
          for (int c = 0; c < 4; ++c) {
            Eigen::Vector3d p;
            p[axis] = side ? max[axis] : min[axis];
            p[u] = coord(u, i + di[c]);
            p[v] = coord(v, j + dj[c]);
            id[c] = bld.V(p);
          }
          bld.Q(id[0], id[1], id[2], id[3], out);
        }
      }
    }
  }
  return bld.Take();
}

TriMesh MakeCylinder(const Eigen::Vector3d& base, int axis, double radius, double length,
                     int segments, double max_edge_m) {
  Builder bld;
  const int u = (axis + 1) % 3, v = (axis + 2) % 3;
  const int nl = Divisions(length, max_edge_m);
  const int nr = Divisions(radius, max_edge_m);
  std::vector<double> cs(segments), sn(segments);
  for (int s = 0; s < segments; ++s) {
    const double th = 2.0 * M_PI * s / segments;
    cs[s] = std::cos(th);
    sn[s] = std::sin(th);
  }
  auto point = [&](double rr, int s, double h) {
    Eigen::Vector3d p = base;
    p[axis] += h;
    p[u] += rr * cs[s % segments];
    p[v] += rr * sn[s % segments];
    return p;
  };
  auto ring_h = [&](int i) { return i == nl ? length : length * i / nl; };
  for (int i = 0; i < nl; ++i) {
    for (int s = 0; s < segments; ++s) {
      Eigen::Vector3d out = Eigen::Vector3d::Zero();
      out[u] = cs[s] + cs[(s + 1) % segments];
      out[v] = sn[s] + sn[(s + 1) % segments];
      bld.Q(bld.V(point(radius, s, ring_h(i))), bld.V(point(radius, s + 1, ring_h(i))),
            bld.V(point(radius, s + 1, ring_h(i + 1))), bld.V(point(radius, s, ring_h(i + 1))), out);
    }
  }
  for (int cap = 0; cap < 2; ++cap) {
    const double h = cap ? length : 0.0;
    Eigen::Vector3d out = Eigen::Vector3d::Zero();
    out[axis] = cap ? 1.0 : -1.0;
    Eigen::Vector3d c = base;
    c[axis] += h;
    const int ic = bld.V(c);
    auto rad = [&](int j) { return j == nr ? radius : radius * j / nr; };
    for (int s = 0; s < segments; ++s) {
      bld.T(ic, bld.V(point(rad(1), s, h)), bld.V(point(rad(1), s + 1, h)), out);
      for (int j = 1; j < nr; ++j) {
        bld.Q(bld.V(point(rad(j), s, h)), bld.V(point(rad(j + 1), s, h)),
              bld.V(point(rad(j + 1), s + 1, h)), bld.V(point(rad(j), s + 1, h)), out);
      }
    }
  }
  return bld.Take();
}

TriMesh MakeIcosphere(const Eigen::Vector3d& centre, double radius, int level) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Eigen::Vector3d> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0},
                                    {0, -1, t}, {0, 1, t}, {0, -1, -t}, {0, 1, -t},
                                    {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  std::vector<std::array<int, 3>> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                       {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                       {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                       {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (auto& p : v) p.normalize();
  for (int l = 0; l < level; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto m = [&](int a, int b) {
      auto key = std::make_pair(std::min(a, b), std::max(a, b));
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back((v[a] + v[b]).normalized());
      return mid[key] = static_cast<int>(v.size()) - 1;
    };
    std::vector<std::array<int, 3>> g;
    for (const auto& tri : f) {
      int a = m(tri[0], tri[1]), b = m(tri[1], tri[2]), c = m(tri[2], tri[0]);
      g.push_back({tri[0], a, c});
      g.push_back({tri[1], b, a});
      g.push_back({tri[2], c, b});
      g.push_back({a, b, c});
    }
    f = std::move(g);
  }
  TriMesh out;
  for (const auto& p : v) out.vertices.push_back(centre + radius * p);
  out.faces = f;
  if (SignedVolume(out) < 0) {
    for (auto& tri : out.faces) std::swap(tri[1], tri[2]);
  }
  return out;
}

bool MeshUnion(const TriMesh& a, const TriMesh& b, TriMesh* out) {
  return internal::CgalUnion(a, b, out);
}

void PumpUnitParams::Validate() const {
  auto need = [](bool ok, const std::string& what) {
    if (!ok) throw InputError("pump unit parameters: " + what);
  };
  need(stator_radius_m > 0 && stator_z_max_m > stator_z_min_m, "stator radius > 0 and z_max > z_min expected");
  need((block_max_m - block_min_m).minCoeff() > 0, "block_max must exceed block_min on every axis");
  need(stator_z_max_m > block_min_m.z() && stator_z_max_m < block_max_m.z(), "stator top must be inside the block");
  need(housing_radius_m > 0 && housing_x_max_m > block_max_m.x(), "cylinder housing must protrude in +x beyond the block");
  need(head_min_m.x() < housing_x_max_m && (head_max_m - head_min_m).minCoeff() > 0, "cylinder head must overlap the housing");
  need(pin_radius_m > 0 && pin_length_m > 0 && leg_half_width_m > pin_radius_m, "pins: radius, length > 0 and leg wider than pin");
  need(resolution_m > 1e-4 && resolution_m < 0.05, "resolution_m in (0.1 mm, 50 mm)");
}

void ShellParams::Validate() const {
  auto need = [](bool ok, const std::string& what) {
    if (!ok) throw InputError("shell parameters: " + what);
  };
  need(a_m > 0 && b_m > 0 && c_lower_m > 0 && c_upper_m > 0, "semi-axes must be > 0");
  need(exponent_xy >= 2.0 && exponent_z_lower >= 2.0 && exponent_z_upper >= 2.0,
       "exponents must be >= 2 (convex shell)");
  need(n_azimuth >= 8 && n_lower >= 2 && n_upper >= 2, "n_azimuth >= 8, n_lower, n_upper >= 2");
}

TriMesh GeneratePumpUnit(const PumpUnitParams& p, bool union_parts, bool* unioned) {
  p.Validate();
  const double res = p.resolution_m;
  auto segs = [&](double r) { return std::max(12, static_cast<int>(std::ceil(2 * M_PI * r / res))); };
  std::vector<std::pair<TriMesh, Part>> parts;
  auto cyl = [&](const std::string& label, const Eigen::Vector3d& base, int axis, double r, double len) {
    parts.push_back({Labelled(MakeCylinder(base, axis, r, len, segs(r), res), label),
                     Part{label, 1, base, Eigen::Vector3d(axis, len, r)}});
  };
  auto box = [&](const std::string& label, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
    parts.push_back({Labelled(MakeBox(lo, hi, res), label), Part{label, 0, lo, hi}});
  };
  cyl("stator", {0, 0, p.stator_z_min_m}, 2, p.stator_radius_m, p.stator_z_max_m - p.stator_z_min_m);
  box("crankcase", p.block_min_m, p.block_max_m);
  cyl("main bearing", {0, 0, p.block_max_m.z() - 0.002}, 2, p.bearing_radius_m,
      p.bearing_z_max_m - p.block_max_m.z() + 0.002);
  const double hx0 = p.block_max_m.x() - 0.004;
  cyl("cylinder housing", {hx0, 0, p.housing_z_m}, 0, p.housing_radius_m, p.housing_x_max_m - hx0);
  box("cylinder head", p.head_min_m, p.head_max_m);
  for (int sx : {1, -1}) {
    for (int sy : {1, -1}) {
      const double x = sx * p.spring_x_m, y = sy * p.spring_y_m, w = p.leg_half_width_m;
      box("spring leg", {x - w, y - w, p.leg_z_min_m}, {x + w, y + w, p.block_min_m.z() + 0.002});
      cyl("stopper", {x, y, p.leg_z_min_m - p.pin_length_m}, 2, p.pin_radius_m, p.pin_length_m + 0.001);
    }
  }
  TriMesh out;
  bool ok = union_parts;
  if (union_parts) {
    TriMesh acc = parts[0].first;
    for (size_t i = 1; i < parts.size() && ok; ++i) {
      TriMesh next;
      ok = MeshUnion(acc, parts[i].first, &next);
      acc = std::move(next);
    }
    // The rounded union must itself be a valid closed manifold.
    if (ok && !CheckMesh(acc, "pump unit union").ok()) ok = false;
    if (ok) {
      out = std::move(acc);
      // Labels: the part whose analytic surface is nearest to the vertex.
      for (const auto& [m, part] : parts) {
        if (std::find(out.label_names.begin(), out.label_names.end(), part.label) == out.label_names.end()) {
          out.label_names.push_back(part.label);
        }
      }
      out.vertex_labels.resize(out.vertices.size());
      for (size_t v = 0; v < out.vertices.size(); ++v) {
        double best = 1e300;
        for (const auto& [m, part] : parts) {
          double d = std::abs(part.Sdf(out.vertices[v]));
          if (d < best) {
            best = d;
            out.vertex_labels[v] = static_cast<int>(
                std::find(out.label_names.begin(), out.label_names.end(), part.label) - out.label_names.begin());
          }
        }
      }
    }
  }
  if (!ok) {
    out = TriMesh();
    for (const auto& [m, part] : parts) out.Append(m);
  }
  if (unioned) *unioned = ok;
  return out;
}

TriMesh GenerateShell(const ShellParams& s) {
  s.Validate();
  Builder bld;
  const int na = s.n_azimuth;
  const double exy = 2.0 / s.exponent_xy;
  auto point = [&](double phi, int k) {
    const double th = 2.0 * M_PI * k / na;
    const double c = phi < 0 ? s.c_lower_m : s.c_upper_m;
    const double ez = 2.0 / (phi < 0 ? s.exponent_z_lower : s.exponent_z_upper);
    const double cp = SignedPow(std::cos(phi), ez);
    return Eigen::Vector3d(s.centre_m.x() + s.a_m * cp * SignedPow(std::cos(th), exy),
                           s.centre_m.y() + s.b_m * cp * SignedPow(std::sin(th), exy),
                           s.centre_m.z() + c * SignedPow(std::sin(phi), ez));
  };
  // Rings from bottom pole (phi = -pi/2) to top pole (+pi/2).
  std::vector<double> phis;
  for (int j = 1; j < s.n_lower; ++j) phis.push_back(-M_PI / 2 + (M_PI / 2) * j / s.n_lower);
  phis.push_back(0.0);
  for (int j = 1; j < s.n_upper; ++j) phis.push_back((M_PI / 2) * j / s.n_upper);
  const Eigen::Vector3d bottom = s.centre_m - Eigen::Vector3d(0, 0, s.c_lower_m);
  const Eigen::Vector3d top = s.centre_m + Eigen::Vector3d(0, 0, s.c_upper_m);
  std::vector<std::vector<int>> ring(phis.size(), std::vector<int>(na));
  for (size_t r = 0; r < phis.size(); ++r) {
    for (int k = 0; k < na; ++k) ring[r][k] = bld.V(point(phis[r], k));
  }
  const int ib = bld.V(bottom), it = bld.V(top);
  const auto& V = bld.mesh().vertices;
  auto out_dir = [&](int a, int b, int c) -> Eigen::Vector3d {
    return (V[a] + V[b] + V[c]) / 3.0 - s.centre_m;
  };
  for (int k = 0; k < na; ++k) {
    const int k1 = (k + 1) % na;
    bld.T(ib, ring[0][k], ring[0][k1], out_dir(ib, ring[0][k], ring[0][k1]));
    const size_t last = phis.size() - 1;
    bld.T(it, ring[last][k], ring[last][k1], out_dir(it, ring[last][k], ring[last][k1]));
    for (size_t r = 0; r + 1 < phis.size(); ++r) {
      const int a = ring[r][k], b = ring[r][k1], c = ring[r + 1][k1], d = ring[r + 1][k];
      bld.Q(a, b, c, d, out_dir(a, b, c));
    }
  }
  return bld.Take();
}

std::string ParamsToToml(const PumpUnitParams& p, const ShellParams& s) {
  std::ostringstream os;
  auto v3 = [](const Eigen::Vector3d& v) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "[%.3f, %.3f, %.3f]", v.x() * 1e3, v.y() * 1e3, v.z() * 1e3);
    return std::string(buf);
  };
  auto mm = [](double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3f", v * 1e3);
    return std::string(buf);
  };
  os << "# Generator parameters (sprung_meshgen), lengths in mm.\n[pump_unit]\n"
     << "stator_radius_mm = " << mm(p.stator_radius_m) << "\nstator_z_min_mm = " << mm(p.stator_z_min_m)
     << "\nstator_z_max_mm = " << mm(p.stator_z_max_m) << "\nblock_min_mm = " << v3(p.block_min_m)
     << "\nblock_max_mm = " << v3(p.block_max_m) << "\nbearing_radius_mm = " << mm(p.bearing_radius_m)
     << "\nbearing_z_max_mm = " << mm(p.bearing_z_max_m) << "\nhousing_radius_mm = " << mm(p.housing_radius_m)
     << "\nhousing_z_mm = " << mm(p.housing_z_m) << "\nhousing_x_max_mm = " << mm(p.housing_x_max_m)
     << "\nhead_min_mm = " << v3(p.head_min_m) << "\nhead_max_mm = " << v3(p.head_max_m)
     << "\nspring_x_mm = " << mm(p.spring_x_m) << "\nspring_y_mm = " << mm(p.spring_y_m)
     << "\nleg_half_width_mm = " << mm(p.leg_half_width_m) << "\nleg_z_min_mm = " << mm(p.leg_z_min_m)
     << "\npin_radius_mm = " << mm(p.pin_radius_m) << "\npin_length_mm = " << mm(p.pin_length_m)
     << "\nresolution_mm = " << mm(p.resolution_m) << "\n\n[shell]\ncentre_mm = " << v3(s.centre_m)
     << "\na_mm = " << mm(s.a_m) << "\nb_mm = " << mm(s.b_m) << "\nc_lower_mm = " << mm(s.c_lower_m)
     << "\nc_upper_mm = " << mm(s.c_upper_m) << "\nexponent_xy = " << s.exponent_xy
     << "\nexponent_z_lower = " << s.exponent_z_lower << "\nexponent_z_upper = " << s.exponent_z_upper << "\nn_azimuth = " << s.n_azimuth
     << "\nn_lower = " << s.n_lower << "\nn_upper = " << s.n_upper << "\n";
  return os.str();
}

}  // namespace sprung::geometry
