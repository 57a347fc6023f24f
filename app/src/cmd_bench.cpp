// Test-bench commands: `sprung synth` (a section 9 file as a bench would write
// it, from the model: validate::SynthesizeCase) and `sprung compare` (model
// against a measurement: validate::CompareCase, its history
// validate::AppendCompareHistory, the files report_compare.h).
#include <ctime>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "format.h"
#include "commands.h"
#include "report_compare.h"
#include "sprung/case_loader.h"
#include "sprung/validate/compare.h"
#include "sprung/validate/compare_history.h"
#include "sprung/validate/measurement.h"
#include "sprung/validate/synth_case.h"

namespace sprung::app {

namespace {


std::string NowUtc() {
  const std::time_t t = std::time(nullptr);
  std::ostringstream os;
  os << std::put_time(std::gmtime(&t), "%Y-%m-%dT%H:%M:%SZ");
  return os.str();
}

}  // namespace

int RunSynth(const SynthArgs& args, const GlobalOptions& global) {
  const CaseFile file = CaseFile::Load(ResolveCasePath(args.case_path));
  const auto probe = BuildModel(file);
  const double fs = args.sample_rate_hz > 0 ? args.sample_rate_hz : probe->sensor().sample_rate_hz;
  const validate::Measurement m = validate::SynthesizeCase(file, args);
  const auto out = args.out.empty() ? DefaultOutDir(probe->name()) / "synthetic_bench.csv" : args.out;
  validate::WriteMeasurement(out, m);
  if (!global.quiet) {
    std::cerr << "synth: wrote " << out.string() << " (" << m.size() << " samples at " << fs
              << " Hz, seed " << args.seed << ", trigger offset " << args.trigger_offset_s
              << " s, chain " << args.chain << (args.clean ? ", clean" : "") << ")\n";
    for (const auto& n : m.notes) std::cerr << "synth: note: " << n << "\n";
  }
  return kExitOk;
}

int RunCompare(const CompareArgs& args, const GlobalOptions& global) {
  validate::Measurement meas = validate::ReadMeasurement(args.measured, {});
  const CaseFile file = CaseFile::Load(ResolveCasePath(args.case_path));
  validate::CompareOptions co;
  co.align = !args.no_align;
  const validate::CompareResult r = validate::CompareCase(file, std::move(meas), co);
  const auto out = args.out_dir.empty() ? DefaultOutDir(r.case_name) / "compare" : args.out_dir;
  // History per case and measurement file: one row per compare run, labelled by what changed.
  const std::string measurement = r.measurement.source.filename().string();
  const validate::HistoryRow row = validate::AppendCompareHistory(
      out, r.compared_case, r.model_revision, measurement, r.mean_nrmse, NowUtc());
  WriteCompareReport(r, validate::HistoryOf(validate::ReadCompareHistory(out), measurement), out);
  if (!global.quiet) {
    for (const auto& n : r.record_notes) std::cerr << "compare: " << n << "\n";
    const auto& al = r.alignment;
    std::cerr << "compare: mean NRMSE " << Fmt(r.mean_nrmse, 3) << ", trigger offset "
              << (al.ok ? Fmt(al.offset_s * 1e3, 4) + " ms" : al.message) << "; revision "
              << r.model_revision << " (" << row.change << "); wrote " << out.string() << "\n";
  }
  return kExitOk;
}

}  // namespace sprung::app
