// `sprung simulate CASE`: one start/stop event with its report.
#include <chrono>
#include <cmath>
#include <ctime>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>

#include "format.h"
#include "commands.h"
#include "sprung/case_loader.h"
#include "sprung/equilibrium.h"
#include "sprung/errors.h"
#include "sprung/report/html_report.h"
#include "sprung/report/json_output.h"
#include "sprung/report/plot.h"
#include "sprung/report/table.h"
#include "sprung/simulation.h"

namespace sprung::app {

namespace {

using report::Cell;
using report::Plot;
using report::Series;

std::string Now() {
  const std::time_t t = std::time(nullptr);
  std::ostringstream os;
  os << std::put_time(std::gmtime(&t), "%Y-%m-%d %H:%M:%S UTC");
  return os.str();
}


nlohmann::json ModesJson(const ModalResult& modal) {
  nlohmann::json modes = nlohmann::json::array();
  for (const Mode& m : modal.modes) {
    nlohmann::json j;
    j["frequency_hz"] = m.frequency_hz;
    j["damping_ratio"] = m.damping_ratio;
    j["label"] = m.label;
    j["shape_x_y_z_m_roll_pitch_yaw_rad"] = std::vector<double>(m.shape.data(), m.shape.data() + 6);
    j["kinetic_energy_share"] =
        std::vector<double>(m.energy_share.begin(), m.energy_share.end());
    modes.push_back(j);
  }
  return modes;
}

void AddTimePlot(report::HtmlReport& html, const Model& model, const TimeSeries& ts,
                 const std::string& title, const std::string& ylabel,
                 const std::vector<std::pair<std::string, std::string>>& cols,
                 const std::string& caption) {
  Plot p;
  p.title = title;
  p.x_label = "time (s)";
  p.y_label = ylabel;
  const auto& t = ts["t_s"];
  for (const auto& [col, label] : cols) {
    if (ts.Find(col) < 0) continue;
    p.series.push_back(Series::Make(label, t, ts[col]));
  }
  if (p.series.empty()) return;
  p.vertical_markers.push_back({model.simulation().t_on, "motor on"});
  p.vertical_markers.push_back({model.simulation().t_off, "motor off"});
  html.AddFigure(report::RenderSvg(p), caption);
}

void WriteReport(const std::filesystem::path& path, const Model& model,
                 const SimulationResult& r, const ModalResult& modal,
                 const SimulationOptions& opt) {
  report::HtmlReport html("sprung simulate: " + model.name());
  html.SetProgramVersion("sprung " + Version());
  html.SetGeneratedAt(Now());
  html.AddSection("Summary");
  const Equilibrium& eq = r.equilibrium;
  std::vector<std::pair<std::string, Cell>> kv = {
      {"case file", model.source().string()},
      {"status", r.status + (r.message.empty() ? "" : ": " + r.message)},
      {"simulated time (s)", model.simulation().t_end},
      {"motor on / off (s)", Fmt(model.simulation().t_on) + " / " + Fmt(model.simulation().t_off)},
      {"static sag of the system CG (mm)", -eq.cg_displacement.z() * 1e3},
      {"integrator", ToString(opt.integrator.method) + ", rtol " + Fmt(opt.integrator.rtol)},
      {"steps / right-hand sides", std::to_string(r.stats.steps) + " / " +
                                       std::to_string(r.rhs_evals_total)},
      {"wall time (s)", r.wall_time_s}};
  html.AddKeyValues(kv);
  if (!r.ok) html.AddWarning("The simulation failed: " + r.message);

  html.AddSection("Model");
  std::string desc;
  for (const auto& e : model.elements()) desc += e->Describe() + "\n";
  html.AddPreformatted(desc);

  html.AddSection("Static equilibrium and suspension modes");
  html.AddParagraph(
      "Static equilibrium under gravity with the crank at its initial angle; modes of the "
      "suspension linearised about it with the crank locked (6 rigid-body modes of the pump "
      "unit).");
  html.AddKeyValues({{"block origin r_x (mm)", eq.r.x() * 1e3},
                     {"block origin r_y (mm)", eq.r.y() * 1e3},
                     {"block origin r_z (mm)", eq.r.z() * 1e3},
                     {"rotation roll (mrad)", eq.phi.x() * 1e3},
                     {"rotation pitch (mrad)", eq.phi.y() * 1e3},
                     {"rotation yaw (mrad)", eq.phi.z() * 1e3},
                     {"Newton iterations", static_cast<long long>(eq.iterations)},
                     {"residual (N, N m)", eq.residual}},
                    "Static equilibrium");
  report::Table mt;
  mt.columns = {"mode", "frequency_Hz", "damping_ratio", "dominant", "x", "y", "z", "roll", "pitch", "yaw"};
  for (std::size_t i = 0; i < modal.modes.size(); ++i) {
    const Mode& m = modal.modes[i];
    std::vector<Cell> row = {static_cast<long long>(i + 1), m.frequency_hz, m.damping_ratio,
                             m.label};
    for (double e : m.energy_share) row.push_back(e);
    mt.rows.push_back(row);
  }
  report::TableFormat tf;
  tf.caption = "Suspension modes (columns x..yaw: kinetic-energy share of each coordinate)";
  tf.significant_digits = 4;
  html.AddTable(mt, tf);

  if (r.ok) {
    html.AddSection("Scalar responses");
    report::Table rt;
    rt.columns = {"response", "value", "description"};
    for (const auto& x : r.responses) rt.rows.push_back({x.name, x.value, x.description});
    report::TableFormat rf;
    rf.significant_digits = 5;
    html.AddTable(rt, rf);
  }

  const TimeSeries& ts = r.series;
  if (ts.size() > 0) {
    html.AddSection("Time histories");
    AddTimePlot(html, model, ts, "Crank speed", "crank speed (rpm)",
                {{"crank_speed_rpm", "crank speed"}}, "Crank speed relative to the block.");
    AddTimePlot(html, model, ts, "Cylinder pressure", "pressure (bar)",
                {{"gas.p_cyl_bar", "p_cyl"}}, "Absolute cylinder pressure.");
    if (ts.Find("gas.volume_m3") >= 0) {
      // p-V diagram of the last revolutions before the stop (thermo mode).
      const auto& t = ts["t_s"];
      const auto& V = ts["gas.volume_m3"];
      const auto& pc = ts["gas.p_cyl_bar"];
      std::vector<double> vx, py;
      for (std::size_t i = 0; i < t.size(); ++i)
        if (t[i] > model.simulation().t_off - 0.1 && t[i] <= model.simulation().t_off) {
          vx.push_back(V[i] * 1e6);
          py.push_back(pc[i]);
        }
      Plot p;
      p.title = "p-V diagram (last 0.1 s before the stop)";
      p.x_label = "cylinder volume (cm3)";
      p.y_label = "cylinder pressure (bar)";
      p.series.push_back(Series::Make("cycle", vx, py));
      html.AddFigure(report::RenderSvg(p), "Indicator diagram of the thermo cylinder model.");
      AddTimePlot(html, model, ts, "Valve mass flows", "mass flow (kg/s)",
                  {{"gas.mdot_suction_kg_s", "suction"}, {"gas.mdot_discharge_kg_s", "discharge"}},
                  "Mass flow through the suction and discharge valves.");
      AddTimePlot(html, model, ts, "Plenum pressure", "pressure (bar)",
                  {{"gas.p_plenum_bar", "plenum"}}, "Discharge plenum pressure.");
    }
    AddTimePlot(html, model, ts, "Torques on the crank", "torque (N m)",
                {{"motor.torque_Nm", "motor"}, {"gas.torque_Nm", "gas"},
                 {"friction.torque_Nm", "friction"}},
                "Motor, gas and friction torque on the crank.");
    for (const auto& p : model.responses().points) {
      AddTimePlot(html, model, ts, "Displacement of " + p.name, "displacement (mm)",
                  {{p.name + "_d_x_mm", "x"}, {p.name + "_d_y_mm", "y"}, {p.name + "_d_z_mm", "z"}},
                  "Displacement of block point '" + p.name + "' (" +
                      Fmt(p.b.x() * 1e3) + ", " + Fmt(p.b.y() * 1e3) + ", " + Fmt(p.b.z() * 1e3) +
                      ") mm from its reference position, shell frame.");
    }
    AddTimePlot(html, model, ts, "Block rotation", "rotation (mrad)",
                {{"rot_roll_mrad", "roll"}, {"rot_pitch_mrad", "pitch"}, {"rot_yaw_mrad", "yaw"}},
                "Rotation vector of the block.");
    std::vector<std::pair<std::string, std::string>> springs;
    for (const auto& e : model.elements())
      if (e->type() == "spring") springs.push_back({e->name() + ".force_N", e->name()});
    AddTimePlot(html, model, ts, "Spring forces", "force (N)", springs,
                "Magnitude of each spring's total force on the block.");
    AddTimePlot(html, model, ts, "Force transmitted to the shell", "force (N)",
                {{"shell_force_x_N", "x"}, {"shell_force_y_N", "y"}, {"shell_force_z_N", "z"}},
                "Sum of spring, tube and stopper forces on the shell.");
  }
  html.Write(path);
}

}  // namespace

std::filesystem::path DefaultOutDir(const std::string& case_name) {
  return std::filesystem::path("results") / case_name;
}

int RunSimulate(const SimulateArgs& args, const GlobalOptions& global) {
  CaseSolverSettings solver;
  const auto model = LoadModel(args.case_path, &solver);
  SimulationOptions opt;
  opt.integrator = solver.integrator;
  if (!args.method.empty()) opt.integrator.method = ParseIntegratorMethod(args.method);
  if (args.rtol > 0) {
    opt.integrator.rtol = args.rtol;
    opt.integrator.atol_scale = args.rtol;
  }
  opt.time_series = true;
  opt.output_rate_hz = args.output_rate_hz;
  if (!global.quiet) {
    opt.progress = [](double t, double t_end) {
      std::cerr << "\rsimulate: t = " << std::fixed << std::setprecision(3) << t << " / "
                << t_end << " s" << std::flush;
    };
  }
  const auto out = args.out_dir.empty() ? DefaultOutDir(model->name()) : args.out_dir;
  const SimulationResult r = Simulate(*model, opt);
  if (!global.quiet) std::cerr << "\n";
  const ModalResult modal = ModalAnalysis(*model, r.equilibrium);

  // Time series: one CSV, units in the column names.
  if (r.series.size() > 0)
    report::WriteCsv(out / "timeseries.csv",
                     report::TableFromColumns(r.series.names, r.series.columns));
  // Scalar responses.
  nlohmann::json j;
  j["case"] = model->name();
  j["case_file"] = model->source().string();
  j["sprung_version"] = Version();
  j["status"] = r.status;
  j["message"] = r.message;
  j["solver"] = {{"method", ToString(opt.integrator.method)},
                 {"rtol", opt.integrator.rtol},
                 {"steps", r.stats.steps},
                 {"rhs_evaluations", r.rhs_evals_total},
                 {"wall_time_s", r.wall_time_s}};
  nlohmann::json resp = nlohmann::json::object(), descr = nlohmann::json::object();
  for (const auto& x : r.responses) {
    resp[x.name] = x.value;
    descr[x.name] = x.description;
  }
  j["responses"] = resp;
  j["descriptions"] = descr;
  report::WriteJson(out / "responses.json", j);
  // Equilibrium and modes.
  nlohmann::json e;
  const Equilibrium& eq = r.equilibrium;
  e["ok"] = eq.ok;
  e["message"] = eq.message;
  e["block_origin_m"] = {eq.r.x(), eq.r.y(), eq.r.z()};
  e["rotation_vector_rad"] = {eq.phi.x(), eq.phi.y(), eq.phi.z()};
  e["system_cg_displacement_m"] = {eq.cg_displacement.x(), eq.cg_displacement.y(),
                                   eq.cg_displacement.z()};
  e["static_sag_mm"] = -eq.cg_displacement.z() * 1e3;
  e["residual"] = eq.residual;
  e["modes"] = ModesJson(modal);
  e["modes_note"] = "crank locked at theta0; shapes about the block origin, (x, y, z) in m and (roll, pitch, yaw) in rad, normalised to max |entry| = 1";
  report::WriteJson(out / "equilibrium.json", e);
  if (!args.no_report) WriteReport(out / "report.html", *model, r, modal, opt);

  if (!global.quiet) {
    std::cerr << "simulate: " << model->name() << ": " << r.status;
    if (r.ok) {
      std::cerr << ", sag " << Fmt(-eq.cg_displacement.z() * 1e3) << " mm, modes";
      for (const auto& m : modal.modes) std::cerr << " " << Fmt(m.frequency_hz, 3);
      std::cerr << " Hz, " << r.stats.steps << " steps, " << Fmt(r.wall_time_s, 3) << " s";
    }
    std::cerr << "\nsimulate: wrote " << out.string() << "/{timeseries.csv, responses.json, "
              << "equilibrium.json" << (args.no_report ? "" : ", report.html") << "}\n";
  }
  if (!r.ok) {
    std::cerr << "sprung: simulation failed: " << r.message << "\n";
    return kExitRunFailed;
  }
  return kExitOk;
}

}  // namespace sprung::app
