// Movement envelope: pose reduction bound, extruded and alpha-wrap envelopes,
// their containment of the sweep and their gap.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <Eigen/Geometry>

#include "sprung/errors.h"
#include "sprung/geometry/distance.h"
#include "sprung/geometry/envelope.h"
#include "sprung/geometry/gap.h"
#include "sprung/geometry/meshgen.h"

namespace sg = sprung::geometry;
using Eigen::Vector3d;

namespace {

// 0.2 s of a box translating 10 mm along x while rocking 2 mm along y.
std::vector<sg::Pose> TranslatingPoses() {
  std::vector<sg::Pose> poses;
  for (int k = 0; k <= 200; ++k) {
    sg::Pose p;
    p.time_s = k * 1e-3;
    p.translation = Vector3d(0.01 * k / 200.0, 0.002 * std::sin(0.05 * k), 0);
    poses.push_back(p);
  }
  return poses;
}

}  // namespace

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
  const std::vector<sg::Pose> poses = TranslatingPoses();
  sg::EnvelopeOptions opt;
  opt.method = sg::EnvelopeMethod::kAlphaWrap;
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

TEST(GeometryEnvelope, HouseholdAlphaWrapEnvelopeIsClosed) {
  sg::PumpUnitParams pp;
  pp.resolution_m = 0.01;
  const sg::TriMesh pump = sg::GeneratePumpUnit(pp);
  const auto poses = sg::SyntheticEventPoses(300, 1.0, 2e-3, 2e-3, 5);
  sg::EnvelopeOptions opt;
  opt.method = sg::EnvelopeMethod::kAlphaWrap;
  opt.alpha_m = 0.006;
  opt.pose_tolerance_m = 1e-3;
  sg::EnvelopeResult env = sg::ComputeEnvelope(pump, poses, opt);
  sg::MeshCheck c = sg::CheckMesh(env.mesh, "envelope");
  EXPECT_TRUE(c.ok()) << (c.problems.empty() ? "" : c.problems[0]);
  EXPECT_GT(c.volume_m3, sg::SignedVolume(pump));
  EXPECT_GE(env.min_vertex_offset_m, 0.0);
}

namespace {


}  // namespace

// A translating box: the extruded envelope is exactly the bounding box of the
// sweep grown by margin + pose bound, and its gap is the swept gap minus that.
TEST(GeometryEnvelope, ExtrudedEnvelopeOfTranslatingBoxIsItsSweepBox) {
  const sg::TriMesh pump = sg::MakeBox(Vector3d(-0.05, -0.03, -0.03), Vector3d(0.05, 0.03, 0.03), 0.01);
  const sg::TriMesh shell = sg::MakeBox(Vector3d(-0.1, -0.1, -0.1), Vector3d(0.1, 0.1, 0.1), 0.02);
  const auto poses = TranslatingPoses();
  double ymax = 0.0, ymin = 0.0;
  for (const auto& p : poses) {
    ymax = std::max(ymax, p.translation.y());
    ymin = std::min(ymin, p.translation.y());
  }
  sg::EnvelopeOptions opt;
  opt.margin_m = 0.002;
  const sg::EnvelopeResult env = sg::ComputeEnvelope(pump, poses, opt);
  EXPECT_EQ(env.mesh.faces, pump.faces);
  EXPECT_LE(env.pose_tolerance_m, opt.extrude_pose_tolerance_m);
  EXPECT_NEAR(env.offset_m, 0.002 + env.pose_tolerance_m, 1e-15);
  const sg::MeshCheck c = sg::CheckMesh(env.mesh, "envelope");
  EXPECT_TRUE(c.ok()) << (c.problems.empty() ? "" : c.problems[0]);
  const double off = env.offset_m;
  const sg::Box3 b = sg::BoundingBox(env.mesh);
  EXPECT_NEAR(b.max.x(), 0.06 + off, 1e-12);
  EXPECT_NEAR(b.min.x(), -0.05 - off, 1e-12);
  EXPECT_NEAR(b.max.y(), 0.03 + ymax + off, 1e-12);
  EXPECT_NEAR(b.min.y(), -0.03 + ymin - off, 1e-12);
  EXPECT_NEAR(b.max.z(), 0.03 + off, 1e-12);
  // The volume is that of the box: every vertex sits on the grown box.
  const double vol = (0.11 + 2 * off) * (0.06 + ymax - ymin + 2 * off) * (0.06 + 2 * off);
  EXPECT_NEAR(c.volume_m3, vol, 1e-12);
  // Every swept vertex is inside by at least the offset.
  EXPECT_LE(sg::MaxSweptVertexExcursion(pump, env.mesh, poses), -off + 1e-12);
  const sg::GapResult swept = sg::ComputeGap(pump, shell, poses);
  const sg::GapResult eg = sg::ComputeGap(env.mesh, shell, {sg::Pose{}});
  EXPECT_NEAR(swept.min_gap_m, 0.04, 1e-12);
  EXPECT_NEAR(eg.min_gap_m, swept.min_gap_m - off, 1e-12);
}

