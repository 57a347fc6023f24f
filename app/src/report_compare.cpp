// The files of `sprung compare` (report_compare.h).
#include "report_compare.h"

#include <cmath>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "commands.h"
#include "sprung/report/html_report.h"
#include "sprung/report/json_output.h"
#include "sprung/report/plot.h"
#include "sprung/validate/measurement.h"
#include "sprung/report/table.h"

namespace sprung::app {

namespace {

using report::Cell;

// The history of one measurement: the mean NRMSE over the revisions, each
// point labelled by what changed (a marker per revision), and the table of
// the changes.
void AddHistory(report::HtmlReport& html, const std::vector<validate::HistoryRow>& history,
                const std::string& measurement) {
  std::vector<double> rev, err;
  report::Plot hp;
  for (std::size_t k = 0; k < history.size(); ++k) {
    rev.push_back(static_cast<double>(k + 1));
    err.push_back(history[k].mean_nrmse);
    const std::string& label = history[k].short_change;
    hp.vertical_markers.push_back(
        {static_cast<double>(k + 1),
         "r" + std::to_string(k + 1) + (label.empty() ? std::string() : ": " + label)});
  }
  hp.title = "Error over model revisions";
  hp.x_label = "compare run";
  hp.y_label = "mean NRMSE (-)";
  hp.series.push_back(report::Series::Make("mean NRMSE", rev, err, report::Series::kLinesPoints));
  if (rev.size() == 1) hp.x_range = std::make_pair(0.5, 1.5);
  html.AddSection("History");
  html.AddFigure(report::RenderSvg(hp), "Mean NRMSE over all channels and windows, per compare "
                                        "run of this case against " + measurement +
                                            "; each run labelled by what changed.");
  report::Table t;
  t.columns = {"run", "time_utc", "model_revision", "case_file", "mean_nrmse_range", "change"};
  for (std::size_t k = 0; k < history.size(); ++k) {
    const auto& r = history[k];
    t.rows.push_back({static_cast<long long>(k + 1), r.time_utc, r.model_revision, r.case_file,
                      r.mean_nrmse, r.change.empty() ? std::string("(not recorded)") : r.change});
  }
  html.AddTable(t, "Model revisions compared with " + measurement +
                       ": what changed from the previous revision (effects added, keys old -> new)");
}

}  // namespace

void WriteCompareReport(const validate::CompareResult& r,
                        const std::vector<validate::HistoryRow>& history,
                        const std::filesystem::path& out) {
  const validate::Measurement& meas = r.measurement;
  const auto& al = r.alignment;
  report::HtmlReport html("sprung compare: " + r.case_name);
  html.SetProgramVersion("sprung " + Version());
  html.AddSection("Measurement");
  html.AddKeyValues({{"file", meas.source.string()},
                     {"samples", static_cast<long long>(meas.size())},
                     {"sample rate (Hz)", meas.sample_rate_hz},
                     {"accelerometer high-pass (Hz)", meas.accelerometer_highpass_hz},
                     {"trigger offset found (s)", al.ok ? Cell(al.offset_s) : Cell(al.message)},
                     {"aligned on", r.align_channel},
                     {"model revision", r.model_revision}});
  for (const auto& n : meas.notes) html.AddNote(n);
  // Holes: shown as breaks in the plots (a NaN point inside each hole).
  nlohmann::json jholes = nlohmann::json::array();
  for (const auto& h : r.holes)
    jholes.push_back({{"t_before_s", h.t_before_s}, {"t_after_s", h.t_after_s},
                      {"duration_s", h.duration_s()}, {"missing_samples", h.missing_samples},
                      {"line", h.line}});
  // A line never crosses a hole (the same steps as the record's holes).
  const double break_step = validate::HoleMinStep(meas.nominal_dt_s);
  auto with_breaks = [&](const char* label, const std::vector<double>& y) {
    return report::Series::MakeBroken(label, r.t, y, break_step);
  };

  html.AddSection("Overlays and residuals");
  for (const auto& c : r.channels) {
    const std::string unit(validate::Measurement::SiUnit(c.name));
    report::Plot p;
    p.title = c.name + ": model and measurement";
    p.x_label = "time (s)";
    p.y_label = c.name + " (" + unit + ")";
    p.series.push_back(with_breaks("measured", c.measured));
    p.series.push_back(with_breaks("model", c.model));
    p.vertical_markers = {{r.t_on_s, "motor on"}, {r.t_off_s, "motor off"}};
    html.AddFigure(report::RenderSvg(p), "Model (virtual sensor, same axes and high-pass) and "
                                         "measurement of " + c.name + ", SI units.");
    report::Plot pr;
    pr.title = c.name + ": residual (model - measured)";
    pr.x_label = "time (s)";
    pr.y_label = "residual (" + unit + ")";
    pr.series.push_back(with_breaks("residual", c.residual));
    html.AddFigure(report::RenderSvg(pr), "Residual of " + c.name + ".");
  }

  nlohmann::json jwindows = nlohmann::json::array();
  for (const auto& w : r.coverage)
    jwindows.push_back({{"window", w.window.name}, {"t0_s", w.window.t0_s},
                        {"t1_s", w.window.t1_s}, {"covered", w.covered},
                        {"covered_fraction", w.fraction}});
  if (!r.record_notes.empty()) {
    html.AddSection("Record coverage and holes");
    for (const auto& n : r.record_notes) html.AddNote(n);
  }

  html.AddSection("Where the model fails");
  nlohmann::json jloc = nlohmann::json::array();
  if (r.localization) {
    for (const auto& f : r.localization->findings)
      jloc.push_back({{"channel", f.channel}, {"window", f.window},
                      {"frequency_hz", f.frequency_hz}, {"share_of_all", f.share_of_all},
                      {"nearest_mode", f.nearest_mode}, {"nearest_mode_hz", f.nearest_mode_hz}});
    html.AddPreformatted(r.localization->Summary());
    for (const auto& n : r.localization->notes) html.AddNote(n);
  } else if (!r.localization_error.empty()) {
    html.AddNote("localisation not available: " + r.localization_error);
  }

  // Metrics table and files.
  report::Table mt;
  mt.columns = {"channel", "window", "covered_fraction", "nrmse_range", "peak_error_rel",
                "peak_time_error_s", "dominant_model_Hz", "dominant_measured_Hz",
                "sprague_geers_M", "sprague_geers_P", "sprague_geers_C", "iso18571_rating"};
  nlohmann::json jm = nlohmann::json::array();
  for (const auto& m : r.metrics) {
    mt.rows.push_back({m.channel, m.window, m.covered_fraction, m.nrmse_range, m.peak_error_rel,
                       m.peak_time_error_s,
                       m.dominant_model_hz, m.dominant_measured_hz, m.sprague_geers.magnitude,
                       m.sprague_geers.phase, m.sprague_geers.combined, m.iso.overall});
    jm.push_back({{"channel", m.channel}, {"window", m.window}, {"covered", m.covered},
                  {"covered_fraction", m.covered_fraction}, {"nrmse_range", m.nrmse_range},
                  {"peak_error_rel", m.peak_error_rel}, {"peak_time_error_s", m.peak_time_error_s},
                  {"dominant_error_hz", m.dominant_error_hz},
                  {"sprague_geers_c", m.sprague_geers.combined}, {"iso_rating", m.iso.overall}});
  }
  html.AddSection("Metrics per channel and window");
  html.AddTable(mt, "NRMSE normalised by the measured range; ISO/TS 18571-style rating (1 = perfect)");
  report::WriteCsv(out / "metrics.csv", mt);

  AddHistory(html, history, meas.source.filename().string());

  nlohmann::json j;
  j["case"] = r.case_name;
  j["measurement"] = meas.source.string();
  j["model_revision"] = r.model_revision;
  j["trigger_offset_s"] = al.ok ? al.offset_s : NAN;
  j["aligned_on"] = r.align_channel;
  j["metrics"] = jm;
  j["findings"] = jloc;
  j["mean_nrmse_range"] = r.mean_nrmse;
  j["notes"] = meas.notes;
  j["holes"] = jholes;
  j["windows"] = jwindows;
  j["record_notes"] = r.record_notes;
  if (!history.empty()) j["change"] = history.back().change;
  report::WriteJson(out / "compare.json", j);
  html.Write(out / "report.html");
}

}  // namespace sprung::app
