// The files of `sprung compare`: metrics.csv, compare.json and report.html
// (overlays, residuals, coverage, where the model fails, metrics, history).
#pragma once

#include <filesystem>
#include <vector>

#include "sprung/validate/compare.h"
#include "sprung/validate/compare_history.h"

namespace sprung::app {

/// Writes the compare files of `result` into `out`; `history` holds the rows
/// of this measurement, the current run last.
void WriteCompareReport(const validate::CompareResult& result,
                        const std::vector<validate::HistoryRow>& history,
                        const std::filesystem::path& out);

}  // namespace sprung::app
