// Minimum gap: exact cases, fast path vs brute force, regions, exports.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <thread>
#include <unistd.h>

#include <Eigen/Geometry>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include "sprung/errors.h"
#include "sprung/geometry/distance.h"
#include "sprung/geometry/distance_field.h"
#include "sprung/geometry/export.h"
#include "sprung/geometry/gap.h"
#include "sprung/geometry/meshgen.h"
#include "gap_check.h"

namespace sg = sprung::geometry;
using Eigen::Vector3d;

namespace {

sg::Pose MakePose(double t, const Vector3d& trans, const Vector3d& rotvec) {
  sg::Pose p;
  p.time_s = t;
  p.translation = trans;
  if (rotvec.norm() > 0) p.rotation = Eigen::AngleAxisd(rotvec.norm(), rotvec.normalized()).toRotationMatrix();
  return p;
}

// Inside distance to a convex polyhedron: min over face planes (exact).
double ConvexInsideDistance(const sg::TriMesh& m, const Vector3d& p) {
  double d = 1e9;
  for (const auto& f : m.faces) {
    Vector3d n = (m.vertices[f[1]] - m.vertices[f[0]]).cross(m.vertices[f[2]] - m.vertices[f[0]]).normalized();
    d = std::min(d, n.dot(m.vertices[f[0]] - p));
  }
  return d;
}

std::vector<sg::Pose> RandomWalk(int n, double step_m, double step_rad, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<sg::Pose> poses;
  Vector3d t = Vector3d::Zero(), w = Vector3d::Zero();
  for (int k = 0; k < n; ++k) {
    poses.push_back(MakePose(1e-3 * k, t, w));
    t += step_m * Vector3d(u(rng), u(rng), u(rng));
    w += step_rad * Vector3d(u(rng), u(rng), u(rng));
    t *= 0.998;
    w *= 0.998;
  }
  return poses;
}

}  // namespace

TEST(GeometryGap, BoxTranslatingInsideBoxIsExact) {
  const sg::TriMesh pump = sg::MakeBox(Vector3d(-0.1, -0.05, -0.05), Vector3d(0.1, 0.05, 0.05), 0.02);
  const sg::TriMesh shell = sg::MakeBox(Vector3d(-0.2, -0.2, -0.2), Vector3d(0.2, 0.2, 0.2), 0.05);
  std::vector<sg::Pose> poses;
  const int n = 401;
  for (int k = 0; k < n; ++k) {
    poses.push_back(MakePose(0.001 * k, Vector3d(0.05 * std::sin(M_PI * k / (n - 1)), 0, 0), Vector3d::Zero()));
  }
  for (bool fast : {true, false}) {
    sg::GapOptions opt;
    opt.fast = fast;
    sg::GapResult r = sg::ComputeGap(pump, shell, poses, opt);
    EXPECT_NEAR(r.min_gap_m, 0.05, 1e-12);
    EXPECT_EQ(r.min_pose, 200);
    EXPECT_NEAR(r.min_time_s, 0.2, 1e-12);
    EXPECT_NEAR(r.min_point_shell.x(), 0.2, 1e-12);
    EXPECT_NEAR(r.min_point_pump.x(), 0.15, 1e-12);
    EXPECT_FALSE(r.penetration);
    for (size_t i = 0; i < pump.vertices.size(); ++i) {
      const Vector3d& v = pump.vertices[i];
      // Exact per-vertex minimum: min over the poses of the box-interior distance.
      double expect = 1e9;
      for (const auto& p : poses) expect = std::min(expect, ConvexInsideDistance(shell, v + p.translation));
      ASSERT_NEAR(r.pump.min_gap_m[i], expect, fast ? opt.tolerance_m : 1e-12) << i;
      ASSERT_LE(r.pump.min_gap_m[i], expect + 1e-12);
    }
    ASSERT_FALSE(r.pump.regions.empty());
    EXPECT_NEAR(r.pump.regions[0].min_gap_m, 0.05, 1e-12);
    EXPECT_NE(r.pump.regions[0].name.find("side +x"), std::string::npos) << r.pump.regions[0].name;
    EXPECT_EQ(r.pump.regions.size(), 1u);  // only the +x face is within 1 mm
    EXPECT_EQ(r.pump.regions[0].vertex_count, 36);  // 6 x 6 grid on the +x face
  }
}

TEST(GeometryGap, StudyModeIsTightOnAxisAlignedWallsOfASlidingRockingBox) {
  // A finely meshed box (5 mm edges: neighbouring band vertices are a few
  // mm apart, so the study mode's direct passes derive their coarse boxes
  // from a neighbour's, FastVertex's anchors) sliding along x and rocking
  // about z inside a box shell. For the shell's axis-aligned walls the
  // hyperplane bound over a box of points is the exact minimum over its
  // poses (the box's x extent is the points' own), so the per-vertex
  // values of the +x face sit at the bounds themselves: a bound made
  // optimistic by 0.001 mm shows as an optimistic vertex (checked once
  // with the anchored boxes shifted by 1e-6 m, issue 15, session 12).
  const sg::TriMesh pump = sg::MakeBox(Vector3d(-0.1, -0.05, -0.05), Vector3d(0.1, 0.05, 0.05), 0.005);
  const sg::TriMesh shell = sg::MakeBox(Vector3d(-0.2, -0.2, -0.2), Vector3d(0.2, 0.2, 0.2), 0.05);
  std::vector<sg::Pose> poses;
  const int n = 400;
  for (int k = 0; k < n; ++k) {
    const double s = 2.0 * M_PI * k / n;
    poses.push_back(MakePose(1e-3 * k, Vector3d(0.05 * std::sin(1.3 * s + 0.4), 0.01 * std::sin(3.0 * s), 0.0),
                             Vector3d(0.0, 0.0, 2e-3 * std::sin(2.0 * s + 1.0))));
  }
  sg::GapOptions bopt;
  bopt.fast = false;
  bopt.shell_side = false;
  const sg::GapResult brute = sg::ComputeGap(pump, shell, poses, bopt);
  const sg::GapContext ctx(pump, shell, /*shell_side=*/false);
  for (double tol : {0.0, 1e-6, 1e-5}) {
    sg::GapOptions sopt;
    sopt.shell_side = false;
    sopt.tolerance_m = tol;
    sopt.all_vertices = false;
    const sg::GapResult study = sg::ComputeGap(ctx, poses, sopt);
    EXPECT_EQ(study.min_gap_m, brute.min_gap_m);
    EXPECT_EQ(study.min_pose, brute.min_pose);
    const int band = gap_check::ExpectStudyGuarantees(pump, study.pump, brute.pump, brute.min_gap_m, tol, 3e-3);
    EXPECT_GT(band, 30) << tol;  // the +x face's vertices, most of them within the band
  }
}

