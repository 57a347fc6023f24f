// Parametric shell: closed-form volume and mass against geometry, gradients
// against differences, and the smooth gap estimate against the exact mesh gap.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "sprung/geometry/gap.h"
#include "sprung/geometry/mesh.h"
#include "sprung/geometry/meshgen.h"
#include "sprung/geometry/shell_model.h"
#include "sprung/constants.h"

namespace sprung::geometry {
namespace {

using sprung::kPi;

ShellParams Ellipsoid(double a, double b, double cl, double cu) {
  ShellParams s;
  s.centre_m = Eigen::Vector3d(0.01, -0.02, 0.03);
  s.a_m = a;
  s.b_m = b;
  s.c_lower_m = cl;
  s.c_upper_m = cu;
  s.exponent_xy = s.exponent_z_lower = s.exponent_z_upper = 2.0;
  return s;
}

TEST(ShellModel, VolumeOfSphereAndEllipsoidIsClosedForm) {
  const ShellParams sphere = Ellipsoid(0.1, 0.1, 0.1, 0.1);
  EXPECT_NEAR(ShellInnerVolume(sphere), 4.0 / 3.0 * kPi * 1e-3, 1e-15);
  // Two half-ellipsoids of depths 0.07 and 0.09 m.
  const ShellParams e = Ellipsoid(0.09, 0.08, 0.07, 0.09);
  EXPECT_NEAR(ShellInnerVolume(e), 2.0 / 3.0 * kPi * 0.09 * 0.08 * (0.07 + 0.09), 1e-15);
  EXPECT_NEAR(SuperellipseArea(2.0), kPi, 1e-14);
  EXPECT_NEAR(SuperellipseArea(1e6), 4.0, 1e-4);
  EXPECT_NEAR(HalfVolumeFactor(2.0, 2.0), 2.0 * kPi / 3.0, 1e-14);
}

TEST(ShellModel, VolumeMatchesTheHouseholdMesh) {
  ShellParams s;  // the household shell (meshgen defaults)
  s.n_azimuth = 288;
  s.n_lower = s.n_upper = 72;
  const double v = ShellInnerVolume(s);
  const double vm = SignedVolume(GenerateShell(s));
  // The mesh is inscribed: slightly smaller, converging with resolution.
  EXPECT_LT(vm, v);
  EXPECT_NEAR(vm / v, 1.0, 2e-3) << "closed form " << v * 1e3 << " L, mesh " << vm * 1e3 << " L";
}

TEST(ShellModel, GradientsMatchDifferences) {
  ShellParams s;
  ShellWall wall;
  for (ShellSizeKind kind : {ShellSizeKind::kVolume, ShellSizeKind::kMass}) {
    ShellGradient g;
    const double f0 = ShellSize(kind, s, wall, &g);
    for (int k = 0; k < kShellParamCount; ++k) {
      const auto p = static_cast<ShellParam>(k);
      // The mass comes from a fine mesh area: check a subset (time).
      if (kind == ShellSizeKind::kMass && p != ShellParam::kA && p != ShellParam::kCLower &&
          p != ShellParam::kExponentZUpper && p != ShellParam::kCentreX)
        continue;
      const double x = GetShellParam(s, p);
      const double h = ShellParamIsLength(p) ? 1e-6 : 1e-4;
      ShellParams sp = s, sm = s;
      SetShellParam(sp, p, x + h);
      SetShellParam(sm, p, x - h);
      const double fd = (ShellSize(kind, sp, wall) - ShellSize(kind, sm, wall)) / (2 * h);
      EXPECT_NEAR(g[k], fd, 1e-6 * std::abs(f0) / (ShellParamIsLength(p) ? 0.01 : 1.0) + 1e-12)
          << ShellParamName(p);
    }
  }
}

TEST(ShellModel, MassOfSphereIsExactAndThinWallOtherwise) {
  ShellWall wall;
  wall.thickness_m = 2e-3;
  const ShellParams sphere = Ellipsoid(0.1, 0.1, 0.1, 0.1);
  const double exact = 7850.0 * 4.0 / 3.0 * kPi * (std::pow(0.102, 3) - std::pow(0.1, 3));
  EXPECT_NEAR(ShellSteelMass(sphere, wall) / exact, 1.0, 1e-3);
  ShellParams s;  // household: compare with density * thickness * mesh area
  s.n_azimuth = 288;
  s.n_lower = s.n_upper = 72;
  const double thin = wall.density_kg_m3 * wall.thickness_m * SurfaceArea(GenerateShell(s));
  // The mid-surface is 1 mm outside the inner one: about 2.5 % more area.
  EXPECT_GT(ShellSteelMass(s, wall), thin);
  EXPECT_NEAR(ShellSteelMass(s, wall) / thin, 1.0, 0.04)
      << ShellSteelMass(s, wall) << " vs " << thin;
}

TEST(ShellModel, DistanceEstimateIsExactForASphereAndCloseForTheHouseholdShell) {
  const ShellParams sphere = Ellipsoid(0.1, 0.1, 0.1, 0.1);
  EXPECT_NEAR(ShellDistanceEstimate(sphere, sphere.centre_m + Eigen::Vector3d(0.03, 0.04, 0.0)),
              0.05, 1e-15);
  EXPECT_NEAR(ShellLevel(sphere, sphere.centre_m + Eigen::Vector3d(0, 0, -0.1)), 1.0, 1e-15);
  // Household shell: points near the surface, compared with the exact
  // distance to a fine mesh (single-vertex "pump" at the identity pose).
  const ShellParams s;  // household, 144 x 72 segments (chord error ~0.02 mm)
  const TriMesh shell = GenerateShell(s);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  double worst = 0;
  TriMesh probe = MakeIcosphere(Eigen::Vector3d::Zero(), 1e-5, 0);
  for (int k = 0; k < 24; ++k) {
    // Random direction, point at a depth of 1..8 mm below the surface (the
    // first-order estimate loses accuracy with depth times curvature: about
    // 3 % at 12 mm near the flat bottom's rim).
    Eigen::Vector3d dir(u(rng), u(rng), u(rng));
    dir.normalize();
    const double g_surf = ShellLevel(s, s.centre_m + dir);
    const Eigen::Vector3d on = s.centre_m + dir / g_surf;  // G homogeneous: on the surface
    const Eigen::Vector3d p = on - ShellLevelNormal(s, on) * (0.001 + 0.007 * (0.5 + 0.5 * u(rng)));
    Pose pose;
    pose.translation = p;
    GapOptions go;
    go.fast = false;
    go.shell_side = false;
    const double exact = ComputeGap(probe, shell, {pose}, go).min_gap_m + 1e-5;
    const double est = ShellDistanceEstimate(s, p);
    worst = std::max(worst, std::abs(est - exact));
    EXPECT_NEAR(est, exact, 0.02 * exact + 0.05e-3) << "point " << p.transpose() * 1e3 << " mm";
  }
  std::printf("household shell: worst |estimate - exact| = %.4f mm\n", worst * 1e3);
}

// The smooth gap of the household pump unit over a synthetic event against
// the exact minimum gap of ComputeGap, for the household shell and two
// smaller shells: conservative (never above the exact gap by more than the
// estimate error) and within 0.3 mm.
TEST(ShellModel, SmoothGapOfThePumpUnitMatchesTheExactMeshGap) {
  const TriMesh pump = ReadMesh(
      std::string(SPRUNG_SOURCE_DIR) + "/cases/household-r600a/meshes/pump_unit.ply", 1e-3);
  const std::vector<Pose> poses = SyntheticEventPoses(100, 1.0, 2e-3, 0.02, 11);
  const ShellParams ref;
  const EnvelopePoints pts = SelectEnvelopePoints(pump, poses, ref);
  EXPECT_GT(pts.candidate_vertices, 500);
  // At most 7 directions + 8 time segments per candidate vertex.
  EXPECT_LE(pts.points.size(), static_cast<std::size_t>(pts.candidate_vertices) * 15);
  EXPECT_EQ(pts.points.size(), pts.cluster.size());
  std::printf("%d candidate vertices, %zu envelope points\n", pts.candidate_vertices,
              pts.points.size());
  EXPECT_EQ(pts.cluster_names.size(), 16u);
  for (int variant = 0; variant < 3; ++variant) {
    ShellParams s = ref;
    if (variant == 1) {
      s.a_m -= 0.004;
      s.c_upper_m -= 0.006;
    } else if (variant == 2) {
      s.b_m -= 0.005;
      s.c_lower_m -= 0.003;
      s.exponent_xy = 3.2;
    }
    GapOptions go;
    go.shell_side = false;
    const double exact = ComputeGap(pump, GenerateShell(s), poses, go).min_gap_m;
    const SmoothGap sg = EvaluateSmoothGap(pts, s);
    double cmin = 1e9;
    for (double g : sg.cluster_gap_m) cmin = std::min(cmin, g);
    std::printf(
        "variant %d: exact %.3f mm, estimate min %.3f mm, KS aggregate %.3f mm, "
        "min cluster %.3f mm\n",
        variant, exact * 1e3, sg.min_estimate_m * 1e3, sg.aggregate_m * 1e3, cmin * 1e3);
    EXPECT_NEAR(sg.min_estimate_m, exact, 0.05e-3);
    EXPECT_LE(sg.aggregate_m, sg.min_estimate_m);
    EXPECT_GE(sg.aggregate_m, sg.min_estimate_m - std::log(double(pts.points.size())) / 2e4);
    EXPECT_NEAR(cmin, sg.aggregate_m, 0.05e-3);
  }
  // Smooth in the parameters: second differences of the aggregate in a are
  // small compared with the first ones.
  auto agg = [&](double da) {
    ShellParams s = ref;
    s.a_m += da;
    return EvaluateSmoothGap(pts, s).aggregate_m;
  };
  const double h = 1e-4;
  const double d1 = (agg(h) - agg(-h)) / (2 * h);
  const double d2 = (agg(h) - 2 * agg(0) + agg(-h)) / (h * h);
  EXPECT_GT(d1, 0.1);  // a larger shell gives a larger gap
  EXPECT_LT(std::abs(d2) * h, 0.05 * d1);
}

}  // namespace
}  // namespace sprung::geometry
