// Movement envelope: per-vertex extrusion, or pose reduction + alpha wrap
// with offset (see envelope.h).
#include "sprung/geometry/envelope.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Dense>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "cgal_ops.h"
#include "sprung/errors.h"
#include "sprung/geometry/distance.h"

namespace sprung::geometry {

void EnvelopeOptions::Validate() const {
  if (!(alpha_m > 0.0)) throw InputError("envelope options: alpha_m = " + std::to_string(alpha_m) + " m must be > 0");
  if (!(margin_m >= 0.0)) throw InputError("envelope options: margin_m = " + std::to_string(margin_m) + " m must be >= 0");
  if (!(pose_tolerance_m > 0.0)) throw InputError("envelope options: pose_tolerance_m must be > 0");
  if (!(min_offset_m > 0.0)) throw InputError("envelope options: min_offset_m must be > 0");
  if (max_representatives < 1) throw InputError("envelope options: max_representatives must be >= 1");
  if (!(crease_angle_deg > 0.0 && crease_angle_deg < 90.0))
    throw InputError("envelope options: crease_angle_deg = " + std::to_string(crease_angle_deg) +
                     " deg must be in (0, 90)");
  if (!(extrude_pose_tolerance_m > 0.0))
    throw InputError("envelope options: extrude_pose_tolerance_m must be > 0");
  if (extrude_max_representatives < 1)
    throw InputError("envelope options: extrude_max_representatives must be >= 1");
}

namespace {

// Displacement D of one vertex with m_c . D = e_c for its normal directions
// (least squares, minimum norm), then raised until every condition holds.
Eigen::Vector3d SolveDisplacement(const std::vector<Eigen::Vector3d>& dirs,
                                  const std::vector<double>& e) {
  const int n = static_cast<int>(dirs.size());
  if (n == 1) return e[0] * dirs[0];
  Eigen::MatrixXd a(n, 3);
  Eigen::VectorXd b(n);
  double emax = 0.0;
  for (int c = 0; c < n; ++c) {
    a.row(c) = dirs[c].transpose();
    b[c] = e[c];
    emax = std::max(emax, std::abs(e[c]));
  }
  Eigen::Vector3d d = a.completeOrthogonalDecomposition().solve(b);
  for (int it = 0; it < 8; ++it) {
    bool ok = true;
    for (int c = 0; c < n; ++c) {
      const double viol = e[c] - dirs[c].dot(d);
      if (viol > 1e-12 * (1.0 + emax)) {
        d += viol * dirs[c];
        ok = false;
      }
    }
    if (ok) break;
  }
  // Thin features (nearly opposite normals) make the system ill-conditioned:
  // cap the displacement at a few times the largest excursion.
  if (!(d.norm() <= 4.0 * emax + 1e-12)) {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& m : dirs) mean += m;
    const Eigen::Vector3d dir = mean.norm() > 1e-6 ? mean.normalized() : dirs[0];
    double ext = -1e300;
    for (int c = 0; c < n; ++c) ext = std::max(ext, e[c]);
    d = ext * dir;
  }
  return d;
}

TriMesh Extrude(const TriMesh& pump, const std::vector<Pose>& poses, const std::vector<int>& reps,
                double add, double crease_cos, double* min_ext, double* max_ext) {
  const int nv = static_cast<int>(pump.vertices.size());
  // Vertex -> incident faces (CSR), face unit normals and areas.
  std::vector<int> start(nv + 1, 0);
  for (const auto& f : pump.faces)
    for (int k = 0; k < 3; ++k) ++start[f[k] + 1];
  for (int i = 0; i < nv; ++i) start[i + 1] += start[i];
  std::vector<int> incident(start[nv]);
  std::vector<int> fill(start.begin(), start.end() - 1);
  std::vector<Eigen::Vector3d> normal(pump.faces.size());
  for (int fi = 0; fi < static_cast<int>(pump.faces.size()); ++fi) {
    const auto& f = pump.faces[fi];
    for (int k = 0; k < 3; ++k) incident[fill[f[k]]++] = fi;
    normal[fi] = (pump.vertices[f[1]] - pump.vertices[f[0]])
                     .cross(pump.vertices[f[2]] - pump.vertices[f[0]]);  // 2 x area x unit normal
  }
  std::vector<Eigen::Matrix3d> rot_minus_i;
  std::vector<Eigen::Vector3d> trans;
  for (int k : reps) {
    rot_minus_i.push_back(poses[k].rotation - Eigen::Matrix3d::Identity());
    trans.push_back(poses[k].translation);
  }
  double beta = 0.0;  // largest ||R_k - I||_F over the representatives
  for (const auto& r : rot_minus_i) beta = std::max(beta, r.norm());
  TriMesh out = pump;
  std::vector<double> ext(nv, 0.0);
  tbb::parallel_for(tbb::blocked_range<int>(0, nv, 256), [&](const tbb::blocked_range<int>& range) {
    std::vector<Eigen::Vector3d> dirs;
    std::vector<double> e;
    for (int v = range.begin(); v < range.end(); ++v) {
      const Eigen::Vector3d& x = pump.vertices[v];
      // Group the incident face normals (area weighted) by the crease angle.
      dirs.clear();
      for (int j = start[v]; j < start[v + 1]; ++j) {
        const Eigen::Vector3d& n = normal[incident[j]];
        const double len = n.norm();
        if (!(len > 0.0)) continue;
        bool merged = false;
        for (auto& d : dirs) {
          if (d.normalized().dot(n / len) >= crease_cos) {
            d += n;
            merged = true;
            break;
          }
        }
        if (!merged) dirs.push_back(n);
      }
      if (dirs.empty()) continue;  // isolated or degenerate vertex: unchanged
      e.assign(dirs.size(), -1e300);
      for (auto& d : dirs) d.normalize();
      for (std::size_t j = 0; j < reps.size(); ++j) {
        const Eigen::Vector3d disp = rot_minus_i[j] * x + trans[j];
        for (std::size_t c = 0; c < dirs.size(); ++c) e[c] = std::max(e[c], dirs[c].dot(disp));
      }
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      for (std::size_t c = 0; c < dirs.size(); ++c) {
        e[c] += add;
        mean += dirs[c];
      }
      Eigen::Vector3d d = SolveDisplacement(dirs, e);
      // Second-order allowance: the moved faces tilt by up to beta (largest
      // rotation of the event) against the extruded ones, which are offset
      // by |d| from the pump: add beta |d| and solve again.
      if (beta > 0.0) {
        const double allowance = beta * d.norm();
        for (double& ec : e) ec += allowance;
        d = SolveDisplacement(dirs, e);
      }
      out.vertices[v] = x + d;
      ext[v] = mean.norm() > 1e-9 ? d.dot(mean.normalized()) : d.norm();
    }
  });
  *min_ext = nv > 0 ? *std::min_element(ext.begin(), ext.end()) : 0.0;
  *max_ext = nv > 0 ? *std::max_element(ext.begin(), ext.end()) : 0.0;
  return out;
}

}  // namespace