TEST(GeometryGap, RotatingBoxInsideFacetedCylinderMatchesClosedForm) {
  // Cylinder: 64-gon prism, apothem R cos(pi/64); box rotating about z.
  const double R = 0.1, hx = 0.06, hy = 0.03;
  const int segs = 64;
  const sg::TriMesh shell = sg::MakeCylinder(Vector3d(0, 0, -0.1), 2, R, 0.2, segs, 0.02);
  const sg::TriMesh pump = sg::MakeBox(Vector3d(-hx, -hy, -0.02), Vector3d(hx, hy, 0.02), 0.01);
  std::vector<sg::Pose> poses;
  for (int k = 0; k <= 400; ++k) poses.push_back(MakePose(0.01 * k, Vector3d::Zero(), Vector3d(0, 0, 1.2 * k / 400.0)));
  sg::GapResult fast = sg::ComputeGap(pump, shell, poses);
  sg::GapOptions bopt;
  bopt.fast = false;
  sg::GapResult brute = sg::ComputeGap(pump, shell, poses, bopt);
  // Closed form: a corner at radius rc = |(hx, hy)|, angle a, against the
  // side plane with normal angle b = 2 pi j / segs + pi / segs: gap = apothem - rc cos(a - b).
  const double apothem = R * std::cos(M_PI / segs), rc = std::hypot(hx, hy);
  double expect = 1e9;
  int expect_pose = -1;
  for (int k = 0; k <= 400; ++k) {
    const double th = 1.2 * k / 400.0;
    for (double a0 : {std::atan2(hy, hx), std::atan2(-hy, hx), std::atan2(hy, -hx), std::atan2(-hy, -hx)}) {
      for (int j = 0; j < segs; ++j) {
        const double b = 2 * M_PI * j / segs + M_PI / segs;
        const double g = apothem - rc * std::cos(a0 + th - b);
        if (g < expect - 1e-15) { expect = g; expect_pose = k; }
      }
    }
  }
  EXPECT_NEAR(brute.min_gap_m, expect, 1e-12 * R);
  EXPECT_NEAR(fast.min_gap_m, expect, 1e-12 * R);
  EXPECT_GE(fast.min_pose, 0);
  (void)expect_pose;
  for (size_t i = 0; i < pump.vertices.size(); ++i) {
    ASSERT_LE(fast.pump.min_gap_m[i], brute.pump.min_gap_m[i] + 1e-12);
    ASSERT_GE(fast.pump.min_gap_m[i], brute.pump.min_gap_m[i] - 1e-6);
  }
  for (size_t i = 0; i < shell.vertices.size(); ++i) {
    ASSERT_LE(fast.shell.min_gap_m[i], brute.shell.min_gap_m[i] + 1e-12);
    ASSERT_GE(fast.shell.min_gap_m[i], brute.shell.min_gap_m[i] - 1e-6);
  }
}

TEST(GeometryGap, SphereOnCircularPathInsideSphere) {
  // Pump: icosphere r = 30 mm moving on a circle of radius 40 mm inside an
  // icosphere shell R = 100 mm. Exact per-vertex value: convex-shell plane
  // distance of the moved vertices.
  const sg::TriMesh pump = sg::MakeIcosphere(Vector3d::Zero(), 0.03, 2);
  const sg::TriMesh shell = sg::MakeIcosphere(Vector3d::Zero(), 0.1, 3);
  std::vector<sg::Pose> poses;
  for (int k = 0; k < 720; ++k) {
    const double a = 2 * M_PI * k / 720;
    poses.push_back(MakePose(k * 1e-3, Vector3d(0.04 * std::cos(a), 0.04 * std::sin(a), 0.01), Vector3d(0, 0, a)));
  }
  sg::GapResult r = sg::ComputeGap(pump, shell, poses);
  double expect = 1e9;
  for (size_t i = 0; i < pump.vertices.size(); ++i) {
    double vi = 1e9;
    for (const auto& p : poses) vi = std::min(vi, ConvexInsideDistance(shell, p.rotation * pump.vertices[i] + p.translation));
    ASSERT_LE(r.pump.min_gap_m[i], vi + 1e-12);
    ASSERT_GE(r.pump.min_gap_m[i], vi - 1e-6);
    expect = std::min(expect, vi);
  }
  EXPECT_NEAR(r.min_gap_m, expect, 1e-12);
  // Facets cost at most the sagitta: gap between the smooth spheres is 30 mm - 0.1 mm.
  EXPECT_GT(r.min_gap_m, 0.1 - 0.03 - std::hypot(0.04, 0.01) - 1e-3);
  EXPECT_LT(r.min_gap_m, 0.1 - 0.03 - std::hypot(0.04, 0.01) + 1e-3);
}

TEST(GeometryGap, PenetrationGivesNegativeGap) {
  const sg::TriMesh pump = sg::MakeBox(Vector3d(-0.1, -0.05, -0.05), Vector3d(0.1, 0.05, 0.05), 0.02);
  const sg::TriMesh shell = sg::MakeBox(Vector3d(-0.2, -0.2, -0.2), Vector3d(0.2, 0.2, 0.2), 0.05);
  std::vector<sg::Pose> poses;
  for (int k = 0; k <= 100; ++k) poses.push_back(MakePose(k * 0.01, Vector3d(0.102 * k / 100.0, 0, 0), Vector3d::Zero()));
  for (bool fast : {true, false}) {
    sg::GapOptions opt;
    opt.fast = fast;
    sg::GapResult r = sg::ComputeGap(pump, shell, poses, opt);
    EXPECT_TRUE(r.penetration);
    EXPECT_NEAR(r.min_gap_m, -0.002, 1e-12);
    EXPECT_EQ(r.min_pose, 100);
  }
  // Study mode: vertices that cross the surface take the signed path.
  sg::GapOptions sopt;
  sopt.all_vertices = false;
  sopt.shell_side = false;
  const sg::GapResult s = sg::ComputeGap(pump, shell, poses, sopt);
  EXPECT_TRUE(s.penetration);
  EXPECT_NEAR(s.min_gap_m, -0.002, 1e-12);
  EXPECT_EQ(s.min_pose, 100);
}

