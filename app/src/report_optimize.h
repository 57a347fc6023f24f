// The files of `sprung optimize`: optimum.json, designs.csv, pareto.csv/.xlsx
// and report.html (result, active constraints, designs, constraints,
// history, gap maps, Pareto front).
#pragma once

#include <chrono>
#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "sprung/report/html_report.h"
#include "sprung/optim/problem.h"
#include "sprung/optim/solver.h"
#include "sprung/study/optimize_problem.h"
#include "sprung/study/optimize_run.h"

namespace sprung::app {

using DesignRow = study::ParetoDesign;

/// What RunOptimize computed, for its files.
struct OptimizeOutcome {
  const study::OptimizeModel& model;
  const optim::Problem& problem;
  const optim::Result& res;
  const std::vector<double>& x0;       ///< the base design
  const study::DesignReport& base;
  const study::DesignReport& best;
  const study::ExactGap& exact;        ///< of the optimum
  const geometry::ShellParams& shell_opt;
  const std::vector<DesignRow>& sweep;  ///< Pareto designs (empty: no sweep)
  const std::vector<std::size_t>& front;
  double pareto_lo, pareto_hi;         ///< eps range, mm or N
  double wall_time_s;                  ///< s
};

/// A table format with a caption.
report::TableFormat Caption(const std::string& text);

/// case_optimum.toml: study::OptimisedCase with a header line naming the program and the case.
void WriteOptimisedCase(const study::OptimizeModel& m, const std::vector<double>& x,
                        const std::filesystem::path& path, const std::string& shell_mesh_name);

/// "shell_volume (L)".
std::string SizeLabel(const study::OptimizeModel& model);

/// The content of optimum.json.
nlohmann::json OptimumJson(const OptimizeArgs& args, const OptimizeOutcome& outcome);

/// designs.csv, pareto.csv/.xlsx (with a sweep) and report.html (unless --no-report).
void WriteOptimizeReport(const OptimizeArgs& args, const OptimizeOutcome& outcome,
                         const std::filesystem::path& out);

}  // namespace sprung::app