TriMesh Transformed(const TriMesh& mesh, const Pose& pose) {
  TriMesh out = mesh;
  for (auto& v : out.vertices) v = pose.rotation * v + pose.translation;
  return out;
}

double MaxSweptVertexExcursion(const TriMesh& pump, const TriMesh& envelope,
                               const std::vector<Pose>& poses, std::size_t pose_stride) {
  if (envelope.vertices.size() != pump.vertices.size() || envelope.faces != pump.faces)
    throw InputError("envelope check: the envelope does not have the pump mesh's connectivity "
                     "(only an extruded envelope can be checked part by part)");
  if (pose_stride < 1) throw InputError("envelope check: pose_stride must be >= 1");
  std::vector<char> all(pump.vertices.size(), 1);
  int parts = 0;
  const std::vector<int> part = ConnectedVertexRegions(pump, all, &parts);
  double worst = -std::numeric_limits<double>::infinity();
  for (int c = 0; c < parts; ++c) {
    TriMesh sub;
    std::vector<int> map(pump.vertices.size(), -1);
    for (std::size_t i = 0; i < pump.vertices.size(); ++i) {
      if (part[i] != c) continue;
      map[i] = static_cast<int>(sub.vertices.size());
      sub.vertices.push_back(envelope.vertices[i]);
    }
    for (const auto& f : pump.faces)
      if (part[f[0]] == c) sub.faces.push_back({map[f[0]], map[f[1]], map[f[2]]});
    const MeshDistance d(sub);
    for (std::size_t k = 0; k < poses.size(); k += pose_stride)
      for (std::size_t i = 0; i < pump.vertices.size(); ++i)
        if (part[i] == c)
          worst = std::max(worst, d.Signed(poses[k].rotation * pump.vertices[i] + poses[k].translation).distance);
  }
  return worst;
}