TEST(GeometryGap, FastPathMatchesBruteForceOnHouseholdMeshes) {
  sg::PumpUnitParams pp;
  pp.resolution_m = 0.008;
  sg::ShellParams sp;
  sp.n_azimuth = 72;
  sp.n_lower = 18;
  sp.n_upper = 18;
  const sg::TriMesh pump = sg::GeneratePumpUnit(pp);
  const sg::TriMesh shell = sg::GenerateShell(sp);
  // Random walk: ~0.05 mm and 0.05 mrad per step, a few mm / mrad overall.
  const std::vector<sg::Pose> poses = RandomWalk(300, 5e-5 * 4, 5e-5 * 4, 42);
  double max_t = 0.0;
  for (const auto& p : poses) max_t = std::max(max_t, p.translation.norm());
  EXPECT_GT(max_t, 1e-3);
  sg::GapOptions fopt;
  fopt.tolerance_m = 1e-5;  // 0.01 mm
  sg::GapResult fast = sg::ComputeGap(pump, shell, poses, fopt);
  sg::GapOptions bopt;
  bopt.fast = false;
  sg::GapResult brute = sg::ComputeGap(pump, shell, poses, bopt);
  EXPECT_NEAR(fast.min_gap_m, brute.min_gap_m, 1e-12);
  EXPECT_EQ(fast.min_pose, brute.min_pose);
  double worst_low = 0.0;
  for (size_t i = 0; i < pump.vertices.size(); ++i) {
    ASSERT_LE(fast.pump.min_gap_m[i], brute.pump.min_gap_m[i] + 1e-9) << "optimistic at pump vertex " << i;
    worst_low = std::max(worst_low, brute.pump.min_gap_m[i] - fast.pump.min_gap_m[i]);
  }
  for (size_t i = 0; i < shell.vertices.size(); ++i) {
    ASSERT_LE(fast.shell.min_gap_m[i], brute.shell.min_gap_m[i] + 1e-9) << "optimistic at shell vertex " << i;
    worst_low = std::max(worst_low, brute.shell.min_gap_m[i] - fast.shell.min_gap_m[i]);
  }
  EXPECT_LE(worst_low, 1e-5);
  EXPECT_LT(fast.distance_queries, brute.distance_queries / 3);
  ASSERT_FALSE(fast.pump.regions.empty());
  EXPECT_NEAR(fast.pump.regions[0].min_gap_m, fast.min_gap_m, 1e-9);
  EXPECT_NE(fast.pump.regions[0].name.find("("), std::string::npos);  // label (location)
  // Two-tier accuracy: 0.01 mm within 1 mm of the minimum, 0.5 mm elsewhere.
  sg::GapOptions topt = fopt;
  topt.far_tolerance_m = 5e-4;
  topt.far_band_m = 1e-3;
  sg::GapResult tier = sg::ComputeGap(pump, shell, poses, topt);
  EXPECT_NEAR(tier.min_gap_m, brute.min_gap_m, 1e-12);
  auto check = [&](const std::vector<double>& t, const std::vector<double>& b) {
    for (size_t i = 0; i < t.size(); ++i) {
      ASSERT_LE(t[i], b[i] + 1e-9) << i;
      ASSERT_GE(t[i], b[i] - (b[i] < brute.min_gap_m + 1e-3 ? 1e-5 : 5e-4)) << i;
    }
  };
  check(tier.pump.min_gap_m, brute.pump.min_gap_m);
  check(tier.shell.min_gap_m, brute.shell.min_gap_m);
}

TEST(GeometryGap, StudyModeMatchesBruteForceOnTheSyntheticEvent) {
  // The harsher synthetic event (3 mm / 3 mrad plus a random walk) on coarse
  // generated household meshes (labelled parts), both sides and pump side
  // only, one context shared by two events; the same result on 1 and 2 threads.
  sg::PumpUnitParams pp;
  pp.resolution_m = 0.008;
  sg::ShellParams sp;
  sp.n_azimuth = 72;
  sp.n_lower = 18;
  sp.n_upper = 18;
  const sg::TriMesh pump = sg::GeneratePumpUnit(pp);
  const sg::TriMesh shell = sg::GenerateShell(sp);
  ASSERT_TRUE(pump.HasLabels());
  const sg::GapContext ctx(pump, shell, /*shell_side=*/true);
  for (unsigned long long seed : {2026ull, 7ull}) {
    const std::vector<sg::Pose> poses = sg::SyntheticEventPoses(240, 1.0, 3e-3, 3e-3, seed);
    sg::GapOptions bopt;
    bopt.fast = false;
    const sg::GapResult brute = sg::ComputeGap(pump, shell, poses, bopt);
    for (bool both : {true, false}) {
      sg::GapOptions sopt;
      sopt.tolerance_m = 1e-5;
      sopt.all_vertices = false;
      sopt.shell_side = both;
      sg::GapResult one, two;
      {
        tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
        one = sg::ComputeGap(ctx, poses, sopt);
      }
      {
        tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
        two = sg::ComputeGap(ctx, poses, sopt);
      }
      EXPECT_EQ(one.pump.min_gap_m, two.pump.min_gap_m);
      EXPECT_EQ(one.shell.min_gap_m, two.shell.min_gap_m);
      EXPECT_EQ(one.distance_queries, two.distance_queries);
      // Global minimum exact (pump side only: the pump-vertex minimum).
      double expect = 1e9;
      for (double g : brute.pump.min_gap_m) expect = std::min(expect, g);
      if (both) {
        for (double g : brute.shell.min_gap_m) expect = std::min(expect, g);
        EXPECT_EQ(one.min_gap_m, brute.min_gap_m);
        EXPECT_EQ(one.min_pose, brute.min_pose);
      }
      EXPECT_NEAR(one.min_gap_m, expect, 1e-15);
      const int band = gap_check::ExpectStudyGuarantees(pump, one.pump, brute.pump, expect, 1e-5, 3e-3);
      EXPECT_GT(band, 5);
      if (both) gap_check::ExpectStudyGuarantees(shell, one.shell, brute.shell, expect, 1e-5, 3e-3);
      EXPECT_LT(one.distance_queries, brute.distance_queries / 20);
    }
  }
  // A context without the shell side refuses shell_side = true.
  const sg::GapContext pump_only(pump, shell, /*shell_side=*/false);
  EXPECT_THROW(sg::ComputeGap(pump_only, {sg::Pose{}}, sg::GapOptions{}), sprung::InputError);
}

// The study mode's first level prunes with LB0 = g0 - (the anisotropic
// reference reach), |p_k(x) - x| bounded by the interval box of (R_k - I,
// T_k - c) over the event. Here it is nearly exact: the pump box rises by
// 3 mm while turning about the vertical axis by 1 mrad, so a top vertex's
// gap to the shell's top wall falls by exactly 3 mm while the reach is
// 3 mm + ~0.1 um (the isotropic a + b |y| is ~3.03 mm). With the band set
// so that the threshold lies between the two, the top vertices are pruned
// by the box with a bound within 0.5 um of their exact minimum: never
// above it (a bound 0.001 mm optimistic fails here).
TEST(GeometryGap, StudyModeReferenceReachIsNeverOptimistic) {
  const sg::TriMesh pump = sg::MakeBox(Vector3d(-0.02, -0.02, -0.02), Vector3d(0.02, 0.02, 0.02), 0.005);
  const sg::TriMesh shell = sg::MakeBox(Vector3d(-0.07, -0.07, -0.07), Vector3d(0.025, 0.07, 0.04), 0.01);
  std::vector<sg::Pose> poses(200);
  for (int k = 0; k < 200; ++k) {
    const double s = k / 199.0;
    poses[k].rotation = Eigen::AngleAxisd(1e-3 * std::sin(6.0 * M_PI * s), Vector3d::UnitZ()).toRotationMatrix();
    poses[k].translation = Vector3d(0.0, 0.0, 3e-3 * s);
    poses[k].time_s = 0.01 * k;
  }
  sg::GapOptions bopt;
  bopt.fast = false;
  bopt.shell_side = false;
  const sg::GapResult brute = sg::ComputeGap(pump, shell, poses, bopt);
  ASSERT_NEAR(brute.min_gap_m, 5e-3, 3e-5);  // the +x wall
  const double threshold = 16.99e-3;         // between the top vertices' isotropic and box LB0
  const sg::GapContext ctx(pump, shell, /*shell_side=*/false);
  sg::GapOptions sopt;
  sopt.shell_side = false;
  sopt.all_vertices = false;
  sopt.tolerance_m = 1e-5;
  sopt.far_band_m = threshold - brute.min_gap_m;
  const sg::GapResult study = sg::ComputeGap(ctx, poses, sopt);
  EXPECT_EQ(study.min_gap_m, brute.min_gap_m);
  int tight = 0;
  for (std::size_t i = 0; i < pump.vertices.size(); ++i) {
    const double exact = brute.pump.min_gap_m[i], reported = study.pump.min_gap_m[i];
    ASSERT_LE(reported, exact + 1e-12) << "optimistic at pump vertex " << i;
    if (reported >= threshold && exact - reported < 5e-7) ++tight;
  }
  EXPECT_GT(tight, 10);  // top vertices pruned by a bound within 0.5 um of the exact value
}

