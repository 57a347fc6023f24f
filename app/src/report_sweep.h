// The report of `sprung sweep`: report.html (histograms, scatter matrix,
// main effects, sensitivity charts and tables, best and worst runs) and the
// sensitivity files (sensitivity.csv/json).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "commands.h"
#include "sprung/doe/factors.h"
#include "sprung/doe/runner.h"
#include "sprung/doe/samplers.h"

namespace sprung::app {

void WriteSweepReport(const std::filesystem::path& out, const std::string& case_name,
                      const SweepArgs& args, const doe::ValueDesign& design,
                      const doe::UnitDesign& unit_design, const doe::ResultsTable& table,
                      const std::vector<std::string>& analysed, const doe::RunSummary& summary);

}  // namespace sprung::app
