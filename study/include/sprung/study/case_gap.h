// `sprung gap` as a library call: a case with meshes simulated (poses
// recorded), the minimum gap of the moving pump unit to the shell (exact, fast
// path or brute force), the movement envelope and its offset by the safety
// margin, the shell gap map and the gap responses. The files (VTK, CSV, JSON,
// report) are written by the caller.
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "sprung/case_file.h"
#include "sprung/geometry/envelope.h"
#include "sprung/geometry/export.h"
#include "sprung/geometry/gap.h"
#include "sprung/simulation.h"
#include "sprung/study/gap_eval.h"

namespace sprung::study {

struct CaseGapOptions {
  bool brute_force = false;          ///< every pose and vertex (reference), not the fast path
  std::string envelope = "extrude";  ///< "extrude" or "wrap" (CGAL alpha wrap)
  int map_azimuth_bins = 144;        ///< gap map cells around the shell
  int map_height_bins = 60;          ///< gap map cells along z
  /// Threads of the gap and the envelopes (a TBB arena; 0: all cores). The
  /// results do not depend on it (geometry::ComputeGap is deterministic for
  /// any thread count).
  std::size_t threads = 0;
  /// Progress lines ("simulating <case>..."); may be empty.
  std::function<void(std::string_view)> progress;
  void Validate() const;  ///< throws InputError
};

struct CaseGapResult {
  bool ok = false;      ///< false: the simulation failed (`message` says why)
  std::string message;
  std::string case_name;
  CaseMeshes meshes;
  std::size_t poses = 0;            ///< poses of the event
  geometry::GapResult gap;
  geometry::EnvelopeResult envelope;         ///< of the pump unit over the event
  geometry::EnvelopeResult envelope_offset;  ///< the same, offset by the safety margin
  geometry::GapMap map;                      ///< minimum gap over the shell (azimuth x height)
  std::vector<Response> responses;           ///< GapResponses
  double meshes_s = 0;  ///< wall time of reading, checking and the gap context, s
  double gap_s = 0, envelopes_s = 0, simulation_s = 0;  ///< wall times, s
};

/// Runs the gap study of `file`. Throws InputError for a case without a
/// [meshes] table, bad meshes or bad options; a failed simulation is a result
/// with ok = false.
CaseGapResult ComputeCaseGap(const CaseFile& file, const CaseGapOptions& options = {});

}  // namespace sprung::study
