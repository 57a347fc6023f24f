// `sprung sweep CASE --factors SHEET`: a design of experiments over case keys,
// run in parallel (TBB) or distributed (MPI / shards), streamed to a results
// table that survives a crash, analysed for sensitivity, reported in HTML/XLSX.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <ctime>
#include <iomanip>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <numeric>
#include <sstream>

#include "format.h"
#include "commands.h"
#include "report_sweep.h"
#include "sprung/study/study.h"
#include "sprung/study/sweep_design.h"
#include "sprung/csv.h"
#include "sprung/doe/factors.h"
#include "sprung/doe/runner.h"
#include "sprung/doe/samplers.h"
#include "sprung/doe/sensitivity.h"
#include "sprung/errors.h"
#include "sprung/report/html_report.h"
#include "sprung/report/json_output.h"
#include "sprung/report/plot.h"
#include "sprung/report/table.h"
#include "sprung/units.h"

namespace sprung::app {

using study::CaseStudy;

namespace {

using report::Cell;

// Responses analysed by default (issue 5's example study), when present.
const std::vector<std::string> kDefaultReportResponses = {
    "sensor_start_pp_x_mm", "sensor_start_pp_y_mm", "sensor_stop_pp_x_mm",
    "sensor_stop_pp_y_mm",  "spring_stress_max_MPa", "shell_force_rms_N",
    "gap_min_mm"};

// True when started by mpirun with more than one rank (Open MPI sets
// OMPI_COMM_WORLD_SIZE, PMI-based launchers PMI_SIZE).
bool UnderMpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"}) {
    const char* s = std::getenv(v);
    if (s && std::atoi(s) > 1) return true;
  }
  return false;
}


}  // namespace

int RunSweep(const SweepArgs& args, const GlobalOptions& global) {
  if (args.factors.empty() == args.design.empty())
    throw InputError("sweep: give exactly one of --factors SHEET or --design SHEET");
  const CaseStudy study(args.case_path, !args.no_gap);
  const auto out = args.out_dir.empty() ? DefaultOutDir(study.case_name()) / "sweep" : args.out_dir;
  doe::DesignOptions sampling;
  sampling.sampler = args.sampler;
  sampling.runs = args.runs;
  sampling.levels = args.levels;
  sampling.seed = args.seed;
  const study::SweepDesign sd =
      study::MakeSweepDesign(study, args.factors, args.design, args.sheet, sampling);
  const doe::ValueDesign& design = sd.design;
  const doe::UnitDesign& unit_design = sd.unit_design;
  const doe::EvaluateFn evaluate = study::SweepEvaluator(study, design);

  doe::RunnerOptions ro;
  ro.table_path = out / "results.csv";
  ro.response_names = study.response_names();
  ro.threads = args.threads;
  ro.retry_failed = args.retry_failed;
  ro.progress_to_stderr = !global.quiet;
  if (!args.shard.empty()) {
    const doe::Shard shard = doe::ParseShard(args.shard);
    ro.run_ids = doe::ShardRunIds(design.run_ids, shard);
    ro.table_path = out / ("results.part" + std::to_string(shard.index + 1) + "of" +
                           std::to_string(shard.count) + ".csv");
  }
  const bool mpi = UnderMpi() && doe::MpiAvailable();
  std::filesystem::create_directories(out);
  if (!mpi) {
    // Record the design (for the report and for reproducibility).
    report::Table dt;
    dt.columns = {"run_id"};
    for (std::size_t i = 0; i < design.names.size(); ++i)
      dt.columns.push_back(doe::ColumnName(design.names[i], design.units[i]));
    for (std::size_t k = 0; k < design.size(); ++k) {
      std::vector<Cell> row = {static_cast<long long>(design.run_ids[k])};
      for (const auto& v : design.rows[k])
        row.push_back(v.is_text() ? Cell(v.text) : Cell(v.value));
      dt.rows.push_back(row);
    }
    report::WriteCsv(out / "design.csv", dt);
  }
  const doe::RunSummary summary = mpi ? doe::RunMpi(design, evaluate, ro)
                                      : doe::RunSweep(design, evaluate, ro);
  if (mpi) doe::MpiFinalize();
  if (!summary.is_master) return kExitOk;

  nlohmann::json meta;
  meta["case"] = study.case_name();
  meta["case_file"] = study.base().path().string();
  meta["sprung_version"] = Version();
  meta["sampler"] = args.design.empty() ? args.sampler : "design sheet";
  meta["seed"] = args.seed;
  meta["runs"] = summary.total;
  meta["ok"] = summary.ok;
  meta["failed"] = summary.failed;
  meta["resumed"] = summary.resumed;
  meta["elapsed_s"] = summary.elapsed_s;
  meta["factors"] = nlohmann::json::array();
  for (std::size_t i = 0; i < design.names.size(); ++i)
    meta["factors"].push_back({{"name", design.names[i]}, {"key", design.keys[i]}, {"unit", design.units[i]}});
  report::WriteJson(out / (args.shard.empty() ? "sweep.json" : "sweep." + std::to_string(doe::ParseShard(args.shard).index + 1) + ".json"), meta);

  if (args.shard.empty()) {
    const doe::ResultsTable table = doe::ReadResultsTable(summary.table_path);
    // XLSX of the whole table for Excel users (numbers as numbers).
    {
      report::Table xt;
      xt.columns = table.columns;
      for (const auto& cells : table.cells) {
        std::vector<Cell> row;
        for (const auto& c : cells) {
          double d;
          if (doe::ParseNumber(c, false, &d)) row.push_back(d);
          else row.push_back(c);
        }
        row.resize(xt.columns.size());
        xt.rows.push_back(row);
      }
      report::WriteXlsx(out / "results.xlsx", {{"results", xt}});
    }
    std::vector<std::string> analysed;
    const auto& wanted = args.report_responses.empty() ? kDefaultReportResponses : args.report_responses;
    for (const auto& r : wanted)
      if (table.Find(r) >= 0) analysed.push_back(r);
    if (!args.no_report)
      WriteSweepReport(out, study.case_name(), args, design, unit_design, table, analysed, summary);
  }
  if (!global.quiet)
    std::cerr << "sweep: " << summary.total << " runs (" << summary.ok << " ok, "
              << summary.failed << " failed, " << summary.resumed << " resumed) in "
              << Fmt(summary.elapsed_s, 3) << " s; wrote " << out.string() << "\n";
  return summary.failed > 0 ? kExitRunFailed : kExitOk;
}

int RunMerge(const MergeArgs& args, const GlobalOptions& global) {
  if (args.parts.empty()) throw InputError("merge: give the part tables to merge");
  const doe::MergeReport r = doe::MergeTables(args.parts, args.out);
  if (!global.quiet) {
    std::cerr << "merge: " << r.rows << " rows written to " << args.out.string() << ", "
              << r.duplicates << " duplicates, " << r.conflicts.size() << " conflicts, "
              << r.missing.size() << " missing run ids\n";
  }
  return r.missing.empty() ? kExitOk : kExitRunFailed;
}

}  // namespace sprung::app
