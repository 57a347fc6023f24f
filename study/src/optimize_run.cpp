// The steps of `sprung optimize` around the solve (optimize_run.h).
#include "sprung/study/optimize_run.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <sstream>

#include "sprung/errors.h"
#include "sprung/geometry/meshgen.h"
#include "sprung/optim/pareto.h"
#include "sprung/constants.h"

namespace sprung::study {

namespace {

using sprung::kNaN;

std::string Fmt5(double v, int p = 5) {
  std::ostringstream os;
  os << std::setprecision(p) << v;
  return os.str();
}

}  // namespace

ExactGap ComputeExactGap(const OptimizeModel& m, const std::vector<double>& x) {
  ExactGap e;
  const auto sim = m.Simulate(x, true);
  if (!sim->ok) {
    e.message = sim->message;
    return e;
  }
  e.shell = geometry::GenerateShell(m.ShellAt(x));
  geometry::GapOptions go;
  go.shell_side = true;
  // Report accuracy: 0.01 mm near the minimum, 0.2 mm elsewhere (never
  // optimistic); the global minimum itself is exact.
  go.tolerance_m = 1e-5;
  go.far_tolerance_m = 2e-4;
  e.gap = geometry::ComputeGap(m.meshes().pump, e.shell, sim->poses, go);
  e.ok = true;
  return e;
}

double MinGap(const DesignReport& d) {
  double g = kNaN;
  for (double v : d.cluster_gap_mm) g = std::isnan(g) ? v : std::min(g, v);
  return g;
}

CaseFile OptimisedCase(const OptimizeModel& m, const std::vector<double>& x,
                       const std::string& shell_mesh_name) {
  CaseFile c = m.study().base();
  for (const auto& kv : m.KeysAt(x)) ApplyKeyValue(c, kv);
  const auto dir = std::filesystem::absolute(m.study().base().path()).parent_path();
  for (const char* key : {"gas.map", "meshes.pump_unit", "motor.curve", "motor.map"}) {
    if (!c.Exists(key)) continue;
    std::string v;
    try {
      v = c.Get(key);
    } catch (const InputError&) {
      continue;
    }
    if (v.empty() || std::filesystem::path(v).is_absolute()) continue;
    if (std::filesystem::exists(dir / v))
      c.SetString(key, std::filesystem::weakly_canonical(dir / v).string());
  }
  if (c.Exists("meshes.shell")) {
    c.SetString("meshes.shell", shell_mesh_name);
    c.SetString("meshes.unit", "1 mm");
  }
  return c;
}

void AddConstraintsAtBounds(const optim::Problem& problem, optim::Result* res) {
  if (!res->active.empty() || res->g.empty()) return;
  for (std::size_t c = 0; c < problem.m() && c < res->g.size(); ++c) {
    const auto& con = problem.constraints()[c];
    for (int side = 0; side < 2; ++side) {
      const double bound = side == 0 ? con.lower : con.upper;
      if (!std::isfinite(bound) || std::abs(res->g[c] - bound) > 1e-2 * (1 + std::abs(bound)))
        continue;
      optim::ActiveConstraint a;
      a.index = c;
      a.name = con.name;
      a.at_lower = side == 0;
      a.value = res->g[c];
      a.bound = bound;
      a.sentence = "constraint '" + con.name + "' is at its " + (side == 0 ? "lower" : "upper") +
                   " bound (g = " + Fmt5(res->g[c], 5) + " " + con.unit + ", bound " +
                   Fmt5(bound, 5) + " " + con.unit +
                   "); the run did not converge, so no multiplier is given";
      res->active.push_back(a);
    }
  }
}

void ParetoOptions::Validate() const {
  if (kind != "gap" && kind != "force")
    throw InputError("optimize: --pareto '" + kind + "': expected gap or force");
  if (points < 2 || points > 50) throw InputError("optimize: --points must be in [2, 50]");
  if (range && !(range->first < range->second))
    throw InputError("optimize: --pareto-range: expected lo:hi with lo < hi");
}

ParetoSweep RunParetoSweep(const OptimizeModel& model, const optim::Problem& problem,
                           const optim::SolverOptions& so, const optim::Result& res,
                           const DesignReport& best, const ParetoOptions& options) {
  options.Validate();
  ParetoSweep out;
  const bool gap = options.kind == "gap";
  const int force_j = model.ConstraintIndex("shell_force_rms_N");
  if (options.range) {
    std::tie(out.eps_low, out.eps_high) = *options.range;
  } else if (gap) {
    out.eps_low = 0.5 * model.margin_m() * 1e3;
    out.eps_high = 2.0 * model.margin_m() * 1e3 + (model.margin_m() > 0 ? 0.0 : 4.0);
  } else {
    const double f = best.ok ? best.sim->Get("shell_force_rms_N") : kNaN;
    if (!std::isfinite(f))
      throw InputError("optimize: --pareto force needs the shell_force_rms_N response");
    out.eps_low = 0.7 * f;
    out.eps_high = f;
  }
  std::vector<double> eps;
  for (int k = 0; k < options.points; ++k)
    eps.push_back(out.eps_low + (out.eps_high - out.eps_low) * k / (options.points - 1));
  if (!gap) std::reverse(eps.begin(), eps.end());  // from the loose limit down: warm starts
  optim::Problem p = problem;
  std::vector<double> start = res.x;
  std::vector<std::vector<double>> objectives;
  for (std::size_t k = 0; k < eps.size(); ++k) {
    if (gap) {
      for (std::size_t j = 0; j < model.gap_constraint_names().size(); ++j)
        p.SetConstraintBounds(j, eps[k], optim::kInf);
    } else {
      p.SetConstraintBounds(static_cast<std::size_t>(force_j), -optim::kInf, eps[k]);
    }
    p.SetInitial(start);
    optim::SolverOptions sk = so;
    sk.checkpoint_path = so.checkpoint_path.string() + ".pareto" + std::to_string(k);
    if (!options.resume && std::filesystem::exists(sk.checkpoint_path))
      std::filesystem::remove(sk.checkpoint_path);
    if (options.progress) {
      std::ostringstream os;
      os << "Pareto point " << k + 1 << "/" << eps.size() << ": "
         << (gap ? "gap margin >= " : "transmitted force <= ") << Fmt5(eps[k], 4)
         << (gap ? " mm" : " N");
      options.progress(os.str());
    }
    ParetoDesign row;
    row.eps = eps[k];
    row.result = optim::Solve(p, sk);
    row.x = row.result.x;
    row.rep = model.Evaluate(row.x);
    if (row.result.feasible && row.rep.ok) start = row.x;
    const bool good = row.rep.ok && row.result.feasible &&
                      (optim::Converged(row.result.status) || row.result.x_is_best_feasible);
    const double second = !good ? kNaN
                          : gap ? MinGap(row.rep)
                                : row.rep.sim->Get("shell_force_rms_N");
    objectives.push_back({good ? row.rep.size : kNaN, second});
    out.designs.push_back(std::move(row));
  }
  out.front = optim::NonDominated(
      objectives,
      {optim::Sense::kMinimize, gap ? optim::Sense::kMaximize : optim::Sense::kMinimize});
  for (std::size_t k = 0; k < out.designs.size(); ++k) {
    const bool on = std::find(out.front.begin(), out.front.end(), k) != out.front.end();
    // Appended piece by piece: "P" + std::to_string(..) makes GCC 12 warn
    // falsely (-Wrestrict in the inlined string insert).
    std::string label = std::to_string(k + 1);
    label.insert(label.begin(), 'P');
    if (on) label += '*';
    out.designs[k].label = std::move(label);
  }
  return out;
}

}  // namespace sprung::study
