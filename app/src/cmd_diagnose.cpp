// `sprung diagnose`: which effect is missing? Every candidate of the library
// (validate/candidates.h) is added to the case in turn, its 1-3 parameters
// fitted (jointly with optional calibration keys) on training samples, scored
// on held-out samples and by information criteria with the effective sample
// size of the noise, checked for plausibility, and compared with placebos.
// Candidates run in parallel (TBB); the result does not depend on the thread
// count (each fit is independent and deterministic).
#include <tbb/parallel_for.h>

#include <chrono>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "commands.h"
#include "fit_args.h"
#include "sprung/study/calibration_keys.h"
#include "sprung/validate/fit.h"
#include "sprung/atomic_file.h"
#include "sprung/errors.h"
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

using study::ApplyCalibrationKeys;
using study::CalibrationKey;
using study::ParseCalibrationKeys;
using validate::AbsolutizeDataPaths;
using validate::EvaluateResiduals;
using validate::FitCase;
using validate::FitOutcome;
using validate::FitSetup;
using validate::PrepareFit;
using validate::Residuals;
using validate::WindowMetrics;

namespace {

using report::Cell;

std::string Fmt(double v, int p = 4) {
  std::ostringstream os;
  os << std::setprecision(p) << v;
  return os.str();
}

double InUnit(double si, const std::string& unit) {
  return unit.empty() || unit == "1" ? si : FromSi(si, unit);
}

struct CandidateRun {
  const validate::Candidate* candidate = nullptr;
  FitOutcome outcome;
  validate::ModelFitSummary summary;
  std::string plausibility;
  double seconds = 0;
};

}  // namespace