TEST(GeometryMeshgen, CommittedCaseMeshesLoadAndAreValid) {
  const std::filesystem::path dir = std::filesystem::path(SPRUNG_SOURCE_DIR) / "cases/household-r600a/meshes";
  const sg::TriMesh pump = sg::ReadMesh(dir / "pump_unit.off", 1e-3);
  const sg::TriMesh labelled = sg::ReadMesh(dir / "pump_unit.ply", 1e-3);
  const sg::TriMesh shell = sg::ReadMesh(dir / "shell.off", 1e-3);
  EXPECT_NO_THROW(sg::RequireValid(pump, "pump_unit.off", true));
  EXPECT_NO_THROW(sg::RequireValid(shell, "shell.off"));
  EXPECT_NO_THROW(sg::RequirePumpInsideShell(pump, "pump_unit.off", shell, "shell.off"));
  ASSERT_TRUE(labelled.HasLabels());
  EXPECT_EQ(labelled.vertices.size(), pump.vertices.size());
  EXPECT_NE(std::find(labelled.label_names.begin(), labelled.label_names.end(), "cylinder head"),
            labelled.label_names.end());
  EXPECT_LT(std::filesystem::file_size(dir / "shell.off"), 2u << 20);
  EXPECT_LT(std::filesystem::file_size(dir / "pump_unit.off"), 2u << 20);
}

TEST(GeometryGap, DeterministicForAnyThreadCount) {
  sg::PumpUnitParams pp;
  pp.resolution_m = 0.01;
  const sg::TriMesh pump = sg::GeneratePumpUnit(pp);
  sg::ShellParams sp;
  sp.n_azimuth = 60;
  const sg::TriMesh shell = sg::GenerateShell(sp);
  const auto poses = sg::SyntheticEventPoses(500, 1.0, 3e-3, 3e-3, 7);
  sg::GapResult a, b;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    a = sg::ComputeGap(pump, shell, poses);
  }
  {
    tbb::global_control two(tbb::global_control::max_allowed_parallelism, 2);
    b = sg::ComputeGap(pump, shell, poses);
  }
  EXPECT_EQ(a.pump.min_gap_m, b.pump.min_gap_m);
  EXPECT_EQ(a.shell.min_gap_m, b.shell.min_gap_m);
  EXPECT_EQ(a.pump.pose, b.pump.pose);
  EXPECT_EQ(a.min_gap_m, b.min_gap_m);
  EXPECT_EQ(a.distance_queries, b.distance_queries);
}

// ComputeGap keeps its per-event arrays in buffers of the calling thread
// (motions, pose-tree nodes, per-vertex results, the study mode's order):
// an event computed after others on the same thread (a longer one, then a
// shorter one, so the buffers hold stale values beyond and within the new
// sizes) gives bit for bit the results of the same event on a fresh thread.
// Every event on a context of its own, so that only the thread's buffers
// are shared (the contexts' sampled fields are not).
TEST(GeometryGap, ThreadBuffersDoNotChangeResults) {
  sg::PumpUnitParams pp;
  pp.resolution_m = 0.01;
  const sg::TriMesh pump = sg::GeneratePumpUnit(pp);
  sg::ShellParams sp;
  sp.n_azimuth = 60;
  const sg::TriMesh shell = sg::GenerateShell(sp);
  const auto event = sg::SyntheticEventPoses(300, 1.0, 3e-3, 3e-3, 21);
  const auto longer = sg::SyntheticEventPoses(420, 1.0, 4e-3, 2e-3, 22);
  const auto shorter = sg::SyntheticEventPoses(150, 1.0, 2e-3, 4e-3, 23);
  sg::GapOptions study;
  study.tolerance_m = 1e-5;
  study.all_vertices = false;
  study.regions = false;
  sg::GapOptions maps;  // all vertices, both sides (sprung gap)
  maps.shell_side = true;
  maps.tolerance_m = 1e-5;
  const auto compute = [&](const std::vector<const std::vector<sg::Pose>*>& before, const sg::GapOptions& o) {
    sg::GapResult r;
    std::thread t([&] {
      tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
      for (const auto* poses : before) {
        const sg::GapContext other(pump, shell, /*shell_side=*/true);
        (void)sg::ComputeGap(other, *poses, study);
        (void)sg::ComputeGap(other, *poses, maps);
      }
      const sg::GapContext ctx(pump, shell, /*shell_side=*/true);
      r = sg::ComputeGap(ctx, event, o);
    });
    t.join();
    return r;
  };
  for (const sg::GapOptions* o : {&study, &maps}) {
    const sg::GapResult fresh = compute({}, *o);
    const sg::GapResult after = compute({&longer, &shorter}, *o);
    ASSERT_EQ(fresh.pump.min_gap_m.size(), pump.vertices.size());
    EXPECT_EQ(fresh.pump.min_gap_m, after.pump.min_gap_m);
    EXPECT_EQ(fresh.pump.pose, after.pump.pose);
    EXPECT_EQ(fresh.pump.time_s, after.pump.time_s);
    EXPECT_EQ(fresh.shell.min_gap_m, after.shell.min_gap_m);
    EXPECT_EQ(fresh.shell.pose, after.shell.pose);
    EXPECT_EQ(fresh.min_gap_m, after.min_gap_m);
    EXPECT_EQ(fresh.min_pose, after.min_pose);
    EXPECT_EQ(fresh.distance_queries, after.distance_queries);
  }
}

TEST(GeometryGap, DisplacementBoundIsConservative) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Vector3d c(0.01, -0.02, 0.03);
  for (int trial = 0; trial < 2000; ++trial) {
    sg::Pose a = MakePose(0, 0.01 * Vector3d(u(rng), u(rng), u(rng)), 0.05 * Vector3d(u(rng), u(rng), u(rng)));
    sg::Pose b = MakePose(0, 0.01 * Vector3d(u(rng), u(rng), u(rng)), 0.05 * Vector3d(u(rng), u(rng), u(rng)));
    Vector3d x = c + 0.1 * Vector3d(u(rng), u(rng), u(rng));
    const double r = (x - c).norm();
    const double actual = ((a.rotation * x + a.translation) - (b.rotation * x + b.translation)).norm();
    ASSERT_LE(actual, sg::PoseDisplacementBound(a, b, c, r) + 1e-15);
  }
}

