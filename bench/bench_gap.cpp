// bench_gap: envelope + minimum gap for one start/stop event on the
// household meshes. Plain program that prints its figures.
//
//   bench_gap [poses=8000] [threads=1] [quick|household|household-gap|household-study|study-scaling|study-poses|full]
//
// "quick" stops after the fast-path gap timings; "household" only runs the
// simulated household event (cases/household-r600a, its meshes and poses),
// "household-gap" only its fast-path gap timings, "household-study" only the
// study mode (40 repeats, for a profiler), "study-scaling" only the study
// mode on the synthetic event for 16.9k/65k-triangle pumps and 8000/32000 poses
// (and the two ratios; a 4th argument: the rounds, default 15), "study-poses" only its 16.9k-triangle case at `poses`
// (the 65k one with a 5th argument "fine");
// otherwise the household event is run last.
//
// Prints: mesh sizes, gap (fast path) time on the requested thread count,
// brute-force time on a pose subset (extrapolated), the envelope time, and
// the scaling with mesh size (about 5k, 20k and 80k triangles per mesh) and
// pose count (2000, 8000, 32000). Wall and process CPU time are printed: on
// a shared machine the CPU time is the figure to compare.
#include <time.h>

#include <chrono>
#include <cstdio>
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>

#include <tbb/global_control.h>

#include "sprung/case_file.h"
#include "sprung/case_loader.h"
#include "sprung/simulation.h"
#include "sprung/geometry/envelope.h"
#include "sprung/geometry/gap.h"
#include "sprung/geometry/meshgen.h"

namespace sg = sprung::geometry;

