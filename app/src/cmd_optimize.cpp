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

#include "commands.h"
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

namespace sprung::app {

using study::DesignReport;
using study::OptimizeModel;
using study::OptimizeSettings;
using study::ComputeExactGap;
using study::ExactGap;
using study::MinGap;
using study::WriteShellFile;

namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

report::TableFormat Caption(const std::string& text) {
  report::TableFormat f;
  f.caption = text;
  return f;
}

std::string Fmt(double v, int p = 5) {
  std::ostringstream os;
  os << std::setprecision(p) << v;
  return os.str();
}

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

using DesignRow = study::ParetoDesign;

std::string SizeLabel(const OptimizeModel& m) {
  return m.objective_name() + " (" + m.objective_unit() + ")";
}

// Table of designs: variables, size, smooth gap, responses.
report::Table DesignTable(const OptimizeModel& m, const std::vector<DesignRow>& rows, bool pareto) {
  report::Table t;
  t.columns = {"design"};
  if (pareto) t.columns.insert(t.columns.end(), {"eps", "status", "on_front"});
  for (const auto& v : m.variables()) t.columns.push_back(doe::ColumnName(v.name, v.unit));
  t.columns.push_back(m.objective_name() + "_" + m.objective_unit());
  t.columns.push_back("gap_smooth_min_mm");
  const std::vector<std::string> resp = {"spring_stress_max_MPa", "shell_force_rms_N",
                                         "stopper_force_max_N", "spring_force_max_N"};
  for (const auto& r : resp) t.columns.push_back(r);
  for (const auto& row : rows) {
    // The row is sized once and filled in place: growing it (push_back of
    // Cell temporaries) makes GCC 12 warn falsely (-Wmaybe-uninitialized on
    // the string alternative moved by the reallocation).
    std::vector<report::Cell> c(t.columns.size());
    std::size_t k = 0;
    c[k++] = row.label;
    if (pareto) {
      c[k++] = row.eps;
      c[k++] = std::string(optim::StatusName(row.result.status));
      c[k++] = std::string(row.label.find('*') != std::string::npos ? "yes" : "no");
    }
    for (double v : row.x) c[k++] = v;
    if (row.rep.ok) {
      c[k++] = row.rep.size;
      c[k++] = MinGap(row.rep);
    } else {
      k += 2;  // empty cells
    }
    for (const auto& r : resp) {
      const double v = row.rep.ok ? row.rep.sim->Get(r) : kNan;
      if (!std::isnan(v)) c[k] = v;
      ++k;
    }
    SPRUNG_ASSERT(k == c.size());
    t.rows.push_back(std::move(c));
  }
  return t;
}

void AddGapMap(report::HtmlReport& html, const ExactGap& e, const std::string& what,
               const geometry::ShellParams& s) {
  const geometry::GapMap map = geometry::ShellGapMap(
      e.shell, e.gap.shell.min_gap_m, 144, 60, Eigen::Vector2d(s.centre_m.x(), s.centre_m.y()));
  report::HeatMap hm;
  hm.title = "Minimum gap over the event, " + what;
  hm.x_label = "shell azimuth (deg)";
  hm.y_label = "height z (mm)";
  hm.cb_label = "gap (mm)";
  hm.palette = report::HeatMap::kRedToGreen;
  hm.x = map.azimuth_deg;
  hm.y = map.height_mm;
  hm.z = map.gap_mm;
  html.AddFigure(report::RenderSvg(hm),
                 "Exact minimum gap (mesh distance, all poses) of every point of the " + what +
                     " to the moving pump unit, against azimuth (0 = +x, cylinder head side) and "
                     "height. Minimum " +
                     Fmt(e.gap.min_gap_m * 1e3, 4) + " mm at t = " + Fmt(e.gap.min_time_s, 4) +
                     " s.");
}

// The optimised case (study::OptimisedCase) with a header line.
void WriteOptimisedCase(const OptimizeModel& m, const std::vector<double>& x,
                        const std::filesystem::path& path, const std::string& shell_mesh_name) {
  const CaseFile c = study::OptimisedCase(m, x, shell_mesh_name);
  std::string text = "# Optimised by sprung optimize " + Version() + " from " +
                     m.study().base().path().string() + "\n" + c.ToToml();
  WriteFileAtomic(path, text);
}

nlohmann::json DesignJson(const OptimizeModel& m, const std::vector<double>& x,
                          const DesignReport& d) {
  nlohmann::json j;
  j["variables"] = nlohmann::json::array();
  for (std::size_t i = 0; i < x.size(); ++i) {
    const auto& v = m.variables()[i];
    j["variables"].push_back({{"name", v.name},
                              {"key", v.key},
                              {"unit", v.unit},
                              {"value", x[i]},
                              {"low", v.low},
                              {"high", v.high},
                              {"initial", v.initial}});
  }
  j["ok"] = d.ok;
  if (!d.ok) j["message"] = d.message;
  j["size"] = {
      {"name", m.objective_name()}, {"unit", m.objective_unit()}, {"value", d.ok ? d.size : kNan}};
  j["shell_mm"] = {
      {"centre",
       {d.shell.centre_m.x() * 1e3, d.shell.centre_m.y() * 1e3, d.shell.centre_m.z() * 1e3}},
      {"a", d.shell.a_m * 1e3},
      {"b", d.shell.b_m * 1e3},
      {"c_lower", d.shell.c_lower_m * 1e3},
      {"c_upper", d.shell.c_upper_m * 1e3},
      {"exponent_xy", d.shell.exponent_xy},
      {"exponent_z_lower", d.shell.exponent_z_lower},
      {"exponent_z_upper", d.shell.exponent_z_upper}};
  if (d.ok) {
    j["gap_smooth_min_mm"] = MinGap(d);
    j["gap_estimate_min_mm"] = d.gap_estimate_mm;
    for (const auto& r : d.sim->responses) j["responses"][r.name] = r.value;
    if (!d.sim->frequencies_hz.empty()) j["frequencies_hz"] = d.sim->frequencies_hz;
  }
  return j;
}

report::Plot HistoryPlot(const optim::Result& r, const OptimizeModel& m) {
  report::Plot p;
  p.title = "Optimisation history";
  p.x_label = "iteration";
  p.y_label = SizeLabel(m);
  p.y2_label = "constraint violation (constraint units)";
  std::vector<double> it, f, v;
  for (const auto& h : r.history) {
    it.push_back(h.iteration);
    f.push_back(h.f);
    v.push_back(h.violation);
  }
  p.series.push_back(report::Series::Make("objective", it, f, report::Series::kLinesPoints));
  p.series.push_back(report::Series::Make("violation", it, v, report::Series::kLinesPoints, 2));
  return p;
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
              << (base.ok ? Fmt(base.size) : std::string("failed: " + base.message))
              << ", smooth gap " << (base.ok ? Fmt(MinGap(base), 4) : "-") << " mm, margin "
              << Fmt(model.margin_m() * 1e3, 4) << " mm\n";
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

  // optimum.json
  nlohmann::json j;
  j["case"] = model.study().case_name();
  j["program"] = "sprung " + Version();
  j["solver"] = res.solver;
  j["status"] = optim::StatusName(res.status);
  j["message"] = res.message;
  j["converged"] = optim::Converged(res.status);
  j["feasible"] = res.feasible;
  j["x_is_best_feasible"] = res.x_is_best_feasible;
  j["objective"] = {
      {"name", model.objective_name()}, {"unit", model.objective_unit()}, {"value", res.f}};
  j["base_design"] = DesignJson(model, x0, base);
  j["optimum"] = DesignJson(model, res.x, best);
  j["margin_mm"] = model.margin_m() * 1e3;
  j["constraints"] = nlohmann::json::array();
  for (std::size_t c = 0; c < problem.m(); ++c) {
    const auto& con = problem.constraints()[c];
    nlohmann::json cj = {
        {"name", con.name}, {"unit", con.unit}, {"value", c < res.g.size() ? res.g[c] : kNan}};
    if (std::isfinite(con.lower)) cj["lower"] = con.lower;
    if (std::isfinite(con.upper)) cj["upper"] = con.upper;
    if (c < res.lambda.size()) cj["multiplier"] = res.lambda[c];
    j["constraints"].push_back(cj);
  }
  j["active"] = nlohmann::json::array();
  for (const auto& a : res.active) j["active"].push_back(a.sentence);
  j["counts"] = {{"iterations", res.n_iterations},
                 {"evaluations", res.n_evaluations},
                 {"model_calls", res.n_model_calls},
                 {"replayed", res.n_replayed},
                 {"failed_evaluations", res.n_failed_evaluations},
                 {"simulations", model.simulations()}};
  if (!res.failures.empty()) j["failures"] = res.failures;
  j["elapsed_s"] = res.elapsed_s;
  j["wall_time_s"] = std::chrono::duration<double>(Clock::now() - t0).count();
  j["size_change_percent"] =
      base.ok && best.ok ? 100.0 * (best.size - base.size) / base.size : kNan;
  if (exact.ok) {
    j["exact_gap"] = {{"min_gap_mm", exact.gap.min_gap_m * 1e3},
                      {"time_s", exact.gap.min_time_s},
                      {"margin_left_mm", (exact.gap.min_gap_m - model.margin_m()) * 1e3},
                      {"shell_triangles", exact.shell.faces.size()}};
  } else {
    j["exact_gap"] = {{"error", exact.message}};
  }
  if (!sweep.empty()) {
    j["pareto"] = {{"kind", args.pareto},
                   {"range", {pareto_lo, pareto_hi}},
                   {"points", nlohmann::json::array()}};
    for (std::size_t k = 0; k < sweep.size(); ++k) {
      auto pj = DesignJson(model, sweep[k].x, sweep[k].rep);
      pj["label"] = sweep[k].label;
      pj["eps"] = sweep[k].eps;
      pj["status"] = optim::StatusName(sweep[k].result.status);
      pj["feasible"] = sweep[k].result.feasible;
      pj["on_front"] = std::find(front.begin(), front.end(), k) != front.end();
      j["pareto"]["points"].push_back(pj);
    }
  }
  j["files"] = {"optimum.json",      "case_optimum.toml", "shell_optimum.toml",
                "shell_optimum.off", "shell_optimum.ply", "shell_gap.vtk",
                "pump_gap.vtk",      "history.csv",       "report.html"};

  // Tables of designs.
  std::vector<DesignRow> main_rows(2);
  main_rows[0].label = "base";
  main_rows[0].x = x0;
  main_rows[0].rep = base;
  main_rows[1].label = "optimum";
  main_rows[1].x = res.x;
  main_rows[1].rep = best;
  const report::Table designs = DesignTable(model, main_rows, false);
  report::WriteCsv(out / "designs.csv", designs);
  report::Table pareto_table;
  if (!sweep.empty()) {
    pareto_table = DesignTable(model, sweep, true);
    report::WriteCsv(out / "pareto.csv", pareto_table);
    report::WriteXlsx(out / "pareto.xlsx", {{"pareto", pareto_table}, {"designs", designs}});
  }

  if (!args.no_report) {
    report::HtmlReport html("sprung optimize: " + model.study().case_name());
    html.SetProgramVersion("sprung " + Version());
    html.AddSection("Result");
    html.AddKeyValues(
        {{"status", std::string(optim::StatusName(res.status))},
         {"message", res.message},
         {"solver", res.solver},
         {SizeLabel(model) + ", base", base.ok ? report::Cell(base.size) : report::Cell()},
         {SizeLabel(model) + ", optimum", best.ok ? report::Cell(best.size) : report::Cell()},
         {"gap margin required (mm)", model.margin_m() * 1e3},
         {"smooth gap at the optimum (mm)", best.ok ? report::Cell(MinGap(best)) : report::Cell()},
         {"exact mesh gap at the optimum (mm)",
          exact.ok ? report::Cell(exact.gap.min_gap_m * 1e3) : report::Cell()},
         {"iterations", static_cast<long long>(res.n_iterations)},
         {"evaluations (replayed, failed)", std::to_string(res.n_evaluations) + " (" +
                                                std::to_string(res.n_replayed) + ", " +
                                                std::to_string(res.n_failed_evaluations) + ")"},
         {"simulations", static_cast<long long>(model.simulations())},
         {"elapsed (s)", res.elapsed_s}});
    if (!res.feasible) html.AddWarning("The design returned is not feasible: " + res.message);
    if (exact.ok && exact.gap.min_gap_m < model.margin_m() - 0.05e-3)
      html.AddWarning("The exact mesh gap " + Fmt(exact.gap.min_gap_m * 1e3, 4) +
                      " mm is below the margin by more than 0.05 mm: the smooth gap estimate is "
                      "optimistic for this shell (refine the envelope point bins).");
    html.AddSubsection("Active constraints");
    if (res.active.empty()) html.AddParagraph("No constraint or bound is active.");
    for (const auto& a : res.active) html.AddParagraph(a.sentence);
    html.AddParagraph(
        "The gap constraints are soft minima (KS aggregation) of the smooth distance "
        "estimates of the pump-unit points in one direction sector of the shell; "
        "its multiplier is the shell size (" +
        model.objective_unit() + ") that one more millimetre of gap in that sector costs.");
    html.AddSubsection("Designs");
    html.AddTable(designs, Caption("Base and optimal design: variables, size and responses"));
    report::Table ct;
    ct.columns = {"constraint", "value", "lower", "upper", "unit", "multiplier"};
    for (std::size_t c = 0; c < problem.m(); ++c) {
      const auto& con = problem.constraints()[c];
      ct.rows.push_back({con.name, c < res.g.size() ? report::Cell(res.g[c]) : report::Cell(),
                         std::isfinite(con.lower) ? report::Cell(con.lower) : report::Cell(),
                         std::isfinite(con.upper) ? report::Cell(con.upper) : report::Cell(),
                         con.unit,
                         c < res.lambda.size() ? report::Cell(res.lambda[c]) : report::Cell()});
    }
    html.AddTable(ct, Caption("Constraints at the optimum"));
    html.AddSection("History");
    html.AddFigure(report::RenderSvg(HistoryPlot(res, model)),
                   "Objective and constraint violation per iteration.");
    if (exact.ok) {
      html.AddSection("Gap map of the optimal shell");
      AddGapMap(html, exact, "optimal shell", shell_opt);
    }
    if (!sweep.empty()) {
      const bool gap = args.pareto == "gap";
      html.AddSection(gap ? "Pareto front: gap margin against shell size"
                          : "Pareto front: transmitted force against shell size");
      report::Plot pp;
      pp.title = gap ? "Shell size against the gap margin"
                     : "Shell size against the steady transmitted force";
      pp.x_label = gap ? "smooth minimum gap (mm)" : "shell_force_rms_N (N)";
      pp.y_label = SizeLabel(model);
      pp.legend_position = "outside right top";
      std::vector<double> fx, fy;
      for (std::size_t k : front) {
        fx.push_back(gap ? MinGap(sweep[k].rep) : sweep[k].rep.sim->Get("shell_force_rms_N"));
        fy.push_back(sweep[k].rep.size);
      }
      std::vector<std::size_t> order(fx.size());
      for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
      std::sort(order.begin(), order.end(),
                [&](std::size_t a, std::size_t b) { return fx[a] < fx[b]; });
      std::vector<double> sx, sy;
      for (auto i : order) {
        sx.push_back(fx[i]);
        sy.push_back(fy[i]);
      }
      pp.series.push_back(report::Series::Make("front", sx, sy, report::Series::kLines));
      for (std::size_t k = 0; k < sweep.size(); ++k) {
        if (!sweep[k].rep.ok) continue;
        const double xv = gap ? MinGap(sweep[k].rep) : sweep[k].rep.sim->Get("shell_force_rms_N");
        pp.series.push_back(
            report::Series::Make(sweep[k].label + (sweep[k].result.feasible ? "" : " (infeasible)"),
                                 {xv}, {sweep[k].rep.size}, report::Series::kPoints));
      }
      html.AddFigure(report::RenderSvg(pp),
                     "Epsilon-constraint sweep with " + res.solver +
                         ": each point P<k> is the smallest shell with " +
                         (gap ? "every gap constraint >= eps" : "the transmitted force <= eps") +
                         "; * marks the non-dominated designs.");
      html.AddTable(pareto_table, Caption("Designs of the sweep (also pareto.csv, pareto.xlsx)"));
      // Gap map of the selected design.
      std::size_t sel = front.empty() ? 0 : front[front.size() / 2];
      if (args.select >= 1 && static_cast<std::size_t>(args.select) <= sweep.size())
        sel = args.select - 1;
      if (sel < sweep.size() && sweep[sel].rep.ok) {
        const ExactGap eg = ComputeExactGap(model, sweep[sel].x);
        if (eg.ok) {
          html.AddSubsection("Gap map of design " + sweep[sel].label);
          AddGapMap(html, eg, "shell of design " + sweep[sel].label, model.ShellAt(sweep[sel].x));
          geometry::WriteGapVtk(
              out / ("pareto_" + sweep[sel].label.substr(0, sweep[sel].label.find('*')) +
                     "_shell_gap.vtk"),
              eg.shell, eg.gap.shell);
        }
      }
    }
    html.AddParagraph(
        "Files: optimum.json, case_optimum.toml (run `sprung gap case_optimum.toml` to "
        "check), shell_optimum.toml/.off/.ply, shell_gap.vtk, pump_gap.vtk, history.csv, "
        "designs.csv" +
        std::string(sweep.empty() ? "" : ", pareto.csv, pareto.xlsx") + ".");
    html.Write(out / "report.html");
  }
  report::WriteJson(out / "optimum.json", j);

  if (!global.quiet)
    std::cerr << "optimize: " << SizeLabel(model) << " " << (base.ok ? Fmt(base.size) : "-")
              << " -> " << (best.ok ? Fmt(best.size) : "-") << ", exact gap "
              << (exact.ok ? Fmt(exact.gap.min_gap_m * 1e3, 4) : "-") << " mm, " << res.n_iterations
              << " iterations, " << res.n_evaluations << " evaluations, " << model.simulations()
              << " simulations, " << Fmt(res.elapsed_s, 3) << " s; wrote " << out.string() << "\n";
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
    for (std::size_t c = 0; c < names.size(); ++c) pts[r][c] = ok[r] ? cols[c][r] : kNan;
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
