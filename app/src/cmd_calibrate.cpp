// `sprung calibrate`: bounded least-squares calibration of chosen case keys
// against a test-bench measurement (virtual sensor, noise-weighted residuals,
// confidence intervals, correlation matrix, error before and after, the
// calibrated case written as a new case file).
#include <chrono>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "format.h"
#include "commands.h"
#include "fit_args.h"
#include "sprung/study/calibration_keys.h"
#include "sprung/validate/fit.h"
#include "sprung/validate/measurement.h"
#include "sprung/atomic_file.h"
#include "sprung/errors.h"
#include "sprung/report/html_report.h"
#include "sprung/report/json_output.h"
#include "sprung/report/plot.h"
#include "sprung/report/table.h"
#include "sprung/units.h"

namespace sprung::app {

using study::CalibrationKey;
using study::ParseCalibrationKeys;
using validate::FitOutcome;
using validate::FitSetup;
using validate::PrepareFit;
using validate::Residuals;

namespace {

using report::Cell;



}  // namespace

int RunCalibrate(const CalibrateArgs& args, const GlobalOptions& global) {
  const auto t_start = std::chrono::steady_clock::now();
  const FitSetup setup = PrepareFit(args.case_path, args.measured, FitSetupOptionsFrom(args));
  const std::vector<CalibrationKey> keys = ParseCalibrationKeys(args.keys, setup.base);
  const auto out =
      args.out_dir.empty() ? DefaultOutDir(setup.case_name) / "calibrate" : args.out_dir;
  std::filesystem::create_directories(out);

  validate::LeastSquaresOptions lo;
  lo.max_evaluations = args.max_evaluations;
  lo.max_iterations = args.max_iterations;
  if (!global.quiet)
    for (const auto& n : setup.record_notes) std::cerr << "calibrate: " << n << "\n";
  if (!global.quiet)
    std::cerr << "calibrate: " << keys.size() << " keys, " << setup.n_train << " samples ("
              << setup.channels.size() << " channels), n_eff/n = " << Fmt(setup.n_eff_ratio, 3)
              << "; " << setup.alignment_note << "\n";
  const study::CalibrationRun run = study::Calibrate(setup, keys, lo);
  const FitOutcome& fo = run.outcome;
  const validate::LeastSquaresResult& r = fo.fit;
  const Residuals& rb = run.before;
  const Residuals& ra = run.after;
  const auto& mb = run.metrics_before;
  const auto& ma = run.metrics_after;
  const CaseFile& calibrated = run.calibrated;

  const auto case_out = out / (setup.case_name + "-calibrated.toml");
  std::ostringstream toml;
  toml << "# Calibrated by sprung calibrate against " << setup.measurement.source.string()
       << "\n# keys:";
  for (std::size_t i = 0; i < keys.size(); ++i)
    toml << " " << keys[i].key << " = " << ValueWithError(r.x[i], r.standard_error[i], keys[i].unit, 6, 3);
  toml << "\n" << calibrated.ToToml();
  WriteFileAtomic(case_out, toml.str());

  // Tables.
  report::Table pt;
  pt.columns = {"key",      "unit",      "initial",     "estimate",    "standard_error",
                "ci95_low", "ci95_high", "lower_bound", "upper_bound", "at_bound"};
  nlohmann::json jp = nlohmann::json::array();
  for (std::size_t i = 0; i < keys.size(); ++i) {
    const auto& k = keys[i];
    pt.rows.push_back({k.key, k.unit, InUnit(r.x_initial[i], k.unit), InUnit(r.x[i], k.unit),
                       InUnit(r.standard_error[i], k.unit), InUnit(r.ci_low[i], k.unit),
                       InUnit(r.ci_high[i], k.unit), InUnit(k.lower, k.unit),
                       InUnit(k.upper, k.unit), static_cast<long long>(r.at_bound[i])});
    jp.push_back({{"key", k.key},
                  {"unit", k.unit},
                  {"initial", InUnit(r.x_initial[i], k.unit)},
                  {"estimate", InUnit(r.x[i], k.unit)},
                  {"standard_error", InUnit(r.standard_error[i], k.unit)},
                  {"ci95", {InUnit(r.ci_low[i], k.unit), InUnit(r.ci_high[i], k.unit)}},
                  {"estimate_si", r.x[i]},
                  {"standard_error_si", r.standard_error[i]},
                  {"at_bound", static_cast<bool>(r.at_bound[i])}});
  }
  report::Table ct;
  ct.columns = {"key"};
  for (const auto& k : keys) ct.columns.push_back(k.key);
  nlohmann::json jc = nlohmann::json::array();
  for (std::size_t i = 0; i < keys.size(); ++i) {
    std::vector<Cell> row = {keys[i].key};
    nlohmann::json jr = nlohmann::json::array();
    for (std::size_t j = 0; j < keys.size(); ++j) {
      const double c = r.correlation(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j));
      row.push_back(c);
      jr.push_back(c);
    }
    ct.rows.push_back(row);
    jc.push_back(jr);
  }
  report::Table et;
  et.columns = {"channel",     "window",         "nrmse_before",
                "nrmse_after", "rmse_before_si", "rmse_after_si"};
  nlohmann::json je = nlohmann::json::array();
  for (std::size_t i = 0; i < mb.size() && i < ma.size(); ++i) {
    et.rows.push_back({mb[i].channel, mb[i].window, mb[i].nrmse_range, ma[i].nrmse_range,
                       mb[i].rmse, ma[i].rmse});
    je.push_back({{"channel", mb[i].channel},
                  {"window", mb[i].window},
                  {"nrmse_before", mb[i].nrmse_range},
                  {"nrmse_after", ma[i].nrmse_range}});
  }
  report::WriteCsv(out / "calibration.csv", pt);
  report::WriteCsv(out / "correlation.csv", ct);
  report::WriteCsv(out / "error_before_after.csv", et);
  const double secs =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();

