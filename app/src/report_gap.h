// The files of `sprung gap`: shell_gap.vtk, pump_gap.vtk, envelope.vtk,
// envelope_offset.vtk, gap_map.csv, gap.json and report.html, and the
// one-line summary on stderr.
#pragma once

#include <filesystem>

#include "sprung/study/case_gap.h"

namespace sprung::app {

void WriteGapReport(const study::CaseGapResult& result, const study::CaseGapOptions& options,
                    const std::filesystem::path& out, bool quiet);

}  // namespace sprung::app
