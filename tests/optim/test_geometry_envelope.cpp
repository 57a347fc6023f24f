// Movement envelope: pose reduction bound, alpha-wrap envelope and its gap.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include <Eigen/Geometry>

#include "sprung/geometry/distance.h"
#include "sprung/geometry/envelope.h"
#include "sprung/geometry/gap.h"
#include "sprung/geometry/meshgen.h"

namespace sg = sprung::geometry;
using Eigen::Vector3d;

TEST(GeometryEnvelope, PoseReductionHonoursItsBound) {
  const auto poses = sg::SyntheticEventPoses(4000, 1.0, 3e-3, 3e-3, 11);
  const Vector3d c(0.0, 0.0, -0.03);
  const double radius = 0.11;
  double achieved = -1;
  std::vector<int> reps = sg::ReducePoses(poses, c, radius, 0.3e-3, 1000, &achieved);
  EXPECT_LE(achieved, 0.3e-3);
  EXPECT_LT(reps.size(), poses.size() / 5);
  for (size_t k = 0; k < poses.size(); ++k) {
    double best = 1e9;
    for (int j : reps) best = std::min(best, sg::PoseDisplacementBound(poses[k], poses[j], c, radius));
    ASSERT_LE(best, 0.3e-3 + 1e-15) << k;
  }
}

TEST(GeometryEnvelope, TranslatingBoxEnvelopeContainsSweepAndHasOffsetGap) {
  const sg::TriMesh pump = sg::MakeBox(Vector3d(-0.05, -0.03, -0.03), Vector3d(0.05, 0.03, 0.03), 0.01);
  const sg::TriMesh shell = sg::MakeBox(Vector3d(-0.1, -0.1, -0.1), Vector3d(0.1, 0.1, 0.1), 0.02);
  std::vector<sg::Pose> poses;
  for (int k = 0; k <= 200; ++k) {
    sg::Pose p;
    p.time_s = k * 1e-3;
    p.translation = Vector3d(0.01 * k / 200.0, 0.002 * std::sin(0.05 * k), 0);
    poses.push_back(p);
  }
  sg::EnvelopeOptions opt;
  opt.alpha_m = 0.004;
  opt.margin_m = 0.002;
  sg::EnvelopeResult env = sg::ComputeEnvelope(pump, poses, opt);
  sg::MeshCheck c = sg::CheckMesh(env.mesh, "envelope");
  EXPECT_TRUE(c.ok()) << (c.problems.empty() ? "" : c.problems[0]);
  EXPECT_NEAR(env.offset_m, 0.002 + env.pose_tolerance_m, 1e-15);
  // Every moved vertex of every pose is inside the envelope (guarantee).
  // Clearance: the offset on flat faces; less at the box corners (the wrap's
  // facets are chords of the offset sphere) and for poses between
  // representatives (up to the pose tolerance): measured 0.26 mm for offset
  // 2.49 mm, alpha 4 mm, pose tolerance 0.5 mm.
  sg::MeshDistance ed(env.mesh);
  double clearance = 1e9;
  for (const auto& p : poses) {
    for (const auto& v : pump.vertices) clearance = std::min(clearance, -ed.Signed(v + p.translation).distance);
  }
  EXPECT_GT(clearance, 0.0);
  EXPECT_LT(clearance, env.offset_m);
  std::printf("envelope: offset %.3f mm, min clearance of swept vertices %.3f mm, %zu triangles\n",
              env.offset_m * 1e3, clearance * 1e3, env.mesh.faces.size());
  // Bounding box: sweep box grown by the offset (alpha-wrap accuracy ~0.1 mm on flat faces).
  const sg::Box3 b = sg::BoundingBox(env.mesh);
  EXPECT_NEAR(b.max.x(), 0.06 + env.offset_m, 0.3e-3);
  EXPECT_NEAR(b.min.x(), -0.05 - env.offset_m, 0.3e-3);
  // Gap of the envelope = swept gap - offset (measured within 0.3 mm).
  sg::GapResult swept = sg::ComputeGap(pump, shell, poses);
  sg::GapResult eg = sg::ComputeGap(env.mesh, shell, {sg::Pose{}});
  EXPECT_NEAR(swept.min_gap_m, 0.04, 1e-12);
  EXPECT_NEAR(eg.min_gap_m, swept.min_gap_m - env.offset_m, 0.3e-3);
  EXPECT_LE(env.min_vertex_offset_m, env.max_vertex_offset_m);
}

TEST(GeometryEnvelope, HouseholdEnvelopeIsClosed) {
  sg::PumpUnitParams pp;
  pp.resolution_m = 0.01;
  const sg::TriMesh pump = sg::GeneratePumpUnit(pp);
  const auto poses = sg::SyntheticEventPoses(300, 1.0, 2e-3, 2e-3, 5);
  sg::EnvelopeOptions opt;
  opt.alpha_m = 0.006;
  opt.pose_tolerance_m = 1e-3;
  sg::EnvelopeResult env = sg::ComputeEnvelope(pump, poses, opt);
  sg::MeshCheck c = sg::CheckMesh(env.mesh, "envelope");
  EXPECT_TRUE(c.ok()) << (c.problems.empty() ? "" : c.problems[0]);
  EXPECT_GT(c.volume_m3, sg::SignedVolume(pump));
  EXPECT_GE(env.min_vertex_offset_m, 0.0);
}
