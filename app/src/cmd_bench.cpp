// Test-bench commands: `sprung synth` (a section 9 file as a bench would write
// it, from the model) and `sprung compare` (model against a measurement, per
// channel and window, and where the residual sits).
#include <chrono>
#include <cmath>
#include <ctime>
#include <fstream>
#include <functional>
#include <iomanip>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>

#include "commands.h"
#include "sprung/validate/fit.h"
#include "sprung/case_loader.h"
#include "sprung/csv.h"
#include "sprung/atomic_file.h"
#include "sprung/equilibrium.h"
#include "sprung/simulation.h"
#include "sprung/errors.h"
#include "sprung/report/html_report.h"
#include "sprung/report/json_output.h"
#include "sprung/report/plot.h"
#include "sprung/report/table.h"
#include "sprung/validate/align.h"
#include "sprung/validate/localize.h"
#include "sprung/validate/measurement.h"
#include "sprung/validate/metrics.h"
#include "sprung/validate/signals.h"
#include "sprung/validate/spectrum.h"
#include "sprung/validate/synth.h"

namespace sprung::app {

using validate::BenchChannels;
using validate::SimulateBenchChannels;

namespace {

constexpr double kPi = std::numbers::pi;
using report::Cell;

std::string Fmt(double v, int p = 4) {
  std::ostringstream os;
  os << std::setprecision(p) << v;
  return os.str();
}

// The model's view of the section 9 channels, SI, on the simulation's output
// grid: crank angle (rad) and speed (rad/s) relative to the block, cylinder
// pressure (Pa), and the accelerometer (specific force in B axes, m/s^2, with
// the sensor's first-order AC-coupling high-pass applied).
struct ModelChannels {
  std::vector<double> t;
  std::map<std::string, std::vector<double>> si;
};

ModelChannels SimulateChannels(const CaseFile& file, double output_rate_hz,
                               SimulationResult* result_out = nullptr,
                               std::shared_ptr<const Model>* model_out = nullptr) {
  // One implementation for compare, calibrate, diagnose (validate/fit.h): the
  // unit at rest before motor-on (pre-start samples), the sensor's high-pass.
  CaseSolverSettings solver;
  (void)BuildModel(file, &solver);
  BenchChannels b = SimulateBenchChannels(file, output_rate_hz, /*sensor_highpass=*/true,
                                          solver.integrator.rtol, result_out, model_out);
  ModelChannels c;
  c.t = std::move(b.t);
  c.si = std::move(b.si);
  return c;
}

std::string CaseRevision(const CaseFile& file) {
  // A short content hash of the case text (FNV-1a), so that compare history
  // rows say which model revision they belong to.
  const std::string text = file.ToToml();
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char ch : text) h = (h ^ ch) * 1099511628211ull;
  std::ostringstream os;
  os << std::hex << std::setw(16) << std::setfill('0') << h;
  return os.str().substr(0, 10);
}

std::string NowUtc() {
  const std::time_t t = std::time(nullptr);
  std::ostringstream os;
  os << std::put_time(std::gmtime(&t), "%Y-%m-%dT%H:%M:%SZ");
  return os.str();
}

}  // namespace