int RunDiagnose(const DiagnoseArgs& args, const GlobalOptions& global) {
  const auto t_start = std::chrono::steady_clock::now();
  const FitSetup setup = PrepareFit(args.case_path, args.measured, FitSetupOptionsFrom(args));
  const auto out =
      args.out_dir.empty() ? DefaultOutDir(setup.case_name) / "diagnose" : args.out_dir;
  std::filesystem::create_directories(out);
  std::vector<CalibrationKey> keys;
  if (!args.calibrate.empty()) keys = ParseCalibrationKeys(args.calibrate, setup.base);
  std::vector<std::string> notes = setup.notes;
  const std::vector<validate::Candidate> library = validate::SelectCandidates(
      validate::BuiltinCandidates(setup.base, &notes), SplitCommaList(args.candidates));

  validate::LeastSquaresOptions lo;
  lo.max_evaluations = args.max_evaluations;
  lo.max_iterations = args.max_iterations;
  const int nk = static_cast<int>(keys.size());
  auto calib_edit = [&](CaseFile& f, const std::vector<double>& x) {
    if (nk) ApplyCalibrationKeys(f, keys, std::vector<double>(x.begin(), x.begin() + nk));
  };

  // The base model (calibration keys fitted, no candidate).
  std::vector<validate::FitParameter> kp;
  for (const auto& k : keys) kp.push_back({k.key, k.unit, k.initial, k.lower, k.upper});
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
    } else {
      const Residuals r = EvaluateResiduals(setup, setup.base, true);
      if (!r.ok) throw SolverError("diagnose: the base case cannot be evaluated: " + r.message);
      for (double v : r.train) base.chi2_train += v * v;
      for (double v : r.holdout) base.chi2_holdout += v * v;
      int n = 0;
      for (const auto& m : WindowMetrics(setup, r.model))
        if (std::isfinite(m.nrmse_range)) base_fit.mean_nrmse += m.nrmse_range, ++n;
      if (n) base_fit.mean_nrmse /= n;
    }
    base.n_train = setup.n_train;
    base.n_holdout = setup.n_holdout;
  }
  if (!global.quiet)
    std::cerr << "diagnose: " << library.size() << " candidates, " << setup.n_train
              << " training + " << setup.n_holdout
              << " held-out samples, n_eff/n = " << Fmt(setup.n_eff_ratio, 3)
              << ", base chi2/n = " << Fmt(base.chi2_train / setup.n_train, 4) << "\n";

  // Each candidate, fitted jointly with the calibration keys.
  auto candidate_params = [&](const validate::Candidate& c) {
    std::vector<validate::FitParameter> ps = kp;
    for (int i = 0; i < nk; ++i)
      ps[static_cast<std::size_t>(i)].initial = x_calib[static_cast<std::size_t>(i)];
    for (const auto& p : c.parameters)
      ps.push_back({c.name + "." + p.name, p.unit, p.start, p.lower, p.upper});
    return ps;
  };
  auto candidate_edit = [&](const std::vector<const validate::Candidate*>& cs) {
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
  std::vector<CandidateRun> runs(library.size());
  tbb::parallel_for(std::size_t{0}, library.size(), [&](std::size_t i) {
    const auto t0 = std::chrono::steady_clock::now();
    CandidateRun& run = runs[i];
    run.candidate = &library[i];
    run.summary.name = library[i].name;
    run.summary.placebo = library[i].placebo;
    run.summary.parameters = nk + static_cast<int>(library[i].parameters.size());
    run.summary.n_train = setup.n_train;
    run.summary.n_holdout = setup.n_holdout;
    try {
      run.outcome = FitCase(setup, candidate_params(library[i]), candidate_edit({&library[i]}), lo);
      const auto& fr = run.outcome.fit;
      run.summary.ok = !fr.x.empty() && fr.status != "failed";
      run.summary.chi2_train = fr.chi2;
      run.summary.chi2_holdout = run.outcome.chi2_holdout;
      const std::vector<double> xc(fr.x.begin() + nk, fr.x.end());
      run.plausibility = validate::CheckPlausibility(library[i], xc);
      run.summary.plausible = run.plausibility.empty();
      run.summary.plausibility_note = run.plausibility;
    } catch (const std::exception& e) {
      run.summary.ok = false;
      run.outcome.message = e.what();
    }
    run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  });
  if (!global.quiet)
    for (const auto& r : runs)
      std::cerr << "diagnose: " << std::left << std::setw(26) << r.summary.name << " chi2/n "
                << Fmt(r.summary.chi2_train / setup.n_train, 4) << " (" << r.outcome.fit.evaluations
                << " runs, " << Fmt(r.seconds, 3) << " s)\n";

  validate::DiagnoseOptions dopt;
  dopt.n_eff_ratio = setup.n_eff_ratio;
  // The sigmas come from the pre-start record: the smallest effective count.
  dopt.noise_estimate_samples = 1e300;
  for (const auto& [c, ne] : setup.noise)
    dopt.noise_estimate_samples = std::min(dopt.noise_estimate_samples, ne.n_eff_tau);
  std::vector<validate::ModelFitSummary> sums;
  for (const auto& r : runs) sums.push_back(r.summary);
  const std::vector<validate::CandidateScore> ranked = validate::ScoreCandidates(base, sums, dopt);
  auto run_of = [&](const std::string& name) -> const CandidateRun& {
    for (const auto& r : runs)
      if (r.summary.name == name) return r;
    SPRUNG_ASSERT(false);
    return runs.front();
  };

  // Second stage: the accepted candidates together.
  std::vector<const validate::Candidate*> accepted;
  for (const auto& s : ranked)
    if (s.accepted) accepted.push_back(run_of(s.name).candidate);
  validate::ModelFitSummary combined;
  FitOutcome combined_fit;
  bool have_combined = false;
  // Only when the winner alone leaves a residual above the noise: the top
  // accepted candidates (at most three) fitted together.
  const auto& first = ranked.front();
  const bool winner_at_noise =
      !accepted.empty() && first.accepted &&
      first.chi2_holdout_per_n <= validate::NoiseLevelLimit(setup.n_holdout, dopt);
  if (accepted.size() > 3) accepted.resize(3);
  if (accepted.size() > 1 && !winner_at_noise) {
    std::vector<validate::FitParameter> ps = kp;
    for (int i = 0; i < nk; ++i)
      ps[static_cast<std::size_t>(i)].initial = x_calib[static_cast<std::size_t>(i)];
    for (const auto* c : accepted) {
      const auto& fx = run_of(c->name).outcome.fit.x;
      for (std::size_t j = 0; j < c->parameters.size(); ++j) {
        const auto& p = c->parameters[j];
        ps.push_back({c->name + "." + p.name, p.unit, fx[static_cast<std::size_t>(nk) + j], p.lower,
                      p.upper});
      }
    }
    validate::LeastSquaresOptions lc = lo;
    lc.max_evaluations = lo.max_evaluations * 2;
    combined_fit = FitCase(setup, ps, candidate_edit(accepted), lc);
    combined.name = "combined";
    combined.parameters = static_cast<int>(ps.size());
    combined.chi2_train = combined_fit.fit.chi2;
    combined.chi2_holdout = combined_fit.chi2_holdout;
    combined.n_train = setup.n_train;
    combined.n_holdout = setup.n_holdout;
    combined.ok = combined_fit.fit.ok;
    have_combined = true;
  }
  const validate::ModelFitSummary* winner_sum = nullptr;
  for (const auto& s : ranked)
    if (s.accepted) {
      winner_sum = &run_of(s.name).summary;
      break;
    }
  validate::DiagnoseVerdict verdict =
      validate::DecideVerdict(base, ranked, winner_sum, have_combined ? &combined : nullptr, dopt);

  // Where the remaining residual sits (after the winner, or of the base model).
  std::string where;
  {
    CaseFile f = setup.base;
    if (winner_sum && verdict.kind != validate::VerdictKind::kTooWeak) {
      const auto& wr = run_of(winner_sum->name);
      candidate_edit({wr.candidate})(f, wr.outcome.fit.x);
    } else if (nk) {
      calib_edit(f, x_calib);
    }
    const Residuals r = EvaluateResiduals(setup, f, true);
    if (r.ok && !verdict.residual_at_noise) {
      std::vector<validate::ResidualChannel> rc;
      for (const auto& c : setup.channels) {
        validate::ResidualChannel ch;
        ch.name = c;
        const auto mod = validate::InterpolateLinear(r.model.t, r.model.si.at(c), setup.t);
        const auto& y = setup.measurement.Channel(c);
        ch.values.resize(y.size());
        for (std::size_t i = 0; i < y.size(); ++i) ch.values[i] = mod[i] - y[i];
        ch.scale = setup.noise.at(c).sd;  // in noise units: channels rank by chi2 share
        rc.push_back(std::move(ch));
      }
      try {
        const std::vector<double> theta =
            validate::InterpolateLinear(r.model.t, r.model.si.at("crank_angle_deg"), setup.t);
        const auto loc = validate::LocalizeResiduals(setup.t, rc, setup.windows, {}, &theta);
        if (!loc.findings.empty()) where = loc.findings.front().sentence;
      } catch (const std::exception& e) {
        where = std::string("(localisation not available: ") + e.what() + ")";
      }
    }
  }
  std::string sentence = verdict.sentence;
  if (!where.empty()) sentence += " Where the residual sits: " + where + ".";

  // The "add it" path.
  std::string add_text, add_case;
  if (winner_sum && (verdict.kind == validate::VerdictKind::kOneFound ||
                     verdict.kind == validate::VerdictKind::kSeveralFound)) {
    CaseFile f = setup.original;
    std::vector<const validate::Candidate*> cs;
    std::vector<double> x;
    if (verdict.kind == validate::VerdictKind::kSeveralFound) {
      cs = accepted;
      x = combined_fit.fit.x;
    } else {
      const auto& wr = run_of(winner_sum->name);
      cs = {wr.candidate};
      x = wr.outcome.fit.x;
    }
    candidate_edit(cs)(f, x);
    std::size_t off = static_cast<std::size_t>(nk);
    for (const auto* c : cs) {
      add_text += c->snippet(
          std::vector<double>(x.begin() + static_cast<long>(off),
                              x.begin() + static_cast<long>(off + c->parameters.size())));
      off += c->parameters.size();
    }
    AbsolutizeDataPaths(f, setup.case_path);
    const auto p = out / (setup.case_name + "-with-" + cs.front()->name + ".toml");
    WriteFileAtomic(
        p, "# sprung diagnose: the case with " + cs.front()->name + " added\n" + f.ToToml());
    add_case = p.string();
  }
  const double secs =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();

  // Ranked table.
  report::Table t;
  t.columns = {"rank",
               "candidate",
               "placebo",
               "parameters",
               "chi2_per_n_train",
               "chi2_per_n_holdout",
               "delta_aic",
               "delta_bic",
               "holdout_drop_rel",
               "mean_nrmse_before",
               "mean_nrmse_after",
               "plausible",
               "accepted",
               "fitted",
               "reason",
               "evaluations",
               "seconds"};
  nlohmann::json jr = nlohmann::json::array();
  for (const auto& s : ranked) {
    const CandidateRun& r = run_of(s.name);
    const auto& fr = r.outcome.fit;
    std::string fitted;
    nlohmann::json jpar = nlohmann::json::array();
    for (std::size_t j = 0; j < fr.x.size() && j < fr.standard_error.size(); ++j) {
      const bool is_key = static_cast<int>(j) < nk;
      const std::string name = is_key ? keys[j].key : r.candidate->parameters[j - nk].name;
      const std::string unit = is_key ? keys[j].unit : r.candidate->parameters[j - nk].unit;
      fitted += (fitted.empty() ? "" : "; ") + name + " = " + Fmt(InUnit(fr.x[j], unit), 4) +
                " +- " + Fmt(InUnit(fr.standard_error[j], unit), 2) +
                (unit.empty() || unit == "1" ? "" : " " + unit);
      jpar.push_back({{"name", name},
                      {"unit", unit},
                      {"value", InUnit(fr.x[j], unit)},
                      {"standard_error", InUnit(fr.standard_error[j], unit)},
                      {"value_si", fr.x[j]},
                      {"standard_error_si", fr.standard_error[j]},
                      {"ci95_si", {fr.ci_low[j], fr.ci_high[j]}},
                      {"at_bound", static_cast<bool>(fr.at_bound[j])},
                      {"calibration_key", is_key}});
    }
    nlohmann::json jder = nlohmann::json::object();
    if (r.candidate->derived &&
        fr.x.size() >= static_cast<std::size_t>(nk) + r.candidate->parameters.size()) {
      for (const auto& [k, v] :
           r.candidate->derived(std::vector<double>(fr.x.begin() + nk, fr.x.end()))) {
        fitted += "; " + k + " = " + v;
        jder[k] = v;
      }
    }
    t.rows.push_back({static_cast<long long>(s.rank), s.name, s.placebo ? "yes" : "no",
                      static_cast<long long>(s.parameters), s.chi2_train_per_n,
                      s.chi2_holdout_per_n, s.delta_aic, s.delta_bic, s.holdout_drop_rel,
                      r.outcome.mean_nrmse_initial, r.outcome.mean_nrmse,
                      s.plausible ? "yes" : "no", s.accepted ? "yes" : "no", fitted, s.reason,
                      static_cast<long long>(fr.evaluations), r.seconds});
    jr.push_back({{"rank", s.rank},
                  {"name", s.name},
                  {"placebo", s.placebo},
                  {"refit", r.candidate->refit},
                  {"section", r.candidate->section},
                  {"parameters", s.parameters},
                  {"chi2_per_n_train", s.chi2_train_per_n},
                  {"chi2_per_n_holdout", s.chi2_holdout_per_n},
                  {"delta_aic", s.delta_aic},
                  {"delta_bic", s.delta_bic},
                  {"holdout_drop_eff", s.holdout_drop_eff},
                  {"holdout_drop_rel", s.holdout_drop_rel},
                  {"mean_nrmse_before", r.outcome.mean_nrmse_initial},
                  {"mean_nrmse_after", r.outcome.mean_nrmse},
                  {"plausible", s.plausible},
                  {"plausibility", r.plausibility},
                  {"accepted", s.accepted},
                  {"reason", s.reason},
                  {"fit_status", fr.status},
                  {"fit_message", r.outcome.message},
                  {"evaluations", fr.evaluations},
                  {"seconds", r.seconds},
                  {"fitted", jpar},
                  {"derived", jder}});
  }
  report::WriteCsv(out / "diagnose.csv", t);

  nlohmann::json j;
  j["case"] = setup.case_name;
  j["measurement"] = setup.measurement.source.string();
  j["verdict"] = validate::VerdictName(verdict.kind);
  j["verdict_sentence"] = sentence;
  j["found"] = verdict.found;
  j["residual_at_noise"] = verdict.residual_at_noise;
  j["noise_limit_chi2_per_n"] = verdict.noise_limit_per_n;
  j["base"] = {{"chi2_per_n_train", base.chi2_train / static_cast<double>(setup.n_train)},
               {"chi2_per_n_holdout",
                setup.n_holdout ? base.chi2_holdout / static_cast<double>(setup.n_holdout) : 0.0},
               {"parameters", base.parameters},
               {"mean_nrmse", base_fit.mean_nrmse}};
  if (nk) {
    nlohmann::json jk = nlohmann::json::array();
    for (int i = 0; i < nk; ++i)
      jk.push_back({{"key", keys[i].key},
                    {"unit", keys[i].unit},
                    {"value", InUnit(base_fit.fit.x[i], keys[i].unit)},
                    {"standard_error", InUnit(base_fit.fit.standard_error[i], keys[i].unit)}});
    j["base"]["calibration"] = jk;
  }
  j["n_train"] = setup.n_train;
  j["n_holdout"] = setup.n_holdout;
  j["n_eff_ratio"] = setup.n_eff_ratio;
  j["holdout"] = args.holdout;
  j["trigger_offset_s"] = setup.offset_s;
  j["alignment"] = setup.alignment_note;
  j["channels"] = setup.channels;
  j["candidates"] = jr;
  j["add_to_case"] = add_text;
  j["case_with_effect"] = add_case;
  j["notes"] = notes;
  j["seconds"] = secs;
  j["rtol"] = setup.rtol;
  if (have_combined)
    j["combined"] = {
        {"chi2_per_n_train", combined.chi2_train / static_cast<double>(setup.n_train)},
        {"chi2_per_n_holdout",
         combined.chi2_holdout / static_cast<double>(std::max<std::size_t>(1, setup.n_holdout))}};
  report::WriteJson(out / "diagnose.json", j);

  report::HtmlReport html("sprung diagnose: " + setup.case_name);
  html.SetProgramVersion("sprung " + Version());
  html.AddSection("Verdict");
  html.AddParagraph(sentence);
  if (!add_text.empty()) {
    html.AddSubsection("Add it and watch the error fall");
    html.AddParagraph(
        "Add these lines to the case (or use " + add_case +
        ", the case with the effect added), then run sprung compare on it with the same "
        "measurement: its history.csv and the History plot of the compare report show "
        "the error over the model revisions.");
    html.AddPreformatted(add_text);
    html.AddPreformatted("sprung compare " + add_case + " --measured " +
                         setup.measurement.source.string());
  }
  html.AddSection("Ranked candidates");
  html.AddKeyValues(
      {{"measurement", setup.measurement.source.string()},
       {"training samples", static_cast<long long>(setup.n_train)},
       {"held-out samples", static_cast<long long>(setup.n_holdout)},
       {"held-out", args.holdout},
       {"n_eff / n (noise autocorrelation)", setup.n_eff_ratio},
       {"base chi2/n (training)", base.chi2_train / static_cast<double>(setup.n_train)},
       {"noise level limit (held-out chi2/n)", verdict.noise_limit_per_n},
       {"alignment", setup.alignment_note},
       {"integrator rtol", setup.rtol},
       {"wall time (s)", secs}});
  html.AddParagraph(
      "chi2 = sum ((model - measured) / sigma)^2, sigma per channel from the samples before "
      "motor-on. Information criteria with the effective sample size: chi2_eff = chi2 n_eff / n, "
      "AIC = chi2_eff + 2k, BIC = chi2_eff + k ln n_eff; Delta against the base case. A candidate "
      "is accepted if Delta BIC <= -10, the held-out chi2_eff falls by >= 10 and its fitted values "
      "are plausible. Placebos are non-physical controls: if one comes within 10 of the winner the "
      "evidence is too weak.");
  html.AddTable(t);
  for (const auto& n : notes) html.AddNote(n);
  {
    report::Plot p;
    p.title = "Delta BIC per candidate (lower is better)";
    p.x_label = "rank";
    p.y_label = "Delta BIC (-)";
    std::vector<double> xr, yr, xp, yp;
    for (const auto& s : ranked) {
      if (!std::isfinite(s.delta_bic)) continue;
      (s.placebo ? xp : xr).push_back(s.rank);
      (s.placebo ? yp : yr).push_back(s.delta_bic);
    }
    p.series.push_back(report::Series::Make("physical", xr, yr, report::Series::kImpulses));
    p.series.push_back(report::Series::Make("placebo", xp, yp, report::Series::kImpulses));
    p.horizontal_markers = {{-dopt.bic_threshold, "acceptance"}};
    html.AddFigure(report::RenderSvg(p),
                   "Delta BIC of each candidate against the base case; "
                   "the ranks are those of the table.");
  }
  html.Write(out / "report.html");
  if (!global.quiet) {
    std::cerr << "diagnose: " << sentence << "\n";
    if (!add_text.empty()) std::cerr << "diagnose: add to the case:\n" << add_text;
    std::cerr << "diagnose: wrote " << out.string() << " (" << Fmt(secs, 3) << " s)\n";
  }
  return kExitOk;
}

}  // namespace sprung::app
