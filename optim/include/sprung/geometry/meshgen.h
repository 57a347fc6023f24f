// Parametric meshes of a household hermetic compressor: pump unit (B frame)
// and shell (S frame). All dimensions in metres. Also simple primitives used
// by tests (boxes, cylinders, icospheres) whose facets are exact.
#pragma once

#include <string>

#include <Eigen/Core>

#include "sprung/geometry/mesh.h"

namespace sprung::geometry {

/// Pump unit parts (see README-geometry.md for the picture). Crank axis = z.
struct PumpUnitParams {
  double stator_radius_m = 0.048;      ///< motor stator, vertical cylinder
  double stator_z_min_m = -0.085;
  double stator_z_max_m = -0.038;      ///< overlaps the block by 2 mm
  Eigen::Vector3d block_min_m{-0.070, -0.058, -0.040};  ///< crankcase box
  Eigen::Vector3d block_max_m{0.058, 0.058, 0.012};
  double bearing_radius_m = 0.022;     ///< main bearing boss on top of the block
  double bearing_z_max_m = 0.035;
  double housing_radius_m = 0.016;     ///< cylinder housing, axis along +x at z = housing_z
  double housing_z_m = 0.004;
  double housing_x_max_m = 0.067;
  Eigen::Vector3d head_min_m{0.065, -0.021, -0.015};   ///< cylinder head box
  Eigen::Vector3d head_max_m{0.075, 0.021, 0.023};
  double spring_x_m = 0.060;           ///< spring points at (+-x, +-y)
  double spring_y_m = 0.055;
  double leg_half_width_m = 0.007;     ///< legs from the block down to the spring seats
  double leg_z_min_m = -0.085;
  double pin_radius_m = 0.004;         ///< stopper pins hanging down
  double pin_length_m = 0.010;
  double resolution_m = 0.004;         ///< target edge length
  void Validate() const;
};

/// Shell: two drawn halves joined at z = seam, superquadric
/// (|x/a|^n + |y/b|^n)^(m/n) + |z/c|^m = 1 around `centre`, with c, m =
/// c_lower, m_lower below the seam and c_upper, m_upper above.
struct ShellParams {
  Eigen::Vector3d centre_m{0.0005, 0.0, -0.038};  ///< seam height = centre z
  double a_m = 0.092;
  double b_m = 0.081;
  double c_lower_m = 0.079;
  double c_upper_m = 0.095;
  double exponent_xy = 4.0;          ///< n >= 2 (2: ellipse, larger: boxier)
  double exponent_z_lower = 6.0;     ///< m >= 2 (larger: flatter bottom)
  double exponent_z_upper = 3.3;     ///< m >= 2
  int n_azimuth = 144;               ///< segments around
  int n_lower = 36;                  ///< rings on the lower half
  int n_upper = 36;                  ///< rings on the upper half
  void Validate() const;
};

/// Pump unit: each part is a closed 2-manifold mesh; the pump unit is the set
/// of these overlapping closed components (default). Distances from points
/// outside all parts to this set equal the distance to the solid union, so
/// gaps are exact; self-intersection is checked per component
/// (RequireValid(..., allow_component_overlap = true)). With `union_parts`
/// the parts are merged with CGAL corefinement and the result is kept only if
/// CheckMesh passes (otherwise `*unioned = false` and the components are
/// returned: on the household parameters the rounded union has slivers).
/// Labels per vertex.
TriMesh GeneratePumpUnit(const PumpUnitParams& params, bool union_parts = false,
                         bool* unioned = nullptr);
TriMesh GenerateShell(const ShellParams& params);

/// Closed box with faces subdivided so edges are <= max_edge_m.
TriMesh MakeBox(const Eigen::Vector3d& min, const Eigen::Vector3d& max, double max_edge_m);
/// Closed cylinder of `segments` sides along `axis` (0 = x, 1 = y, 2 = z)
/// with centre of its base disc at `base`, caps fanned, sides subdivided.
TriMesh MakeCylinder(const Eigen::Vector3d& base, int axis, double radius, double length,
                     int segments, double max_edge_m);
/// Icosphere (subdivision level >= 0) with vertices exactly on the sphere.
TriMesh MakeIcosphere(const Eigen::Vector3d& centre, double radius, int level);

/// Union of closed meshes (CGAL corefinement). Returns false on failure.
bool MeshUnion(const TriMesh& a, const TriMesh& b, TriMesh* out);

/// Parameters as TOML text (lengths in mm) for the meshes' README.
std::string ParamsToToml(const PumpUnitParams& pump, const ShellParams& shell);

}  // namespace sprung::geometry
