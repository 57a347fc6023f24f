// Exports that open in ParaView (VTK legacy PolyData) and the 2D shell gap map.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "sprung/geometry/gap.h"
#include "sprung/geometry/mesh.h"

namespace sprung::geometry {

/// A per-vertex scalar array (name carries the unit, e.g. "min_gap_mm").
struct PointArray {
  std::string name;
  std::vector<double> values;
};

/// Writes a VTK legacy PolyData file (.vtk, ASCII) with point data.
/// Coordinates are written in mm (scale 1e3) by default. If the mesh has
/// labels, an int array "part_label" is added. Atomic.
void WriteVtkPolyData(const std::filesystem::path& path, const TriMesh& mesh,
                      const std::vector<PointArray>& arrays, double scale = 1e3);

/// Writes the mesh with "min_gap_mm" and "time_of_min_gap_s" point data.
void WriteGapVtk(const std::filesystem::path& path, const TriMesh& mesh, const VertexGaps& gaps);

/// Gap of the shell vertices resampled on a regular (azimuth, height) grid.
/// Azimuth = atan2(y - cy, x - cx) in degrees in [-180, 180), height = z in mm.
struct GapMap {
  std::vector<double> azimuth_deg;  ///< n_azimuth cell centres
  std::vector<double> height_mm;    ///< n_height cell centres
  /// gap_mm[ih * n_azimuth + ia], mm, linear interpolation on the shell
  /// triangles (projected to (azimuth, z)); NaN where the grid point is not
  /// covered (above/below the shell's vertical range).
  std::vector<double> gap_mm;
};

/// @param shell shell mesh (S, m); gap_m per shell vertex, m
/// @param axis_xy_m centre of the azimuth axis (x, y), m
GapMap ShellGapMap(const TriMesh& shell, const std::vector<double>& gap_m, int n_azimuth,
                   int n_height, const Eigen::Vector2d& axis_xy_m = Eigen::Vector2d::Zero());

/// CSV: azimuth_deg,height_mm,gap_mm rows. Atomic.
void WriteGapMapCsv(const std::filesystem::path& path, const GapMap& map);

}  // namespace sprung::geometry
