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

constexpr int kSolveMaxRows = 16;

// The minimum-norm least-squares D of m_c . D = e_c (complete orthogonal
// decomposition), on matrices of type A and vectors of type B.
template <class A, class B>
Eigen::Vector3d LeastSquaresDisplacement(const std::vector<Eigen::Vector3d>& dirs, const std::vector<double>& e) {
  const int n = static_cast<int>(dirs.size());
  A a(n, 3);
  B b(n);
  for (int c = 0; c < n; ++c) {
    a.row(c) = dirs[c].transpose();
    b[c] = e[c];
  }
  return a.completeOrthogonalDecomposition().solve(b);
}

// Displacement D of one vertex with m_c . D = e_c for its normal directions
// (least squares, minimum norm), then raised until every condition holds.
Eigen::Vector3d SolveDisplacement(const std::vector<Eigen::Vector3d>& dirs,
                                  const std::vector<double>& e) {
  const int n = static_cast<int>(dirs.size());
  if (n == 1) return e[0] * dirs[0];
  double emax = 0.0;
  for (int c = 0; c < n; ++c) emax = std::max(emax, std::abs(e[c]));
  Eigen::Vector3d d;
  if (n <= kSolveMaxRows) {
    // At most kSolveMaxRows directions (every household vertex): the same
    // decomposition on storage of a fixed maximum size, no heap allocation.
    d = LeastSquaresDisplacement<Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::ColMajor, kSolveMaxRows, 3>,
                                 Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, kSolveMaxRows, 1>>(dirs, e);
  } else {
    d = LeastSquaresDisplacement<Eigen::MatrixXd, Eigen::VectorXd>(dirs, e);
  }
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

// The pose reduction's centre (the vertices' mean) and radius (m).
void EnvelopeCentreAndRadius(const TriMesh& pump, Eigen::Vector3d* centre, double* radius) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& v : pump.vertices) c += v;
  c /= static_cast<double>(pump.vertices.size());
  double r = 0.0;
  for (const auto& v : pump.vertices) r = std::max(r, (v - c).norm());
  *centre = c;
  *radius = r;
}

// The displacements (R_j - I) x + t_j of a point x at the representative
// poses j (m), from structure-of-arrays copies of R_j - I (a[3 i + k] =
// entry (i, k)) and t_j: the same products and sums in the same order as
// Eigen's `(R_j - I) * x + t_j` on a Vector3d at the SSE2 baseline (rows 0
// and 1 as one packet, ((a_i0 x + a_i1 y) + a_i2 z) + t_i; row 2 a scalar
// reduction, (a_20 x + (a_21 y + a_22 z)) + t_2; no FMA: measured on 600k
// random cases, and the household envelopes compared bit for bit with the
// scalar loop's), so the same values, for a loop the compiler vectorises
// across the poses (AVX2 and baseline clones, as gap.cpp's direct points).
// Issue 15, session 12: Extrude's loop over (vertex, representative) was
// 0.37 G of the 2.75 G instructions of `sprung gap cases/household-r600a`.
__attribute__((target_clones("avx2", "default"))) void ExtrudeDisplacements(
    const double* const* __restrict a, const double* const* __restrict t, int count, double x, double y,
    double z, double* __restrict dx, double* __restrict dy, double* __restrict dz) {
  const double *__restrict a0 = a[0], *__restrict a1 = a[1], *__restrict a2 = a[2], *__restrict a3 = a[3],
                           *__restrict a4 = a[4], *__restrict a5 = a[5], *__restrict a6 = a[6],
                           *__restrict a7 = a[7], *__restrict a8 = a[8], *__restrict t0 = t[0],
                           *__restrict t1 = t[1], *__restrict t2 = t[2];
  for (int j = 0; j < count; ++j) {
    dx[j] = a0[j] * x + a1[j] * y + a2[j] * z + t0[j];
    dy[j] = a3[j] * x + a4[j] * y + a5[j] * z + t1[j];
    dz[j] = a6[j] * x + (a7[j] * y + a8[j] * z) + t2[j];
  }
}

