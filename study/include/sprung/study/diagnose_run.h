// `sprung diagnose` as a library call: the candidate library of the case
// (validate/candidates.h) fitted by greedy forward selection
// (validate::ForwardSelect) on a prepared fit (validate/fit.h), optionally
// jointly with calibration keys (calibration_keys.h); the final model with
// every accepted effect, where the residual left sits, the verdict sentence,
// the TOML lines to add and the case with the accepted effects. Candidates of
// a step run in parallel (TBB); the result does not depend on the thread
// count. The files (diagnose.csv/json, report, the -with- case) are written
// by the caller.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "sprung/case_file.h"
#include "sprung/study/calibration_keys.h"
#include "sprung/validate/candidates.h"
#include "sprung/validate/diagnose.h"
#include "sprung/validate/fit.h"

namespace sprung::study {

struct DiagnoseRunOptions {
  std::string calibrate;                ///< calibration keys fitted jointly (ParseCalibrationKeys)
  std::vector<std::string> candidates;  ///< library names; empty: all
  int max_evaluations = 40;             ///< simulations per candidate fit
  int max_iterations = 25;
  /// Progress lines (the summary after the base fit, one per candidate fit); may be empty.
  std::function<void(const std::string&)> progress;
};

/// One candidate fitted at one step.
struct CandidateRun {
  const validate::Candidate* candidate = nullptr;  ///< into DiagnoseRun::library
  validate::FitOutcome outcome;
  validate::ModelFitSummary summary;
  std::string plausibility;  ///< "" if plausible
  double seconds = 0;        ///< wall time of the fit, s
};

struct DiagnoseRun {
  DiagnoseRun() = default;
  DiagnoseRun(const DiagnoseRun&) = delete;  // holds pointers into its own vectors
  DiagnoseRun& operator=(const DiagnoseRun&) = delete;
  DiagnoseRun(DiagnoseRun&&) = default;
  DiagnoseRun& operator=(DiagnoseRun&&) = default;

  std::vector<CalibrationKey> keys;
  std::vector<std::string> notes;  ///< the setup's notes, then the library's
  std::vector<validate::Candidate> library;
  validate::DiagnoseOptions options;  ///< the thresholds used
  validate::ModelFitSummary base;     ///< the case (calibration keys fitted), no candidate
  validate::FitOutcome base_fit;
  std::vector<double> x_calib;  ///< fitted calibration keys of the base (SI)
  std::vector<std::vector<CandidateRun>> step_runs;  ///< per forward-selection step
  validate::SelectionResult selection;
  std::vector<const validate::Candidate*> accepted;  ///< in the order accepted
  const CandidateRun* final_run = nullptr;  ///< the fit of the last accepted step (null: none)
  std::optional<CaseFile> final_case;       ///< base plus the accepted effects at their fit
  validate::Residuals final_residuals, base_residuals;  ///< with their model channels
  std::string sentence;       ///< the verdict, with where the residual left sits
  std::string add_text;       ///< TOML lines that switch the accepted effects on
  std::string effects_label;  ///< accepted effects joined by '+'
  /// The case as given with every accepted effect, data-file paths absolute.
  std::optional<CaseFile> case_with_effects;

  /// The run of candidate `name` at step index `step` (0-based).
  const CandidateRun& RunAt(std::size_t step, const std::string& name) const;
};

/// Runs the diagnosis. Throws InputError for bad keys or candidate names,
/// SolverError if the base case cannot be evaluated.
DiagnoseRun RunDiagnosis(const validate::FitSetup& setup, const DiagnoseRunOptions& options);

}  // namespace sprung::study
