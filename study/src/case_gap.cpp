// `sprung gap` as a library call (case_gap.h).
#include "sprung/study/case_gap.h"

#include <chrono>
#include <memory>

#include <tbb/task_arena.h>

#include "sprung/case_loader.h"
#include "sprung/errors.h"

namespace sprung::study {

namespace {
using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}
}  // namespace

void CaseGapOptions::Validate() const {
  if (envelope != "extrude" && envelope != "wrap")
    throw InputError("gap: --envelope '" + envelope + "': expected extrude or wrap");
  if (map_azimuth_bins < 2 || map_height_bins < 2)
    throw InputError("gap: the gap map needs at least 2 x 2 cells");
}

namespace {

CaseGapResult ComputeCaseGapIn(const CaseFile& file, const CaseGapOptions& options) {
  CaseSolverSettings solver;
  const auto model = BuildModel(file, &solver);
  // One gap context of both sides: the inside check and the gap use it.
  std::shared_ptr<const geometry::GapContext> context;
  const auto t_m0 = Clock::now();
  auto meshes = LoadCaseMeshes(file, &context, /*shell_side=*/true);
  const double t_meshes = Since(t_m0);
  if (!meshes)
    throw InputError(file.path().string() +
                     ": no [meshes] table: give pump_unit, shell, unit and safety_margin "
                     "(see docs/case-file.md)");
  CaseGapResult r;
  r.case_name = model->name();
  r.meshes = std::move(*meshes);
  r.meshes_s = t_meshes;
  SimulationOptions opt;
  opt.integrator = solver.integrator;
  opt.record_poses = true;
  if (options.progress) options.progress("simulating " + model->name() + "...");
  const SimulationResult sim = Simulate(*model, opt);
  r.simulation_s = sim.wall_time_s;
  if (!sim.ok) {
    r.message = sim.message;
    return r;
  }
  const auto poses = geometry::ToGeometryPoses(sim.poses);
  r.poses = poses.size();

  auto t0 = Clock::now();
  geometry::GapOptions go;
  go.fast = !options.brute_force;
  r.gap = geometry::ComputeGap(*context, poses, go);
  r.gap_s = Since(t0);
  t0 = Clock::now();
  geometry::EnvelopeOptions eo;
  eo.method = options.envelope == "wrap" ? geometry::EnvelopeMethod::kAlphaWrap
                                         : geometry::EnvelopeMethod::kExtrude;
  // Without and with the safety margin: one pose reduction and one pass
  // over the vertices' excursions for both (ComputeEnvelopes).
  if (r.meshes.safety_margin_m > 0) {
    auto both = geometry::ComputeEnvelopes(r.meshes.pump, poses, eo, {0.0, r.meshes.safety_margin_m});
    r.envelope = std::move(both[0]);
    r.envelope_offset = std::move(both[1]);
  } else {
    r.envelope = geometry::ComputeEnvelope(r.meshes.pump, poses, eo);
    r.envelope_offset = r.envelope;
  }
  r.envelopes_s = Since(t0);
  r.map = geometry::ShellGapMap(r.meshes.shell, r.gap.shell.min_gap_m, options.map_azimuth_bins,
                                options.map_height_bins);
  r.responses = GapResponses(r.meshes, r.gap);
  r.ok = true;
  return r;
}

}  // namespace

CaseGapResult ComputeCaseGap(const CaseFile& file, const CaseGapOptions& options) {
  options.Validate();
  // Every parallel step (the context, the gap, the envelopes) in one TBB
  // arena of options.threads (the results do not depend on it).
  tbb::task_arena arena(options.threads > 0 ? static_cast<int>(options.threads) : tbb::task_arena::automatic);
  return arena.execute([&] { return ComputeCaseGapIn(file, options); });
}

}  // namespace sprung::study
