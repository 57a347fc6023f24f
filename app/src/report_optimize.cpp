// The files of `sprung optimize` (report_optimize.h).
#include "format.h"
#include "report_optimize.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

#include "sprung/atomic_file.h"
#include "sprung/doe/factors.h"
#include "sprung/doe/runner.h"
#include "sprung/errors.h"
#include "sprung/geometry/export.h"
#include "sprung/optim/pareto.h"
#include "sprung/report/html_report.h"
#include "sprung/report/json_output.h"
#include "sprung/report/plot.h"
#include "sprung/report/table.h"
#include "sprung/constants.h"

namespace sprung::app {

using study::DesignReport;
using study::ExactGap;
using study::MinGap;
using study::OptimizeModel;

namespace {

using sprung::kNaN;



using DesignRow = study::ParetoDesign;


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
      const double v = row.rep.ok ? row.rep.sim->Get(r) : kNaN;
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
                     Fmt5(e.gap.min_gap_m * 1e3, 4) + " mm at t = " + Fmt5(e.gap.min_time_s, 4) +
                     " s.");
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
      {"name", m.objective_name()}, {"unit", m.objective_unit()}, {"value", d.ok ? d.size : kNaN}};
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

report::TableFormat Caption(const std::string& text) {
  report::TableFormat f;
  f.caption = text;
  return f;
}

// The optimised case (study::OptimisedCase) with a header line.
void WriteOptimisedCase(const OptimizeModel& m, const std::vector<double>& x,
                        const std::filesystem::path& path, const std::string& shell_mesh_name) {
  const CaseFile c = study::OptimisedCase(m, x, shell_mesh_name);
  std::string text = "# Optimised by sprung optimize " + Version() + " from " +
                     m.study().base().path().string() + "\n" + c.ToToml();
  WriteFileAtomic(path, text);
}

std::string SizeLabel(const OptimizeModel& m) {
  return m.objective_name() + " (" + m.objective_unit() + ")";
}

nlohmann::json OptimumJson(const OptimizeArgs& args, const OptimizeOutcome& o) {
  const OptimizeModel& model = o.model;
  const optim::Problem& problem = o.problem;
  const optim::Result& res = o.res;
  const std::vector<double>& x0 = o.x0;
  const DesignReport& base = o.base;
  const DesignReport& best = o.best;
  const ExactGap& exact = o.exact;
  const std::vector<DesignRow>& sweep = o.sweep;
  const std::vector<std::size_t>& front = o.front;
  const double pareto_lo = o.pareto_lo, pareto_hi = o.pareto_hi;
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
        {"name", con.name}, {"unit", con.unit}, {"value", c < res.g.size() ? res.g[c] : kNaN}};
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
  j["wall_time_s"] = o.wall_time_s;
  j["size_change_percent"] =
      base.ok && best.ok ? 100.0 * (best.size - base.size) / base.size : kNaN;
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

  return j;
}

void WriteOptimizeReport(const OptimizeArgs& args, const OptimizeOutcome& o,
                         const std::filesystem::path& out) {
  const OptimizeModel& model = o.model;
  const optim::Problem& problem = o.problem;
  const optim::Result& res = o.res;
  const std::vector<double>& x0 = o.x0;
  const DesignReport& base = o.base;
  const DesignReport& best = o.best;
  const ExactGap& exact = o.exact;
  const geometry::ShellParams& shell_opt = o.shell_opt;
  const std::vector<DesignRow>& sweep = o.sweep;
  const std::vector<std::size_t>& front = o.front;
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
      html.AddWarning("The exact mesh gap " + Fmt5(exact.gap.min_gap_m * 1e3, 4) +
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
  }}

}  // namespace sprung::app
