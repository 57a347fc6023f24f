// The parametric shell as an optimisation model: its size (inner volume or
// steel mass) in closed form with gradients, and a smooth estimate of the gap
// between the moving pump unit and the shell, for gradient-based optimisers.
//
// Shell: the superquadric of meshgen.h (ShellParams), two drawn halves joined
// at z = centre z:  F(p) = (|x/a|^n + |y/b|^n)^(m/n) + |z/c|^m = 1 with
// (x, y, z) = p - centre and (c, m) = (c_lower, m_lower) below the seam,
// (c_upper, m_upper) above. F is homogeneous of degree m in (x, y, z), so the
// level function G = F^(1/m) is homogeneous of degree 1 (G = 1 on the shell,
// < 1 inside) and continuous with a continuous gradient across the seam.
//
// Smooth gap: at a point p inside the shell, d(p) = (1 - G(p)) / |grad G(p)|
// (m, positive inside) is the first-order signed distance to the surface; it
// is exact for a sphere and, for the household shell, within a few hundredths
// of a millimetre of the exact mesh gap near the surface (tests/optim/
// test_shell.cpp). The gap of a pump unit moving over a set of poses is
// aggregated per direction cluster by a Kreisselmeier-Steinhauser soft
// minimum: smooth in every shell parameter, never above the minimum of d over
// the cluster's points and at most ln(N)/rho below it.
//
// All lengths in metres, volumes in m^3, masses in kg (SI).
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "sprung/geometry/gap.h"
#include "sprung/geometry/mesh.h"
#include "sprung/geometry/meshgen.h"

