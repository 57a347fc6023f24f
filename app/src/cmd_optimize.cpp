// `sprung optimize CASE --variables SHEET`: smallest parametric shell (inner
// volume or steel mass) and suspension design subject to a gap margin to the
// moving pump unit, spring stress, transmitted force, suspension frequencies
// and stopper contact; optional epsilon-constraint Pareto sweeps.
// `sprung pareto TABLE.csv --objectives a:min,b:max`: non-dominated set of a
// DoE results table.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "format.h"
#include "commands.h"
#include "report_optimize.h"
#include "sprung/study/optimize_problem.h"
#include "sprung/study/optimize_run.h"
#include "sprung/atomic_file.h"
#include "sprung/doe/runner.h"
#include "sprung/errors.h"
#include "sprung/geometry/export.h"
#include "sprung/geometry/meshgen.h"
#include "sprung/optim/pareto.h"
#include "sprung/optim/solver.h"
#include "sprung/report/html_report.h"
#include "sprung/report/json_output.h"
#include "sprung/report/plot.h"
#include "sprung/report/table.h"
#include "sprung/units.h"
#include "sprung/constants.h"

namespace sprung::app {

using study::DesignReport;
using study::OptimizeModel;
using study::OptimizeSettings;
using study::ComputeExactGap;
using study::ExactGap;
using study::MinGap;
using study::WriteShellFile;

namespace {

using sprung::kNaN;


// "3mm" -> "3 mm" (ParseQuantity wants a blank between number and unit).
std::string SpaceUnit(std::string s) {
  for (std::size_t i = 1; i < s.size(); ++i)
    if (std::isalpha(static_cast<unsigned char>(s[i])) &&
        (std::isdigit(static_cast<unsigned char>(s[i - 1])) || s[i - 1] == '.') &&
        !(s[i] == 'e' && i + 1 < s.size() &&
          (std::isdigit(static_cast<unsigned char>(s[i + 1])) || s[i + 1] == '-' ||
           s[i + 1] == '+'))) {
      s.insert(i, " ");
      break;
    }
  return s;
}

double ParseOption(const std::string& option, const std::string& text, const std::string& unit) {
  try {
    return ParseQuantity(SpaceUnit(text), unit).si_values.at(0);
  } catch (const std::exception& e) {
    throw InputError("optimize: " + option + " '" + text + "': " + e.what());
  }
}

std::pair<double, double> ParseRange(const std::string& option, const std::string& text) {
  const auto colon = text.find(':');
  double lo, hi;
  if (colon == std::string::npos || !doe::ParseNumber(text.substr(0, colon), false, &lo) ||
      !doe::ParseNumber(text.substr(colon + 1), false, &hi) || !(lo < hi))
    throw InputError(option + " '" + text + "': expected lo:hi with lo < hi, e.g. 5:40");
  return {lo, hi};
}

optim::SolverOptions MakeSolverOptions(const OptimizeArgs& args) {
  optim::SolverOptions so;
  if (args.solver == "ipopt") {
    so.solver = optim::SolverOptions::Solver::kIpopt;
  } else if (args.solver.rfind("nlopt:", 0) == 0) {
    so.solver = optim::SolverOptions::Solver::kNlopt;
    so.algorithm = args.solver.substr(6);
  } else {
    throw InputError(
        "optimize: --solver '" + args.solver +
        "': expected ipopt or nlopt:<ALGORITHM> (e.g. nlopt:LD_SLSQP, nlopt:LN_COBYLA)");
  }
  so.tol = args.tol;
  so.constraint_tol = 1e-3;  // mm, MPa, N, Hz: 1 um of gap, far below the gap model accuracy
  so.max_iterations = args.max_iterations;
  so.max_evaluations = args.max_evaluations;
  so.time_budget_s = args.time_budget_s;
  so.resume = true;
  so.Validate();
  return so;
}

}  // namespace

int RunOptimize(const OptimizeArgs& args, const GlobalOptions& global) {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  OptimizeSettings st;
  if (args.objective == "volume")
    st.size_kind = geometry::ShellSizeKind::kVolume;
  else if (args.objective == "mass")
    st.size_kind = geometry::ShellSizeKind::kMass;
  else
    throw InputError("optimize: --objective '" + args.objective + "': expected volume or mass");
  if (!args.margin.empty()) st.margin_m = ParseOption("--margin", args.margin, "m");
  if (!args.max_stress.empty())
    st.max_stress_pa =
        ParseOption("--max-stress",
                    args.max_stress +
                        (args.max_stress.find_first_of("aAPp") == std::string::npos ? " MPa" : ""),
                    "Pa");
  if (!args.max_force.empty())
    st.max_force_n = ParseOption(
        "--max-force", args.max_force + (args.max_force.find('N') == std::string::npos ? " N" : ""),
        "N");
  if (!args.freq_window.empty()) {
    const auto [lo, hi] = ParseRange("--freq-window", args.freq_window);
    st.freq_lo_hz = lo;
    st.freq_hi_hz = hi;
  }
  st.no_stopper_contact = args.no_stopper_contact;
  st.gap_aggregate = args.gap_aggregate;
  st.fd_relative_step = args.fd_step;
  st.sim_rtol = args.sim_rtol;
  st.threads = args.threads;
  study::ParetoOptions pareto;
  if (!args.pareto.empty()) {
    pareto.kind = args.pareto;
    pareto.points = args.pareto_points;
    if (!args.pareto_range.empty()) pareto.range = ParseRange("--pareto-range", args.pareto_range);
    pareto.Validate();
  }
  if (args.pareto == "force" && std::isnan(st.max_force_n))
    st.max_force_n = 1e9;  // inactive, swept later
  optim::SolverOptions so = MakeSolverOptions(args);  // validates the solver name early

  if (!global.quiet)
    std::cerr << "optimize: loading " << args.case_path.string() << " (base simulation)...\n";
  const OptimizeModel model(args.case_path, args.shell, args.variables, st);
  const auto out =
      args.out_dir.empty() ? DefaultOutDir(model.study().case_name()) / "optimize" : args.out_dir;
  std::filesystem::create_directories(out);
  optim::Problem problem = model.MakeProblem();

  so.checkpoint_path = args.checkpoint.empty() ? out / "checkpoint.json" : args.checkpoint;
  if (!args.resume && std::filesystem::exists(so.checkpoint_path))
    std::filesystem::remove(so.checkpoint_path);
  if (!global.quiet)
    so.log = [](const std::string& line) { std::cerr << "optimize: " << line << "\n"; };

  // Baseline (the case's own design).
  const std::vector<double> x0 = problem.InitialPoint();
  const DesignReport base = model.Evaluate(x0);
  if (!global.quiet) {
    std::cerr << "optimize: " << model.variables().size() << " variables, " << problem.m()
              << " constraints; base design " << SizeLabel(model) << " = "
              << (base.ok ? Fmt5(base.size) : std::string("failed: " + base.message))
              << ", smooth gap " << (base.ok ? Fmt5(MinGap(base), 4) : "-") << " mm, margin "
              << Fmt5(model.margin_m() * 1e3, 4) << " mm\n";
  }

  optim::Result res = optim::Solve(problem, so);
  // Not converged (time budget, iteration limit): no multipliers, but say
  // which constraints hold the design.
  study::AddConstraintsAtBounds(problem, &res);
  const DesignReport best = model.Evaluate(res.x);
  if (!global.quiet)
    std::cerr << "optimize: " << optim::StatusName(res.status) << ": " << res.message << "\n";

  // Exact check of the optimum with the mesh gap, exports.
  const geometry::ShellParams shell_opt = model.ShellAt(res.x);
  const ExactGap exact = ComputeExactGap(model, res.x);
  geometry::WriteMesh(out / "shell_optimum.off",
                      exact.ok ? exact.shell : geometry::GenerateShell(shell_opt), 1e3);
  geometry::WriteMesh(out / "shell_optimum.ply",
                      exact.ok ? exact.shell : geometry::GenerateShell(shell_opt), 1e3);
  WriteShellFile(out / "shell_optimum.toml", shell_opt, model.wall());
  if (exact.ok) {
    geometry::WriteGapVtk(out / "shell_gap.vtk", exact.shell, exact.gap.shell);
    geometry::WriteGapVtk(out / "pump_gap.vtk", model.meshes().pump, exact.gap.pump);
  }
  WriteOptimisedCase(model, res.x, out / "case_optimum.toml", "shell_optimum.off");

  report::Table hist;
  hist.columns = {"iteration", "evaluations", "objective_" + model.objective_unit(), "violation",
                  "elapsed_s"};
  for (const auto& h : res.history)
    hist.rows.push_back({static_cast<long long>(h.iteration),
                         static_cast<long long>(h.n_evaluations), h.f, h.violation, h.elapsed_s});
  report::WriteCsv(out / "history.csv", hist);

  // Pareto sweep.
  std::vector<DesignRow> sweep;
  std::vector<std::size_t> front;
  double pareto_lo = 0, pareto_hi = 0;
  if (!args.pareto.empty()) {
    pareto.resume = args.resume;
    if (!global.quiet)
      pareto.progress = [](const std::string& line) { std::cerr << "optimize: " << line << "\n"; };
    study::ParetoSweep ps = study::RunParetoSweep(model, problem, so, res, best, pareto);
    sweep = std::move(ps.designs);
    front = std::move(ps.front);
    pareto_lo = ps.eps_low;
    pareto_hi = ps.eps_high;
  }

  // optimum.json, the tables and the report.
  const OptimizeOutcome outcome{model, problem, res, x0, base, best, exact, shell_opt, sweep, front,
                                pareto_lo, pareto_hi,
                                std::chrono::duration<double>(Clock::now() - t0).count()};
  const nlohmann::json j = OptimumJson(args, outcome);
  WriteOptimizeReport(args, outcome, out);

  report::WriteJson(out / "optimum.json", j);

  if (!global.quiet)
    std::cerr << "optimize: " << SizeLabel(model) << " " << (base.ok ? Fmt5(base.size) : "-")
              << " -> " << (best.ok ? Fmt5(best.size) : "-") << ", exact gap "
              << (exact.ok ? Fmt5(exact.gap.min_gap_m * 1e3, 4) : "-") << " mm, " << res.n_iterations
              << " iterations, " << res.n_evaluations << " evaluations, " << model.simulations()
              << " simulations, " << Fmt5(res.elapsed_s, 3) << " s; wrote " << out.string() << "\n";
  // 0: converged (or stopped by the time budget) with a feasible design.
  const bool ok = res.feasible && best.ok &&
                  (optim::Converged(res.status) || res.status == optim::Status::kTimeBudgetReached);
  return ok ? kExitOk : kExitRunFailed;
}

int RunPareto(const ParetoArgs& args, const GlobalOptions& global) {
  const doe::ResultsTable t = doe::ReadResultsTable(args.table);
  std::vector<std::string> names;
  std::vector<optim::Sense> senses;
  std::stringstream ss(args.objectives);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const auto colon = item.rfind(':');
    const std::string name = item.substr(0, colon);
    const std::string sense = colon == std::string::npos ? "min" : item.substr(colon + 1);
    if (name.empty() || (sense != "min" && sense != "max"))
      throw InputError("pareto: --objectives item '" + item +
                       "': expected column:min or column:max");
    if (t.Find(name) < 0) (void)t.Numbers(name);  // throws naming the file and the columns
    names.push_back(name);
    senses.push_back(sense == "min" ? optim::Sense::kMinimize : optim::Sense::kMaximize);
  }
  if (names.empty())
    throw InputError("pareto: --objectives is empty; e.g. shell_force_rms_N:min,gap_min_mm:max");
  std::vector<std::vector<double>> cols;
  for (const auto& n : names) cols.push_back(t.Numbers(n));
  const auto ok = t.Ok();
  std::vector<std::vector<double>> pts(t.cells.size(), std::vector<double>(names.size()));
  for (std::size_t r = 0; r < pts.size(); ++r)
    for (std::size_t c = 0; c < names.size(); ++c) pts[r][c] = ok[r] ? cols[c][r] : kNaN;
  const auto front = optim::NonDominated(pts, senses);
  const auto out = args.out_dir.empty() ? args.table.parent_path() / "pareto" : args.out_dir;

