// `sprung compare` as a library call (compare.h).
#include "sprung/validate/compare.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iomanip>
#include <map>
#include <memory>
#include <sstream>

#include "format.h"
#include "sprung/case_loader.h"
#include "sprung/equilibrium.h"
#include "sprung/errors.h"
#include "sprung/simulation.h"
#include "sprung/validate/fit.h"
#include "sprung/validate/signals.h"

namespace sprung::validate {

using internal::Fmt;

void CompareOptions::Validate() const {
  if (!(min_model_rate_hz > 0) || !(model_rate_factor >= 1))
    throw InputError("compare: the model rate needs min_model_rate_hz > 0 and "
                     "model_rate_factor >= 1 (got " + Fmt(min_model_rate_hz) + " Hz, " +
                     Fmt(model_rate_factor) + ")");
}

std::string CaseRevision(const CaseFile& file) {
  const std::string text = file.ToToml();
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char ch : text) h = (h ^ ch) * 1099511628211ull;
  std::ostringstream os;
  os << std::hex << std::setw(16) << std::setfill('0') << h;
  return os.str().substr(0, 10);
}

CompareResult CompareCase(const CaseFile& case_file, Measurement meas,
                          const CompareOptions& options) {
  options.Validate();
  CompareResult r(case_file);
  CaseFile& file = r.compared_case;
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
  r.model_revision = CaseRevision(file);
  SimulationResult sim;
  std::shared_ptr<const Model> model;
  const double rate =
      std::max(options.min_model_rate_hz, options.model_rate_factor * meas.sample_rate_hz);
  CaseSolverSettings solver;
  (void)BuildModel(file, &solver);
  const BenchChannels mc = SimulateBenchChannels(file, rate, /*sensor_highpass=*/true,
                                                 solver.integrator.rtol, &sim, &model);
  r.case_name = model->name();

  // Trigger offset from the crank speed (or the first common channel).
  for (const char* c : {"crank_speed_rpm", "crank_angle_deg", "acc_y_ms2", "acc_x_ms2"})
    if (meas.Has(c) && mc.si.count(c)) {
      r.align_channel = c;
      break;
    }
  if (r.align_channel.empty())
    throw InputError(meas.source.string() +
                     ": no channel in common with the model (crank_speed_rpm, crank_angle_deg, "
                     "cylinder_pressure_bar, acc_x_ms2, acc_y_ms2, acc_z_ms2)");
  r.t = meas.t;
  r.alignment = AlignToModel(mc.t, mc.si.at(r.align_channel), meas.t,
                             meas.Channel(r.align_channel), meas.nominal_dt_s);
  if (r.alignment.ok && options.align) r.t = ShiftTime(meas.t, r.alignment.offset_s);
  const std::vector<double>& t = r.t;

  const auto& ss = model->simulation();
  r.t_on_s = ss.t_on;
  r.t_off_s = ss.t_off;
  r.windows = {{"start", ss.t_on, ss.t_on + model->responses().start_window},
               {"steady", ss.t_off - model->responses().steady_window, ss.t_off},
               {"stop", ss.t_off, ss.t_end}};

  // Holes of the record: listed, left out of every metric (never interpolated across).
  const std::string file_name = meas.source.string();
  r.holes = meas.Holes();
  for (const auto& h : r.holes)
    r.record_notes.push_back(file_name + ": hole of " + Fmt(h.duration_s(), 4) + " s after t = " +
                             Fmt(h.t_before_s, 6) + " s (line " + std::to_string(h.line) + ", " +
                             std::to_string(h.missing_samples) +
                             " samples missing): left out of every metric");

  // Channels and metrics. The crank angle is compared as it is, but left out
  // of the localisation and the mean NRMSE.
  std::vector<ResidualChannel> residuals;
  const std::vector<double>* theta = nullptr;
  for (const auto& [name, values] : meas.channels_si) {
    if (!mc.si.count(name)) continue;
    ComparedChannel c;
    c.name = name;
    c.model = ResampleLinear(mc.t, mc.si.at(name), t);
    c.measured = values;
    auto ms = CompareChannelWindows(name, t, c.model, c.measured, r.windows);
    r.metrics.insert(r.metrics.end(), ms.begin(), ms.end());
    ResidualChannel rc;
    rc.name = name;
    rc.values.resize(c.model.size());
    double lo = 1e300, hi = -1e300;
    for (std::size_t i = 0; i < c.model.size(); ++i) {
      rc.values[i] = c.model[i] - c.measured[i];
      if (std::isfinite(c.measured[i])) lo = std::min(lo, c.measured[i]), hi = std::max(hi, c.measured[i]);
    }
    rc.scale = hi > lo ? hi - lo : 1.0;
    c.residual = rc.values;
    if (name != "crank_angle_deg") residuals.push_back(std::move(rc));
    r.channels.push_back(std::move(c));
  }
  for (const auto& c : r.channels)
    if (c.name == "crank_angle_deg") theta = &c.model;

  // Windows the record covers: the metrics say per channel; a window is
  // covered if any channel is, to the largest fraction any channel reaches.
  std::vector<TimeWindow> covered_windows;
  for (const auto& w : r.windows) {
    WindowCoverage wc;
    wc.window = w;
    std::size_t n_holes = 0;
    for (const auto& m : r.metrics) {
      if (m.window != w.name) continue;
      wc.covered |= m.covered;
      wc.fraction = std::max(wc.fraction, m.covered_fraction);
      n_holes = std::max(n_holes, m.holes.size());
    }
    const std::string span = "window '" + w.name + "' [" + Fmt(w.t0_s, 4) + ", " + Fmt(w.t1_s, 4) +
                             ") s";
    const std::string record = "the record covers " + Fmt(t.front(), 4) + " to " + Fmt(t.back(), 4) +
                               " s";
    if (!wc.covered) {
      r.record_notes.push_back(file_name + ": " + span + " is not covered (" + record +
                               "): no metrics for it");
    } else {
      covered_windows.push_back(w);
      if (wc.fraction < 0.99)
        r.record_notes.push_back(file_name + ": " + span + " is only partly covered, " +
                                 Fmt(100 * wc.fraction, 3) + " % (" + record +
                                 (n_holes ? ", with holes" : "") + "): metrics on that part");
    }
    r.coverage.push_back(wc);
  }
  if (covered_windows.empty())
    throw InputError(file_name + ": the record (" + Fmt(t.front(), 4) + " to " + Fmt(t.back(), 4) +
                     " s after alignment) covers none of the windows start, steady, stop");

  // Where it fails.
  const ModalResult modal = ModalAnalysis(*model, sim.equilibrium);
  std::vector<ModelMode> modes;
  for (const auto& m : modal.modes) modes.push_back({m.label, m.frequency_hz});
  if (!residuals.empty()) {
    try {
      r.localization = LocalizeResiduals(t, residuals, covered_windows, modes, theta);
    } catch (const std::exception& e) {
      r.localization_error = e.what();
    }
  }

  int n = 0;
  for (const auto& m : r.metrics)
    if (std::isfinite(m.nrmse_range) && m.channel != "crank_angle_deg")
      r.mean_nrmse += m.nrmse_range, ++n;
  if (n) r.mean_nrmse /= n;
  r.measurement = std::move(meas);
  return r;
}

}  // namespace sprung::validate
