#include "sprung/study/gap_eval.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "sprung/errors.h"

namespace sprung::study {

namespace {
std::string Slug(const std::string& s) {
  std::string out;
  for (char c : s) out += std::isalnum(static_cast<unsigned char>(c)) ? static_cast<char>(std::tolower(c)) : '_';
  return out;
}
}  // namespace

std::optional<CaseMeshes> LoadCaseMeshes(const CaseFile& file,
                                         std::shared_ptr<const geometry::GapContext>* pump_side_context,
                                         bool shell_side) {
  const auto node = file.Root().OptionalTable("meshes");
  if (!node) return std::nullopt;
  CaseMeshes m;
  m.pump_path = node->Path("pump_unit");
  m.shell_path = node->Path("shell");
  const double scale = node->Scalar("unit", "m", 1e-3);  // metres per file unit
  m.safety_margin_m = node->ScalarInRange("safety_margin", "m", 0.0, 0.1, 0.0);
  node->CheckAllKeysUsed();
  // The parsed meshes from their disk cache when it holds these files'
  // bytes (mesh.h: the same meshes, bit for bit, without parsing).
  const std::filesystem::path mesh_cache = geometry::MeshReadCacheDir();
  m.pump = geometry::ReadMeshCached(m.pump_path, scale, mesh_cache);
  m.shell = geometry::ReadMeshCached(m.shell_path, scale, mesh_cache);
  geometry::RequireValid(m.pump, m.pump_path.string(), /*allow_component_overlap=*/true);
  geometry::RequireValid(m.shell, m.shell_path.string());
  if (pump_side_context) {
    // With the disk cache of the context's per-mesh products (gap.h: the
    // vertices' reference gaps, the shell field's nodes of earlier studies
    // of these meshes; identical results, only the time differs).
    auto ctx = std::make_shared<const geometry::GapContext>(m.pump, m.shell, shell_side, geometry::GapCacheDir());
    geometry::RequirePumpInsideShell(*ctx, m.pump_path.string(), m.shell_path.string());
    *pump_side_context = std::move(ctx);
  } else {
    geometry::RequirePumpInsideShell(m.pump, m.pump_path.string(), m.shell, m.shell_path.string());
  }
  return m;
}

std::vector<std::string> GapResponseNames(const CaseMeshes& meshes) {
  std::vector<std::string> names = {"gap_min_mm", "gap_margin_mm", "gap_min_time_s"};
  for (const auto& l : meshes.pump.label_names) names.push_back("gap_" + Slug(l) + "_mm");
  return names;
}

std::vector<Response> GapResponses(const CaseMeshes& meshes, const geometry::GapResult& gap) {
  std::vector<Response> r;
  r.push_back({"gap_min_mm", gap.min_gap_m * 1e3,
               "minimum gap between the moving pump unit and the shell over the event, mm"});
  r.push_back({"gap_margin_mm", (gap.min_gap_m - meshes.safety_margin_m) * 1e3,
               "minimum gap minus the safety margin (negative: margin violated), mm"});
  r.push_back({"gap_min_time_s", gap.min_time_s, "time of the minimum gap, s"});
  const auto& pump = meshes.pump;
  // Every part's minimum in one pass over the vertices (the same values as
  // a pass per part: each part's minimum over its vertices in vertex order).
  std::vector<double> part_min(pump.label_names.size(), std::numeric_limits<double>::quiet_NaN());
  const std::size_t labelled = std::min(pump.vertex_labels.size(), gap.pump.min_gap_m.size());
  for (std::size_t v = 0; v < labelled; ++v) {
    const int l = pump.vertex_labels[v];
    if (l < 0 || static_cast<std::size_t>(l) >= part_min.size()) continue;
    double& g = part_min[l];
    g = std::isnan(g) ? gap.pump.min_gap_m[v] : std::min(g, gap.pump.min_gap_m[v]);
  }
  for (std::size_t l = 0; l < pump.label_names.size(); ++l) {
    const double g = part_min[l];
    r.push_back({"gap_" + Slug(pump.label_names[l]) + "_mm", g * 1e3,
                 "minimum gap of the pump part '" + pump.label_names[l] + "' to the shell, mm"});
  }
  return r;
}

}  // namespace sprung::study