  nlohmann::json j;
  j["case"] = setup.case_name;
  j["measurement"] = setup.measurement.source.string();
  j["status"] = r.status;
  j["ok"] = r.ok;
  j["message"] = fo.message;
  j["parameters"] = jp;
  j["correlation"] = jc;
  j["error_before_after"] = je;
  j["chi2_per_n_before"] = r.chi2_initial / static_cast<double>(r.n);
  j["chi2_per_n_after"] = r.chi2 / static_cast<double>(r.n);
  j["n"] = r.n;
  j["n_eff"] = r.n_eff;
  j["residual_variance"] = r.residual_variance;
  j["evaluations"] = r.evaluations;
  j["trigger_offset_s"] = setup.offset_s;
  j["channels"] = setup.channels;
  j["notes"] = setup.notes;
  j["noise"] = NoiseJson(setup);
  j["calibrated_case"] = case_out.string();
  j["seconds"] = secs;
  report::WriteJson(out / "calibrate.json", j);

  report::HtmlReport html("sprung calibrate: " + setup.case_name);
  html.SetProgramVersion("sprung " + Version());
  html.AddSection("Calibration");
  html.AddKeyValues({{"measurement", setup.measurement.source.string()},
                     {"channels",
                      [&] {
                        std::string s;
                        for (const auto& c : setup.channels) s += (s.empty() ? "" : ", ") + c;
                        return s;
                      }()},
                     {"samples n", static_cast<long long>(r.n)},
                     {"effective samples n_eff", r.n_eff},
                     {"chi2 / n before", r.chi2_initial / static_cast<double>(r.n)},
                     {"chi2 / n after", r.chi2 / static_cast<double>(r.n)},
                     {"status", r.status},
                     {"evaluations", static_cast<long long>(r.evaluations)},
                     {"alignment", setup.alignment_note},
                     {"wall time (s)", secs},
                     {"calibrated case", case_out.string()}});
  html.AddParagraph(
      "Weighted least squares: residuals (model - measured) / sigma, sigma per channel and "
      "window (table below). Standard errors from the Jacobian at the optimum: "
      "cov = s^2 (n / n_eff) (J^T J)^-1, s^2 = chi2 / (n - p n / n_eff); n_eff from the noise "
      "autocorrelation (integrated autocorrelation time). Intervals: Student t with n_eff - p "
      "degrees of freedom, 95 %.");
  for (const auto& n : setup.notes) html.AddNote(n);
  report::TableFormat pf;
  pf.caption = "Estimates in the unit of the case key";
  html.AddTable(pt, pf);
  html.AddSubsection("Parameter correlation");
  html.AddTable(ct);
  html.AddSubsection("Noise per channel and window");
  html.AddTable(NoiseTable(setup),
                "sigma used (SI unit of the channel): the larger of the pre-start sigma and the "
                "sigma where the motion is (second differences of the base residual); n the fitted "
                "samples (a tachometer's speed: one per held value), n_record the record samples "
                "behind them, n_eff the independent ones");
  html.AddSubsection("Error before and after (NRMSE by the measured range)");
  html.AddTable(et);
  html.AddSection("Overlays");
  for (const auto& c : setup.channels) {
    report::Plot p;
    p.title = c + ": measured, before and after calibration";
    p.x_label = "time (s)";
    p.y_label = c + " (" + std::string(validate::Measurement::SiUnit(c)) + ")";
    // The measured line breaks at the record's holes; the model is continuous.
    p.series.push_back(report::Series::MakeBroken(
        "measured", setup.t, setup.measurement.Channel(c),
        validate::HoleMinStep(setup.measurement.nominal_dt_s)));
    p.series.push_back(report::Series::Make("before", rb.model.t, rb.model.si.at(c)));
    p.series.push_back(report::Series::Make("after", ra.model.t, ra.model.si.at(c)));
    html.AddFigure(report::RenderSvg(p),
                   "Virtual sensor (same axes and high-pass) and measurement, SI units.");
  }
  html.Write(out / "report.html");
  if (!global.quiet) {
    std::cerr << "calibrate: " << r.message << "\n";
    for (std::size_t i = 0; i < keys.size(); ++i)
      std::cerr << "  " << keys[i].key << " = " << ValueWithError(r.x[i], r.standard_error[i], keys[i].unit, 6, 3)
                << " (95 %: " << Fmt(InUnit(r.ci_low[i], keys[i].unit), 5) << " .. "
                << Fmt(InUnit(r.ci_high[i], keys[i].unit), 5) << ")\n";
    std::cerr << "calibrate: wrote " << out.string() << " (" << Fmt(secs, 3) << " s)\n";
  }
  return r.ok ? kExitOk : kExitRunFailed;
}

}  // namespace sprung::app