int RunSynth(const SynthArgs& args, const GlobalOptions& global) {
  CaseFile file = CaseFile::Load(ResolveCasePath(args.case_path));
  const auto probe = BuildModel(file);
  const double fs = args.sample_rate_hz > 0 ? args.sample_rate_hz : probe->sensor().sample_rate_hz;
  // The measurement chain: the preset's values, then each option given.
  const bool ideal = args.chain == "ideal";
  const double k = args.clean ? 0.0 : args.noise_scale;
  validate::BenchOptions bo;
  bo.speed.source = validate::ParseSpeedSensor(
      args.speed_source.value_or(ideal ? std::string("direct") : std::string("encoder")));
  bo.speed.encoder_counts_per_rev = args.encoder_counts_per_rev.value_or(4096);
  bo.speed.smoothing_s = args.speed_smoothing_s.value_or(2e-3);
  bo.speed.tacho_pulses_per_rev = args.tacho_pulses_per_rev.value_or(1);
  bo.speed.write_header = !args.no_chain_header;
  // --clean keeps the encoder's differentiation but not its quantisation.
  if (args.clean) bo.speed.encoder_counts_per_rev = 1 << 24;
  const bool speed_direct = bo.speed.source == validate::SpeedSensor::kDirect;
  // Direct speed: 0.5 rad/s (~4.8 rpm) white noise; an encoder's noise is its quantisation.
  const double speed_noise_si =
      args.speed_noise_rpm ? *args.speed_noise_rpm * kPi / 30 : (speed_direct ? 0.5 : 0.0);
  const double acc_noise = args.acc_noise_ms2.value_or(0.05);
  const double acc_pink = args.acc_pink_ms2.value_or(ideal ? 0.0 : 0.02);
  const int acc_bits = args.clean ? 0 : args.acc_bits.value_or(16);
  const double acc_range = args.acc_range_ms2.value_or(50.0);
  if (!(acc_range > 0) || speed_noise_si < 0 || acc_noise < 0 || acc_pink < 0)
    throw InputError("synth: --acc-range must be > 0 and --speed-noise, --acc-noise, --acc-pink >= 0");
  // The true sensor: the stated point plus --sensor-offset (the header states the point).
  const Eigen::Vector3d sp = probe->sensor().point;
  if (!args.sensor_offset_mm.empty()) {
    const Eigen::Vector3d truth =
        sp + 1e-3 * Eigen::Vector3d(args.sensor_offset_mm[0], args.sensor_offset_mm[1],
                                    args.sensor_offset_mm[2]);
    std::ostringstream os;
    os.precision(17);
    os << "\"[" << truth.x() * 1e3 << ", " << truth.y() * 1e3 << ", " << truth.z() * 1e3 << "] mm\"";
    file.Set("sensor.point", os.str(), true);
  }
  for (std::size_t i = 0; i < args.sensor_tilt_deg.size() && i < 3; ++i)
    bo.accelerometer_tilt_rad[i] = args.sensor_tilt_deg[i] * kPi / 180;
  // Fine model grid: 4x the bench rate (the emulator samples it). The raw
  // specific force goes in: EmulateBench applies the sensor high-pass itself
  // (high-passing here too would filter twice).
  const BenchChannels mc = SimulateBenchChannels(file, 4 * fs, /*sensor_highpass=*/false);
  bo.sample_rate_hz = fs;
  // File times t_file = t_true + offset; the file starts 0.1 s before the
  // motor is switched on (pre-start samples at rest, for the noise estimate).
  bo.t_start_s = -0.1 + std::max(0.0, args.trigger_offset_s);
  bo.t_end_s = mc.t.back() + std::min(0.0, args.trigger_offset_s);
  bo.trigger_offset_s = args.trigger_offset_s;
  bo.dropped_samples = args.dropped_samples;
  bo.nan_cells = args.nan_cells;
  bo.holes = args.holes;
  bo.hole_length_s = args.hole_length_s;
  bo.seed = args.seed;
  bo.accelerometer_highpass_hz = args.acc_highpass_hz.value_or(probe->sensor().highpass_hz);
  bo.accelerometer_position_m = std::array<double, 3>{sp.x(), sp.y(), sp.z()};
  std::vector<validate::BenchChannel> ch;
  auto add = [&](const std::string& name, double noise, double lo, double hi, int bits,
                 double drift, double pink = 0.0) {
    validate::BenchChannel c;
    c.name = name;
    c.values_si = mc.si.at(name);
    c.noise_sd_si = noise * k;
    c.adc_bits = args.clean ? 0 : bits;
    c.adc_min_si = lo;
    c.adc_max_si = hi;
    c.drift_rate_si_per_s = drift * k;
    c.pink_sd_si = pink * k;
    ch.push_back(c);
  };
  add("crank_angle_deg", speed_direct ? 0.001 : 0.0, -1e6, 1e6, 0, 0.0);  // direct: ~0.06 deg
  add("crank_speed_rpm", speed_noise_si, -1e4, 1e4, 0, 0.0);
  if (mc.si.count("cylinder_pressure_bar")) add("cylinder_pressure_bar", 2000.0, 0, 2e6, 16, 50.0);
  for (char ax : {'x', 'y', 'z'})  // IEPE accelerometer, 16-bit ADC over +-50 m/s^2
    add(std::string("acc_") + ax + "_ms2", acc_noise, -acc_range, acc_range, acc_bits, 0.0,
        acc_pink);
  const validate::Measurement m = validate::EmulateBench(mc.t, ch, bo);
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
  validate::MeasurementReadOptions ro;
  const validate::Measurement meas = validate::ReadMeasurement(args.measured, ro);
  CaseFile file = CaseFile::Load(ResolveCasePath(args.case_path));
  // Compare like with like: the virtual accelerometer sits where the real one was.
  if (meas.accelerometer_position_m) {
    const auto& p = *meas.accelerometer_position_m;
    std::ostringstream os;
    os.precision(17);
    os << "\"[" << p[0] << ", " << p[1] << ", " << p[2] << "] m\"";
    if (file.Exists("sensor.point")) file.Set("sensor.point", os.str());
  }
  if (file.Exists("sensor.highpass")) {
    std::ostringstream os;
    os.precision(17);
    os << "\"" << meas.accelerometer_highpass_hz << " Hz\"";
    file.Set("sensor.highpass", os.str());
  }
  SimulationResult sim;
  std::shared_ptr<const Model> model;
  const double rate = std::max(10000.0, 4 * meas.sample_rate_hz);
  const ModelChannels mc = SimulateChannels(file, rate, &sim, &model);
  const auto out = args.out_dir.empty() ? DefaultOutDir(model->name()) / "compare" : args.out_dir;

  // Trigger offset from the crank speed (or the first common channel).
  std::string align_channel;
  for (const char* c : {"crank_speed_rpm", "crank_angle_deg", "acc_y_ms2", "acc_x_ms2"})
    if (meas.Has(c) && mc.si.count(c)) {
      align_channel = c;
      break;
    }
  if (align_channel.empty())
    throw InputError(args.measured.string() +
                     ": no channel in common with the model (crank_speed_rpm, crank_angle_deg, "
                     "cylinder_pressure_bar, acc_x_ms2, acc_y_ms2, acc_z_ms2)");
  std::vector<double> t_meas = meas.t;
  const validate::Alignment al = validate::AlignToModel(
      mc.t, mc.si.at(align_channel), meas.t, meas.Channel(align_channel), meas.nominal_dt_s);
  if (al.ok && !args.no_align) t_meas = validate::ShiftTime(meas.t, al.offset_s);

  const auto& sim_settings = model->simulation();
  const std::vector<validate::TimeWindow> windows = {
      {"start", sim_settings.t_on, sim_settings.t_on + model->responses().start_window},
      {"steady", sim_settings.t_off - model->responses().steady_window, sim_settings.t_off},
      {"stop", sim_settings.t_off, sim_settings.t_end}};

  report::HtmlReport html("sprung compare: " + model->name());
  html.SetProgramVersion("sprung " + Version());
  html.AddSection("Measurement");
  html.AddKeyValues({{"file", meas.source.string()},
                     {"samples", static_cast<long long>(meas.size())},
                     {"sample rate (Hz)", meas.sample_rate_hz},
                     {"accelerometer high-pass (Hz)", meas.accelerometer_highpass_hz},
                     {"trigger offset found (s)", al.ok ? Cell(al.offset_s) : Cell(al.message)},
                     {"aligned on", align_channel},
                     {"model revision", CaseRevision(file)}});
  for (const auto& n : meas.notes) html.AddNote(n);
  // Holes of the record: listed, left out of every metric (never interpolated
  // across), and shown as breaks in the plots.
  const std::string file_name = meas.source.string();
  std::vector<std::string> record_notes;  // also on stderr and in compare.json
  const std::vector<validate::TimeGap> holes = meas.Holes();
  nlohmann::json jholes = nlohmann::json::array();
  for (const auto& h : holes) {
    record_notes.push_back(file_name + ": hole of " + Fmt(h.duration_s(), 4) + " s after t = " +
                           Fmt(h.t_before_s, 6) + " s (line " + std::to_string(h.line) + ", " +
                           std::to_string(h.missing_samples) +
                           " samples missing): left out of every metric");
    jholes.push_back({{"t_before_s", h.t_before_s}, {"t_after_s", h.t_after_s},
                      {"duration_s", h.duration_s()}, {"missing_samples", h.missing_samples},
                      {"line", h.line}});
  }
  auto with_breaks = [&](const std::vector<double>& y) {
    // A NaN point inside each hole, so that the plotted lines stop there.
    report::Series s;
    std::size_t k = 0;
    for (std::size_t i = 0; i < y.size(); ++i) {
      if (k < holes.size() && holes[k].index == i) {
        s.x.push_back(0.5 * (t_meas[i - 1] + t_meas[i]));
        s.y.push_back(NAN);
        ++k;
      }
      s.x.push_back(t_meas[i]);
      s.y.push_back(y[i]);
    }
    return s;
  };

  std::vector<validate::ChannelMetrics> metrics;
  std::vector<validate::ResidualChannel> residuals;
  std::map<std::string, std::vector<double>> model_on_t;
  html.AddSection("Overlays and residuals");
  for (const auto& [name, values] : meas.channels_si) {
    if (!mc.si.count(name)) continue;
    // The crank angle is compared after removing its start value (encoders are zeroed).
    std::vector<double> mod = validate::ResampleLinear(mc.t, mc.si.at(name), t_meas);
    std::vector<double> mes = values;
    model_on_t[name] = mod;
    auto ms = validate::CompareChannelWindows(name, t_meas, mod, mes, windows);
    metrics.insert(metrics.end(), ms.begin(), ms.end());
    validate::ResidualChannel rc;
    rc.name = name;
    rc.values.resize(mod.size());
    double lo = 1e300, hi = -1e300;
    for (std::size_t i = 0; i < mod.size(); ++i) {
      rc.values[i] = mod[i] - mes[i];
      if (std::isfinite(mes[i])) lo = std::min(lo, mes[i]), hi = std::max(hi, mes[i]);
    }
    rc.scale = hi > lo ? hi - lo : 1.0;
    if (name != "crank_angle_deg") residuals.push_back(rc);
    const std::string unit(validate::Measurement::SiUnit(name));
    report::Plot p;
    p.title = name + ": model and measurement";
    p.x_label = "time (s)";
    p.y_label = name + " (" + unit + ")";
    const report::Series mes_s = with_breaks(mes), mod_s = with_breaks(mod);
    p.series.push_back(report::Series::Make("measured", mes_s.x, mes_s.y));
    p.series.push_back(report::Series::Make("model", mod_s.x, mod_s.y));
    p.vertical_markers = {{sim_settings.t_on, "motor on"}, {sim_settings.t_off, "motor off"}};
    html.AddFigure(report::RenderSvg(p), "Model (virtual sensor, same axes and high-pass) and "
                                         "measurement of " + name + ", SI units.");
    report::Plot pr;
    pr.title = name + ": residual (model - measured)";
    pr.x_label = "time (s)";
    pr.y_label = "residual (" + unit + ")";
    const report::Series res_s = with_breaks(rc.values);
    pr.series.push_back(report::Series::Make("residual", res_s.x, res_s.y));
    html.AddFigure(report::RenderSvg(pr), "Residual of " + name + ".");
  }

  // Windows the record covers: the metrics say per channel; a window is
  // covered if any channel is, to the largest fraction any channel reaches.
  nlohmann::json jwindows = nlohmann::json::array();
  std::vector<validate::TimeWindow> covered_windows;
  for (const auto& w : windows) {
    bool covered = false;
    double fraction = 0;
    std::size_t n_holes = 0;
    for (const auto& m : metrics) {
      if (m.window != w.name) continue;
      covered |= m.covered;
      fraction = std::max(fraction, m.covered_fraction);
      n_holes = std::max(n_holes, m.holes.size());
    }
    const std::string span = "window '" + w.name + "' [" + Fmt(w.t0_s) + ", " + Fmt(w.t1_s) +
                             ") s";
    const std::string record = "the record covers " + Fmt(t_meas.front()) + " to " +
                               Fmt(t_meas.back()) + " s";
    if (!covered) {
      record_notes.push_back(file_name + ": " + span + " is not covered (" + record +
                             "): no metrics for it");
    } else {
      covered_windows.push_back(w);
      if (fraction < 0.99)
        record_notes.push_back(file_name + ": " + span + " is only partly covered, " +
                               Fmt(100 * fraction, 3) + " % (" + record +
                               (n_holes ? ", with holes" : "") + "): metrics on that part");
    }
    jwindows.push_back({{"window", w.name}, {"t0_s", w.t0_s}, {"t1_s", w.t1_s},
                        {"covered", covered}, {"covered_fraction", fraction}});
  }
  if (covered_windows.empty())
    throw InputError(file_name + ": the record (" + Fmt(t_meas.front()) + " to " +
                     Fmt(t_meas.back()) +
                     " s after alignment) covers none of the windows start, steady, stop");
  if (!record_notes.empty()) {
    html.AddSection("Record coverage and holes");
    for (const auto& n : record_notes) html.AddNote(n);
  }

  // Where it fails.
  const ModalResult modal = ModalAnalysis(*model, sim.equilibrium);
  std::vector<validate::ModelMode> modes;
  for (const auto& m : modal.modes) modes.push_back({m.label, m.frequency_hz});
  std::vector<double> theta_on_t;
  const std::vector<double>* theta = nullptr;
  if (model_on_t.count("crank_angle_deg")) {
    theta_on_t = model_on_t["crank_angle_deg"];
    theta = &theta_on_t;
  }
  html.AddSection("Where the model fails");
  nlohmann::json jloc = nlohmann::json::array();
  if (!residuals.empty()) {
    try {
      const validate::Localization loc =
          validate::LocalizeResiduals(t_meas, residuals, covered_windows, modes, theta);
      std::string text;
      for (const auto& f : loc.findings) {
        jloc.push_back({{"channel", f.channel}, {"window", f.window},
                        {"frequency_hz", f.frequency_hz}, {"share_of_all", f.share_of_all},
                        {"nearest_mode", f.nearest_mode}, {"nearest_mode_hz", f.nearest_mode_hz}});
      }
      html.AddPreformatted(loc.Summary());
      for (const auto& n : loc.notes) html.AddNote(n);
    } catch (const std::exception& e) {
      html.AddNote(std::string("localisation not available: ") + e.what());
    }
  }

  // Metrics table and files.
  report::Table mt;
  mt.columns = {"channel", "window", "covered_fraction", "nrmse_range", "peak_error_rel",
                "peak_time_error_s", "dominant_model_Hz", "dominant_measured_Hz",
                "sprague_geers_M", "sprague_geers_P", "sprague_geers_C", "iso18571_rating"};
  nlohmann::json jm = nlohmann::json::array();
  for (const auto& m : metrics) {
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

  // History per case and measurement file: one row per compare run.
  const auto history_path = out / "history.csv";
  double mean_nrmse = 0;
  int n = 0;
  for (const auto& m : metrics)
    if (std::isfinite(m.nrmse_range) && m.channel != "crank_angle_deg") mean_nrmse += m.nrmse_range, ++n;
  if (n) mean_nrmse /= n;
  {
    std::string previous;
    if (std::filesystem::exists(history_path)) {
      std::ifstream in(history_path);
      std::stringstream ss;
      ss << in.rdbuf();
      previous = ss.str();
    }
    std::ostringstream row;
    row.precision(10);
    if (previous.empty()) previous = "time_utc,model_revision,measurement,mean_nrmse_range\n";
    row << NowUtc() << "," << CaseRevision(file) << "," << meas.source.filename().string() << ","
        << mean_nrmse << "\n";
    WriteFileAtomic(history_path, previous + row.str());
  }
  {
    CsvReadOptions co;
    co.allow_missing = true;
    std::ifstream in(history_path);
    std::vector<double> rev, err;
    std::string line;
    std::getline(in, line);
    int k = 0;
    while (std::getline(in, line)) {
      auto f = SplitCsvLine(line, ',');
      if (f.size() >= 4 && f[2] == meas.source.filename().string()) {
        rev.push_back(++k);
        err.push_back(std::atof(f[3].c_str()));
      }
    }
    report::Plot hp;
    hp.title = "Error over model revisions";
    hp.x_label = "compare run";
    hp.y_label = "mean NRMSE (-)";
    hp.series.push_back(report::Series::Make("mean NRMSE", rev, err, report::Series::kLinesPoints));
    html.AddSection("History");
    html.AddFigure(report::RenderSvg(hp), "Mean NRMSE over all channels and windows, per compare "
                                          "run of this case against " +
                                              meas.source.filename().string() + ".");
  }
  nlohmann::json j;
  j["case"] = model->name();
  j["measurement"] = meas.source.string();
  j["model_revision"] = CaseRevision(file);
  j["trigger_offset_s"] = al.ok ? al.offset_s : NAN;
  j["aligned_on"] = align_channel;
  j["metrics"] = jm;
  j["findings"] = jloc;
  j["mean_nrmse_range"] = mean_nrmse;
  j["notes"] = meas.notes;
  j["holes"] = jholes;
  j["windows"] = jwindows;
  j["record_notes"] = record_notes;
  report::WriteJson(out / "compare.json", j);
  html.Write(out / "report.html");
  if (!global.quiet)
    for (const auto& n : record_notes) std::cerr << "compare: " << n << "\n";
  if (!global.quiet)
    std::cerr << "compare: mean NRMSE " << Fmt(mean_nrmse, 3) << ", trigger offset "
              << (al.ok ? Fmt(al.offset_s * 1e3, 4) + " ms" : al.message) << "; wrote "
              << out.string() << "\n";
  return kExitOk;
}

}  // namespace sprung::app
