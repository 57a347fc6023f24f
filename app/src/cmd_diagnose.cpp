// `sprung diagnose`: which effect is missing? Every candidate of the library
// (validate/candidates.h) is added to the case in turn, its 1-3 parameters
// fitted (jointly with optional calibration keys) on training samples, scored
// on held-out samples and by information criteria with the effective sample
// size of the noise, checked for plausibility, and compared with placebos.
// Candidates run in parallel (TBB); the result does not depend on the thread
// count (each fit is independent and deterministic).
#include <chrono>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "format.h"
#include "commands.h"
#include "report_diagnose.h"
#include "fit_args.h"
#include "sprung/study/diagnose_run.h"
#include "sprung/validate/fit.h"
#include "sprung/atomic_file.h"
#include "sprung/errors.h"
#include "sprung/force_element.h"
#include "sprung/case_loader.h"
#include "sprung/report/html_report.h"
#include "sprung/report/json_output.h"
#include "sprung/report/plot.h"
#include "sprung/report/table.h"
#include "sprung/units.h"
#include "sprung/validate/candidates.h"
#include "sprung/validate/diagnose.h"
#include "sprung/validate/localize.h"
#include "sprung/validate/signals.h"

namespace sprung::app {

using validate::FitOutcome;
using validate::FitSetup;
using validate::PrepareFit;
using validate::Residuals;

namespace {

using report::Cell;


using study::CandidateRun;

}  // namespace

int RunEffects(const std::string& case_path, const GlobalOptions& /*global*/) {
  if (case_path.empty()) {
    std::cout << validate::FormatEffectListing(nullptr);
    return kExitOk;
  }
  const CaseFile base = CaseFile::Load(ResolveCasePath(case_path));
  std::cout << validate::FormatEffectListing(&base);
  return kExitOk;
}

int RunDiagnose(const DiagnoseArgs& args, const GlobalOptions& global) {
  const auto t_start = std::chrono::steady_clock::now();
  const FitSetup setup = PrepareFit(args.case_path, args.measured, FitSetupOptionsFrom(args));
  const auto out =
      args.out_dir.empty() ? DefaultOutDir(setup.case_name) / "diagnose" : args.out_dir;
  std::filesystem::create_directories(out);
  if (!global.quiet)
    for (const auto& n : setup.record_notes) std::cerr << "diagnose: " << n << "\n";
  study::DiagnoseRunOptions ro;
  ro.calibrate = args.calibrate;
  ro.candidates = SplitCommaList(args.candidates);
  ro.max_evaluations = args.max_evaluations;
  ro.max_iterations = args.max_iterations;
  if (!global.quiet)
    ro.progress = [](const std::string& line) { std::cerr << "diagnose: " << line << "\n"; };
  const study::DiagnoseRun d = study::RunDiagnosis(setup, ro);
  // The "add it" path: the case with every accepted effect.
  std::string add_case;
  if (d.case_with_effects) {
    const auto p = out / (setup.case_name + "-with-" + d.effects_label + ".toml");
    WriteFileAtomic(p, "# sprung diagnose: the case with " + d.effects_label + " added\n" +
                           d.case_with_effects->ToToml());
    add_case = p.string();
  }
  const double secs =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();

  WriteDiagnoseReport(args, setup, d, add_case, secs, out);
  if (!global.quiet) {
    std::cerr << "diagnose: " << d.sentence << "\n";
    if (!d.add_text.empty()) std::cerr << "diagnose: add to the case:\n" << d.add_text;
    std::cerr << "diagnose: wrote " << out.string() << " (" << Fmt(secs, 3) << " s)\n";
  }
  return kExitOk;
}

}  // namespace sprung::app