// The generated household pump unit (cylinders, boxes, stoppers) rocking and
// translating: every moved vertex of every pose lies inside its part of the
// extruded envelope, without margin and with it (by the margin).
TEST(GeometryEnvelope, ExtrudedHouseholdEnvelopeContainsTheSweep) {
  sg::PumpUnitParams pp;
  pp.resolution_m = 0.01;
  const sg::TriMesh pump = sg::GeneratePumpUnit(pp);
  const auto poses = sg::SyntheticEventPoses(300, 1.0, 2e-3, 3e-3, 5);
  for (double margin : {0.0, 3e-3}) {
    sg::EnvelopeOptions opt;
    opt.margin_m = margin;
    const sg::EnvelopeResult env = sg::ComputeEnvelope(pump, poses, opt);
    const sg::MeshCheck c = sg::CheckMesh(env.mesh, "envelope");
    EXPECT_EQ(c.border_edges, 0);
    EXPECT_GT(sg::SignedVolume(env.mesh), sg::SignedVolume(pump));
    const double worst = sg::MaxSweptVertexExcursion(pump, env.mesh, poses);
    std::printf("extruded envelope, margin %.0f mm: %zu representatives (bound %.4f mm), displacement "
                "%.3f..%.3f mm, worst swept vertex %.4f mm inside\n",
                margin * 1e3, env.representatives.size(), env.pose_tolerance_m * 1e3,
                env.min_vertex_offset_m * 1e3, env.max_vertex_offset_m * 1e3, -worst * 1e3);
    // The extruded faces tilt against the moved ones (rotation x
    // displacement, 3 mrad x 3-8 mm ~ 0.01-0.025 mm here): without the
    // allowance beta |D| swept vertices were 0.008 mm outside (0.015 mm
    // outside the margin); with it, all are inside.
    EXPECT_LE(worst, -margin);
    EXPECT_GT(env.max_vertex_offset_m, margin + 1e-3);  // the unit does move
  }
}

TEST(GeometryEnvelope, InvalidOptionsThrow) {
  const sg::TriMesh pump = sg::MakeBox(Vector3d(-0.05, -0.03, -0.03), Vector3d(0.05, 0.03, 0.03), 0.01);
  sg::EnvelopeOptions opt;
  opt.crease_angle_deg = 95.0;
  EXPECT_THROW(sg::ComputeEnvelope(pump, TranslatingPoses(), opt), sprung::InputError);
  opt = {};
  opt.margin_m = -1e-3;
  EXPECT_THROW(sg::ComputeEnvelope(pump, TranslatingPoses(), opt), sprung::InputError);
  EXPECT_THROW(sg::ComputeEnvelope(pump, {}, {}), sprung::InputError);
  // The part-by-part containment check needs the pump's connectivity (an
  // extruded envelope), not e.g. an alpha wrap.
  const sg::TriMesh other = sg::MakeBox(Vector3d(-0.06, -0.04, -0.04), Vector3d(0.06, 0.04, 0.04), 0.02);
  try {
    sg::MaxSweptVertexExcursion(pump, other, TranslatingPoses());
    ADD_FAILURE() << "no error for an envelope with other connectivity";
  } catch (const sprung::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("connectivity"), std::string::npos) << e.what();
  }
  EXPECT_THROW(sg::MaxSweptVertexExcursion(pump, pump, TranslatingPoses(), 0), sprung::InputError);
}

