// The files of `sprung diagnose` (report_diagnose.h): moved unchanged from
// cmd_diagnose.cpp.
#include "format.h"
#include "report_diagnose.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <sstream>

#include "fit_args.h"
#include "sprung/report/html_report.h"
#include "sprung/report/json_output.h"
#include "sprung/report/plot.h"
#include "sprung/report/table.h"
#include "sprung/units.h"
#include "sprung/validate/localize.h"
#include "sprung/validate/measurement.h"
#include "sprung/validate/signals.h"

namespace sprung::app {

using study::CandidateRun;
using validate::FitOutcome;
using validate::Residuals;

namespace {

using report::Cell;



}  // namespace

void WriteDiagnoseReport(const DiagnoseArgs& args, const validate::FitSetup& setup,
                         const study::DiagnoseRun& d, const std::string& add_case, double secs,
                         const std::filesystem::path& out) {
  // The report below reads the run under its former local names.
  const auto& keys = d.keys;
  const auto& notes = d.notes;
  const int nk = static_cast<int>(keys.size());
  const validate::ModelFitSummary& base = d.base;
  const FitOutcome& base_fit = d.base_fit;
  const validate::DiagnoseOptions& dopt = d.options;
  const validate::SelectionResult& sel = d.selection;
  const validate::DiagnoseVerdict& verdict = sel.verdict;
  const Residuals& final_res = d.final_residuals;
  const Residuals& base_res = d.base_residuals;
  const std::string& sentence = d.sentence;
  const std::string& add_text = d.add_text;
  const std::string& effects_label = d.effects_label;
  const CandidateRun* final_run = d.final_run;
  auto run_at = [&](std::size_t step, const std::string& name) -> const CandidateRun& {
    return d.RunAt(step, name);
  };

  // Ranked tables: every step, every column (diagnose.csv); step 1 is `candidates` in the JSON.
  report::Table t;
  t.columns = {"step",
               "rank",
               "candidate",
               "placebo",
               "parameters",
               "chi2_per_n_train",
               "chi2_per_n_holdout",
               "delta_aic",
               "delta_bic",
               "p_value",
               "p_value_adjusted",
               "holdout_drop_rel",
               "mean_nrmse_before",
               "mean_nrmse_after",
               "plausible",
               "accepted",
               "fitted",
               "warning",
               "reason",
               "evaluations",
               "seconds"};
  report::Table brief;  // fits the page
  brief.columns = {"rank", "candidate", "delta_bic", "chi2_per_n_holdout", "p_value_adjusted",
                   "accepted", "fitted"};
  auto fitted_of = [&](const CandidateRun& r, std::string* text) {
    const auto& fr = r.outcome.fit;
    nlohmann::json jpar = nlohmann::json::array();
    const std::size_t np = r.candidate->parameters.size();
    // The candidate's own parameters are the last np of x (after the keys and the accepted ones).
    for (std::size_t j = 0; j < fr.x.size() && j < fr.standard_error.size(); ++j) {
      const bool is_key = static_cast<int>(j) < nk;
      const bool own = j + np >= fr.x.size();
      if (!is_key && !own) continue;
      const std::string name =
          is_key ? keys[j].key : r.candidate->parameters[j + np - fr.x.size()].name;
      const std::string unit =
          is_key ? keys[j].unit : r.candidate->parameters[j + np - fr.x.size()].unit;
      *text += (text->empty() ? "" : "; ") + name + " = " + ValueWithError(fr.x[j], fr.standard_error[j], unit);
      jpar.push_back({{"name", name},
                      {"unit", unit},
                      {"value", InUnit(fr.x[j], unit)},
                      {"standard_error", InUnit(fr.standard_error[j], unit)},
                      {"value_si", fr.x[j]},
                      {"standard_error_si", fr.standard_error[j]},
                      {"determined", static_cast<bool>(std::isfinite(fr.standard_error[j]))},
                      {"ci95_si", {fr.ci_low[j], fr.ci_high[j]}},
                      {"at_bound", static_cast<bool>(fr.at_bound[j])},
                      {"calibration_key", is_key}});
    }
    return jpar;
  };
  nlohmann::json jr = nlohmann::json::array(), jsteps = nlohmann::json::array();
  for (std::size_t si = 0; si < sel.steps.size(); ++si) {
    const auto& st = sel.steps[si];
    nlohmann::json jrows = nlohmann::json::array();
    for (const auto& s : st.ranked) {
      const CandidateRun& r = run_at(si, s.name);
      const auto& fr = r.outcome.fit;
      std::string fitted;
      nlohmann::json jpar = fitted_of(r, &fitted);
      nlohmann::json jder = nlohmann::json::object();
      const std::size_t np = r.candidate->parameters.size();
      if (r.candidate->derived && fr.x.size() >= np && r.summary.ok) {
        for (const auto& [k, v] :
             r.candidate->derived(std::vector<double>(fr.x.end() - static_cast<long>(np), fr.x.end()))) {
          fitted += "; " + k + " = " + v;
          jder[k] = v;
        }
      }
      t.rows.push_back({static_cast<long long>(st.step), static_cast<long long>(s.rank), s.name,
                        s.placebo ? "yes" : "no", static_cast<long long>(s.parameters),
                        s.chi2_train_per_n, s.chi2_holdout_per_n, s.delta_aic, s.delta_bic,
                        s.p_value, s.p_value_adjusted, s.holdout_drop_rel,
                        r.outcome.mean_nrmse_initial, r.outcome.mean_nrmse,
                        s.plausible ? "yes" : "no", s.accepted ? "yes" : "no", fitted, s.warning,
                        s.reason, static_cast<long long>(fr.evaluations), r.seconds});
      if (si == 0)
        brief.rows.push_back({static_cast<long long>(s.rank), s.name, s.delta_bic,
                              s.chi2_holdout_per_n, s.p_value_adjusted,
                              s.accepted ? "yes" : "no", fitted});
      jrows.push_back({{"rank", s.rank},
                       {"name", s.name},
                       {"placebo", s.placebo},
                       {"refit", r.candidate->refit},
                       {"section", r.candidate->section},
                       {"group", r.candidate->group},
                       {"parameters", s.parameters},
                       {"chi2_per_n_train", s.chi2_train_per_n},
                       {"chi2_per_n_holdout", s.chi2_holdout_per_n},
                       {"delta_aic", s.delta_aic},
                       {"delta_bic", s.delta_bic},
                       {"p_value", s.p_value},
                       {"p_value_adjusted", s.p_value_adjusted},
                       {"holdout_drop_eff", s.holdout_drop_eff},
                       {"holdout_drop_rel", s.holdout_drop_rel},
                       {"mean_nrmse_before", r.outcome.mean_nrmse_initial},
                       {"mean_nrmse_after", r.outcome.mean_nrmse},
                       {"plausible", s.plausible},
                       {"plausibility", r.plausibility},
                       {"warning", s.warning},
                       {"accepted", s.accepted},
                       {"reason", s.reason},
                       {"fit_status", fr.status},
                       {"fit_message", r.outcome.message},
                       {"evaluations", fr.evaluations},
                       {"seconds", r.seconds},
                       {"fitted", jpar},
                       {"derived", jder}});
    }
    if (si == 0) jr = jrows;
    const auto per_n = [](double c2, std::size_t n) { return n ? c2 / static_cast<double>(n) : 0.0; };
    nlohmann::json js = {{"step", st.step},
                         {"added", st.added},
                         {"tried", st.tried},
                         {"note", st.note},
                         {"chi2_per_n_train_before", per_n(st.before.chi2_train, st.before.n_train)},
                         {"chi2_per_n_holdout_before", per_n(st.before.chi2_holdout, st.before.n_holdout)},
                         {"chi2_per_n_train_after", per_n(st.after.chi2_train, st.after.n_train)},
                         {"chi2_per_n_holdout_after", per_n(st.after.chi2_holdout, st.after.n_holdout)},
                         {"ranked", jrows}};
    if (!st.added.empty()) {
      const CandidateRun& r = run_at(si, st.added);
      std::string fitted;
      js["fitted"] = fitted_of(r, &fitted);
      js["fitted_text"] = fitted;
      js["mean_nrmse_after"] = r.outcome.mean_nrmse;
      for (const auto& s : st.ranked)
        if (s.name == st.added) {
          js["delta_bic"] = s.delta_bic;
          js["p_value_adjusted"] = s.p_value_adjusted;
          js["warning"] = s.warning;
        }
    }
    jsteps.push_back(js);
  }
  report::WriteCsv(out / "diagnose.csv", t);

  nlohmann::json j;
  j["case"] = setup.case_name;
  j["measurement"] = setup.measurement.source.string();
  j["verdict"] = validate::VerdictName(verdict.kind);
  j["verdict_sentence"] = sentence;
  j["found"] = verdict.found;
  j["warnings"] = verdict.warnings;
  j["ambiguous_with"] = verdict.ambiguous_with;  // the rival of "ambiguous: X or Y" ("" if none)
  j["form_note"] = verdict.form_note;  // why the selection stopped at a residual left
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
  j["final"] = {{"chi2_per_n_train", sel.final_model.chi2_train / static_cast<double>(setup.n_train)},
                {"chi2_per_n_holdout", setup.n_holdout ? sel.final_model.chi2_holdout /
                                                             static_cast<double>(setup.n_holdout)
                                                       : 0.0},
                {"parameters", sel.final_model.parameters}};
  j["n_train"] = setup.n_train;
  j["n_holdout"] = setup.n_holdout;
  j["n_eff_ratio"] = setup.n_eff_ratio;
  j["noise"] = NoiseJson(setup);
  j["holdout"] = args.holdout;
  j["trigger_offset_s"] = setup.offset_s;
  // The final model's own refinement of it (FitSetupOptions::refine_offset), s.
  j["trigger_offset_refined_s"] = final_res.time_shift_s;
  j["alignment"] = setup.alignment_note;
  j["channels"] = setup.channels;
  j["candidates"] = jr;  // step 1: every candidate against the base
  j["steps"] = jsteps;
  j["add_to_case"] = add_text;
  j["case_with_effect"] = add_case;
  j["notes"] = notes;
  j["seconds"] = secs;
  j["rtol"] = setup.rtol;
  j["thresholds"] = {{"delta_bic", -dopt.bic_threshold},
                     {"holdout_drop_eff", dopt.holdout_threshold},
                     {"p_value_adjusted", dopt.p_threshold},
                     {"placebo_margin", dopt.placebo_margin},
                     {"first_excess_fraction", dopt.first_excess_fraction},
                     {"later_step_fraction", dopt.later_step_fraction},
                     {"later_excess_fraction", dopt.later_excess_fraction},
                     {"later_step_needs_excess", dopt.later_step_needs_excess},
                     {"later_step_needs_free_offset", dopt.later_step_needs_free_offset},
                     {"require_plausible", dopt.require_plausible},
                     {"noise_sigmas", dopt.noise_sigmas},
                     {"noise_slack", dopt.noise_slack},
                     {"noise_estimate_samples", dopt.noise_estimate_samples},
                     {"ambiguity_fraction", dopt.ambiguity_fraction},
                     {"ambiguity_bic_fraction", dopt.ambiguity_bic_fraction},
                     {"ambiguity_fit_separates", dopt.ambiguity_fit_separates},
                     {"ambiguity_excess_ratio", dopt.ambiguity_excess_ratio},
                     {"ambiguity_near_noise", dopt.ambiguity_near_noise},
                     {"ambiguity_excess_floor_sigmas", dopt.ambiguity_excess_floor_sigmas},
                     {"ambiguity_separation_sigmas", dopt.ambiguity_separation_sigmas},
                     {"ambiguity_min_sigmas", dopt.ambiguity_min_sigmas},
                     {"max_steps", dopt.max_steps}};
  report::WriteJson(out / "diagnose.json", j);

  report::HtmlReport html("sprung diagnose: " + setup.case_name);
  html.SetProgramVersion("sprung " + Version());
  html.AddSection("Verdict");
  html.AddParagraph(sentence);
  {
    // The error falling over the forward-selection steps.
    report::Plot p;
    p.title = "Held-out chi2/n over the forward-selection steps";
    p.x_label = "step (0 = the case as given)";
    p.y_label = "held-out chi2/n (-)";
    std::vector<double> xs = {0}, ys = {base.n_holdout ? base.chi2_holdout / base.n_holdout : 0.0};
    for (const auto& st : sel.steps)
      if (!st.added.empty()) {
        xs.push_back(st.step);
        ys.push_back(st.after.chi2_holdout / static_cast<double>(std::max<std::size_t>(1, st.after.n_holdout)));
      }
    p.series.push_back(report::Series::Make("accepted effects", xs, ys, report::Series::kLinesPoints));
    p.horizontal_markers = {{verdict.noise_limit_per_n, "noise level"}};
    p.log_y = true;
    p.height_px = 300;
    std::string cap = "step 0: the case";
    for (const auto& st : sel.steps)
      if (!st.added.empty()) cap += "; step " + std::to_string(st.step) + ": + " + st.added;
    html.AddFigure(report::RenderSvg(p), cap + ".");
  }
  if (base_res.ok && final_res.ok) {
    // Measured against modelled where the base residual is largest.
    double best = -1;
    std::size_t bc = 0;
    const validate::TimeWindow* bw = &setup.windows.front();
    for (std::size_t k = 0; k < setup.channels.size(); ++k) {
      const auto mod = validate::InterpolateLinear(base_res.model.t,
                                                   base_res.model.si.at(setup.channels[k]), setup.t);
      const auto& y = setup.measurement.Channel(setup.channels[k]);
      for (const auto& w : setup.windows) {
        const auto [i0, i1] = validate::WindowIndices(setup.t, w.t0_s, w.t1_s);
        double e = 0;
        for (std::size_t i = i0; i < i1; ++i)
          if (std::isfinite(mod[i] - y[i])) e += std::pow((mod[i] - y[i]) / setup.sigma_max.at(setup.channels[k]), 2);
        if (e > best) best = e, bc = k, bw = &w;
      }
    }
    const std::string& c = setup.channels[bc];
    const auto [i0, i1] = validate::WindowIndices(setup.t, bw->t0_s, std::min(bw->t1_s, bw->t0_s + 0.2));
    std::vector<double> tt(setup.t.begin() + static_cast<long>(i0), setup.t.begin() + static_cast<long>(i1));
    auto cut = [&](const std::vector<double>& v) {
      return std::vector<double>(v.begin() + static_cast<long>(i0), v.begin() + static_cast<long>(i1));
    };
    const std::string unit(validate::Measurement::SiUnit(c));
    report::Plot p;
    p.title = c + " in the " + bw->name + " window (where the base residual is largest)";
    p.x_label = "time (s)";
    p.y_label = c + " (" + unit + ", SI)";
    // All three on the record's times: every line breaks at its holes.
    const double break_step = validate::HoleMinStep(setup.measurement.nominal_dt_s);
    p.series.push_back(report::Series::MakeBroken("measured", tt, cut(setup.measurement.Channel(c)), break_step));
    p.series.push_back(report::Series::MakeBroken(
        "case as given", tt, cut(validate::InterpolateLinear(base_res.model.t, base_res.model.si.at(c), setup.t)),
        break_step));
    if (final_run)
      p.series.push_back(report::Series::MakeBroken(
          "with " + effects_label, tt,
          cut(validate::InterpolateLinear(final_res.model.t, final_res.model.si.at(c), setup.t)), break_step));
    html.AddFigure(report::RenderSvg(p), "Measured against modelled, before and after the accepted effects "
                                         "(the first 0.2 s of the window).");
  }
  if (!add_text.empty()) {
    html.AddSubsection("Add it and watch the error fall");
    html.AddParagraph(
        "Add these lines to the case (or use " + add_case +
        ", the case with the effects added), then run sprung compare on it with the same "
        "measurement: its history.csv and the History plot of the compare report show "
        "the error over the model revisions.");
    html.AddPreformatted(add_text);
    html.AddPreformatted("sprung compare " + add_case + " --measured " +
                         setup.measurement.source.string());
  }
  html.AddSection("Forward selection");
  {
    report::Table ts;
    ts.columns = {"step", "added", "delta_bic", "p_value_adjusted", "chi2_per_n_holdout_before",
                  "chi2_per_n_holdout_after", "fitted", "note"};
    for (const auto& js : jsteps)
      ts.rows.push_back({js["step"].get<long long>(), js["added"].get<std::string>(),
                         js.value("delta_bic", NAN), js.value("p_value_adjusted", NAN),
                         js["chi2_per_n_holdout_before"].get<double>(),
                         js["chi2_per_n_holdout_after"].get<double>(),
                         js.value("fitted_text", std::string()), js["note"].get<std::string>()});
    html.AddTable(ts, "each step refits every remaining candidate on top of the accepted ones; "
                      "the best is added only if it passes again (Delta BIC, held-out drop, "
                      "p-value, placebos)");
  }
  html.AddSection("Ranked candidates (step 1, against the case as given)");
  html.AddKeyValues(
      {{"measurement", setup.measurement.source.string()},
       {"training samples", static_cast<long long>(setup.n_train)},
       {"held-out samples", static_cast<long long>(setup.n_holdout)},
       {"held-out", args.holdout},
       {"n_eff / n (noise autocorrelation)", setup.n_eff_ratio},
       {"base chi2/n (training)", base.chi2_train / static_cast<double>(setup.n_train)},
       {"noise level limit (held-out chi2/n)", verdict.noise_limit_per_n},
       {"alignment", setup.alignment_note},
       {"trigger offset refined for the final model (s)", final_res.time_shift_s},
       {"integrator rtol", setup.rtol},
       {"wall time (s)", secs}});
  html.AddParagraph(
      "chi2 = sum ((model - measured) / sigma)^2, sigma per channel and window (table below). "
      "Information criteria with the effective sample size: chi2_eff = chi2 n_eff / n, "
      "AIC = chi2_eff + 2k, BIC = chi2_eff + k ln n_eff; Delta against the model before the step. "
      "A candidate is accepted if Delta BIC <= -" + Fmt(dopt.bic_threshold) +
      ", the held-out chi2_eff falls by >= " + Fmt(dopt.holdout_threshold) +
      ", its likelihood-ratio p-value (Bonferroni over the candidates of the step) is <= " +
      Fmt(dopt.p_threshold) + " and no placebo comes within " + Fmt(dopt.placebo_margin) +
      " of its BIC. Out-of-range fitted values are warnings. Every column is in diagnose.csv.");
  html.AddTable(brief);
  html.AddSubsection("Noise per channel and window");
  html.AddTable(NoiseTable(setup),
                "sigma used (SI unit of the channel): the larger of the pre-start sigma and the "
                "sigma where the motion is (second differences of the base residual); n the fitted "
                "samples (a tachometer's speed: one per held value), n_record the record samples "
                "behind them, n_eff the independent ones");
  for (const auto& n : notes) html.AddNote(n);
  {
    report::Plot p;
    p.title = "Delta BIC per candidate at step 1 (lower is better)";
    p.x_label = "rank";
    p.y_label = "Delta BIC (-)";
    std::vector<double> xr, yr, xp, yp;
    for (const auto& s : sel.steps.front().ranked) {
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
}

}  // namespace sprung::app