namespace sprung::geometry {

/// Shell parameters that can be design variables (index into ShellGradient).
enum class ShellParam {
  kA,               ///< semi-axis along x, m
  kB,               ///< semi-axis along y, m
  kCLower,          ///< lower half depth below the seam, m
  kCUpper,          ///< upper half height above the seam, m
  kExponentXy,      ///< horizontal exponent n (2: ellipse, larger: boxier), 1
  kExponentZLower,  ///< vertical exponent of the lower half, 1
  kExponentZUpper,  ///< vertical exponent of the upper half, 1
  kCentreX,         ///< centre (seam) position, m
  kCentreY,
  kCentreZ,
};
inline constexpr int kShellParamCount = 10;
/// d(size)/d(parameter), indexed by static_cast<int>(ShellParam).
using ShellGradient = std::array<double, kShellParamCount>;

/// "a", "b", "c_lower", "c_upper", "exponent_xy", "exponent_z_lower",
/// "exponent_z_upper", "centre_x", "centre_y", "centre_z".
const char* ShellParamName(ShellParam p);
/// Parses a name of ShellParamName; false if unknown.
bool ShellParamFromName(const std::string& name, ShellParam* p);
/// True for the lengths (semi-axes, centre), false for the exponents.
bool ShellParamIsLength(ShellParam p);
/// Value of a parameter (m or 1).
double GetShellParam(const ShellParams& s, ShellParam p);
/// Sets a parameter (m or 1). No validation (see ShellParams::Validate).
void SetShellParam(ShellParams& s, ShellParam p, double value);

/// What "shell size" means for the optimisation.
enum class ShellSizeKind {
  kVolume,  ///< inner volume, m^3
  kMass,    ///< steel mass of a wall of constant thickness, kg
};

/// Wall of the drawn halves (for the mass).
struct ShellWall {
  double thickness_m = 2.5e-3;    ///< wall thickness, m, in (0, 0.05]
  double density_kg_m3 = 7850.0;  ///< steel, kg/m^3, > 0
  /// Throws InputError for out-of-range values.
  void Validate() const;
};

/// Area of the superellipse |x|^n + |y|^n <= 1: 4 Gamma(1+1/n)^2 / Gamma(1+2/n)
/// (pi for n = 2, 4 for n -> infinity). n >= 1.
double SuperellipseArea(double n);

/// Volume of the unit superquadric half z >= 0 with horizontal exponent n and
/// vertical exponent m, relative to a b c: SuperellipseArea(n) * Gamma(1+1/m)
/// Gamma(1+2/m) / Gamma(1+3/m) (2 pi / 3 for a hemisphere).
double HalfVolumeFactor(double n, double m);

/// Inner volume of the shell, m^3 (closed form, sum of both halves). With
/// `gradient`, d(volume)/d(parameter) in m^3 per parameter unit: analytic for
/// the semi-axes (and 0 for the centre), central differences of the closed
/// form for the exponents (relative error ~1e-9).
double ShellInnerVolume(const ShellParams& s, ShellGradient* gradient = nullptr);

/// Steel mass, kg, thin wall: density * thickness * area of the mid-surface
/// (the superquadric with every semi-axis grown by thickness / 2), the area
/// from a fine mesh of it (288 x 144 segments; a smooth function of the
/// parameters, within 1e-3 of the exact area). Sphere: within 1e-3 of the
/// exact shell volume times density. Gradient by central differences of the
/// same area, kg per parameter unit (0 for the centre).
double ShellSteelMass(const ShellParams& s, const ShellWall& wall,
                      ShellGradient* gradient = nullptr);

/// ShellInnerVolume or ShellSteelMass.
double ShellSize(ShellSizeKind kind, const ShellParams& s, const ShellWall& wall,
                 ShellGradient* gradient = nullptr);

/// Level function G = F^(1/m) at p (S frame, m): 1 on the shell, < 1 inside,
/// 0 at the centre. Optional gradient w.r.t. p (1/m).
double ShellLevel(const ShellParams& s, const Eigen::Vector3d& p,
                  Eigen::Vector3d* gradient = nullptr);

/// Smooth signed distance estimate of p to the shell surface, m, positive
/// inside: (1 - G) / |grad G| (exact for a sphere). Near the centre where
/// grad G vanishes, (1 - G) times the smallest semi-axis.
double ShellDistanceEstimate(const ShellParams& s, const Eigen::Vector3d& p);

/// Outward unit normal of the level set of G through p (S frame).
Eigen::Vector3d ShellLevelNormal(const ShellParams& s, const Eigen::Vector3d& p);

/// How the gap-critical points of a moving pump unit are selected.
struct EnvelopePointOptions {
  /// Direction bins around the reference shell's centre (azimuth x
  /// elevation): only the outermost pump vertices of each bin (in the
  /// reference pose) are candidates. >= 4 each.
  int azimuth_bins = 72;
  int elevation_bins = 36;
  int per_bin = 2;  ///< outermost vertices kept per bin, >= 1
  /// For each candidate vertex, the positions over the poses that reach
  /// furthest along the reference shell's normal, tilted by +-`tilt` towards
  /// x, y and z (7 directions), are kept: the extreme points of the vertex's
  /// trajectory for any nearby shell. >= 0.
  double tilt = 0.5;
  /// The event is split into this many equal time segments; the furthest
  /// position along the normal is kept in each of them too, so that the soft
  /// minimum switches smoothly when the critical moment moves from one part
  /// of the event to another (start and stop transients). >= 1.
  int time_segments = 8;
  /// Direction clusters of the smooth constraints: azimuth sectors x
  /// {lower half, upper half}. >= 1.
  int sectors = 8;
  bool split_halves = true;
  void Validate() const;
};

/// The selected envelope points: positions of pump vertices at poses, S frame.
struct EnvelopePoints {
  std::vector<Eigen::Vector3d> points;     ///< m, S frame
  std::vector<int> vertex;                 ///< pump vertex of each point
  std::vector<int> pose;                   ///< pose index of each point
  std::vector<int> cluster;                ///< cluster of each point, in [0, cluster_names.size())
  std::vector<std::string> cluster_names;  ///< e.g. "lower half, az 0 deg (+x)"
  int candidate_vertices = 0;              ///< vertices kept by the direction bins
};

/// Selects the gap-critical points of `pump` (B frame, m) moved over `poses`
/// with respect to shells near `reference` (the directions and normals come
/// from it). Deterministic. Throws InputError for empty poses or mesh.
EnvelopePoints SelectEnvelopePoints(const TriMesh& pump, const std::vector<Pose>& poses,
                                    const ShellParams& reference,
                                    const EnvelopePointOptions& options = {});

/// Kreisselmeier-Steinhauser aggregation of the distance estimates.
struct SmoothGapOptions {
  /// Sharpness rho of the soft minimum, 1/m, > 0: the aggregate is in
  /// [min - ln(N)/rho, min]. 2e4 /m: points within ~0.05 mm of the minimum
  /// share the constraint.
  double rho_per_m = 2e4;
  void Validate() const;
};

/// Smooth gap per cluster of envelope points, and overall.
struct SmoothGap {
  std::vector<double>
      cluster_gap_m;            ///< KS soft minimum per cluster, m (+1 m for an empty cluster)
  double aggregate_m = 0.0;     ///< KS soft minimum over all points, m
  double min_estimate_m = 0.0;  ///< plain minimum of the distance estimates, m
  int min_point = -1;           ///< index of that point
};

/// Evaluates the smooth gap of the envelope points to the shell `s`.
SmoothGap EvaluateSmoothGap(const EnvelopePoints& points, const ShellParams& s,
                            const SmoothGapOptions& options = {});

}  // namespace sprung::geometry