// ReducePoses skips, without the matrix norm, the representatives whose
// centre points are already farther apart than the tolerance (issue 15,
// session 12): the same representatives and achieved bound as the plain
// greedy scan (newest representative first, stop at the first within the
// tolerance, the tolerance x1.5 until the cap fits).
TEST(GeometryEnvelope, PoseReductionEqualsThePlainGreedyScan) {
  const auto poses = sg::SyntheticEventPoses(3000, 1.0, 3e-3, 3e-3, 5);
  const Vector3d c(0.01, -0.02, -0.03);
  const double radius = 0.12;
  for (int cap : {2000, 300, 40}) {
    double tol = 0.02e-3, achieved = 0.0;
    std::vector<int> expect;
    for (;;) {
      expect.clear();
      achieved = 0.0;
      bool capped = false;
      for (int k = 0; k < static_cast<int>(poses.size()) && !capped; ++k) {
        double best = 1e300;
        for (int j = static_cast<int>(expect.size()) - 1; j >= 0; --j) {
          best = std::min(best, sg::PoseDisplacementBound(poses[k], poses[expect[j]], c, radius));
          if (best <= tol) break;
        }
        if (best <= tol) {
          achieved = std::max(achieved, best);
        } else {
          expect.push_back(k);
          capped = static_cast<int>(expect.size()) > cap;
        }
      }
      if (!capped) break;
      tol *= 1.5;
    }
    double got_achieved = -1.0;
    const std::vector<int> got = sg::ReducePoses(poses, c, radius, 0.02e-3, cap, &got_achieved);
    EXPECT_EQ(got, expect) << cap;
    EXPECT_EQ(got_achieved, achieved) << cap;
  }
}

// ComputeEnvelopes (one pose reduction and excursion pass for several
// margins, what `sprung gap` computes) gives ComputeEnvelope's envelope for
// each margin bit for bit.
TEST(GeometryEnvelope, SeveralMarginsAtOnceEqualOneAtATime) {
  const sg::TriMesh pump = sg::MakeCylinder(Vector3d(0, 0, -0.03), 2, 0.04, 0.06, 48, 0.008);
  const auto poses = sg::SyntheticEventPoses(1500, 1.0, 3e-3, 3e-3, 7);
  sg::EnvelopeOptions opt;
  const std::vector<double> margins = {0.0, 3e-3, 1e-3};
  const std::vector<sg::EnvelopeResult> all = sg::ComputeEnvelopes(pump, poses, opt, margins);
  ASSERT_EQ(all.size(), margins.size());
  for (std::size_t i = 0; i < margins.size(); ++i) {
    opt.margin_m = margins[i];
    const sg::EnvelopeResult one = sg::ComputeEnvelope(pump, poses, opt);
    EXPECT_EQ(all[i].representatives, one.representatives);
    EXPECT_EQ(all[i].pose_tolerance_m, one.pose_tolerance_m);
    EXPECT_EQ(all[i].offset_m, one.offset_m);
    EXPECT_EQ(all[i].min_vertex_offset_m, one.min_vertex_offset_m);
    EXPECT_EQ(all[i].max_vertex_offset_m, one.max_vertex_offset_m);
    ASSERT_EQ(all[i].mesh.vertices.size(), one.mesh.vertices.size());
    for (std::size_t v = 0; v < one.mesh.vertices.size(); ++v)
      ASSERT_TRUE(all[i].mesh.vertices[v] == one.mesh.vertices[v]) << i << ' ' << v;
    EXPECT_EQ(all[i].mesh.faces, one.mesh.faces);
  }
  // The margin moves every vertex outward (the excursions are shared).
  EXPECT_GT(all[1].min_vertex_offset_m, all[0].min_vertex_offset_m + 2.9e-3);
  EXPECT_THROW(sg::ComputeEnvelopes(pump, poses, opt, {-1e-3}), sprung::InputError);
}
