// Shared checks of the study-mode gap (GapOptions::all_vertices = false)
// against a brute-force result of the same meshes and poses.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <vector>

#include "sprung/geometry/gap.h"
#include "sprung/geometry/mesh.h"

namespace gap_check {

/// Per vertex: never optimistic; within `tol` (m) for every vertex whose exact
/// minimum is within `band` (m) of `global_min`; per part (vertex label, the
/// whole mesh when unlabelled): the part minimum within `tol`. Returns the
/// number of vertices within the band.
inline int ExpectStudyGuarantees(const sprung::geometry::TriMesh& mesh,
                                 const sprung::geometry::VertexGaps& study,
                                 const sprung::geometry::VertexGaps& brute, double global_min,
                                 double tol, double band) {
  const std::size_t n = mesh.vertices.size();
  EXPECT_EQ(study.min_gap_m.size(), n);
  EXPECT_EQ(brute.min_gap_m.size(), n);
  const int parts = mesh.HasLabels() ? static_cast<int>(mesh.label_names.size()) + 1 : 1;
  auto part_of = [&](std::size_t i) {
    return mesh.HasLabels() && mesh.vertex_labels[i] >= 0 ? mesh.vertex_labels[i] + 1 : 0;
  };
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> part_study(parts, inf), part_brute(parts, inf);
  int in_band = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double s = study.min_gap_m[i], b = brute.min_gap_m[i];
    EXPECT_LE(s, b + 1e-12) << "optimistic at vertex " << i;
    if (b <= global_min + band) {
      ++in_band;
      EXPECT_GE(s, b - tol - 1e-12) << "vertex " << i << " within the band: " << s << " vs " << b;
    }
    part_study[part_of(i)] = std::min(part_study[part_of(i)], s);
    part_brute[part_of(i)] = std::min(part_brute[part_of(i)], b);
  }
  for (int p = 0; p < parts; ++p) {
    if (part_brute[p] == inf) continue;
    EXPECT_LE(part_study[p], part_brute[p] + 1e-12) << "part " << p;
    EXPECT_GE(part_study[p], part_brute[p] - tol - 1e-12) << "part " << p;
  }
  return in_band;
}

}  // namespace gap_check