// The sampled field never exceeds the exact unsigned distance (squared
// distance is semiconcave for any closed set: the convex shell and the
// non-convex pump unit of overlapping parts), is within the Lipschitz worst
// case h sqrt(3) of it below the cap, much closer where the surface is
// locally flat, and its values do not depend on which thread samples a brick.
TEST(GeometryDistance, SampledFieldIsAConservativeLowerBound) {
  sg::ShellParams sp;
  sp.n_azimuth = 72;
  sp.n_lower = 18;
  sp.n_upper = 18;
  sg::PumpUnitParams pp;
  pp.resolution_m = 0.008;
  const double h = 4e-3, cap = 30e-3;
  for (const sg::TriMesh& mesh : {sg::GenerateShell(sp), sg::GeneratePumpUnit(pp)}) {
    const sg::MeshDistance dist(mesh);
    const sg::Box3 box = sg::BoundingBox(mesh);
    const sg::LowerDistanceField field(&dist, box, h, cap);
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    int near = 0, worst_count = 0;
    double worst = 0.0, sum = 0.0;
    for (int k = 0; k < 12000; ++k) {
      Vector3d p;
      for (int a = 0; a < 3; ++a) p[a] = box.min[a] - 2 * h + (box.max[a] - box.min[a] + 4 * h) * u(rng);
      if (k % 2 == 0) {
        // Cell centres: the interpolation's worst point (t = 1/2 on every axis).
        for (int a = 0; a < 3; ++a) p[a] = box.min[a] - h + h * (std::floor((p[a] - box.min[a] + h) / h) + 0.5);
      }
      const double d = std::abs(dist.Signed(p).distance);
      const double l = field.LowerBound(p);
      ASSERT_LE(l, d) << "at " << p.transpose();
      ASSERT_LE(l, cap);
      // (Outside the grid, box + one cell, the field is 0.)
      const bool in_box = (p.array() >= box.min.array()).all() && (p.array() <= box.max.array()).all();
      if (in_box && d > 2 * h && d < cap - 2 * h) {
        EXPECT_GE(l, d - std::sqrt(3.0) * h) << "at " << p.transpose();
        worst = std::max(worst, d - l);
        sum += d - l;
        ++near;
        if (d - l > 0.5e-3) ++worst_count;
      }
    }
    ASSERT_GT(near, 500);
    // Mostly the curvature term 3 h^2 / (8 d) (0.6 mm at 10 mm for 4 mm cells),
    // far below the nearest-node Lipschitz bound h sqrt(3) / 2 = 3.5 mm.
    EXPECT_LT(sum / near, 0.5e-3);
    std::printf("field: %d points within (2h, cap - 2h): mean error %.3f mm, worst %.3f mm, %.1f %% above 0.5 mm; "
                "%lld exact queries, %lld bricks, %lld bytes\n",
                near, 1e3 * sum / near, 1e3 * worst, 100.0 * worst_count / near, field.sampling_queries(),
                field.bricks(), field.memory_bytes());
    // The same values whatever the thread count and order of the sampling.
    const sg::LowerDistanceField parallel(&dist, box, h, cap);
    std::vector<Vector3d> pts(4000);
    for (auto& p : pts)
      for (int a = 0; a < 3; ++a) p[a] = box.min[a] + (box.max[a] - box.min[a]) * u(rng);
    std::vector<double> par(pts.size());
    {
      tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
      tbb::parallel_for(std::size_t(0), pts.size(), [&](std::size_t i) { par[pts.size() - 1 - i] = parallel.LowerBound(pts[pts.size() - 1 - i]); });
    }
    for (std::size_t i = 0; i < pts.size(); ++i) ASSERT_EQ(par[i], field.LowerBound(pts[i]));
  }
}

// The field walks' corner bound: MinSquaredAtCorners is the minimum of
// LowerBound(c)^2 over the box's 8 corners bit for bit (boxes inside one
// cell, across cells and bricks, partly outside the grid), and stops below
// `need` exactly where a corner-by-corner loop would (its value < need);
// with any first corner, the same minimum and a value below `need`.
TEST(GeometryDistance, SampledFieldCornerMinimumIsTheCornersLowerBounds) {
  sg::ShellParams sp;
  sp.n_azimuth = 48;
  const sg::TriMesh mesh = sg::GenerateShell(sp);
  const sg::MeshDistance dist(mesh);
  const sg::Box3 box = sg::BoundingBox(mesh);
  const double h = 4e-3, cap = 30e-3;
  const sg::LowerDistanceField field(&dist, box, h, cap), fresh(&dist, box, h, cap);
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int stopped = 0, full = 0, zero = 0;
  for (int k = 0; k < 6000; ++k) {
    Vector3d o, half;
    for (int a = 0; a < 3; ++a) {
      o[a] = box.min[a] - 2 * h + (box.max[a] - box.min[a] + 4 * h) * u(rng);
      // Half extents from 0.01 to 20 mm (inside one 4 mm cell up to 10 cells).
      half[a] = 1e-5 * std::pow(2000.0, u(rng));
    }
    double fmin2 = std::numeric_limits<double>::infinity();
    for (int c = 0; c < 8; ++c) {
      const Vector3d q(o.x() + ((c & 1) ? half.x() : -half.x()), o.y() + ((c & 2) ? half.y() : -half.y()),
                       o.z() + ((c & 4) ? half.z() : -half.z()));
      const double f = field.LowerBound(q);
      fmin2 = std::min(fmin2, f * f);
    }
    // No early stop: the exact minimum (from a field that has not seen the
    // corners: the node values are the same).
    ASSERT_EQ(fresh.MinSquaredAtCorners(o, half, 0.0), fmin2) << k;
    zero += fmin2 == 0.0;
    // A `need` above the minimum: a value below it (and never above the
    // minimum's corner-by-corner prefix, >= the true minimum).
    const double need = fmin2 * (1.0 + 0.5 * u(rng)) + 1e-9;
    const double got = field.MinSquaredAtCorners(o, half, need);
    ASSERT_LT(got, need);
    ASSERT_GE(got, fmin2);
    // A `need` at or below the minimum: the minimum itself.
    ASSERT_EQ(field.MinSquaredAtCorners(o, half, fmin2), fmin2);
    (got > fmin2 ? stopped : full) += 1;
    // Another first corner (the field walks put the one toward the
    // surface first): the same minimum, and below `need` when it is.
    const int first = k % 8;
    ASSERT_EQ(fresh.MinSquaredAtCorners(o, half, 0.0, first), fmin2) << k;
    ASSERT_EQ(field.MinSquaredAtCorners(o, half, fmin2, first), fmin2) << k;
    const double got_first = field.MinSquaredAtCorners(o, half, need, first);
    ASSERT_LT(got_first, need);
    ASSERT_GE(got_first, fmin2);
  }
  EXPECT_GT(zero, 100);      // corners outside the grid
  EXPECT_GT(stopped, 100);   // stopped before the minimum's corner
  EXPECT_GT(full, 1000);
  // Boxes around the surface's own vertices: corners whose bound is 0 or
  // below 1e-10 m (MinSquaredAtCorners takes them one by one there, not by
  // the square root of the smallest interpolated value), and the same
  // minimum bit for bit.
  int tiny = 0;
  for (std::size_t v = 0; v < mesh.vertices.size(); v += 7) {
    const Vector3d o = mesh.vertices[v] + Vector3d(1e-5, -2e-5, 3e-5) * u(rng);
    const Vector3d half = Vector3d::Constant(1e-6 + 4e-4 * u(rng));
    double fmin2 = std::numeric_limits<double>::infinity();
    for (int c = 0; c < 8; ++c) {
      const Vector3d q(o.x() + ((c & 1) ? half.x() : -half.x()), o.y() + ((c & 2) ? half.y() : -half.y()),
                       o.z() + ((c & 4) ? half.z() : -half.z()));
      const double f = field.LowerBound(q);
      fmin2 = std::min(fmin2, f * f);
    }
    ASSERT_EQ(field.MinSquaredAtCorners(o, half, 0.0, static_cast<int>(v % 8)), fmin2) << v;
    tiny += fmin2 < 1e-20;
  }
  EXPECT_GT(tiny, 20);
}

