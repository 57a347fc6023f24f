// The files of `sprung gap` (report_gap.h).
#include "format.h"
#include "report_gap.h"

#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "commands.h"
#include "sprung/geometry/export.h"
#include "sprung/report/html_report.h"
#include "sprung/report/json_output.h"
#include "sprung/report/plot.h"
#include "sprung/report/table.h"

namespace sprung::app {

namespace {
}  // namespace

void WriteGapReport(const study::CaseGapResult& r, const study::CaseGapOptions& options,
                    const std::filesystem::path& out, bool quiet) {
  const auto& meshes = r.meshes;
  const auto& gap = r.gap;
  const auto& env = r.envelope;
  const auto& env_off = r.envelope_offset;
  const auto& map = r.map;
  const auto& responses = r.responses;
  const double t_gap = r.gap_s, t_env = r.envelopes_s;
  // Exports for ParaView.
  geometry::WriteGapVtk(out / "shell_gap.vtk", meshes.shell, gap.shell);
  geometry::WriteGapVtk(out / "pump_gap.vtk", meshes.pump, gap.pump);
  geometry::WriteVtkPolyData(out / "envelope.vtk", env.mesh, {});
  geometry::WriteVtkPolyData(out / "envelope_offset.vtk", env_off.mesh, {});
  geometry::WriteGapMapCsv(out / "gap_map.csv", map);

  nlohmann::json j;
  j["case"] = r.case_name;
  j["poses"] = r.poses;
  j["fast_path"] = !options.brute_force;
  j["min_gap_mm"] = gap.min_gap_m * 1e3;
  j["min_time_s"] = gap.min_time_s;
  j["safety_margin_mm"] = meshes.safety_margin_m * 1e3;
  j["penetration"] = gap.penetration;
  j["min_point_shell_mm"] = {gap.min_point_shell.x() * 1e3, gap.min_point_shell.y() * 1e3,
                             gap.min_point_shell.z() * 1e3};
  j["min_point_pump_block_frame_mm"] = {gap.min_point_pump_b.x() * 1e3,
                                        gap.min_point_pump_b.y() * 1e3,
                                        gap.min_point_pump_b.z() * 1e3};
  for (const auto& r : responses) j["responses"][r.name] = r.value;
  j["regions"] = nlohmann::json::array();
  for (const auto& r : gap.pump.regions)
    j["regions"].push_back({{"name", r.name}, {"min_gap_mm", r.min_gap_m * 1e3},
                            {"time_s", r.time_s}, {"vertices", r.vertex_count}});
  j["timing_s"] = {{"meshes", r.meshes_s}, {"gap", t_gap}, {"envelopes", t_env}, {"simulation", r.simulation_s}};
  j["envelope"] = {{"method", options.envelope},
                   {"representative_poses", env.representatives.size()},
                   {"pose_tolerance_mm", env.pose_tolerance_m * 1e3},
                   {"offset_mm", env.offset_m * 1e3}};
  report::WriteJson(out / "gap.json", j);

  // Report.
  report::HtmlReport html("sprung gap: " + r.case_name);
  html.SetProgramVersion("sprung " + Version());
  html.AddSection("Summary");
  html.AddKeyValues({{"minimum gap (mm)", gap.min_gap_m * 1e3},
                     {"at time (s)", gap.min_time_s},
                     {"safety margin (mm)", meshes.safety_margin_m * 1e3},
                     {"margin left (mm)", (gap.min_gap_m - meshes.safety_margin_m) * 1e3},
                     {"pump-unit mesh", meshes.pump_path.string() + " (" +
                                            std::to_string(meshes.pump.faces.size()) + " triangles)"},
                     {"shell mesh", meshes.shell_path.string() + " (" +
                                        std::to_string(meshes.shell.faces.size()) + " triangles)"},
                     {"poses", static_cast<long long>(r.poses)},
                     {"meshes: read, checks, gap context (s)", r.meshes_s},
                     {"gap computation (s)", t_gap},
                     {"envelopes (s)", t_env}});
  if (gap.penetration)
    html.AddWarning("The pump unit penetrates the shell: the minimum gap is negative.");
  else if (gap.min_gap_m < meshes.safety_margin_m)
    html.AddWarning("The safety margin is violated: minimum gap " + Fmt(gap.min_gap_m * 1e3) +
                    " mm < margin " + Fmt(meshes.safety_margin_m * 1e3) + " mm.");
  html.AddSection("Critical regions");
  report::Table rt;
  rt.columns = {"rank", "region (pump unit)", "min_gap_mm", "time_s", "vertices"};
  int rank = 0;
  for (const auto& r : gap.pump.regions)
    rt.rows.push_back({static_cast<long long>(++rank), r.name, r.min_gap_m * 1e3, r.time_s,
                       static_cast<long long>(r.vertex_count)});
  html.AddTable(rt, "Regions of small gap on the pump unit, smallest first");
  report::Table rs;
  rs.columns = {"rank", "region (shell)", "min_gap_mm", "time_s", "vertices"};
  rank = 0;
  for (const auto& r : gap.shell.regions)
    rs.rows.push_back({static_cast<long long>(++rank), r.name, r.min_gap_m * 1e3, r.time_s,
                       static_cast<long long>(r.vertex_count)});
  html.AddTable(rs, "Regions of small gap on the shell, smallest first");
  report::Table pt;
  pt.columns = {"response", "value"};
  for (const auto& r : responses) pt.rows.push_back({r.name, r.value});
  html.AddTable(pt, "Gap responses");

  html.AddSection("Gap map of the shell");
  report::HeatMap hm;
  hm.title = "Minimum gap over the event";
  hm.x_label = "shell azimuth (deg)";
  hm.y_label = "height z (mm)";
  hm.cb_label = "gap (mm)";
  hm.x = map.azimuth_deg;
  hm.y = map.height_mm;
  hm.z = map.gap_mm;
  html.AddFigure(report::RenderSvg(hm),
                 "Minimum gap of every shell point to the moving pump unit, against azimuth "
                 "(atan2(y, x), 0 = +x, the cylinder head side) and height.");
  html.AddParagraph("Open shell_gap.vtk, pump_gap.vtk, envelope.vtk and envelope_offset.vtk in "
                    "ParaView (point data min_gap_mm and time_of_min_gap_s).");
  html.Write(out / "report.html");

  if (!quiet)
    std::cerr << "gap: minimum gap " << Fmt(gap.min_gap_m * 1e3) << " mm at t = "
              << Fmt(gap.min_time_s) << " s (margin " << Fmt(meshes.safety_margin_m * 1e3)
              << " mm); gap " << Fmt(t_gap, 3) << " s, envelopes " << Fmt(t_env, 3)
              << " s; wrote " << out.string() << "\n";
}

}  // namespace sprung::app
