// Meshes of a case ([meshes] table) and the gap responses of a simulated event.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sprung/case_file.h"
#include "sprung/geometry/gap.h"
#include "sprung/geometry/mesh.h"
#include "sprung/simulation.h"

namespace sprung::study {

/// [meshes] pump_unit = "meshes/pump_unit.ply", shell = "meshes/shell.off",
/// unit = "mm" (length unit of the mesh files), safety_margin = "3 mm".
struct CaseMeshes {
  std::filesystem::path pump_path, shell_path;
  geometry::TriMesh pump;   ///< block frame B, m
  geometry::TriMesh shell;  ///< shell frame S, m
  double safety_margin_m = 0.0;
};

/// Reads and checks the meshes of a case (closed, oriented, pump inside the
/// shell). Returns nullopt if the case has no [meshes] table. Throws InputError.
/// With `pump_side_context`, also builds the pump-side gap context of the
/// meshes (GapContext(pump, shell, false)) into it and runs the inside check
/// from it (geometry::RequirePumpInsideShell(context, ...): the same checks,
/// from the distances the context computes anyway, about 0.08 -> 0.002 s on
/// the household meshes). `shell_side`: build the context of both sides
/// instead (GapContext(pump, shell, true), what `sprung gap` needs for its
/// shell gap map), the same inside check from it. The context uses the
/// disk cache of its per-mesh products in geometry::GapCacheDir() (gap.h;
/// SPRUNG_CACHE_DIR=off: none): identical results, a later study of the
/// same meshes builds it without the reference queries and reuses the
/// shell field's nodes.
std::optional<CaseMeshes> LoadCaseMeshes(
    const CaseFile& file, std::shared_ptr<const geometry::GapContext>* pump_side_context = nullptr,
    bool shell_side = false);

/// Scalar gap responses: gap_min_mm, gap_margin_mm (= min gap - safety
/// margin), gap_min_time_s and gap_<part>_mm for every labelled pump part.
std::vector<Response> GapResponses(const CaseMeshes& meshes, const geometry::GapResult& gap);

/// Names of GapResponses for these meshes (fixed for a case).
std::vector<std::string> GapResponseNames(const CaseMeshes& meshes);

}  // namespace sprung::study