TriMesh MovedSoup(const TriMesh& pump, const std::vector<Pose>& poses, const std::vector<int>& which) {
  TriMesh soup;
  soup.vertices.reserve(pump.vertices.size() * which.size());
  soup.faces.reserve(pump.faces.size() * which.size());
  for (int k : which) {
    const int off = static_cast<int>(soup.vertices.size());
    for (const auto& v : pump.vertices) soup.vertices.push_back(poses[k].rotation * v + poses[k].translation);
    for (const auto& f : pump.faces) soup.faces.push_back({f[0] + off, f[1] + off, f[2] + off});
  }
  return soup;
}

std::vector<int> ReducePoses(const std::vector<Pose>& poses, const Eigen::Vector3d& centre,
                             double radius, double tolerance_m, int max_count, double* achieved_m) {
  double tol = tolerance_m;
  for (;;) {
    std::vector<int> reps;
    double achieved = 0.0;
    bool capped = false;
    for (int k = 0; k < static_cast<int>(poses.size()); ++k) {
      double best = 1e300;
      // Most recent representatives first: motion is continuous in time.
      for (int j = static_cast<int>(reps.size()) - 1; j >= 0; --j) {
        best = std::min(best, PoseDisplacementBound(poses[k], poses[reps[j]], centre, radius));
        if (best <= tol) break;
      }
      if (best <= tol) {
        achieved = std::max(achieved, best);
        continue;
      }
      reps.push_back(k);
      if (static_cast<int>(reps.size()) > max_count) {
        capped = true;
        break;
      }
    }
    if (!capped) {
      if (achieved_m) *achieved_m = achieved;
      return reps;
    }
    tol *= 1.5;
  }
}

EnvelopeResult ComputeEnvelope(const TriMesh& pump, const std::vector<Pose>& poses,
                               const EnvelopeOptions& options) {
  options.Validate();
  if (poses.empty()) throw InputError("envelope: the pose sequence is empty (need at least one pose)");
  if (pump.faces.empty()) throw InputError("envelope: the pump-unit mesh has no faces");
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& v : pump.vertices) centre += v;
  centre /= static_cast<double>(pump.vertices.size());
  double radius = 0.0;
  for (const auto& v : pump.vertices) radius = std::max(radius, (v - centre).norm());
  EnvelopeResult res;
  if (options.method == EnvelopeMethod::kExtrude) {
    res.representatives = ReducePoses(poses, centre, radius, options.extrude_pose_tolerance_m,
                                      options.extrude_max_representatives, &res.pose_tolerance_m);
    res.offset_m = options.margin_m + res.pose_tolerance_m;
    res.mesh = Extrude(pump, poses, res.representatives, res.offset_m,
                       std::cos(options.crease_angle_deg * M_PI / 180.0), &res.min_vertex_offset_m,
                       &res.max_vertex_offset_m);
    return res;
  }
  res.representatives = ReducePoses(poses, centre, radius, options.pose_tolerance_m,
                                    options.max_representatives, &res.pose_tolerance_m);
  const TriMesh soup = MovedSoup(pump, poses, res.representatives);
  res.offset_m = std::max(options.min_offset_m, options.margin_m + res.pose_tolerance_m);
  res.mesh = internal::AlphaWrap(soup.vertices, soup.faces, options.alpha_m, res.offset_m);
  // Measured clearance of the wrap to the swept soup (vertices and face centroids).
  MeshDistance d(soup);
  double lo = 1e300, hi = 0.0;
  auto probe = [&](const Eigen::Vector3d& p) {
    double u = d.UnsignedWithin(p, 1e300).distance;
    lo = std::min(lo, u);
    hi = std::max(hi, u);
  };
  for (const auto& v : res.mesh.vertices) probe(v);
  for (const auto& f : res.mesh.faces) {
    probe((res.mesh.vertices[f[0]] + res.mesh.vertices[f[1]] + res.mesh.vertices[f[2]]) / 3.0);
  }
  res.min_vertex_offset_m = res.mesh.vertices.empty() ? 0.0 : lo;
  res.max_vertex_offset_m = hi;
  return res;
}

}  // namespace sprung::geometry