TEST(GeometryDistance, SampledFieldRestoresOnlyItsOwnNodes) {
  // Serialize / Restore (the gap context's disk cache): the same field's
  // bytes restore to the same bounds with no new query; a field of another
  // mesh on the same grid, another grid, or damaged bytes are refused.
  sg::ShellParams sp;
  sp.n_azimuth = 48;
  const sg::TriMesh mesh = sg::GenerateShell(sp);
  sg::TriMesh other = mesh;
  const sg::Box3 box = sg::BoundingBox(mesh);
  const Vector3d c = 0.5 * (box.min + box.max);
  for (auto& v : other.vertices) v = c + 0.97 * (v - c);  // inside the same grid
  const sg::MeshDistance dist(mesh), other_dist(other);
  const double h = 4e-3, cap = 30e-3;
  const sg::LowerDistanceField field(&dist, box, h, cap);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Vector3d> pts(3000);
  for (auto& p : pts)
    for (int a = 0; a < 3; ++a) p[a] = box.min[a] + (box.max[a] - box.min[a]) * u(rng);
  std::vector<double> values;
  for (const auto& p : pts) values.push_back(field.LowerBound(p));
  const std::string bytes = field.Serialize();
  ASSERT_GT(field.sampling_queries(), 100);
  sg::LowerDistanceField same(&dist, box, h, cap);
  ASSERT_TRUE(same.Restore(bytes, 64));
  EXPECT_GT(same.restored_nodes(), 100);
  EXPECT_FALSE(same.Restore(bytes, 0));  // once
  for (std::size_t i = 0; i < pts.size(); ++i) ASSERT_EQ(same.LowerBound(pts[i]), values[i]);
  EXPECT_EQ(same.sampling_queries(), 0);  // every node the points need was restored
  {
    // In place (the bricks in writable memory the field keeps, as the gap
    // context's copy-on-write mapping of the record): the same bounds; a
    // field restored from half the points' nodes computes the others, in
    // its restored bricks too, to the values of a field sampled from scratch.
    auto kept = std::make_shared<std::string>(bytes);
    sg::LowerDistanceField here(&dist, box, h, cap);
    ASSERT_TRUE(here.Restore(*kept, 64, kept));
    EXPECT_EQ(here.restored_nodes(), same.restored_nodes());
    for (std::size_t i = 0; i < pts.size(); ++i) ASSERT_EQ(here.LowerBound(pts[i]), values[i]);
    sg::LowerDistanceField half(&dist, box, h, cap);
    for (std::size_t i = 0; i < pts.size() / 2; ++i) half.LowerBound(pts[i]);
    auto half_bytes = std::make_shared<std::string>(half.Serialize());
    sg::LowerDistanceField rest(&dist, box, h, cap);
    ASSERT_TRUE(rest.Restore(*half_bytes, 16, half_bytes));
    half_bytes.reset();  // the field keeps its memory
    for (std::size_t i = 0; i < pts.size(); ++i) ASSERT_EQ(rest.LowerBound(pts[i]), values[i]);
    EXPECT_GT(rest.sampling_queries(), 0);
    EXPECT_LT(rest.sampling_queries(), field.sampling_queries());
  }
  sg::LowerDistanceField wrong_mesh(&other_dist, box, h, cap);
  EXPECT_FALSE(wrong_mesh.Restore(bytes, 16));
  EXPECT_EQ(wrong_mesh.restored_nodes(), 0);
  EXPECT_EQ(wrong_mesh.bricks(), 0);
  sg::LowerDistanceField wrong_cell(&dist, box, 0.5 * h, cap), wrong_cap(&dist, box, h, 0.5 * cap);
  EXPECT_FALSE(wrong_cell.Restore(bytes, 16));
  EXPECT_FALSE(wrong_cap.Restore(bytes, 16));
  sg::LowerDistanceField cut(&dist, box, h, cap), bad_value(&dist, box, h, cap);
  EXPECT_FALSE(cut.Restore(std::string_view(bytes).substr(0, bytes.size() - 3), 16));
  std::string damaged = bytes;
  const float too_far = 2.0f * static_cast<float>(cap * cap);  // not a clamped squared distance
  std::memcpy(damaged.data() + damaged.size() - sizeof(float), &too_far, sizeof too_far);
  EXPECT_FALSE(bad_value.Restore(damaged, 16));
  // A value that is no clamped squared distance anywhere in a brick (the
  // check takes four values at a time: first, inner and last lanes) is refused.
  {
    constexpr std::size_t per_brick = sizeof(std::int32_t) + 9 * 9 * 9 * sizeof(float);
    const std::size_t head = bytes.size() % per_brick;  // the grid's header before the bricks
    ASSERT_GE(bytes.size(), head + per_brick);
    const float above_cap = std::nextafter(static_cast<float>(cap * cap) * (1.0f + 1e-6f), 1.0f);
    for (const float bad : {std::numeric_limits<float>::quiet_NaN(), -1e-9f, -2.0f, above_cap}) {
      for (const int at : {0, 5, 363, 727}) {
        std::string d = bytes;
        std::memcpy(d.data() + head + sizeof(std::int32_t) + at * sizeof(float), &bad, sizeof bad);
        sg::LowerDistanceField f(&dist, box, h, cap);
        EXPECT_FALSE(f.Restore(d, 16)) << "value " << bad << " at " << at;
      }
    }
  }
}