  report::Table ft;
  ft.columns = t.columns;
  for (std::size_t r : front) {
    std::vector<report::Cell> row;
    for (const auto& cell : t.cells[r]) {
      double v = 0.0;
      if (!cell.empty() && doe::ParseNumber(cell, false, &v))
        row.push_back(v);
      else
        row.push_back(cell);
    }
    ft.rows.push_back(std::move(row));
  }
  report::WriteCsv(out / "pareto_front.csv", ft);
  report::WriteXlsx(out / "pareto_front.xlsx", {{"front", ft}});

  report::HtmlReport html("sprung pareto: " + args.table.filename().string());
  html.SetProgramVersion("sprung " + Version());
  html.AddSection("Non-dominated designs");
  std::string obj;
  for (std::size_t c = 0; c < names.size(); ++c)
    obj +=
        (c ? ", " : "") + names[c] + (senses[c] == optim::Sense::kMinimize ? " (min)" : " (max)");
  std::size_t n_ok = 0;
  for (bool b : ok) n_ok += b;
  html.AddKeyValues(
      {{"table", args.table.string()},
       {"objectives", obj},
       {"rows (ok)", std::to_string(t.cells.size()) + " (" + std::to_string(n_ok) + ")"},
       {"non-dominated", static_cast<long long>(front.size())}});
  if (names.size() == 2) {
    report::Plot p;
    p.title = "Non-dominated set";
    p.x_label = names[0];
    p.y_label = names[1];
    std::vector<double> ax, ay, fx, fy;
    for (std::size_t r = 0; r < pts.size(); ++r) {
      ax.push_back(pts[r][0]);
      ay.push_back(pts[r][1]);
    }
    std::vector<std::size_t> sorted = front;
    std::sort(sorted.begin(), sorted.end(),
              [&](std::size_t a, std::size_t b) { return pts[a][0] < pts[b][0]; });
    for (std::size_t r : sorted) {
      fx.push_back(pts[r][0]);
      fy.push_back(pts[r][1]);
    }
    p.series.push_back(report::Series::Make("all runs", ax, ay, report::Series::kPoints));
    p.series.push_back(report::Series::Make("non-dominated", fx, fy, report::Series::kLinesPoints));
    html.AddFigure(report::RenderSvg(p), "All ok runs and the non-dominated set.");
  } else {
    report::ScatterMatrix sm;
    sm.title = "Objectives";
    sm.names = names;
    sm.columns = cols;
    sm.highlight = front;
    sm.highlight_label = "non-dominated";
    html.AddFigure(report::RenderSvg(sm), "Pairs of objectives; the non-dominated runs in red.");
  }
  html.AddTable(ft, Caption("Non-dominated runs (also pareto_front.csv, pareto_front.xlsx)"));
  html.Write(out / "report.html");
  if (!global.quiet)
    std::cerr << "pareto: " << front.size() << " non-dominated of " << n_ok << " ok runs; wrote "
              << out.string() << "\n";
  return kExitOk;
}

}  // namespace sprung::app