// The direction's excursions m . d_j ((m_x d_x + m_y d_y) + m_z d_z, as
// Eigen's Vector3d dot) into e[j].
__attribute__((target_clones("avx2", "default"))) void ExtrudeExcursions(
    const double* __restrict dx, const double* __restrict dy, const double* __restrict dz, int count, double mx,
    double my, double mz, double* __restrict e) {
  for (int j = 0; j < count; ++j) e[j] = mx * dx[j] + my * dy[j] + mz * dz[j];
}

// What Extrude needs of the event for one vertex that does not depend on
// the margin: its normal directions (crease-merged, unit) and the largest
// excursion along each over the representatives.
struct ExtrudeVertex {
  std::vector<Eigen::Vector3d> dirs;
  std::vector<double> max_excursion;  // m
};

// One envelope per entry of `adds` (margin + pose tolerance, m): the
// directions and excursion maxima once per vertex, then each envelope's
// displacements (SolveDisplacement, the beta allowance) from them, with
// the same operations as one Extrude per margin (`e[c] = max + add`).
std::vector<TriMesh> Extrude(const TriMesh& pump, const std::vector<Pose>& poses, const std::vector<int>& reps,
                             const std::vector<double>& adds, double crease_cos, std::vector<double>* min_ext,
                             std::vector<double>* max_ext) {
  const int nv = static_cast<int>(pump.vertices.size());
  const std::size_t nm = adds.size();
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
  const int nr = static_cast<int>(reps.size());
  std::vector<double> soa(12 * static_cast<std::size_t>(nr));
  double* a[9];
  double* t[3];
  for (int i = 0; i < 9; ++i) a[i] = soa.data() + static_cast<std::size_t>(i) * nr;
  for (int i = 0; i < 3; ++i) t[i] = soa.data() + static_cast<std::size_t>(9 + i) * nr;
  double beta = 0.0;  // largest ||R_k - I||_F over the representatives
  for (int j = 0; j < nr; ++j) {
    const Eigen::Matrix3d r = poses[reps[j]].rotation - Eigen::Matrix3d::Identity();
    beta = std::max(beta, r.norm());
    for (int i = 0; i < 3; ++i) {
      for (int k = 0; k < 3; ++k) a[3 * i + k][j] = r(i, k);
      t[i][j] = poses[reps[j]].translation[i];
    }
  }
  std::vector<TriMesh> out(nm, pump);
  std::vector<std::vector<double>> ext(nm, std::vector<double>(nv, 0.0));
  tbb::parallel_for(tbb::blocked_range<int>(0, nv, 256), [&](const tbb::blocked_range<int>& range) {
    std::vector<Eigen::Vector3d> dirs;
    std::vector<double> e, emax, disp(3 * static_cast<std::size_t>(nr)), exc(nr);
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
      for (auto& d : dirs) d.normalize();
      double* dx = disp.data();
      double* dy = dx + nr;
      double* dz = dy + nr;
      ExtrudeDisplacements(a, t, nr, x.x(), x.y(), x.z(), dx, dy, dz);
      emax.assign(dirs.size(), -1e300);
      for (std::size_t c = 0; c < dirs.size(); ++c) {
        ExtrudeExcursions(dx, dy, dz, nr, dirs[c].x(), dirs[c].y(), dirs[c].z(), exc.data());
        // In the representatives' order, as the scalar loop took it.
        double m = emax[c];
        for (int j = 0; j < nr; ++j) m = std::max(m, exc[j]);
        emax[c] = m;
      }
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      for (std::size_t c = 0; c < dirs.size(); ++c) mean += dirs[c];
      for (std::size_t i = 0; i < nm; ++i) {
        e.resize(dirs.size());
        for (std::size_t c = 0; c < dirs.size(); ++c) e[c] = emax[c] + adds[i];
        Eigen::Vector3d d = SolveDisplacement(dirs, e);
        // Second-order allowance: the moved faces tilt by up to beta (largest
        // rotation of the event) against the extruded ones, which are offset
        // by |d| from the pump: add beta |d| and solve again.
        if (beta > 0.0) {
          const double allowance = beta * d.norm();
          for (double& ec : e) ec += allowance;
          d = SolveDisplacement(dirs, e);
        }
        out[i].vertices[v] = x + d;
        ext[i][v] = mean.norm() > 1e-9 ? d.dot(mean.normalized()) : d.norm();
      }
    }
  });
  min_ext->assign(nm, 0.0);
  max_ext->assign(nm, 0.0);
  for (std::size_t i = 0; i < nm && nv > 0; ++i) {
    (*min_ext)[i] = *std::min_element(ext[i].begin(), ext[i].end());
    (*max_ext)[i] = *std::max_element(ext[i].begin(), ext[i].end());
  }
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
  // The centre's point of every pose, R_k c + t_k, as PoseDisplacementBound
  // computes it: |T_k - T_j| is its first term, and the second is >= 0, so
  // a pair with |T_k - T_j| > tol has a bound > tol (rounding is monotone)
  // and is skipped without the matrix norm. The pairs skipped are those
  // the scan would have passed over (it stops at the first representative
  // within tol, whose bound is then the running minimum), so the result is
  // the same (issue 15, session 12: the household event's reduction, five
  // passes as the bound grows to fit 512 representatives, was 0.11 G
  // instructions per envelope).
  std::vector<Eigen::Vector3d> at(poses.size());
  for (std::size_t k = 0; k < poses.size(); ++k) at[k] = poses[k].rotation * centre + poses[k].translation;
  for (;;) {
    std::vector<int> reps;
    double achieved = 0.0;
    bool capped = false;
    for (int k = 0; k < static_cast<int>(poses.size()); ++k) {
      double best = 1e300;
      // Most recent representatives first: motion is continuous in time.
      for (int j = static_cast<int>(reps.size()) - 1; j >= 0; --j) {
        if ((at[k] - at[reps[j]]).norm() > tol) continue;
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
  if (options.method == EnvelopeMethod::kExtrude)
    return std::move(ComputeEnvelopes(pump, poses, options, {options.margin_m})[0]);
  if (poses.empty()) throw InputError("envelope: the pose sequence is empty (need at least one pose)");
  if (pump.faces.empty()) throw InputError("envelope: the pump-unit mesh has no faces");
  Eigen::Vector3d centre;
  double radius = 0.0;
  EnvelopeCentreAndRadius(pump, &centre, &radius);
  EnvelopeResult res;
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

std::vector<EnvelopeResult> ComputeEnvelopes(const TriMesh& pump, const std::vector<Pose>& poses,
                                             const EnvelopeOptions& options,
                                             const std::vector<double>& margins_m) {
  options.Validate();
  for (double m : margins_m)
    if (!(m >= 0.0)) throw InputError("envelope options: margin_m = " + std::to_string(m) + " m must be >= 0");
  std::vector<EnvelopeResult> out;
  if (options.method != EnvelopeMethod::kExtrude) {
    for (double m : margins_m) {
      EnvelopeOptions o = options;
      o.margin_m = m;
      out.push_back(ComputeEnvelope(pump, poses, o));
    }
    return out;
  }
  if (poses.empty()) throw InputError("envelope: the pose sequence is empty (need at least one pose)");
  if (pump.faces.empty()) throw InputError("envelope: the pump-unit mesh has no faces");
  Eigen::Vector3d centre;
  double radius = 0.0;
  EnvelopeCentreAndRadius(pump, &centre, &radius);
  double achieved = 0.0;
  const std::vector<int> reps = ReducePoses(poses, centre, radius, options.extrude_pose_tolerance_m,
                                            options.extrude_max_representatives, &achieved);
  std::vector<double> adds;
  for (double m : margins_m) adds.push_back(m + achieved);
  std::vector<double> lo, hi;
  std::vector<TriMesh> meshes =
      Extrude(pump, poses, reps, adds, std::cos(options.crease_angle_deg * M_PI / 180.0), &lo, &hi);
  for (std::size_t i = 0; i < margins_m.size(); ++i) {
    EnvelopeResult r;
    r.mesh = std::move(meshes[i]);
    r.representatives = reps;
    r.pose_tolerance_m = achieved;
    r.offset_m = adds[i];
    r.min_vertex_offset_m = lo[i];
    r.max_vertex_offset_m = hi[i];
    out.push_back(std::move(r));
  }
  return out;
}

}  // namespace sprung::geometry