TEST(GeometryGap, ContextDiskCacheGivesIdenticalResults) {
  // The context's disk cache (reference gaps, the shell field's nodes): the
  // same results cold, warm and with damaged or foreign files; a changed
  // mesh is a new key; an unwritable folder only costs the time.
  sg::PumpUnitParams pp;
  pp.resolution_m = 0.01;
  sg::ShellParams sp;
  sp.n_azimuth = 60;
  const sg::TriMesh pump = sg::GeneratePumpUnit(pp);
  const sg::TriMesh shell = sg::GenerateShell(sp);
  const auto poses = sg::SyntheticEventPoses(240, 1.0, 3e-3, 3e-3, 11);
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("sprung-gap-cache-test-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  for (const bool both : {false, true}) {
    sg::GapOptions o;
    o.tolerance_m = 1e-5;
    o.all_vertices = false;
    o.shell_side = both;
    const auto same = [&](const sg::GapResult& a, const sg::GapResult& b) {
      EXPECT_EQ(a.pump.min_gap_m, b.pump.min_gap_m);
      EXPECT_EQ(a.pump.pose, b.pump.pose);
      EXPECT_EQ(a.shell.min_gap_m, b.shell.min_gap_m);
      EXPECT_EQ(a.min_gap_m, b.min_gap_m);
      EXPECT_EQ(a.min_pose, b.min_pose);
      EXPECT_EQ(a.distance_queries, b.distance_queries);
    };
    sg::GapResult ref;
    long long fresh_nodes = 0;
    {
      const sg::GapContext ctx(pump, shell, both);
      ref = sg::ComputeGap(ctx, poses, o);
      fresh_nodes = ctx.field_stats().queries;
    }
    ASSERT_GT(fresh_nodes, 0);
    {
      const sg::GapContext cold(pump, shell, both, dir);  // writes the reference gaps
      EXPECT_EQ(cold.cache_stats().pump_reference, both);  // the pump side's exists after the first pass
      EXPECT_FALSE(cold.cache_stats().shell_reference);
      EXPECT_EQ(cold.cache_stats().shell_hierarchy, both);  // stored by the first pass
      EXPECT_FALSE(cold.cache_stats().pump_hierarchy);
      same(sg::ComputeGap(cold, poses, o), ref);
    }  // writes the field's nodes
    {
      const sg::GapContext warm(pump, shell, both, dir);
      EXPECT_TRUE(warm.cache_stats().pump_reference);
      EXPECT_EQ(warm.cache_stats().shell_reference, both);
      EXPECT_TRUE(warm.cache_stats().shell_hierarchy);
      EXPECT_EQ(warm.cache_stats().pump_hierarchy, both);
      EXPECT_GE(warm.field_stats().restored, fresh_nodes);
      same(sg::ComputeGap(warm, poses, o), ref);
      EXPECT_EQ(warm.field_stats().queries, 0);  // the same poses: every node restored
      // A second event (other poses) from the warm context: still the same
      // as without the cache.
      const auto other = sg::SyntheticEventPoses(200, 1.0, 3e-3, 3e-3, 12);
      const sg::GapContext plain(pump, shell, both);
      same(sg::ComputeGap(warm, other, o), sg::ComputeGap(plain, other, o));
    }
  }
  // Damaged files: one byte of every file's data flipped: ignored (and
  // rewritten), the results unchanged.
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    ++files;
    std::fstream f(e.path(), std::ios::in | std::ios::out | std::ios::binary);
    f.seekg(-5, std::ios::end);
    const char byte = static_cast<char>(f.get() ^ 0x10);
    f.seekp(-5, std::ios::end);
    f.put(byte);
  }
  EXPECT_EQ(files, 5);  // pump-ref, shell-ref, field, shell-bvh, pump-bvh
  sg::GapOptions o;
  o.tolerance_m = 1e-5;
  o.all_vertices = false;
  o.shell_side = false;
  const sg::GapResult ref = sg::ComputeGap(sg::GapContext(pump, shell, false), poses, o);
  {
    const sg::GapContext damaged(pump, shell, false, dir);
    EXPECT_FALSE(damaged.cache_stats().pump_reference);
    EXPECT_FALSE(damaged.cache_stats().shell_hierarchy);
    EXPECT_EQ(damaged.field_stats().restored, 0);
    EXPECT_EQ(sg::ComputeGap(damaged, poses, o).pump.min_gap_m, ref.pump.min_gap_m);
  }
  {
    const sg::GapContext rewritten(pump, shell, false, dir);
    EXPECT_TRUE(rewritten.cache_stats().pump_reference);
    EXPECT_TRUE(rewritten.cache_stats().shell_hierarchy);
    EXPECT_EQ(sg::ComputeGap(rewritten, poses, o).pump.min_gap_m, ref.pump.min_gap_m);
    EXPECT_GT(rewritten.field_stats().restored, 0);
  }
  // A mesh changed by 1e-12 m in one coordinate: another key, nothing read.
  sg::TriMesh moved = shell;
  moved.vertices[7].x() += 1e-12;
  {
    const sg::GapContext changed(pump, moved, false, dir);
    EXPECT_FALSE(changed.cache_stats().pump_reference);
    EXPECT_FALSE(changed.cache_stats().shell_hierarchy);
    EXPECT_EQ(changed.field_stats().restored, 0);
  }
  // An unwritable folder (a regular file in its place): only the time.
  const std::filesystem::path blocked = dir / "not-a-folder";
  std::ofstream(blocked) << "x";
  {
    const sg::GapContext nowhere(pump, shell, false, blocked);
    EXPECT_FALSE(nowhere.cache_stats().pump_reference);
    EXPECT_EQ(sg::ComputeGap(nowhere, poses, o).pump.min_gap_m, ref.pump.min_gap_m);
  }
  std::filesystem::remove_all(dir);
}

TEST(GeometryGap, InvalidInputThrows) {
  const sg::TriMesh box = sg::MakeBox(Vector3d(-0.1, -0.1, -0.1), Vector3d(0.1, 0.1, 0.1), 0.1);
  EXPECT_THROW(sg::ComputeGap(box, box, {}), sprung::InputError);
  sg::Pose bad;
  bad.rotation(0, 0) = 2.0;
  EXPECT_THROW(sg::ComputeGap(box, box, {bad}), sprung::InputError);
  sg::GapOptions opt;
  opt.tolerance_m = -1;
  EXPECT_THROW(opt.Validate(), sprung::InputError);
}