namespace {

double Seconds(const std::chrono::steady_clock::time_point& t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double CpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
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

// The gap as a study runs it (pump side, study mode, one context built
// before). Returns the best CPU time per event, s.
struct StudyCase {
  StudyCase(const sg::TriMesh& p, const sg::TriMesh& s, std::vector<sg::Pose> ps)
      : pump(&p), shell(&s), poses(std::move(ps)) {}
  const sg::TriMesh* pump;
  const sg::TriMesh* shell;
  std::vector<sg::Pose> poses;
  std::unique_ptr<sg::GapContext> ctx;
  double context_s = 0.0, first_s = 0.0, best_s = 1e9;
  int events = 0;
  sg::GapResult result;
};

sg::GapOptions StudyOptions() {
  sg::GapOptions o;
  o.shell_side = false;
  o.tolerance_m = 1e-5;
  o.all_vertices = false;
  return o;
}

void StudyContext(StudyCase* c) {
  const double c0 = CpuSeconds();
  c->ctx = std::make_unique<sg::GapContext>(*c->pump, *c->shell, /*shell_side=*/false);
  c->context_s = CpuSeconds() - c0;
}

// One event of the case, timed (CPU); the first one is kept apart (it
// samples the shell's field), the later ones enter the best.
void StudyEvent(StudyCase* c) {
  const double c0 = CpuSeconds();
  c->result = sg::ComputeGap(*c->ctx, c->poses, StudyOptions());
  const double t = CpuSeconds() - c0;
  if (c->events++ == 0) {
    c->first_s = t;
  } else {
    c->best_s = std::min(c->best_s, t);
  }
}

void PrintStudy(const StudyCase& c, const char* indent) {
  const sg::GapContext::FieldStats f = c.ctx->field_stats();
  std::printf("%sgap, study mode (pump side, 0.01 mm within 3 mm of the minimum and at each part minimum; "
              "context %.3f s CPU, built once per study): %.4f s CPU per event (best of %d after the first), "
              "%lld queries, min gap %.4f mm at t = %.4f s\n",
              indent, c.context_s, c.best_s, c.events - 1, c.result.distance_queries, c.result.min_gap_m * 1e3,
              c.result.min_time_s);
  // The first event also samples the shell's distance field where it is
  // needed (once per study: the later events of the study reuse it).
  std::printf("%s  first event %.4f s CPU (samples the shell's distance field where needed, once per study: "
              "%lld exact queries; %.1f mm cells, cap %.1f mm, %lld bricks of 8^3 cells, %.2f MB)\n",
              indent, c.first_s, f.queries, f.cell_m * 1e3, f.cap_m * 1e3, f.bricks, f.bytes / 1048576.0);
}

// One case: its context, then `repeats` events (the first samples the
// field and is not in the best). Returns the best CPU time per event, s.
double StudyMode(const sg::TriMesh& pump, const sg::TriMesh& shell, const std::vector<sg::Pose>& poses,
                 const char* indent, int repeats = 3) {
  StudyCase c(pump, shell, poses);
  StudyContext(&c);
  for (int rep = 0; rep < repeats; ++rep) StudyEvent(&c);
  PrintStudy(c, indent);
  return c.best_s;
}

// The two cases of a scaling ratio measured together: both contexts, both
// first events, then `rounds` rounds of one event of each, alternating, so
// that a change of the host's speed (load, frequency) reaches both cases
// alike; the ratio of the two best times. (Until session 12 the cases ran
// one after the other, each the best of the 2 events after its first: the
// printed ratios moved by +-15 % under load.)
double StudyRatio(StudyCase* a, StudyCase* b, int rounds, const char* label_a, const char* label_b) {
  StudyContext(a);
  StudyContext(b);
  StudyEvent(a);
  StudyEvent(b);
  for (int i = 0; i < rounds; ++i) {
    StudyEvent(a);
    StudyEvent(b);
  }
  std::printf("%s:\n", label_a);
  PrintStudy(*a, "  ");
  std::printf("%s:\n", label_b);
  PrintStudy(*b, "  ");
  return b->best_s / a->best_s;
}

// The household event itself: simulate cases/household-r600a (recording the
// poses) and compute the gap and the envelopes as `sprung gap` does, on the
// case's own meshes.
void HouseholdEvent(bool gap_only = false, bool study_only = false) {
  const std::filesystem::path dir = std::filesystem::path(SPRUNG_SOURCE_DIR) / "cases/household-r600a";
  const sprung::CaseFile file = sprung::CaseFile::Load(dir / "case.toml");
  sprung::CaseSolverSettings solver;
  const auto model = sprung::BuildModel(file, &solver);
  sprung::SimulationOptions so;
  so.integrator = solver.integrator;
  so.record_poses = true;
  const sprung::SimulationResult sim = sprung::Simulate(*model, so);
  const std::vector<sg::Pose> poses = sg::ToGeometryPoses(sim.poses);
  const sg::TriMesh pump = sg::ReadMesh(dir / "meshes/pump_unit.ply", 1e-3);
  const sg::TriMesh shell = sg::ReadMesh(dir / "meshes/shell.off", 1e-3);
  std::printf("household event (cases/household-r600a, simulated): %zu poses, pump %zu tri, shell %zu tri\n",
              poses.size(), pump.faces.size(), shell.faces.size());
  for (double tol : {1e-6, 1e-5}) {
    if (study_only) break;
    for (bool both : {true, false}) {
      sg::GapOptions o;
      o.tolerance_m = tol;
      o.shell_side = both;
      auto t0 = std::chrono::steady_clock::now();
      const double c0 = CpuSeconds();
      const sg::GapResult r = sg::ComputeGap(pump, shell, poses, o);
      std::printf("  gap, tol %.3f mm, %s: %.3f s wall, %.3f s CPU, %lld queries (%.1f per vertex), "
                  "min gap %.4f mm at t = %.4f s\n",
                  tol * 1e3, both ? "both sides" : "pump side", Seconds(t0), CpuSeconds() - c0,
                  r.distance_queries,
                  double(r.distance_queries) / double(pump.vertices.size() + (both ? shell.vertices.size() : 0)),
                  r.min_gap_m * 1e3, r.min_time_s);
    }
  }
  double study_c = 0.0;
  if (!study_only) {
    // What a study run computes (CaseStudy::Run): pump side, 0.01 mm within
    // 3 mm of the minimum, 0.1 mm elsewhere, the global minimum exact.
    sg::GapOptions o;
    o.shell_side = false;
    o.tolerance_m = 1e-5;
    o.far_tolerance_m = 1e-4;
    auto t0 = std::chrono::steady_clock::now();
    const double c0 = CpuSeconds();
    const sg::GapResult r = sg::ComputeGap(pump, shell, poses, o);
    study_c = CpuSeconds() - c0;
    std::printf("  gap as a study runs it (pump side, 0.01 mm within 3 mm of the minimum, 0.1 mm elsewhere): "
                "%.3f s wall, %.3f s CPU, %lld queries, min gap %.4f mm\n",
                Seconds(t0), CpuSeconds() - c0, r.distance_queries, r.min_gap_m * 1e3);
  }
  // The same with a prebuilt context (built once per study) and the study
  // mode (GapOptions::all_vertices = false): what CaseStudy::RunModel does.
  StudyMode(pump, shell, poses, "  ", study_only ? 40 : 5);
  if (study_only) return;
  {
    // Fast envelope (per-vertex extrusion), without and with the 3 mm margin,
    // as `sprung gap` computes them; then its containment of the sweep,
    // measured part by part (the pump mesh is a set of overlapping closed
    // parts): signed distance of every moved vertex, every 4th pose, to its
    // own part of the envelope (> 0: outside).
    double total_c = 0.0;
    sg::EnvelopeResult env;
    for (double margin : {0.0, 3e-3}) {
      sg::EnvelopeOptions eo;
      eo.margin_m = margin;
      auto t0 = std::chrono::steady_clock::now();
      const double c0 = CpuSeconds();
      sg::EnvelopeResult e = sg::ComputeEnvelope(pump, poses, eo);
      const double c = CpuSeconds() - c0;
      total_c += c;
      std::printf("  envelope (extrude, margin %.0f mm): %.3f s wall, %.3f s CPU, %zu representative poses "
                  "(bound %.4f mm), outward displacement %.3f..%.3f mm\n",
                  margin * 1e3, Seconds(t0), c, e.representatives.size(), e.pose_tolerance_m * 1e3,
                  e.min_vertex_offset_m * 1e3, e.max_vertex_offset_m * 1e3);
      if (margin == 0.0) env = std::move(e);
    }
    std::vector<char> all(pump.vertices.size(), 1);
    int parts = 0;
    sg::ConnectedVertexRegions(pump, all, &parts);
    const double worst = sg::MaxSweptVertexExcursion(pump, env.mesh, poses, 4);
    std::printf("  envelope containment (%d parts, every 4th pose, all vertices): largest excursion outside "
                "%.4f mm\n",
                parts, worst * 1e3);
    std::printf("  study gap + both envelopes: %.3f s CPU\n", study_c + total_c);
  }
  if (gap_only) return;
  {
    sg::GapOptions o;
    o.fast = false;
    auto t0 = std::chrono::steady_clock::now();
    const double c0 = CpuSeconds();
    const sg::GapResult r = sg::ComputeGap(pump, shell, poses, o);
    std::printf("  gap brute force (every pose and vertex): %.3f s wall, %.3f s CPU, min gap %.4f mm\n",
                Seconds(t0), CpuSeconds() - c0, r.min_gap_m * 1e3);
  }
  for (double margin : {0.0, 3e-3}) {
    sg::EnvelopeOptions eo;
    eo.margin_m = margin;
    auto t0 = std::chrono::steady_clock::now();
    const double c0 = CpuSeconds();
    const sg::EnvelopeResult env = sg::ComputeEnvelope(pump, poses, eo);
    std::printf("  envelope (default options, margin %.0f mm): %.3f s wall, %.3f s CPU, %zu representative "
                "poses, %zu triangles\n",
                margin * 1e3, Seconds(t0), CpuSeconds() - c0, env.representatives.size(), env.mesh.faces.size());
  }
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  const int n_poses = argc > 1 ? std::atoi(argv[1]) : 8000;
  const int threads = argc > 2 ? std::atoi(argv[2]) : 1;
  const bool quick = argc > 3 && std::string(argv[3]) == "quick";
  const bool household = argc > 3 && std::string(argv[3]).rfind("household", 0) == 0;
  tbb::global_control ctl(tbb::global_control::max_allowed_parallelism, threads);
  if (household) {
    HouseholdEvent(std::string(argv[3]) == "household-gap", std::string(argv[3]) == "household-study");
    return 0;
  }
  const auto poses = sg::SyntheticEventPoses(n_poses, 1.0, 3e-3, 3e-3, 2026);
  if (argc > 3 && std::string(argv[3]) == "study-scaling") {
    // Only the study-mode scaling (mesh size at n_poses, then pose count),
    // each ratio from its two cases in alternating rounds (StudyRatio).
    const int rounds = argc > 4 ? std::atoi(argv[4]) : 15;
    const Meshes small = Make(0.004, 144), large = Make(0.002, 288);
    char la[160], lb[160];
    StudyCase a(small.pump, small.shell, poses), b(large.pump, large.shell, poses);
    std::snprintf(la, sizeof la, "pump %zu tri, shell %zu tri, %d poses", small.pump.faces.size(),
                  small.shell.faces.size(), n_poses);
    std::snprintf(lb, sizeof lb, "pump %zu tri, shell %zu tri, %d poses", large.pump.faces.size(),
                  large.shell.faces.size(), n_poses);
    const double by_mesh = StudyRatio(&a, &b, rounds, la, lb);
    StudyCase c(small.pump, small.shell, sg::SyntheticEventPoses(8000, 1.0, 3e-3, 3e-3, 2026));
    StudyCase d(small.pump, small.shell, sg::SyntheticEventPoses(32000, 1.0, 3e-3, 3e-3, 2026));
    const double by_poses = StudyRatio(&c, &d, rounds, "8000 poses", "32000 poses");
    std::printf("study-mode scaling (best of %d alternating rounds): 65k + 82k triangles / 16.9k + 20.4k: %.2fx "
                "(target <= 4); 32000 poses / 8000: %.2fx (target <= 2)\n",
                rounds, by_mesh, by_poses);
    return 0;
  }
  if (argc > 3 && std::string(argv[3]) == "study-poses") {
    // One case of study-scaling, for a profiler: the 16.9k-triangle pump at
    // `poses`, or with a 5th argument "fine" the 65k-triangle one.
    const bool fine = argc > 4 && std::string(argv[4]) == "fine";
    const Meshes mm = fine ? Make(0.002, 288) : Make(0.004, 144);
    std::printf("%d poses:\n", n_poses);
    StudyMode(mm.pump, mm.shell, poses, "  ");
    return 0;
  }
  std::printf("bench_gap: %d poses (synthetic event, 3 mm / 3 mrad), %d thread(s)\n", n_poses, threads);

  const Meshes m = Make(0.004, 144);
  std::printf("meshes: pump %zu vertices / %zu triangles, shell %zu vertices / %zu triangles\n",
              m.pump.vertices.size(), m.pump.faces.size(), m.shell.vertices.size(), m.shell.faces.size());

  auto t0 = std::chrono::steady_clock::now();
  double c0 = CpuSeconds();
  sg::GapOptions opt;
  opt.tolerance_m = 1e-5;
  sg::GapResult fast = sg::ComputeGap(m.pump, m.shell, poses, opt);
  const double t_fast = Seconds(t0), c_fast = CpuSeconds() - c0;
  std::printf("gap fast path (tol 0.01 mm): %.3f s wall, %.3f s CPU, min gap %.4f mm at t = %.4f s, %lld distance queries "
              "(%.1f per vertex, brute force would need %lld)\n",
              t_fast, c_fast, fast.min_gap_m * 1e3, fast.min_time_s, fast.distance_queries,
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
  c0 = CpuSeconds();
  sg::GapResult fast6 = sg::ComputeGap(m.pump, m.shell, poses, opt);
  std::printf("gap fast path (tol 0.001 mm): %.3f s wall, %.3f s CPU, %lld queries\n", Seconds(t0),
              CpuSeconds() - c0, fast6.distance_queries);
  opt.tolerance_m = 1e-5;
  opt.far_tolerance_m = 5e-4;
  opt.far_band_m = 3e-3;
  t0 = std::chrono::steady_clock::now();
  c0 = CpuSeconds();
  sg::GapResult tier = sg::ComputeGap(m.pump, m.shell, poses, opt);
  std::printf("gap fast path two-tier (0.01 mm within 3 mm of the minimum, 0.5 mm elsewhere): %.3f s wall, "
              "%.3f s CPU, %lld queries, min gap %.4f mm\n", Seconds(t0), CpuSeconds() - c0,
              tier.distance_queries, tier.min_gap_m * 1e3);
  opt.far_tolerance_m = 0.0;
  opt.shell_side = false;
  t0 = std::chrono::steady_clock::now();
  c0 = CpuSeconds();
  sg::GapResult pump_only = sg::ComputeGap(m.pump, m.shell, poses, opt);
  std::printf("gap fast path, pump vertices only: %.3f s wall, %.3f s CPU (min gap %.4f mm)\n", Seconds(t0),
              CpuSeconds() - c0, pump_only.min_gap_m * 1e3);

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

  double c_env = 0.0;
  for (const auto method : {sg::EnvelopeMethod::kExtrude, sg::EnvelopeMethod::kAlphaWrap}) {
    const bool wrap = method == sg::EnvelopeMethod::kAlphaWrap;
    t0 = std::chrono::steady_clock::now();
    c0 = CpuSeconds();
    sg::EnvelopeOptions eopt;
    eopt.method = method;
    eopt.alpha_m = 4e-3;
    eopt.margin_m = 2e-3;
    eopt.pose_tolerance_m = 1e-3;
    sg::EnvelopeResult env = sg::ComputeEnvelope(m.pump, poses, eopt);
    const double t_env = Seconds(t0), c = CpuSeconds() - c0;
    if (!wrap) c_env = c;
    t0 = std::chrono::steady_clock::now();
    sg::GapOptions gopt;
    sg::GapResult eg = sg::ComputeGap(env.mesh, m.shell, {sg::Pose{}}, gopt);
    std::printf("envelope %s (margin 2 mm%s): %.3f s wall (%.3f s CPU), %zu representative poses (bound %.3f mm), "
                "offset %.3f mm, %zu triangles, %s %.3f..%.3f mm; envelope gap %.4f mm "
                "(= min gap - %.3f mm) in %.3f s\n",
                wrap ? "alpha wrap" : "extrude", wrap ? ", alpha 4 mm, pose tolerance 1 mm" : "", t_env, c,
                env.representatives.size(), env.pose_tolerance_m * 1e3, env.offset_m * 1e3,
                env.mesh.faces.size(), wrap ? "measured offset" : "vertex displacement",
                env.min_vertex_offset_m * 1e3, env.max_vertex_offset_m * 1e3, eg.min_gap_m * 1e3,
                (fast.min_gap_m - eg.min_gap_m) * 1e3, Seconds(t0));
  }
  std::printf("total envelope (extrude) + gap: %.3f s CPU\n", c_fast + c_env);

  std::printf("\nscaling with mesh size (%d poses):\n", n_poses);
  for (auto [res, naz] : {std::pair{0.008, 72}, std::pair{0.004, 144}, std::pair{0.002, 288}}) {
    const Meshes mm = Make(res, naz);
    t0 = std::chrono::steady_clock::now();
    c0 = CpuSeconds();
    sg::GapOptions o;
    o.tolerance_m = 1e-5;
    sg::GapResult r = sg::ComputeGap(mm.pump, mm.shell, poses, o);
    const double w = Seconds(t0), c = CpuSeconds() - c0;
    o.shell_side = false;
    t0 = std::chrono::steady_clock::now();
    const double c1 = CpuSeconds();
    sg::GapResult rp = sg::ComputeGap(mm.pump, mm.shell, poses, o);
    std::printf("  pump %6zu tri, shell %6zu tri: both sides %.3f s wall / %.3f s CPU, %lld queries, "
                "min gap %.4f mm; pump side only %.3f s wall / %.3f s CPU\n",
                mm.pump.faces.size(), mm.shell.faces.size(), w, c, r.distance_queries,
                r.min_gap_m * 1e3, Seconds(t0), CpuSeconds() - c1);
    (void)rp;
    StudyMode(mm.pump, mm.shell, poses, "    ");
  }
  std::printf("scaling with pose count (pump %zu tri, shell %zu tri):\n", m.pump.faces.size(), m.shell.faces.size());
  for (int n : {2000, 8000, 32000}) {
    const auto p = sg::SyntheticEventPoses(n, 1.0, 3e-3, 3e-3, 2026);
    t0 = std::chrono::steady_clock::now();
    c0 = CpuSeconds();
    sg::GapOptions o;
    o.tolerance_m = 1e-5;
    sg::GapResult r = sg::ComputeGap(m.pump, m.shell, p, o);
    std::printf("  %6d poses: %.3f s wall / %.3f s CPU, %lld queries, min gap %.4f mm\n", n, Seconds(t0),
                CpuSeconds() - c0, r.distance_queries, r.min_gap_m * 1e3);
    StudyMode(m.pump, m.shell, p, "    ");
  }
  HouseholdEvent();
  return 0;
}
