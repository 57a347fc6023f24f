// Parametric shell size and smooth gap (see shell_model.h).
#include "sprung/geometry/shell_model.h"

#include <tbb/parallel_for.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "sprung/errors.h"
#include "sprung/constants.h"

namespace sprung::geometry {

namespace {

using sprung::kPi;

struct ParamInfo {
  ShellParam p;
  const char* name;
  bool length;
};
constexpr ParamInfo kParams[kShellParamCount] = {
    {ShellParam::kA, "a", true},
    {ShellParam::kB, "b", true},
    {ShellParam::kCLower, "c_lower", true},
    {ShellParam::kCUpper, "c_upper", true},
    {ShellParam::kExponentXy, "exponent_xy", false},
    {ShellParam::kExponentZLower, "exponent_z_lower", false},
    {ShellParam::kExponentZUpper, "exponent_z_upper", false},
    {ShellParam::kCentreX, "centre_x", true},
    {ShellParam::kCentreY, "centre_y", true},
    {ShellParam::kCentreZ, "centre_z", true},
};

double Sign(double v) { return v < 0 ? -1.0 : 1.0; }

// Half-volume factor with its derivatives w.r.t. n and m by central
// differences of the closed form (lgamma is smooth; step ~ eps^(1/3)).
void FactorAndDerivs(double n, double m, double* f, double* df_dn, double* df_dm) {
  *f = HalfVolumeFactor(n, m);
  if (df_dn) {
    const double h = 1e-5 * std::max(1.0, n);
    *df_dn = (HalfVolumeFactor(n + h, m) - HalfVolumeFactor(n - h, m)) / (2 * h);
  }
  if (df_dm) {
    const double h = 1e-5 * std::max(1.0, m);
    *df_dm = (HalfVolumeFactor(n, m + h) - HalfVolumeFactor(n, m - h)) / (2 * h);
  }
}

}  // namespace

const char* ShellParamName(ShellParam p) { return kParams[static_cast<int>(p)].name; }

bool ShellParamFromName(const std::string& name, ShellParam* p) {
  for (const auto& info : kParams)
    if (name == info.name) {
      *p = info.p;
      return true;
    }
  return false;
}

bool ShellParamIsLength(ShellParam p) { return kParams[static_cast<int>(p)].length; }

double GetShellParam(const ShellParams& s, ShellParam p) {
  switch (p) {
    case ShellParam::kA:
      return s.a_m;
    case ShellParam::kB:
      return s.b_m;
    case ShellParam::kCLower:
      return s.c_lower_m;
    case ShellParam::kCUpper:
      return s.c_upper_m;
    case ShellParam::kExponentXy:
      return s.exponent_xy;
    case ShellParam::kExponentZLower:
      return s.exponent_z_lower;
    case ShellParam::kExponentZUpper:
      return s.exponent_z_upper;
    case ShellParam::kCentreX:
      return s.centre_m.x();
    case ShellParam::kCentreY:
      return s.centre_m.y();
    case ShellParam::kCentreZ:
      return s.centre_m.z();
  }
  return 0.0;
}

void SetShellParam(ShellParams& s, ShellParam p, double v) {
  switch (p) {
    case ShellParam::kA:
      s.a_m = v;
      break;
    case ShellParam::kB:
      s.b_m = v;
      break;
    case ShellParam::kCLower:
      s.c_lower_m = v;
      break;
    case ShellParam::kCUpper:
      s.c_upper_m = v;
      break;
    case ShellParam::kExponentXy:
      s.exponent_xy = v;
      break;
    case ShellParam::kExponentZLower:
      s.exponent_z_lower = v;
      break;
    case ShellParam::kExponentZUpper:
      s.exponent_z_upper = v;
      break;
    case ShellParam::kCentreX:
      s.centre_m.x() = v;
      break;
    case ShellParam::kCentreY:
      s.centre_m.y() = v;
      break;
    case ShellParam::kCentreZ:
      s.centre_m.z() = v;
      break;
  }
}

void ShellWall::Validate() const {
  if (!(thickness_m > 0 && thickness_m <= 0.05))
    throw InputError("shell wall: thickness " + std::to_string(thickness_m * 1e3) +
                     " mm is out of range, expected in (0, 50] mm");
  if (!(density_kg_m3 > 0 && std::isfinite(density_kg_m3)))
    throw InputError("shell wall: density " + std::to_string(density_kg_m3) +
                     " kg/m^3 must be > 0 (steel: 7850 kg/m^3)");
}

double SuperellipseArea(double n) {
  return 4.0 * std::exp(2.0 * std::lgamma(1.0 + 1.0 / n) - std::lgamma(1.0 + 2.0 / n));
}

double HalfVolumeFactor(double n, double m) {
  return SuperellipseArea(n) * std::exp(std::lgamma(1.0 + 1.0 / m) + std::lgamma(1.0 + 2.0 / m) -
                                        std::lgamma(1.0 + 3.0 / m));
}

double ShellInnerVolume(const ShellParams& s, ShellGradient* gradient) {
  double fl, dfl_dn, dfl_dm, fu, dfu_dn, dfu_dm;
  FactorAndDerivs(s.exponent_xy, s.exponent_z_lower, &fl, gradient ? &dfl_dn : nullptr,
                  gradient ? &dfl_dm : nullptr);
  FactorAndDerivs(s.exponent_xy, s.exponent_z_upper, &fu, gradient ? &dfu_dn : nullptr,
                  gradient ? &dfu_dm : nullptr);
  const double ab = s.a_m * s.b_m;
  const double h = s.c_lower_m * fl + s.c_upper_m * fu;
  if (gradient) {
    gradient->fill(0.0);
    auto& g = *gradient;
    g[static_cast<int>(ShellParam::kA)] = s.b_m * h;
    g[static_cast<int>(ShellParam::kB)] = s.a_m * h;
    g[static_cast<int>(ShellParam::kCLower)] = ab * fl;
    g[static_cast<int>(ShellParam::kCUpper)] = ab * fu;
    g[static_cast<int>(ShellParam::kExponentXy)] =
        ab * (s.c_lower_m * dfl_dn + s.c_upper_m * dfu_dn);
    g[static_cast<int>(ShellParam::kExponentZLower)] = ab * s.c_lower_m * dfl_dm;
    g[static_cast<int>(ShellParam::kExponentZUpper)] = ab * s.c_upper_m * dfu_dm;
  }
  return ab * h;
}

namespace {
// Area of the mid-surface (semi-axes grown by t/2), from a fine mesh of the
// superquadric (fixed topology: a smooth function of the parameters).
double MidSurfaceArea(const ShellParams& s, double thickness_m) {
  ShellParams mid = s;
  mid.a_m += 0.5 * thickness_m;
  mid.b_m += 0.5 * thickness_m;
  mid.c_lower_m += 0.5 * thickness_m;
  mid.c_upper_m += 0.5 * thickness_m;
  mid.n_azimuth = 288;
  mid.n_lower = mid.n_upper = 72;
  return SurfaceArea(GenerateShell(mid));
}
}  // namespace

double ShellSteelMass(const ShellParams& s, const ShellWall& wall, ShellGradient* gradient) {
  wall.Validate();
  const double k = wall.density_kg_m3 * wall.thickness_m;
  const double mass = k * MidSurfaceArea(s, wall.thickness_m);
  if (gradient) {
    gradient->fill(0.0);
    for (int i = 0; i < kShellParamCount; ++i) {
      const auto p = static_cast<ShellParam>(i);
      if (p == ShellParam::kCentreX || p == ShellParam::kCentreY || p == ShellParam::kCentreZ)
        continue;
      const double x = GetShellParam(s, p);
      const double h = 1e-6 * std::max(std::abs(x), ShellParamIsLength(p) ? 0.01 : 1.0);
      ShellParams sp = s, sm = s;
      SetShellParam(sp, p, x + h);
      SetShellParam(sm, p, x - h);
      (*gradient)[i] =
          k * (MidSurfaceArea(sp, wall.thickness_m) - MidSurfaceArea(sm, wall.thickness_m)) /
          (2 * h);
    }
  }
  return mass;
}

double ShellSize(ShellSizeKind kind, const ShellParams& s, const ShellWall& wall,
                 ShellGradient* gradient) {
  return kind == ShellSizeKind::kVolume ? ShellInnerVolume(s, gradient)
                                        : ShellSteelMass(s, wall, gradient);
}

double ShellLevel(const ShellParams& s, const Eigen::Vector3d& p, Eigen::Vector3d* gradient) {
  const Eigen::Vector3d q = p - s.centre_m;
  const bool lower = q.z() < 0;
  const double c = lower ? s.c_lower_m : s.c_upper_m;
  const double m = lower ? s.exponent_z_lower : s.exponent_z_upper;
  const double n = s.exponent_xy;
  const double X = std::abs(q.x()) / s.a_m, Y = std::abs(q.y()) / s.b_m, Z = std::abs(q.z()) / c;
  // Scaled powers to avoid under/overflow: R = (X^n + Y^n)^(1/n).
  const double hm = std::max(X, Y);
  const double R = hm > 0 ? hm * std::pow(std::pow(X / hm, n) + std::pow(Y / hm, n), 1.0 / n) : 0.0;
  const double vm = std::max(R, Z);
  const double G = vm > 0 ? vm * std::pow(std::pow(R / vm, m) + std::pow(Z / vm, m), 1.0 / m) : 0.0;
  if (gradient) {
    if (G <= 0) {
      gradient->setZero();
    } else {
      const double rg = std::pow(R / G, m - 1.0);
      const double xr = R > 0 ? std::pow(X / R, n - 1.0) : 0.0;
      const double yr = R > 0 ? std::pow(Y / R, n - 1.0) : 0.0;
      (*gradient) << rg * xr * Sign(q.x()) / s.a_m, rg * yr * Sign(q.y()) / s.b_m,
          std::pow(Z / G, m - 1.0) * Sign(q.z()) / c;
    }
  }
  return G;
}

double ShellDistanceEstimate(const ShellParams& s, const Eigen::Vector3d& p) {
  Eigen::Vector3d g;
  const double G = ShellLevel(s, p, &g);
  const double norm = g.norm();
  const double smallest = std::min({s.a_m, s.b_m, s.c_lower_m, s.c_upper_m});
  if (!(norm > 1e-12)) return (1.0 - G) * smallest;
  return (1.0 - G) / norm;
}

Eigen::Vector3d ShellLevelNormal(const ShellParams& s, const Eigen::Vector3d& p) {
  Eigen::Vector3d g;
  ShellLevel(s, p, &g);
  const double norm = g.norm();
  if (!(norm > 1e-12)) return Eigen::Vector3d::UnitZ();
  return g / norm;
}

void EnvelopePointOptions::Validate() const {
  if (azimuth_bins < 4 || elevation_bins < 4 || azimuth_bins > 4096 || elevation_bins > 4096)
    throw InputError("envelope points: azimuth_bins and elevation_bins must be in [4, 4096]");
  if (per_bin < 1 || per_bin > 64) throw InputError("envelope points: per_bin must be in [1, 64]");
  if (!(tilt >= 0 && tilt <= 10)) throw InputError("envelope points: tilt must be in [0, 10]");
  if (sectors < 1 || sectors > 360)
    throw InputError("envelope points: sectors must be in [1, 360]");
  if (time_segments < 1 || time_segments > 1000)
    throw InputError("envelope points: time_segments must be in [1, 1000]");
}

void SmoothGapOptions::Validate() const {
  if (!(rho_per_m > 0 && std::isfinite(rho_per_m)))
    throw InputError("smooth gap: rho must be > 0 (1/m), e.g. 2e4");
}

EnvelopePoints SelectEnvelopePoints(const TriMesh& pump, const std::vector<Pose>& poses,
                                    const ShellParams& ref, const EnvelopePointOptions& o) {
  o.Validate();
  if (poses.empty()) throw InputError("envelope points: no poses (empty simulation)");
  if (pump.vertices.empty())
    throw InputError("envelope points: the pump-unit mesh has no vertices");
  const int na = o.azimuth_bins, ne = o.elevation_bins;
  // 1. Direction bins in the reference pose (B = S), in coordinates scaled by
  // the semi-axes so that the bins spread evenly over the shell.
  struct Cand {
    double level;
    int vertex;
  };
  std::vector<std::vector<Cand>> bins(static_cast<std::size_t>(na) * ne);
  for (int v = 0; v < static_cast<int>(pump.vertices.size()); ++v) {
    const Eigen::Vector3d q = pump.vertices[v] - ref.centre_m;
    const double c = q.z() < 0 ? ref.c_lower_m : ref.c_upper_m;
    const Eigen::Vector3d u(q.x() / ref.a_m, q.y() / ref.b_m, q.z() / c);
    const double az = std::atan2(u.y(), u.x());                     // [-pi, pi]
    const double el = std::atan2(u.z(), std::hypot(u.x(), u.y()));  // [-pi/2, pi/2]
    const int ia = std::clamp(static_cast<int>((az + kPi) / (2 * kPi) * na), 0, na - 1);
    const int ie = std::clamp(static_cast<int>((el + kPi / 2) / kPi * ne), 0, ne - 1);
    bins[static_cast<std::size_t>(ie) * na + ia].push_back({ShellLevel(ref, pump.vertices[v]), v});
  }
  std::vector<int> cand;
  for (auto& b : bins) {
    std::sort(b.begin(), b.end(), [](const Cand& x, const Cand& y) {
      return x.level != y.level ? x.level > y.level : x.vertex < y.vertex;
    });
    for (int k = 0; k < o.per_bin && k < static_cast<int>(b.size()); ++k)
      cand.push_back(b[k].vertex);
  }
  std::sort(cand.begin(), cand.end());

  // 2. Extreme positions of each candidate vertex over the poses.
  const int nd = o.tilt > 0 ? 7 : 1;
  const int nseg = o.time_segments;
  const double t0 = poses.front().time_s, t1 = poses.back().time_s;
  std::vector<int> segment(poses.size(), 0);
  for (std::size_t k = 0; k < poses.size(); ++k)
    segment[k] = t1 > t0 ? std::clamp(static_cast<int>((poses[k].time_s - t0) / (t1 - t0) * nseg),
                                      0, nseg - 1)
                         : 0;
  std::vector<std::array<int, 7>> best(cand.size());
  std::vector<std::vector<int>> best_seg(cand.size(), std::vector<int>(nseg, -1));
  tbb::parallel_for(std::size_t(0), cand.size(), [&](std::size_t i) {
    const Eigen::Vector3d& v = pump.vertices[cand[i]];
    const Eigen::Vector3d n0 = ShellLevelNormal(ref, v);
    std::array<Eigen::Vector3d, 7> dirs;
    dirs[0] = n0;
    for (int a = 0; a < 3; ++a)
      for (int sgn = 0; sgn < 2; ++sgn) {
        Eigen::Vector3d d = n0;
        d[a] += (sgn ? -1.0 : 1.0) * o.tilt;
        dirs[1 + 2 * a + sgn] = d.norm() > 0 ? d.normalized() : n0;
      }
    std::array<double, 7> reach;
    reach.fill(-std::numeric_limits<double>::infinity());
    best[i].fill(0);
    std::vector<double> seg_reach(nseg, -std::numeric_limits<double>::infinity());
    for (int k = 0; k < static_cast<int>(poses.size()); ++k) {
      const Eigen::Vector3d x = poses[k].rotation * v + poses[k].translation;
      const double r0 = dirs[0].dot(x);
      if (r0 > seg_reach[segment[k]]) {
        seg_reach[segment[k]] = r0;
        best_seg[i][segment[k]] = k;
      }
      for (int d = 0; d < nd; ++d) {
        const double r = dirs[d].dot(x);
        if (r > reach[d]) {
          reach[d] = r;
          best[i][d] = k;
        }
      }
    }
  });

  // 3. Points (unique poses per vertex) and clusters.
  EnvelopePoints out;
  out.candidate_vertices = static_cast<int>(cand.size());
  const int halves = o.split_halves ? 2 : 1;
  for (int h = 0; h < halves; ++h)
    for (int sct = 0; sct < o.sectors; ++sct) {
      const double az = 360.0 * sct / o.sectors;
      std::string name = o.split_halves ? (h == 0 ? "lower half" : "upper half") : "shell";
      if (o.sectors > 1) {
        const double a180 = az > 180 ? az - 360 : az;
        char buf[64];
        std::snprintf(buf, sizeof buf, ", azimuth %+.0f deg", a180);
        name += buf;
      }
      out.cluster_names.push_back(name);
    }
  for (std::size_t i = 0; i < cand.size(); ++i) {
    const Eigen::Vector3d& v = pump.vertices[cand[i]];
    const Eigen::Vector3d q = v - ref.centre_m;
    const double az = std::atan2(q.y() / ref.b_m, q.x() / ref.a_m) * 180.0 / kPi;  // [-180, 180]
    const double width = 360.0 / o.sectors;
    double shifted = az + width / 2;
    if (shifted < 0) shifted += 360.0;
    const int sct = std::clamp(static_cast<int>(shifted / width), 0, o.sectors - 1) % o.sectors;
    const int h = o.split_halves && q.z() >= 0 ? 1 : 0;
    const int cluster = h * o.sectors + sct;
    std::vector<int> ks(best[i].begin(), best[i].begin() + nd);
    for (int k : best_seg[i])
      if (k >= 0) ks.push_back(k);
    std::sort(ks.begin(), ks.end());
    for (std::size_t d = 0; d < ks.size(); ++d) {
      if (d > 0 && ks[d] == ks[d - 1]) continue;
      const Pose& P = poses[ks[d]];
      out.points.push_back(P.rotation * v + P.translation);
      out.vertex.push_back(cand[i]);
      out.pose.push_back(ks[d]);
      out.cluster.push_back(cluster);
    }
  }
  return out;
}

SmoothGap EvaluateSmoothGap(const EnvelopePoints& pts, const ShellParams& s,
                            const SmoothGapOptions& o) {
  o.Validate();
  const std::size_t nc = pts.cluster_names.size();
  const std::size_t np = pts.points.size();
  std::vector<double> d(np);
  for (std::size_t i = 0; i < np; ++i) d[i] = ShellDistanceEstimate(s, pts.points[i]);
  SmoothGap out;
  out.cluster_gap_m.assign(nc, 1.0);
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> cmin(nc, inf);
  double gmin = inf;
  for (std::size_t i = 0; i < np; ++i) {
    cmin[pts.cluster[i]] = std::min(cmin[pts.cluster[i]], d[i]);
    if (d[i] < gmin) {
      gmin = d[i];
      out.min_point = static_cast<int>(i);
    }
  }
  std::vector<double> csum(nc, 0.0);
  double gsum = 0.0;
  for (std::size_t i = 0; i < np; ++i) {  // fixed order: deterministic sums
    csum[pts.cluster[i]] += std::exp(-o.rho_per_m * (d[i] - cmin[pts.cluster[i]]));
    gsum += std::exp(-o.rho_per_m * (d[i] - gmin));
  }
  for (std::size_t c = 0; c < nc; ++c)
    if (std::isfinite(cmin[c])) out.cluster_gap_m[c] = cmin[c] - std::log(csum[c]) / o.rho_per_m;
  out.min_estimate_m = np ? gmin : std::numeric_limits<double>::quiet_NaN();
  out.aggregate_m = np ? gmin - std::log(gsum) / o.rho_per_m : out.min_estimate_m;
  return out;
}

}  // namespace sprung::geometry
