// Movement envelope: the union of the pump unit over all poses, as a closed
// mesh in the shell frame, optionally offset by a safety margin.
//
// Two methods (EnvelopeOptions::method):
//
// kExtrude (default, fast: milliseconds for 20k triangles): the pump mesh
// with every vertex moved outward so that, along the normal m of each of its
// incident faces (coplanar faces merged), it reaches the vertex's largest
// excursion over the event, max_k m . (R_k x + t_k - x), plus the margin and
// the pose-reduction bound (least squares, then raised until every
// condition holds).
// Flat and curved faces move by their vertices' excursions, edges and
// corners solve the two or three face-plane conditions, so a translating box
// gives exactly the bounding box of its sweep. For a convex part the
// extruded faces are supporting planes of the swept copies (the maximum of
// affine functions over a face is below the interpolation of its vertex
// maxima); the moved faces tilt against the extruded ones by up to the
// event's largest rotation beta, a second-order effect covered by adding
// beta |D| to every condition (without it, swept vertices were up to
// 0.008 mm outside for 3 mrad and 3 mm). Measured, part by part: every
// swept vertex inside (tests, bench_gap); not proven for arbitrary shapes.
// Concave regions of a part are not covered by the argument (a vertex in a
// concave crease can be overtaken by a neighbouring face sliding over it):
// use kAlphaWrap for such meshes. Same connectivity (and part labels) as
// the pump mesh: closed and manifold whenever the pump mesh is (it may
// self-intersect where the displacement varies fast, e.g. at thin parts).
//
// kAlphaWrap (CGAL, seconds): (1) pose reduction: a greedy pass keeps a
// representative pose set P' such that every pose is within
// `pose_tolerance_m` of a representative for every pump point (bound of
// PoseDisplacementBound with the pump's bounding radius), so union(all
// poses) is inside union(P') offset by the tolerance; (2) the moved pump
// meshes of P' are wrapped with CGAL::alpha_wrap_3 with offset = margin +
// achieved tolerance. The wrap is closed, 2-manifold and encloses union(P')
// offset by (roughly) that amount; the wrap surface lies between (offset -
// sagitta) and (offset + alpha-scale error) from the union, see
// EnvelopeResult for the measured deviation.
#pragma once

#include <vector>

#include "sprung/geometry/gap.h"
#include "sprung/geometry/mesh.h"

namespace sprung::geometry {

enum class EnvelopeMethod {
  kExtrude,    ///< per-vertex excursion along the face normals (fast, default)
  kAlphaWrap,  ///< CGAL alpha wrap of the moved meshes (slow, any topology)
};

struct EnvelopeOptions {
  EnvelopeMethod method = EnvelopeMethod::kExtrude;
  /// kExtrude: incident faces whose normals differ by less than this share
  /// one direction at a vertex; every other face normal is a condition of
  /// its own (on a faceted curved surface the facets' own normals matter:
  /// a vertex moving along the vertex tangent leaves the facets by up to
  /// motion x sin(facet angle)). deg, in (0, 90).
  double crease_angle_deg = 1.0;
  /// kExtrude: pose reduction bound (added to every excursion), m, > 0, and
  /// the cap on the representatives (the bound grows by 1.5x until it fits).
  double extrude_pose_tolerance_m = 0.02e-3;
  int extrude_max_representatives = 512;
  double alpha_m = 4e-3;             ///< alpha-wrap ball size (detail), m, > 0
  double margin_m = 0.0;             ///< safety margin added outward, m, >= 0
  double pose_tolerance_m = 0.5e-3;  ///< pose reduction tolerance, m, > 0
  /// Minimum wrap offset, m (alpha wrap needs offset > 0).
  double min_offset_m = 0.2e-3;
  /// Cap on the representative set: if exceeded the tolerance grows by 1.5x
  /// until it fits (the achieved bound is reported and added to the offset,
  /// so containment still holds). Bounds the alpha-wrap input size/time.
  int max_representatives = 64;
  void Validate() const;
};

struct EnvelopeResult {
  TriMesh mesh;                        ///< closed envelope in S, m
  std::vector<int> representatives;    ///< indices of the representative poses
  double pose_tolerance_m = 0.0;       ///< achieved reduction bound, m
  /// kAlphaWrap: the wrap offset used; kExtrude: margin + achieved pose
  /// tolerance added to every excursion. m
  double offset_m = 0.0;
  /// kAlphaWrap: measured signed distance of the envelope vertices to
  /// union(P') (m), the envelope surface is this far outside the swept pump
  /// unit. kExtrude: smallest and largest outward displacement of a vertex
  /// along its normal (m; negative where the unit only moves inward).
  double min_vertex_offset_m = 0.0;
  double max_vertex_offset_m = 0.0;
};

/// Greedy representative poses: every pose k has a representative j with
/// PoseDisplacementBound(k, j, centre, radius) <= tolerance. Deterministic.
/// @param achieved_m set to the achieved bound (<= tolerance unless capped)
std::vector<int> ReducePoses(const std::vector<Pose>& poses, const Eigen::Vector3d& centre,
                             double radius, double tolerance_m, int max_count,
                             double* achieved_m);

/// Computes the envelope of `pump` (B frame, m) over `poses`.
/// The gap of the envelope to the shell is ComputeGap(envelope, shell,
/// {identity pose}); it is approximately min gap - offset (see README).
EnvelopeResult ComputeEnvelope(const TriMesh& pump, const std::vector<Pose>& poses,
                               const EnvelopeOptions& options = {});

/// The envelopes of `pump` over `poses` for several margins (m, each >= 0):
/// element i is ComputeEnvelope with options.margin_m = margins_m[i], bit for
/// bit. kExtrude shares what does not depend on the margin (the pose
/// reduction and every vertex's excursion maxima: `sprung gap` computes
/// the envelope without and with the safety margin); kAlphaWrap computes
/// each on its own.
std::vector<EnvelopeResult> ComputeEnvelopes(const TriMesh& pump, const std::vector<Pose>& poses,
                                             const EnvelopeOptions& options,
                                             const std::vector<double>& margins_m);

/// Containment check of an envelope with the pump mesh's connectivity
/// (EnvelopeMethod::kExtrude): the largest signed distance (m; > 0 outside,
/// < 0 inside) of a moved pump vertex, over every `pose_stride`-th pose, to
/// the envelope part made of the same connected component (the pump mesh may
/// be a set of overlapping closed parts, so each is checked against its own).
/// `pose_stride` >= 1. Cost: one signed distance query per vertex and pose.
double MaxSweptVertexExcursion(const TriMesh& pump, const TriMesh& envelope,
                               const std::vector<Pose>& poses, std::size_t pose_stride = 1);

/// Union of the moved pump meshes (triangle soup, not closed as a whole).
TriMesh MovedSoup(const TriMesh& pump, const std::vector<Pose>& poses,
                  const std::vector<int>& which);

/// Moves a mesh by a pose (x_S = R x + t).
TriMesh Transformed(const TriMesh& mesh, const Pose& pose);

}  // namespace sprung::geometry
