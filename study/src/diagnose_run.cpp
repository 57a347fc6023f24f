// `sprung diagnose` as a library call (diagnose_run.h): the forward
// selection over the candidate library with its fits, moved from
// app/src/cmd_diagnose.cpp unchanged.
#include "sprung/study/diagnose_run.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <sstream>

#include "sprung/errors.h"
#include "sprung/validate/localize.h"
#include "sprung/validate/signals.h"

namespace sprung::study {

using validate::AbsolutizeDataPaths;
using validate::EvaluateResiduals;
using validate::FitCase;
using validate::FitOutcome;
using validate::Residuals;
using validate::WindowMetrics;

namespace {

std::string Fmt(double v, int p = 4) {
  std::ostringstream os;
  os << std::setprecision(p) << v;
  return os.str();
}

}  // namespace

const CandidateRun& DiagnoseRun::RunAt(std::size_t step, const std::string& name) const {
  for (const auto& r : step_runs.at(step))
    if (r.candidate->name == name) return r;
  SPRUNG_ASSERT(false);
  return step_runs[step].front();
}

DiagnoseRun RunDiagnosis(const validate::FitSetup& setup, const DiagnoseRunOptions& options) {
  std::vector<CalibrationKey> keys;
  if (!options.calibrate.empty()) keys = ParseCalibrationKeys(options.calibrate, setup.base);
  std::vector<std::string> notes = setup.notes;
  std::vector<validate::Candidate> library = validate::SelectCandidates(
      validate::BuiltinCandidates(setup.base, &notes), options.candidates);

  validate::LeastSquaresOptions lo;
  lo.max_evaluations = options.max_evaluations;
  lo.max_iterations = options.max_iterations;
  const int nk = static_cast<int>(keys.size());
  auto calib_edit = [&](CaseFile& f, const std::vector<double>& x) {
    if (nk) ApplyCalibrationKeys(f, keys, std::vector<double>(x.begin(), x.begin() + nk));
  };

  // The base model (calibration keys fitted, no candidate).
  std::vector<validate::FitParameter> kp;
  for (const auto& k : keys) kp.push_back({k.key, k.unit, k.initial, k.lower, k.upper});
  // A model whose own trigger-offset refinement ends at its limit
  // (validate::ModelFitSummary::time_shift_at_limit; 1 ns short of it counts).
  auto shift_at_limit = [&](double shift_s) {
    return setup.refine_offset_max_s > 0 &&
           std::abs(shift_s) >= setup.refine_offset_max_s - 1e-9;
  };
  validate::ModelFitSummary base;
  base.name = "";
  base.parameters = nk;
  std::vector<double> x_calib;
  FitOutcome base_fit;
  {
    if (nk) {
      base_fit = FitCase(setup, kp, calib_edit, lo);
      x_calib = base_fit.fit.x;
      base.chi2_train = base_fit.fit.chi2;
      base.chi2_holdout = base_fit.chi2_holdout;
      base.ok = base_fit.fit.ok;
      base.time_shift_at_limit = shift_at_limit(base_fit.time_shift_s);
    } else {
      const Residuals r = EvaluateResiduals(setup, setup.base, true);
      if (!r.ok) throw SolverError("diagnose: the base case cannot be evaluated: " + r.message);
      for (double v : r.train) base.chi2_train += v * v;
      for (double v : r.holdout) base.chi2_holdout += v * v;
      base.time_shift_at_limit = shift_at_limit(r.time_shift_s);
      int n = 0;
      for (const auto& m : WindowMetrics(setup, r.model))
        if (std::isfinite(m.nrmse_range)) base_fit.mean_nrmse += m.nrmse_range, ++n;
      if (n) base_fit.mean_nrmse /= n;
    }
    base.n_train = setup.n_train;
    base.n_holdout = setup.n_holdout;
  }
  if (options.progress) {
    std::ostringstream os;
    os << library.size() << " candidates, " << setup.n_train << " training + " << setup.n_holdout
       << " held-out samples, n_eff/n = " << Fmt(setup.n_eff_ratio, 3)
       << ", base chi2/n = " << Fmt(base.chi2_train / setup.n_train, 4);
    options.progress(os.str());
  }

  // Forward selection: at each step every remaining candidate is fitted on
  // top of the accepted ones (their values and the calibration keys refitted
  // from where the previous step left them), all candidates of a step in
  // parallel (TBB); deterministic (each fit is independent).
  auto by_name = [&](const std::string& name) -> const validate::Candidate& {
    for (const auto& c : library)
      if (c.name == name) return c;
    SPRUNG_ASSERT(false);
    return library.front();
  };
  auto edit_of = [&](std::vector<const validate::Candidate*> cs) -> validate::CaseEdit {
    return [&, cs](CaseFile& f, const std::vector<double>& x) {
      calib_edit(f, x);
      std::size_t off = static_cast<std::size_t>(nk);
      for (const auto* c : cs) {
        const std::vector<double> xc(x.begin() + static_cast<long>(off),
                                     x.begin() + static_cast<long>(off + c->parameters.size()));
        c->apply(f, xc);
        off += c->parameters.size();
      }
    };
  };
  std::vector<std::vector<CandidateRun>> step_runs;
  std::vector<double> x_current = x_calib;  // calibration keys, then the accepted effects
  const validate::StepFitter fitter = [&](const std::vector<std::string>& accepted,
                                          const std::vector<std::string>& trial) {
    // x_current holds the values of the accepted effects from the last step.
    if (!step_runs.empty() && !accepted.empty()) {
      for (const auto& r : step_runs.back())
        if (r.candidate->name == accepted.back()) x_current = r.outcome.fit.x;
    }
    std::vector<const validate::Candidate*> acc;
    std::vector<validate::FitParameter> ps = kp;
    for (std::size_t i = 0; i < ps.size(); ++i) ps[i].initial = x_current[i];
    std::size_t off = static_cast<std::size_t>(nk);
    for (const auto& a : accepted) {
      acc.push_back(&by_name(a));
      for (const auto& p : acc.back()->parameters)
        ps.push_back({a + "." + p.name, p.unit, std::clamp(x_current[off++], p.lower, p.upper),
                      p.lower, p.upper, p.log_scale});
    }
    std::vector<CandidateRun> runs(trial.size());
    tbb::parallel_for(std::size_t{0}, trial.size(), [&](std::size_t i) {
      const auto t0 = std::chrono::steady_clock::now();
      CandidateRun& run = runs[i];
      run.candidate = &by_name(trial[i]);
      std::vector<validate::FitParameter> pi = ps;
      for (const auto& p : run.candidate->parameters)
        pi.push_back({trial[i] + "." + p.name, p.unit, p.start, p.lower, p.upper, p.log_scale});
      // The candidate's other starts (Candidate::start_grid), the accepted
      // values and calibration keys where they are; one simulation each, on
      // top of the evaluation budget.
      validate::LeastSquaresOptions lo_i = lo;
      for (const auto& g : run.candidate->start_grid) {
        std::vector<double> x0;
        for (const auto& q : ps) x0.push_back(q.initial);
        x0.insert(x0.end(), g.begin(), g.end());
        lo_i.other_starts.push_back(std::move(x0));
      }
      lo_i.max_evaluations += static_cast<int>(lo_i.other_starts.size());
      std::vector<const validate::Candidate*> cs = acc;
      cs.push_back(run.candidate);
      run.summary.name = trial[i];
      run.summary.placebo = run.candidate->placebo;
      run.summary.parameters = static_cast<int>(pi.size());
      run.summary.n_train = setup.n_train;
      run.summary.n_holdout = setup.n_holdout;
      try {
        run.outcome = FitCase(setup, pi, edit_of(cs), lo_i);
        const auto& fr = run.outcome.fit;
        run.summary.ok = !fr.x.empty() && fr.status != "failed";
        run.summary.chi2_train = fr.chi2;
        run.summary.chi2_holdout = run.outcome.chi2_holdout;
        run.summary.time_shift_at_limit = shift_at_limit(run.outcome.time_shift_s);
        if (run.summary.ok) {
          const std::vector<double> xc(
              fr.x.end() - static_cast<long>(run.candidate->parameters.size()), fr.x.end());
          run.plausibility = validate::CheckPlausibility(*run.candidate, xc);
        }
        run.summary.plausible = run.plausibility.empty();
        run.summary.plausibility_note = run.plausibility;
      } catch (const std::exception& e) {
        run.summary.ok = false;
        run.outcome.message = e.what();
      }
      run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    });
    if (options.progress)
      for (const auto& r : runs) {
        std::ostringstream os;
        os << "step " << step_runs.size() + 1 << " " << std::left << std::setw(26)
           << r.summary.name << " chi2/n "
           << Fmt(r.summary.chi2_train / static_cast<double>(setup.n_train), 4) << " ("
           << r.outcome.fit.evaluations << " runs, " << Fmt(r.seconds, 3) << " s)";
        options.progress(os.str());
      }
    std::vector<validate::ModelFitSummary> sums;
    for (const auto& r : runs) sums.push_back(r.summary);
    step_runs.push_back(std::move(runs));
    return sums;
  };

  validate::DiagnoseOptions dopt;
  dopt.n_eff_ratio = setup.n_eff_ratio;
  dopt.noise_estimate_samples = setup.noise_estimate_samples;
  std::vector<validate::SelectionCandidate> sel_lib;
  for (const auto& c : library) sel_lib.push_back({c.name, c.placebo, c.group});
  const validate::SelectionResult sel = validate::ForwardSelect(base, sel_lib, fitter, dopt);
  const validate::DiagnoseVerdict& verdict = sel.verdict;
  auto run_at = [&](std::size_t step, const std::string& name) -> const CandidateRun& {
    for (const auto& r : step_runs[step])
      if (r.candidate->name == name) return r;
    SPRUNG_ASSERT(false);
    return step_runs[step].front();
  };
  // The final model: the base plus every accepted effect, at the last accepted step's fit.
  std::vector<const validate::Candidate*> accepted;
  for (const auto& a : sel.accepted) accepted.push_back(&by_name(a));
  const CandidateRun* final_run = nullptr;
  for (std::size_t i = 0; i < sel.steps.size(); ++i)
    if (!sel.steps[i].added.empty()) final_run = &run_at(i, sel.steps[i].added);
  CaseFile final_case = setup.base;
  if (final_run)
    edit_of(accepted)(final_case, final_run->outcome.fit.x);
  else if (nk)
    calib_edit(final_case, x_calib);

  // Where the remaining residual sits (after the accepted effects, or of the base model).
  std::string where;
  const Residuals final_res = EvaluateResiduals(setup, final_case, true);
  const Residuals base_res = EvaluateResiduals(setup, setup.base, true);
  if (final_res.ok && !verdict.residual_at_noise) {
    std::vector<validate::ResidualChannel> rc;
    for (const auto& c : setup.channels) {
      validate::ResidualChannel ch;
      ch.name = c;
      const auto mod = validate::InterpolateLinear(final_res.model.t, final_res.model.si.at(c), setup.t);
      const auto& y = setup.measurement.Channel(c);
      ch.values.resize(y.size());
      for (std::size_t i = 0; i < y.size(); ++i) ch.values[i] = mod[i] - y[i];
      ch.scale = setup.sigma_max.at(c);  // in noise units: channels rank by chi2 share
      rc.push_back(std::move(ch));
    }
    try {
      const std::vector<double> theta = validate::InterpolateLinear(
          final_res.model.t, final_res.model.si.at("crank_angle_deg"), setup.t);
      const auto loc = validate::LocalizeResiduals(setup.t, rc, setup.windows, {}, &theta);
      if (!loc.findings.empty()) where = loc.findings.front().sentence;
    } catch (const std::exception& e) {
      where = std::string("(localisation not available: ") + e.what() + ")";
    }
  }
  std::string sentence = verdict.sentence;
  if (!where.empty()) {
    if (!sel.accepted.empty())
      sentence += " " + sel.accepted.back() +
                  " is accepted, but its form may differ from the bench's (or another effect is "
                  "missing): residual left " + where + ".";
    else
      sentence += " Where the residual sits: " + where + ".";
  }

  // The "add it" path: the case with every accepted effect.
  std::string add_text, effects_label;
  std::optional<CaseFile> case_with_effects;
  if (final_run) {
    CaseFile f = setup.original;
    const auto& x = final_run->outcome.fit.x;
    edit_of(accepted)(f, x);
    std::size_t off = static_cast<std::size_t>(nk);
    for (const auto* c : accepted) {
      add_text += c->snippet(
          std::vector<double>(x.begin() + static_cast<long>(off),
                              x.begin() + static_cast<long>(off + c->parameters.size())));
      off += c->parameters.size();
      effects_label += (effects_label.empty() ? "" : "+") + c->name;
    }
    AbsolutizeDataPaths(f, setup.case_path);
    case_with_effects = std::move(f);
  }

  DiagnoseRun d;
  d.keys = std::move(keys);
  d.notes = std::move(notes);
  d.library = std::move(library);  // the candidates keep their addresses
  d.options = dopt;
  d.base = base;
  d.base_fit = std::move(base_fit);
  d.x_calib = std::move(x_calib);
  d.step_runs = std::move(step_runs);  // final_run keeps its address
  d.selection = sel;
  d.accepted = std::move(accepted);
  d.final_run = final_run;
  d.final_case = std::move(final_case);
  d.final_residuals = final_res;
  d.base_residuals = base_res;
  d.sentence = std::move(sentence);
  d.add_text = std::move(add_text);
  d.effects_label = std::move(effects_label);
  d.case_with_effects = std::move(case_with_effects);
  return d;
}

}  // namespace sprung::study
