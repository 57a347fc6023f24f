// Verification on the household case itself (issue 4): the simulated
// start/stop event of cases/household-r600a with its committed meshes
// (16.9k + 20.4k triangles). The fast path against brute force over every
// pose and vertex of every third pose of the event (544 poses): per vertex
// never optimistic and within the 0.01 mm tolerance, the global minimum
// exact; the extruded envelope contains every swept vertex.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "sprung/case_file.h"
#include "sprung/case_loader.h"
#include "sprung/geometry/envelope.h"
#include "sprung/geometry/gap.h"
#include "sprung/geometry/mesh.h"
#include "sprung/simulation.h"
#include "gap_check.h"

namespace sg = sprung::geometry;

namespace {

struct Household {
  sg::TriMesh pump, shell;
  std::vector<sg::Pose> poses;
};

const Household& Event() {
  static const Household h = [] {
    const std::filesystem::path dir = std::filesystem::path(SPRUNG_SOURCE_DIR) / "cases/household-r600a";
    const sprung::CaseFile file = sprung::CaseFile::Load(dir / "case.toml");
    sprung::CaseSolverSettings solver;
    const auto model = sprung::BuildModel(file, &solver);
    sprung::SimulationOptions so;
    so.integrator = solver.integrator;
    so.record_poses = true;
    const sprung::SimulationResult sim = sprung::Simulate(*model, so);
    Household out;
    const std::vector<sg::Pose> all = sg::ToGeometryPoses(sim.poses);
    for (std::size_t k = 0; k < all.size(); k += 3) out.poses.push_back(all[k]);
    out.pump = sg::ReadMesh(dir / "meshes/pump_unit.ply", 1e-3);
    out.shell = sg::ReadMesh(dir / "meshes/shell.off", 1e-3);
    return out;
  }();
  return h;
}

}  // namespace

TEST(HouseholdGap, FastPathMatchesBruteForcePerVertex) {
  const Household& h = Event();
  ASSERT_GT(h.poses.size(), 400u);  // every third pose of the ~1480 accepted steps
  ASSERT_GT(h.pump.faces.size(), 15000u);
  sg::GapOptions bopt;
  bopt.fast = false;
  const sg::GapResult brute = sg::ComputeGap(h.pump, h.shell, h.poses, bopt);
  sg::GapOptions fopt;
  fopt.tolerance_m = 1e-5;  // 0.01 mm
  const sg::GapResult fast = sg::ComputeGap(h.pump, h.shell, h.poses, fopt);
  EXPECT_NEAR(fast.min_gap_m, brute.min_gap_m, 1e-12);
  EXPECT_EQ(fast.min_pose, brute.min_pose);
  EXPECT_GT(brute.min_gap_m, 5e-3);  // a few mm at the crankcase corner
  double worst_low = 0.0;
  for (std::size_t i = 0; i < h.pump.vertices.size(); ++i) {
    ASSERT_LE(fast.pump.min_gap_m[i], brute.pump.min_gap_m[i] + 1e-12) << "optimistic at pump vertex " << i;
    worst_low = std::max(worst_low, brute.pump.min_gap_m[i] - fast.pump.min_gap_m[i]);
  }
  for (std::size_t i = 0; i < h.shell.vertices.size(); ++i) {
    ASSERT_LE(fast.shell.min_gap_m[i], brute.shell.min_gap_m[i] + 1e-12) << "optimistic at shell vertex " << i;
    worst_low = std::max(worst_low, brute.shell.min_gap_m[i] - fast.shell.min_gap_m[i]);
  }
  EXPECT_LE(worst_low, 1e-5 + 1e-12);
  // The fast path does a small fraction of the work.
  EXPECT_LT(fast.distance_queries, brute.distance_queries / 5);
  std::printf("household, %zu poses: min gap %.4f mm, fast %lld queries vs %lld, worst pessimism %.4f mm\n",
              h.poses.size(), fast.min_gap_m * 1e3, fast.distance_queries, brute.distance_queries,
              worst_low * 1e3);
  // Study mode with a shared context, as a sweep runs it: pump side, 0.01 mm
  // within 3 mm of the minimum and at every part minimum, global minimum exact.
  const sg::GapContext ctx(h.pump, h.shell, /*shell_side=*/false);
  sg::GapOptions sopt;
  sopt.shell_side = false;
  sopt.tolerance_m = 1e-5;
  sopt.all_vertices = false;
  const sg::GapResult study = sg::ComputeGap(ctx, h.poses, sopt);
  EXPECT_EQ(study.min_gap_m, brute.min_gap_m);
  EXPECT_EQ(study.min_pose, brute.min_pose);
  EXPECT_TRUE(study.shell.min_gap_m.empty());
  const int in_band = gap_check::ExpectStudyGuarantees(h.pump, study.pump, brute.pump, brute.min_gap_m, 1e-5, 3e-3);
  EXPECT_GT(in_band, 20);  // the check covers a real band of vertices
  // It discards most vertices without resolving them: far fewer queries.
  EXPECT_LT(study.distance_queries, fast.distance_queries / 10);
  // The same context serves another event (here: the other poses).
  std::vector<sg::Pose> other;
  for (std::size_t k = 1; k < h.poses.size(); k += 4) other.push_back(h.poses[k]);
  sg::GapOptions bo;
  bo.fast = false;
  bo.shell_side = false;
  const sg::GapResult brute2 = sg::ComputeGap(h.pump, h.shell, other, bo);
  const sg::GapResult study2 = sg::ComputeGap(ctx, other, sopt);
  EXPECT_EQ(study2.min_gap_m, brute2.min_gap_m);
  gap_check::ExpectStudyGuarantees(h.pump, study2.pump, brute2.pump, brute2.min_gap_m, 1e-5, 3e-3);
  std::printf("household study mode: %d vertices within 3 mm of the minimum, %lld queries (all-vertex fast "
              "path %lld)\n", in_band, study.distance_queries, fast.distance_queries);
}

TEST(HouseholdGap, ExtrudedEnvelopeContainsEverySweptVertex) {
  const Household& h = Event();
  sg::EnvelopeOptions opt;
  const sg::EnvelopeResult env = sg::ComputeEnvelope(h.pump, h.poses, opt);
  const double worst = sg::MaxSweptVertexExcursion(h.pump, env.mesh, h.poses, 4);
  EXPECT_LT(worst, 0.0);
  // The envelope's gap to the shell is below the swept gap (it contains the sweep).
  const sg::GapResult swept = sg::ComputeGap(h.pump, h.shell, h.poses);
  const sg::GapResult eg = sg::ComputeGap(env.mesh, h.shell, {sg::Pose{}});
  EXPECT_LT(eg.min_gap_m, swept.min_gap_m);
  EXPECT_GT(eg.min_gap_m, swept.min_gap_m - 3e-3);
  std::printf("extruded envelope: worst swept vertex %.4f mm inside; envelope gap %.4f mm, swept %.4f mm\n",
              -worst * 1e3, eg.min_gap_m * 1e3, swept.min_gap_m * 1e3);
}
