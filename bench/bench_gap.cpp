// bench_gap: envelope + minimum gap for one start/stop event on the
// household meshes. Plain program that prints its figures.
//
//   bench_gap [poses=8000] [threads=1] [quick]
//
// "quick" stops after the fast-path gap timings.
//
// Prints: mesh sizes, gap (fast path) time on the requested thread count,
// brute-force time on a pose subset (extrapolated), the envelope time, and
// the scaling with mesh size and pose count.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>

#include <tbb/global_control.h>

#include "sprung/geometry/envelope.h"
#include "sprung/geometry/gap.h"
#include "sprung/geometry/meshgen.h"

namespace sg = sprung::geometry;

namespace {

double Seconds(const std::chrono::steady_clock::time_point& t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

struct Meshes {
  sg::TriMesh pump, shell;
};

Meshes Make(double res_m, int n_az) {
  sg::PumpUnitParams pp;
  pp.resolution_m = res_m;
  sg::ShellParams sp;
  sp.n_azimuth = n_az;
  sp.n_lower = n_az / 4;
  sp.n_upper = n_az / 4;
  return {sg::GeneratePumpUnit(pp), sg::GenerateShell(sp)};
}

}  // namespace

int main(int argc, char** argv) {
  const int n_poses = argc > 1 ? std::atoi(argv[1]) : 8000;
  const int threads = argc > 2 ? std::atoi(argv[2]) : 1;
  const bool quick = argc > 3 && std::string(argv[3]) == "quick";
  tbb::global_control ctl(tbb::global_control::max_allowed_parallelism, threads);
  const auto poses = sg::SyntheticEventPoses(n_poses, 1.0, 3e-3, 3e-3, 2026);
  std::printf("bench_gap: %d poses (synthetic event, 3 mm / 3 mrad), %d thread(s)\n", n_poses, threads);

  const Meshes m = Make(0.004, 144);
  std::printf("meshes: pump %zu vertices / %zu triangles, shell %zu vertices / %zu triangles\n",
              m.pump.vertices.size(), m.pump.faces.size(), m.shell.vertices.size(), m.shell.faces.size());

  auto t0 = std::chrono::steady_clock::now();
  sg::GapOptions opt;
  opt.tolerance_m = 1e-5;
  sg::GapResult fast = sg::ComputeGap(m.pump, m.shell, poses, opt);
  const double t_fast = Seconds(t0);
  std::printf("gap fast path (tol 0.01 mm): %.3f s, min gap %.4f mm at t = %.4f s, %lld distance queries "
              "(%.1f per vertex, brute force would need %lld)\n",
              t_fast, fast.min_gap_m * 1e3, fast.min_time_s, fast.distance_queries,
              double(fast.distance_queries) / double(m.pump.vertices.size() + m.shell.vertices.size()),
              (long long)(m.pump.vertices.size() + m.shell.vertices.size()) * n_poses);
  if (!fast.pump.regions.empty()) {
    std::printf("  critical pump region: %s, %.3f mm\n", fast.pump.regions[0].name.c_str(),
                fast.pump.regions[0].min_gap_m * 1e3);
  }
  if (!fast.shell.regions.empty()) {
    std::printf("  critical shell region: %s, %.3f mm\n", fast.shell.regions[0].name.c_str(),
                fast.shell.regions[0].min_gap_m * 1e3);
  }
  opt.tolerance_m = 1e-6;
  t0 = std::chrono::steady_clock::now();
  sg::GapResult fast6 = sg::ComputeGap(m.pump, m.shell, poses, opt);
  std::printf("gap fast path (tol 0.001 mm): %.3f s, %lld queries\n", Seconds(t0), fast6.distance_queries);
  opt.tolerance_m = 1e-5;
  opt.far_tolerance_m = 5e-4;
  opt.far_band_m = 3e-3;
  t0 = std::chrono::steady_clock::now();
  sg::GapResult tier = sg::ComputeGap(m.pump, m.shell, poses, opt);
  std::printf("gap fast path two-tier (0.01 mm within 3 mm of the minimum, 0.5 mm elsewhere): %.3f s, "
              "%lld queries, min gap %.4f mm\n", Seconds(t0), tier.distance_queries, tier.min_gap_m * 1e3);
  opt.far_tolerance_m = 0.0;
  opt.shell_side = false;
  t0 = std::chrono::steady_clock::now();
  sg::GapResult pump_only = sg::ComputeGap(m.pump, m.shell, poses, opt);
  std::printf("gap fast path, pump vertices only: %.3f s (min gap %.4f mm)\n", Seconds(t0),
              pump_only.min_gap_m * 1e3);

  std::fflush(stdout);
  if (quick) return 0;
  // Brute force on a subset of poses, extrapolated.
  {
    const int sub = std::min(n_poses, 200);
    std::vector<sg::Pose> subset(poses.begin(), poses.begin() + sub);
    sg::GapOptions bopt;
    bopt.fast = false;
    t0 = std::chrono::steady_clock::now();
    sg::ComputeGap(m.pump, m.shell, subset, bopt);
    const double t = Seconds(t0);
    std::printf("brute force: %.3f s for %d poses -> %.1f s extrapolated to %d poses\n", t, sub,
                t * n_poses / sub, n_poses);
  }

  t0 = std::chrono::steady_clock::now();
  sg::EnvelopeOptions eopt;
  eopt.alpha_m = 4e-3;
  eopt.margin_m = 2e-3;
  eopt.pose_tolerance_m = 1e-3;
  sg::EnvelopeResult env = sg::ComputeEnvelope(m.pump, poses, eopt);
  const double t_env = Seconds(t0);
  t0 = std::chrono::steady_clock::now();
  sg::GapOptions gopt;
  sg::GapResult eg = sg::ComputeGap(env.mesh, m.shell, {sg::Pose{}}, gopt);
  std::printf("envelope (alpha 4 mm, margin 2 mm, pose tolerance 1 mm): %.3f s, %zu representative poses (bound %.3f mm), "
              "offset %.3f mm, %zu triangles, measured offset %.3f..%.3f mm; envelope gap %.4f mm "
              "(= min gap - %.3f mm) in %.3f s\n",
              t_env, env.representatives.size(), env.pose_tolerance_m * 1e3, env.offset_m * 1e3,
              env.mesh.faces.size(), env.min_vertex_offset_m * 1e3, env.max_vertex_offset_m * 1e3,
              eg.min_gap_m * 1e3, (fast.min_gap_m - eg.min_gap_m) * 1e3, Seconds(t0));
  std::printf("total envelope + gap: %.3f s\n", t_fast + t_env);

  std::printf("\nscaling with mesh size (%d poses):\n", n_poses);
  for (auto [res, naz] : {std::pair{0.008, 72}, std::pair{0.006, 100}, std::pair{0.004, 144}, std::pair{0.003, 200}}) {
    const Meshes mm = Make(res, naz);
    t0 = std::chrono::steady_clock::now();
    sg::GapOptions o;
    o.tolerance_m = 1e-5;
    sg::GapResult r = sg::ComputeGap(mm.pump, mm.shell, poses, o);
    std::printf("  pump %6zu tri, shell %6zu tri: %.3f s, %lld queries, min gap %.4f mm\n",
                mm.pump.faces.size(), mm.shell.faces.size(), Seconds(t0), r.distance_queries,
                r.min_gap_m * 1e3);
  }
  std::printf("scaling with pose count (pump %zu tri, shell %zu tri):\n", m.pump.faces.size(), m.shell.faces.size());
  for (int n : {2000, 8000, 20000}) {
    const auto p = sg::SyntheticEventPoses(n, 1.0, 3e-3, 3e-3, 2026);
    t0 = std::chrono::steady_clock::now();
    sg::GapOptions o;
    o.tolerance_m = 1e-5;
    sg::GapResult r = sg::ComputeGap(m.pump, m.shell, p, o);
    std::printf("  %6d poses: %.3f s, %lld queries, min gap %.4f mm\n", n, Seconds(t0), r.distance_queries,
                r.min_gap_m * 1e3);
  }
  return 0;
}