// The pose check of both ComputeGap paths (the context path checks each
// pose in the pass that copies and packs the poses, Motion::Fill): a
// rotation off orthonormal by more than 1e-6 in the Frobenius norm of
// R^T R - I, or a non-finite value, is refused with the pose's index; one
// within it is accepted.
TEST(GeometryGap, PoseCheckRefusesNonOrthonormalAndNonFinitePoses) {
  const sg::TriMesh shell = sg::MakeBox(Vector3d(-0.1, -0.1, -0.1), Vector3d(0.1, 0.1, 0.1), 0.1);
  const sg::TriMesh pump = sg::MakeBox(Vector3d(-0.02, -0.02, -0.02), Vector3d(0.02, 0.02, 0.02), 0.02);
  const sg::GapContext ctx(pump, shell, /*shell_side=*/true);
  std::vector<sg::Pose> poses(4);
  for (int k = 0; k < 4; ++k) {
    poses[k].rotation = Eigen::AngleAxisd(0.1 * k, Vector3d(1, 2, 3).normalized()).toRotationMatrix();
    poses[k].translation = Vector3d(0.001 * k, 0.0, 0.0);
    poses[k].time_s = 0.01 * k;
  }
  const auto refused = [&](const std::vector<sg::Pose>& p) {
    int n = 0;
    for (const bool shell_side : {false, true}) {
      sg::GapOptions o;
      o.shell_side = shell_side;
      o.all_vertices = !shell_side;
      try {
        sg::ComputeGap(ctx, p, o);
      } catch (const sprung::InputError& e) {
        EXPECT_NE(std::string(e.what()).find("pose 2 "), std::string::npos) << e.what();
        ++n;
      }
    }
    try {
      sg::ComputeGap(pump, shell, p);
    } catch (const sprung::InputError& e) {
      EXPECT_NE(std::string(e.what()).find("pose 2 "), std::string::npos) << e.what();
      ++n;
    }
    return n;  // of 3 calls
  };
  EXPECT_EQ(refused(poses), 0);
  // (1 + e) R: ||R^T R - I||_F = sqrt(3) (2 e + e^2).
  std::vector<sg::Pose> p = poses;
  p[2].rotation *= 1.0 + 1e-6;  // 3.5e-6
  EXPECT_EQ(refused(p), 3);
  p = poses;
  p[2].rotation *= 1.0 + 2e-7;  // 6.9e-7
  EXPECT_EQ(refused(p), 0);
  // A shear of one entry by s: about sqrt(2) s off the diagonal.
  p = poses;
  p[2].rotation(0, 1) += 2e-6;
  EXPECT_EQ(refused(p), 3);
  p = poses;
  p[2].rotation(0, 1) += 3e-7;
  EXPECT_EQ(refused(p), 0);
  for (const double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    for (int entry = 0; entry < 12; ++entry) {
      p = poses;
      if (entry < 9) {
        p[2].rotation(entry / 3, entry % 3) = bad;
      } else {
        p[2].translation[entry - 9] = bad;
      }
      EXPECT_EQ(refused(p), 3) << "entry " << entry << " = " << bad;
    }
  }
}

TEST(GeometryExport, VtkAndGapMap) {
  // Cylinder shell with gap = vertex height: the map must reproduce z in mm.
  const sg::TriMesh shell = sg::MakeCylinder(Vector3d(0, 0, -0.05), 2, 0.08, 0.1, 72, 0.01);
  std::vector<double> g;
  for (const auto& v : shell.vertices) g.push_back(v.z());
  sg::GapMap map = sg::ShellGapMap(shell, g, 90, 20);
  ASSERT_EQ(map.gap_mm.size(), 90u * 20u);
  for (size_t j = 0; j < map.height_mm.size(); ++j) {
    for (size_t i = 0; i < map.azimuth_deg.size(); ++i) {
      const double v = map.gap_mm[j * 90 + i];
      ASSERT_FALSE(std::isnan(v)) << i << ' ' << j;
      ASSERT_NEAR(v, map.height_mm[j], 1e-9);
    }
  }
  const auto dir = std::filesystem::temp_directory_path() / ("sprung_geometry_vtk_" + std::to_string(::getpid()));
  sg::VertexGaps vg;
  vg.min_gap_m = g;
  vg.time_s.assign(g.size(), 0.5);
  sg::WriteGapVtk(dir / "shell_gap.vtk", shell, vg);
  sg::WriteGapMapCsv(dir / "gap_map.csv", map);
  std::ifstream in(dir / "shell_gap.vtk");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  EXPECT_EQ(text.rfind("# vtk DataFile Version 3.0", 0), 0u);
  EXPECT_NE(text.find("POINTS " + std::to_string(shell.vertices.size()) + " double"), std::string::npos);
  EXPECT_NE(text.find("SCALARS min_gap_mm double 1"), std::string::npos);
  EXPECT_NE(text.find("SCALARS time_of_min_gap_s double 1"), std::string::npos);
  EXPECT_TRUE(std::filesystem::exists(dir / "gap_map.csv"));
}

// The VTK and CSV writers format numbers with std::to_chars (issue 15,
// session 12): the same bytes as the snprintf("%.9g") they replaced, for
// the awkward cases (exponents, -0, subnormals, rounding at the 9th digit,
// non-finite values written as "nan").
TEST(GeometryExport, NumbersAreThoseOfPrintf) {
  const std::vector<double> values = {0.0, -0.0, 1.0, -1.5, 0.1, 1.0 / 3.0, 2.0 / 3.0, 1e-5, -1.25e-7,
                                      123456789.5, 999999999.5, 1e9, 1.23456789e10, 5e-324, 2.2250738585072014e-308,
                                      1.7976931348623157e308, 8.215985217096303, -74.60146213930113,
                                      0.000123456785, std::nan(""), std::numeric_limits<double>::infinity()};
  sg::TriMesh mesh;
  for (std::size_t i = 0; i < values.size(); ++i)
    mesh.vertices.emplace_back(values[i], values[values.size() - 1 - i], values[(i * 7) % values.size()]);
  for (int i = 0; i + 2 < static_cast<int>(values.size()); ++i) mesh.faces.push_back({i, i + 1, i + 2});
  auto num = [](double v) {
    if (!std::isfinite(v)) return std::string("nan");
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.9g", v);
    return std::string(buf);
  };
  std::string expect = "# vtk DataFile Version 3.0\nsprung geometry (coordinates in " + num(1.0 / 2.5) +
                       " m)\nASCII\nDATASET POLYDATA\nPOINTS " + std::to_string(mesh.vertices.size()) +
                       " double\n";
  for (const auto& v : mesh.vertices)
    expect += num(v.x() * 2.5) + ' ' + num(v.y() * 2.5) + ' ' + num(v.z() * 2.5) + '\n';
  expect += "POLYGONS " + std::to_string(mesh.faces.size()) + ' ' + std::to_string(4 * mesh.faces.size()) + '\n';
  for (const auto& f : mesh.faces)
    expect += "3 " + std::to_string(f[0]) + ' ' + std::to_string(f[1]) + ' ' + std::to_string(f[2]) + '\n';
  expect += "POINT_DATA " + std::to_string(mesh.vertices.size()) + "\nSCALARS v_mm double 1\nLOOKUP_TABLE default\n";
  for (double v : values) expect += num(v) + '\n';
  const auto dir = std::filesystem::temp_directory_path() / ("sprung_geometry_num_" + std::to_string(::getpid()));
  sg::WriteVtkPolyData(dir / "n.vtk", mesh, {{"v_mm", values}}, 2.5);
  std::stringstream ss;
  ss << std::ifstream(dir / "n.vtk").rdbuf();
  EXPECT_EQ(ss.str(), expect);
  sg::GapMap map;
  map.azimuth_deg = {values[4], values[5]};
  map.height_mm = {values[7], values[9], values[19]};
  for (int k = 0; k < 6; ++k) map.gap_mm.push_back(values[k + 10]);
  sg::WriteGapMapCsv(dir / "m.csv", map);
  std::string csv = "azimuth_deg,height_mm,gap_mm\n";
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 2; ++i)
      csv += num(map.azimuth_deg[i]) + ',' + num(map.height_mm[j]) + ',' + num(map.gap_mm[j * 2 + i]) + '\n';
  std::stringstream cs;
  cs << std::ifstream(dir / "m.csv").rdbuf();
  EXPECT_EQ(cs.str(), csv);
  std::filesystem::remove_all(dir);
}
