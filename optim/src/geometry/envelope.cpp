// Movement envelope: pose reduction + alpha wrap with offset.
#include "sprung/geometry/envelope.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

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
}

TriMesh Transformed(const TriMesh& mesh, const Pose& pose) {
  TriMesh out = mesh;
  for (auto& v : out.vertices) v = pose.rotation * v + pose.translation;
  return out;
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
