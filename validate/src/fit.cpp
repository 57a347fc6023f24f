#include "sprung/validate/fit.h"

#include <tbb/parallel_for.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include "sprung/case_loader.h"
#include "sprung/errors.h"
#include "sprung/simulation.h"
#include "sprung/validate/align.h"
#include "sprung/validate/signals.h"
#include "sprung/validate/speed_chain.h"
#include "sprung/constants.h"

#include "format.h"

namespace sprung::validate {

namespace {

using sprung::kPi;

std::string Num6(double v, int digits = 6) { return internal::Fmt(v, digits); }

std::string VecMm(const std::array<double, 3>& p) {
  std::ostringstream os;
  os.precision(17);
  os << "\"[" << p[0] * 1e3 << ", " << p[1] * 1e3 << ", " << p[2] * 1e3 << "] mm\"";
  return os.str();
}

}  // namespace

void FitSetupOptions::Validate() const {
  for (const auto& w : windows)
    if (w != "start" && w != "steady" && w != "stop")
      throw InputError("--windows: '" + w + "' is not a window; expected start, steady, stop");
  if (holdout != "blocks" && holdout != "none" && holdout != "start" && holdout != "steady" &&
      holdout != "stop")
    throw InputError("--holdout: '" + holdout + "'; expected blocks, none, start, steady or stop");
  if (!(block_s > 0)) throw InputError("holdout block length must be > 0 s");
  if (!(rtol >= 0 && rtol < 1e-2)) throw InputError("--rtol: expected 0 (case) or 1e-13..1e-2");
  if (!(model_rate_factor >= 1)) throw InputError("model rate factor must be >= 1");
  if (!(tacho_sigma_relative > 0 && tacho_sigma_relative < 0.1))
    throw InputError("tacho_sigma_relative = " + Num6(tacho_sigma_relative) +
                     "; expected a fraction of the speed in (0, 0.1)");
  if (!(refine_offset_max_s >= 0 && refine_offset_max_s < 1))
    throw InputError("refine_offset_max_s = " + Num6(refine_offset_max_s) +
                     " s; expected 0 <= value < 1 s");
}

BenchChannels SimulateBenchChannels(const CaseFile& file, double rate_hz, bool sensor_highpass,
                                    double rtol, SimulationResult* result_out,
                                    std::shared_ptr<const Model>* model_out) {
  CaseSolverSettings solver;
  const auto model = BuildModel(file, &solver);
  SimulationOptions opt;
  opt.integrator = solver.integrator;
  if (rtol > 0) opt.integrator.rtol = rtol;
  opt.time_series = true;
  opt.output_rate_hz = rate_hz;
  SimulationResult r = Simulate(*model, opt);
  if (!r.ok) throw SolverError("simulation failed: " + r.message);
  BenchChannels c;
  const TimeSeries& ts = r.series;
  // At rest in the static equilibrium for 0.2 s before motor-on (as `compare`).
  const double dt = 1.0 / rate_hz;
  const std::size_t n_pre = static_cast<std::size_t>(std::round(0.2 / dt));
  for (std::size_t i = n_pre; i > 0; --i) c.t.push_back(-static_cast<double>(i) * dt);
  for (double t : ts["t_s"]) c.t.push_back(t);
  auto scaled = [&](const std::string& col, double f) {
    const std::vector<double>& src = ts[col];
    std::vector<double> v(n_pre, src.front() * f);
    for (double x : src) v.push_back(x * f);
    return v;
  };
  c.si["crank_angle_deg"] = scaled("theta_deg", kPi / 180);
  c.si["crank_speed_rpm"] = scaled("crank_speed_rpm", kPi / 30);
  if (ts.Find("gas.p_cyl_bar") >= 0) c.si["cylinder_pressure_bar"] = scaled("gas.p_cyl_bar", 1e5);
  // Before motor-on the accelerometer is at rest in the static equilibrium: it
  // reads the specific force -g in block axes, R_eq^T (-g) (not the t = 0
  // sample, which already holds the motor's reaction torque: the sensor sees
  // that step at switch-on).
  const Eigen::Vector3d phi = r.equilibrium.phi;
  const double angle = phi.norm();
  const Eigen::Matrix3d rot = angle > 0 ? Eigen::AngleAxisd(angle, phi / angle).toRotationMatrix()
                                        : Eigen::Matrix3d::Identity();
  const Eigen::Vector3d sf_rest = rot.transpose() * (-model->simulation().gravity);
  const double hp = model->sensor().highpass_hz;
  std::vector<double> sf[3];
  for (char ax : {'x', 'y', 'z'}) {
    sf[ax - 'x'] = scaled(std::string("sensor_sf_") + ax + "_m_s2", 1.0);
    if (r.equilibrium.ok)
      std::fill(sf[ax - 'x'].begin(), sf[ax - 'x'].begin() + static_cast<long>(n_pre),
                sf_rest[ax - 'x']);
  }
  // A sensor mounted with its axes rotated by R against B reads R^T sf.
  const Eigen::Vector3d so = model->sensor().orientation;
  if (so.norm() > 0) {
    const Eigen::Matrix3d rs_t = Eigen::AngleAxisd(so.norm(), so / so.norm()).toRotationMatrix().transpose();
    for (std::size_t i = 0; i < sf[0].size(); ++i) {
      const Eigen::Vector3d v = rs_t * Eigen::Vector3d(sf[0][i], sf[1][i], sf[2][i]);
      for (int a = 0; a < 3; ++a) sf[a][i] = v(a);
    }
  }
  for (char ax : {'x', 'y', 'z'}) {
    std::vector<double>& v = sf[ax - 'x'];
    c.si[std::string("acc_") + ax + "_ms2"] =
        sensor_highpass && hp > 0 ? validate::HighPassFirstOrderAt(c.t, v, hp) : v;
  }
  if (result_out) *result_out = std::move(r);
  if (model_out) *model_out = model;
  return c;
}

std::vector<std::size_t> OneSamplePerHeldValue(const std::vector<double>& y,
                                               const std::vector<std::size_t>& candidates) {
  std::vector<std::size_t> out;
  std::size_t j = 0;
  while (j < candidates.size()) {
    const std::size_t i = candidates[j];
    if (i >= y.size() || !std::isfinite(y[i])) {  // not a held value: kept as it is
      out.push_back(i);
      ++j;
      continue;
    }
    // The run of identical values around sample i: [a, b].
    std::size_t a = i, b = i;
    while (a > 0 && y[a - 1] == y[i]) --a;
    while (b + 1 < y.size() && y[b + 1] == y[i]) ++b;
    // Twice the distance to the middle (a + b) / 2, in whole samples.
    const auto off = [&](std::size_t k) {
      const long long d = 2 * static_cast<long long>(k) - static_cast<long long>(a + b);
      return d < 0 ? -d : d;
    };
    std::size_t best = i;
    for (; j < candidates.size() && candidates[j] <= b; ++j)
      if (off(candidates[j]) < off(best)) best = candidates[j];
    out.push_back(best);
  }
  return out;
}

std::vector<double> MovingAverageCentred(const std::vector<double>& t, const std::vector<double>& x,
                                         double window_s) {
  if (t.size() != x.size()) throw InputError("MovingAverageCentred: t and x differ in length");
  if (t.size() < 2 || !(window_s > 0)) return x;
  const double dt = (t.back() - t.front()) / static_cast<double>(t.size() - 1);
  const long h = std::max(0L, std::lround(0.5 * window_s / dt));
  if (h == 0) return x;
  // Running sums (prefix sums: O(n) for any window).
  std::vector<double> pre(x.size() + 1, 0.0);
  for (std::size_t i = 0; i < x.size(); ++i) pre[i + 1] = pre[i] + x[i];
  std::vector<double> out(x.size());
  const long n = static_cast<long>(x.size());
  for (long i = 0; i < n; ++i) {
    const long a = std::max(0L, i - h), b = std::min(n - 1, i + h);
    out[static_cast<std::size_t>(i)] = (pre[static_cast<std::size_t>(b + 1)] - pre[static_cast<std::size_t>(a)]) /
                                        static_cast<double>(b - a + 1);
  }
  return out;
}

std::vector<double> ChainSpeedOnModelGrid(const FitSetup& s, const BenchChannels& mc) {
  const std::vector<double>& speed = mc.si.at("crank_speed_rpm");
  if (s.speed_chain.kind == "tachometer")
    return TachometerSpeed(mc.t, mc.si.at("crank_angle_deg"), s.speed_chain.tacho_pulses_per_rev,
                           s.speed_chain.tacho_timeout_s, mc.t);
  if (s.speed_smoothing_s > 0) return MovingAverageCentred(mc.t, speed, s.speed_smoothing_s);
  return speed;
}

std::vector<double> ModelAtSamples(const FitSetup& s, const BenchChannels& mc,
                                   const std::string& channel) {
  // The tachometer's held value is evaluated at the sample times themselves:
  // interpolating it between model samples would blend two pulse intervals.
  if (channel == "crank_speed_rpm" && s.speed_chain.kind == "tachometer")
    return TachometerSpeed(mc.t, mc.si.at("crank_angle_deg"), s.speed_chain.tacho_pulses_per_rev,
                           s.speed_chain.tacho_timeout_s, s.t);
  if (channel == "crank_speed_rpm") return InterpolateLinear(mc.t, ChainSpeedOnModelGrid(s, mc), s.t);
  return InterpolateLinear(mc.t, mc.si.at(channel), s.t);
}

FitSetup PrepareFit(const std::filesystem::path& case_path, const std::filesystem::path& measured,
                    const FitSetupOptions& o) {
  o.Validate();
  FitSetup s(ResolveCasePath(case_path));
  s.measurement = validate::ReadMeasurement(measured);
  const validate::Measurement& m = s.measurement;
  // Compare like with like: the virtual accelerometer sits where the real one was.
  if (m.accelerometer_position_m) {
    s.base.Set("sensor.point", VecMm(*m.accelerometer_position_m), true);
    s.notes.push_back("virtual sensor at the measurement's accelerometer_position_mm");
  }
  {
    std::ostringstream os;
    os.precision(17);
    os << "\"" << m.accelerometer_highpass_hz << " Hz\"";
    s.base.Set("sensor.highpass", os.str(), true);
  }
  const auto model = BuildModel(s.base);
  s.case_name = model->name();
  const auto& sim = model->simulation();
  s.all_windows = {{"start", sim.t_on, sim.t_on + model->responses().start_window},
                   {"steady", sim.t_off - model->responses().steady_window, sim.t_off},
                   {"stop", sim.t_off, sim.t_end}};
  const std::vector<std::string> wn =
      o.windows.empty() ? std::vector<std::string>{"start", "steady", "stop"} : o.windows;
  for (const auto& w : s.all_windows)
    if (std::find(wn.begin(), wn.end(), w.name) != wn.end()) s.windows.push_back(w);
  s.model_rate_hz = o.model_rate_factor * m.sample_rate_hz;
  s.rtol = o.rtol;

  // Channels.
  if (o.channels.empty()) {
    for (const char* c : {"acc_x_ms2", "acc_y_ms2", "acc_z_ms2", "crank_speed_rpm"})
      if (m.Has(c)) s.channels.push_back(c);
  } else {
    for (const auto& c : o.channels) {
      if (!validate::FindKnownColumn(c) || c == "time_s")
        throw InputError("--channels: '" + c +
                         "' is not a section 9 channel (crank_angle_deg, crank_speed_rpm, "
                         "cylinder_pressure_bar, acc_x_ms2, acc_y_ms2, acc_z_ms2)");
      (void)m.Channel(c);  // names the file and the channels present if absent
      s.channels.push_back(c);
    }
  }
  if (s.channels.empty())
    throw InputError(measured.string() +
                     ": none of acc_x_ms2, acc_y_ms2, acc_z_ms2, crank_speed_rpm "
                     "is present; choose channels with --channels");

  // The speed chain: from the header, else detected from the data; the
  // model's speed goes through the same chain (ModelAtSamples).
  s.speed_chain = m.speed_source;
  if (std::find(s.channels.begin(), s.channels.end(), "crank_speed_rpm") != s.channels.end() &&
      s.speed_chain.kind.empty()) {
    const DetectedSpeedChain det = DetectSpeedChain(m);
    s.speed_chain_detected = true;
    s.speed_chain.kind = det.kind;
    s.speed_chain.encoder_counts_per_rev = det.encoder_counts_per_rev;
    s.speed_chain.smoothing_s = det.smoothing_s;
    s.speed_chain.tacho_pulses_per_rev = det.tacho_pulses_per_rev;
    s.speed_chain.tacho_timeout_s = det.tacho_timeout_s;
    s.speed_chain_note = "no speed_source in the header; detected from the data: " + det.note;
    if (det.kind.empty()) {
      if (o.channels.empty()) {
        // Modelled wrongly it would raise an alarm that only says the chain is unknown.
        s.channels.erase(std::find(s.channels.begin(), s.channels.end(), "crank_speed_rpm"));
        s.speed_chain_note += "; crank_speed_rpm is left out of the fit (choose it with "
                              "--channels to fit it as a direct, white-noise speed)";
      } else {
        s.speed_chain_note += "; crank_speed_rpm is fitted as a direct speed, as asked";
      }
    }
    s.record_notes.push_back(measured.string() + ": " + s.speed_chain_note);
    if (s.channels.empty())
      throw InputError(measured.string() + ": " + s.speed_chain_note +
                       "; no other channel to fit: choose channels with --channels");
  } else if (!s.speed_chain.kind.empty()) {
    s.speed_chain_note = "crank_speed_rpm from " + s.speed_chain.kind + " (header)";
  }
  // Noise from the pre-start samples (t < 0); an encoder at rest reads a
  // constant (sd 0): its noise exists only while the crank turns and comes
  // from the residual where the motion is (below).
  const auto noise = validate::EstimateNoiseAll(m);
  for (const auto& c : s.channels) {
    const auto it = noise.find(c);
    if (it != noise.end()) s.noise[c] = it->second;
  }
  const SpeedSource& ss = s.speed_chain;
  const bool encoder = ss.kind == "encoder";
  const bool tacho = ss.kind == "tachometer";
  if (encoder) {
    s.speed_smoothing_s = ss.smoothing_s;
    s.notes.push_back("crank_speed_rpm from an encoder: the model speed is averaged over " +
                      Num6(ss.smoothing_s * 1e3, 4) + " ms like the bench's");
  }
  if (tacho) {
    if (ss.tacho_pulses_per_rev < 1) {
      const DetectedSpeedChain det = DetectSpeedChain(m);
      if (det.kind != "tachometer")
        throw InputError(measured.string() + ": speed_source tachometer without "
                         "tacho_pulses_per_rev in the header, and the data do not show them (" +
                         det.note + "); expected e.g. '# tacho_pulses_per_rev: 1'");
      s.speed_chain.tacho_pulses_per_rev = det.tacho_pulses_per_rev;
      if (!(ss.tacho_timeout_s > 0)) s.speed_chain.tacho_timeout_s = det.tacho_timeout_s;
      s.speed_chain_note += "; pulses per revolution from the data: " + det.note;
      s.record_notes.push_back(measured.string() + ": " + s.speed_chain_note);
    }
    s.speed_chain.tacho_timeout_s =
        ss.tacho_timeout_s > 0 ? ss.tacho_timeout_s : kDefaultTachoTimeoutS;
    s.notes.push_back("crank_speed_rpm from a tachometer: the model speed is its pulse-interval "
                      "speed, " + std::to_string(ss.tacho_pulses_per_rev) +
                      " pulses/rev from the model's crank angle, held between pulses, 0 after " +
                      Num6(s.speed_chain.tacho_timeout_s, 4) + " s without a pulse");
  }

  // Trigger offset on crank speed against the base model.
  s.t = m.t;
  const BenchChannels mc = SimulateBenchChannels(s.base, s.model_rate_hz, true, s.rtol);
  if (o.align) {
    // Align on the angle when there is one: the speed is the angle
    // differentiated (and, from an encoder, late by a fraction of a count at
    // the start-up), and its noise biases the correlation peak (measured:
    // 5 us on the hidden case with encoder speed and on the household null
    // file; at switch-on that is enough for motor_torque_lag or
    // motor_pulsation to pass on null data).
    std::string ch;
    for (const char* c : {"crank_angle_deg", "crank_speed_rpm"})
      if (m.Has(c)) {
        ch = c;
        break;
      }
    if (!ch.empty()) {
      // Like with like: the model's speed through the bench's chain, and the
      // model's angle quantised like an encoder's when the speed comes from
      // one (the bench angle is then its staircase, late by half a count on
      // average: against the smooth angle the peak moved by 6 us on the
      // short case's null file with 1024 counts, enough for a switch-on
      // candidate to pass on null data).
      const bool enc_angle = ch == "crank_angle_deg" && s.speed_chain.kind == "encoder" &&
                             s.speed_chain.encoder_counts_per_rev > 0;
      const std::vector<double> mod_ch =
          ch == "crank_speed_rpm" ? ChainSpeedOnModelGrid(s, mc)
          : enc_angle ? EncoderAngle(mc.si.at(ch), s.speed_chain.encoder_counts_per_rev)
                      : mc.si.at(ch);
      const validate::Alignment al =
          validate::AlignToModel(mc.t, mod_ch, m.t, m.Channel(ch), m.nominal_dt_s);
      if (al.ok) {
        s.offset_s = al.offset_s;
        s.t = validate::ShiftTime(m.t, al.offset_s);
        if (o.refine_offset) s.refine_offset_max_s = o.refine_offset_max_s;
        s.alignment_note = "trigger offset " + Num6(al.offset_s * 1e3, 4) + " ms found on " + ch +
                           " (base model) and removed";
      } else {
        s.alignment_note = "no trigger offset applied: " + al.message;
      }
    }
  } else {
    s.alignment_note = "not aligned (--no-align)";
  }

  // The windows the record covers (benches often record only the start, or
  // stop early): the others are left out, with a note naming the file; holes
  // are listed (no sample there can enter the fit, nothing is interpolated).
  const std::string file = measured.string();
  const std::string record = "the record covers " + Num6(s.t.front(), 4) + " to " +
                             Num6(s.t.back(), 4) + " s";
  for (const auto& h : m.Holes())
    s.record_notes.push_back(file + ": hole of " + Num6(h.duration_s(), 4) + " s after t = " +
                      Num6(h.t_before_s) + " s (line " + std::to_string(h.line) + ", " +
                      std::to_string(h.missing_samples) +
                      " samples missing): left out of the fit and every metric");
  std::vector<validate::TimeWindow> covered;
  for (const auto& w : s.windows) {
    const auto [i0, i1] = validate::WindowIndices(s.t, w.t0_s, w.t1_s);
    const std::string span =
        "window '" + w.name + "' [" + Num6(w.t0_s, 4) + ", " + Num6(w.t1_s, 4) + ") s";
    if (i1 < i0 + 10) {
      s.record_notes.push_back(file + ": " + span + " is not covered (" + record + "): not fitted");
      continue;
    }
    const double first = std::max(s.t[i0], w.t0_s), last = std::min(s.t[i1 - 1], w.t1_s);
    if (last - first < 0.99 * (w.t1_s - w.t0_s) - 2 * m.nominal_dt_s)
      s.record_notes.push_back(file + ": " + span + " is only partly covered (" + record +
                        "): fitted on that part");
    covered.push_back(w);
  }
  if (covered.empty())
    throw InputError(file + ": " + record +
                     " (after alignment): it covers none of the chosen windows; choose others "
                     "with --windows or a longer record");
  s.windows = std::move(covered);
  s.notes.insert(s.notes.end(), s.record_notes.begin(), s.record_notes.end());

  // Encoder speed at a crawl (fewer than kMinCounts counts over the
  // differentiation window: start-up, run-out) is a staircase whose
  // quantisation errors are correlated over many samples; such samples are
  // not fitted (measured: on null data they let motor_torque_lag pass).
  constexpr double kMinCounts = 4;
  double crawl_speed = 0;  // rad/s
  if (encoder && ss.encoder_counts_per_rev > 0) {
    const auto en =
        EncoderSpeedNoiseModel(ss.encoder_counts_per_rev, ss.smoothing_s, m.nominal_dt_s);
    crawl_speed = kMinCounts * 2 * kPi / ss.encoder_counts_per_rev /
                  (en.window_samples * m.nominal_dt_s);
  }
  std::size_t n_crawl = 0;
  // Tachometer: a sample next to a pulse whose held value jumps by more than
  // the speed's sigma floor flips between the two values when the model's
  // pulse is a few microseconds off the bench's (measured: on null data such
  // samples alone gave chi2/n of order 1e6); they are not fitted.
  const double tacho_jump = 3.0 * o.tacho_sigma_relative;
  std::size_t n_tacho_edge = 0;
  // Tachometer: record samples that passed the rules above, the held values
  // fitted of them (one per run, OneSamplePerHeldValue), and which samples they were.
  std::size_t n_tacho_record = 0, n_tacho_values = 0;
  std::vector<char> held_record;

  // Training / held-out samples per channel.
  double n_over_tau = 0;
  for (const auto& c : s.channels) {
    const std::vector<double>& y = m.Channel(c);
    const bool crawl_check = c == "crank_speed_rpm" && crawl_speed > 0;
    std::vector<std::size_t> tr, ho;
    for (const auto& w : s.windows) {
      const auto [i0, i1] = validate::WindowIndices(s.t, w.t0_s, w.t1_s);
      for (std::size_t i = i0; i < i1; ++i) {
        if (!std::isfinite(y[i])) continue;
        if (s.t[i] > sim.t_end - 1.0 / s.model_rate_hz || s.t[i] < -0.2)
          continue;  // outside the model
        // The switching instants themselves are ill-defined (the torque steps
        // between two samples): one sample period either side is left out.
        if (std::abs(s.t[i] - sim.t_on) < m.nominal_dt_s ||
            std::abs(s.t[i] - sim.t_off) < m.nominal_dt_s)
          continue;
        if (crawl_check && std::abs(y[i]) < crawl_speed) {
          ++n_crawl;
          continue;
        }
        if (tacho && c == "crank_speed_rpm") {
          auto jumps = [&](std::size_t j) {  // between samples j - 1 and j
            return j > 0 && j < y.size() && std::isfinite(y[j - 1]) && y[j] != y[j - 1] &&
                   std::abs(y[j] - y[j - 1]) >
                       tacho_jump * std::max(std::abs(y[j]), std::abs(y[j - 1]));
          };
          if (jumps(i) || jumps(i + 1)) {
            ++n_tacho_edge;
            continue;
          }
        }
        bool hold = false;
        if (o.holdout == "blocks")
          hold = static_cast<long>(std::floor((s.t[i] - w.t0_s) / o.block_s)) % 2 == 1;
        else if (o.holdout != "none")
          hold = w.name == o.holdout;
        (hold ? ho : tr).push_back(i);
      }
    }
    // A sample in two overlapping windows counts once.
    for (auto* v : {&tr, &ho}) {
      std::sort(v->begin(), v->end());
      v->erase(std::unique(v->begin(), v->end()), v->end());
    }
    std::vector<std::size_t> ho2;
    std::set_difference(ho.begin(), ho.end(), tr.begin(), tr.end(), std::back_inserter(ho2));
    if (tacho && c == "crank_speed_rpm") {
      // One sample per held value (OneSamplePerHeldValue): a run that spans
      // training and held-out samples keeps its middle one in its own set.
      std::vector<std::size_t> all;
      std::merge(tr.begin(), tr.end(), ho2.begin(), ho2.end(), std::back_inserter(all));
      const std::vector<std::size_t> keep = OneSamplePerHeldValue(y, all);
      n_tacho_record += all.size();
      n_tacho_values += keep.size();
      const auto kept = [&](const std::vector<std::size_t>& v) {
        std::vector<std::size_t> o2;
        std::set_intersection(v.begin(), v.end(), keep.begin(), keep.end(),
                              std::back_inserter(o2));
        return o2;
      };
      tr = kept(tr);
      ho2 = kept(ho2);
      held_record.assign(y.size(), 0);
      for (std::size_t i : all) held_record[i] = 1;
    }
    s.n_train += tr.size();
    s.n_holdout += ho2.size();
    s.train.push_back(std::move(tr));
    s.holdout.push_back(std::move(ho2));
  }
  // Noise per channel and window: the pre-start sigma, and the sigma where the
  // motion is, from the second differences of the base model's residual
  // (a slow model error hardly shows there), corrected for the noise
  // autocorrelation (pre-start, or the encoder's); the larger one is used.
  s.noise_estimate_samples = 1e300;
  for (std::size_t k = 0; k < s.channels.size(); ++k) {
    const std::string& c = s.channels[k];
    const bool speed = c == "crank_speed_rpm";
    const auto nit = s.noise.find(c);
    const bool pre_ok = nit != s.noise.end() && nit->second.ok && nit->second.sd > 0 &&
                        nit->second.message.find("exactly zero") == std::string::npos;
    std::vector<double> rho;
    std::string rho_note;
    double tau = 1;
    if (speed && encoder && ss.encoder_counts_per_rev > 0) {
      const auto en = EncoderSpeedNoiseModel(ss.encoder_counts_per_rev, ss.smoothing_s,
                                             m.nominal_dt_s);
      rho = en.rho;
      s.notes.push_back("encoder speed noise model: " + std::to_string(ss.encoder_counts_per_rev) +
                        " counts/rev, window " + std::to_string(en.window_samples) +
                        " samples: sd " + Num6(en.sd * 30 / kPi, 4) +
                        " rpm if the quantisation errors are independent");
    } else if (speed && tacho) {
      // The held pulse-interval speed has no noise of its own in the chain;
      // what differs from the model's is taken as white where the motion is.
      s.notes.push_back("tachometer speed: its noise is estimated where the motion is");
    } else if (pre_ok) {
      rho = {nit->second.rho1, nit->second.rho1 * nit->second.rho1};  // AR(1) at lag 2
      tau = std::max(1.0, nit->second.tau_int);
    } else {
      s.notes.push_back(c + ": no noise before motor-on (an encoder at rest?) and no speed_source "
                        "header: its noise is taken as white where the motion is");
    }
    const std::vector<double>& y = m.Channel(c);
    const std::vector<double> mod = ModelAtSamples(s, mc, c);
    std::vector<char> used(y.size(), 0);
    for (std::size_t i : s.train[k]) used[i] = 1;
    for (std::size_t i : s.holdout[k]) used[i] = 1;
    std::vector<double> sig_of(y.size(), 0.0);
    for (const auto& w : s.windows) {
      const auto [i0, i1] = validate::WindowIndices(s.t, w.t0_s, w.t1_s);
      std::vector<double> r;
      std::size_t n = 0;
      for (std::size_t i = i0; i < i1; ++i) {
        r.push_back(used[i] ? mod[i] - y[i] : NAN);
        n += used[i];
      }
      NoiseCell cell;
      cell.channel = c;
      cell.window = w.name;
      cell.n = n;
      cell.n_record = n;
      if (speed && tacho && !held_record.empty()) {
        cell.n_record = 0;
        for (std::size_t i = i0; i < i1; ++i) cell.n_record += held_record[i];
      }
      cell.n_eff = static_cast<double>(n) / tau;
      const DifferenceNoise d = EstimateNoiseFromDifferences(r, rho);
      if (d.ok) cell.sigma_motion = d.sd;
      if (pre_ok) cell.sigma_prestart = nit->second.sd;
      if (pre_ok && cell.sigma_prestart >= cell.sigma_motion) {
        cell.sigma = cell.sigma_prestart;
        cell.source = "pre-start";
        cell.n_sigma = nit->second.n_eff_tau;
      } else if (speed && tacho) {
        // A pulse-interval speed has no noise of its own; its sigma is at
        // least the floor of a pulse timed to tacho_sigma_relative of its interval.
        std::vector<double> speeds;
        for (std::size_t i = i0; i < i1; ++i)
          if (used[i]) speeds.push_back(std::abs(y[i]));
        const double floor = o.tacho_sigma_relative * FiniteMedian(speeds);
        const bool motion = d.ok && d.sd > floor;
        cell.sigma = motion ? d.sd : floor;
        cell.source = motion ? "motion (second differences)"
                             : "tachometer floor (" + Num6(100 * o.tacho_sigma_relative, 3) +
                                   " % of the median speed)";
        cell.n_sigma = motion ? d.n_eff : 1e300;  // a floor is not an estimate
        if (!(cell.sigma > 0)) {
          if (n == 0) continue;
          throw InputError(measured.string() + ": cannot set the noise of the tachometer speed in "
                           "the " + w.name + " window: the crank does not turn there");
        }
      } else if (d.ok && d.sd > 0) {
        cell.sigma = d.sd;
        cell.source = "motion (second differences)";
        cell.n_sigma = d.n_eff;
      } else {
        if (n == 0) continue;
        throw InputError(measured.string() + ": cannot estimate the noise of " + c + " in the " +
                         w.name + " window: " +
                         (nit == s.noise.end() ? std::string("no pre-start samples")
                                               : nit->second.message) +
                         "; " + d.message);
      }
      for (std::size_t i = i0; i < i1; ++i)
        if (used[i] && sig_of[i] == 0) sig_of[i] = cell.sigma;  // first window wins
      s.noise_estimate_samples = std::min(s.noise_estimate_samples, cell.n_sigma);
      s.sigma_max[c] = std::max(s.sigma_max[c], cell.sigma);
      s.noise_cells.push_back(cell);
    }
    std::vector<double> st, sh;
    for (std::size_t i : s.train[k]) st.push_back(sig_of[i]);
    for (std::size_t i : s.holdout[k]) sh.push_back(sig_of[i]);
    s.sigma_train.push_back(std::move(st));
    s.sigma_holdout.push_back(std::move(sh));
    n_over_tau += static_cast<double>(s.train[k].size()) / tau;
  }
  if (n_tacho_edge)
    s.notes.push_back(std::to_string(n_tacho_edge) +
                      " crank_speed_rpm samples next to a tachometer pulse whose held value jumps "
                      "by more than " + Num6(100 * tacho_jump, 3) +
                      " % are not fitted (a model pulse microseconds off flips them)");
  if (n_tacho_values)
    s.notes.push_back("tachometer speed: " + std::to_string(n_tacho_values) +
                      " held values fitted, one sample each (the one nearest the middle of its "
                      "run of identical values), in place of the " +
                      std::to_string(n_tacho_record) +
                      " record samples that repeat them: chi2, n and every test count the pulse "
                      "intervals, not the samples");
  if (n_crawl)
    s.notes.push_back(std::to_string(n_crawl) + " crank_speed_rpm samples below " +
                      Num6(crawl_speed * 30 / kPi, 4) + " rpm (fewer than " + Num6(kMinCounts) +
                      " encoder counts over the differentiation window) are not fitted");
  if (s.n_train < 10)
    throw InputError(measured.string() +
                     ": fewer than 10 finite training samples in the chosen windows");
  s.n_eff_ratio = std::clamp(n_over_tau / static_cast<double>(s.n_train), 1e-6, 1.0);
  if (o.holdout == "none") s.notes.push_back("no held-out samples (--holdout none)");
  s.notes.push_back(
      "samples within one sample period of motor on and off are not fitted (the torque steps "
      "there)");
  return s;
}

namespace {

// The time shift of the model that minimises its training chi2, one
// Gauss-Newton step from 0 (FitSetupOptions::refine_offset): with the model's
// times moved by d, r_i(d) ~ r_i(0) + d g_i, g_i the central difference over
// +-1 model sample, so d = -sum r g / sum g^2 (clamped to +-max_s). The
// trigger offset is then a nuisance parameter profiled out of every model,
// not fixed by the base model alone. Hand-written: a one-parameter linear
// least-squares step on residuals we already hold.
double ProfiledTimeShift(const FitSetup& s, const BenchChannels& mc) {
  const double h = 1.0 / s.model_rate_hz;
  BenchChannels plus = mc, minus = mc;
  for (auto& t : plus.t) t += h;
  for (auto& t : minus.t) t -= h;
  double rg = 0, gg = 0;
  // A tachometer's held pulse-interval speed is a staircase: its difference
  // over +-1 model sample is a spike at every pulse, not a slope, so it does
  // not enter the time shift (the accelerometers set it).
  const bool tacho = s.speed_chain.kind == "tachometer";
  for (std::size_t k = 0; k < s.channels.size(); ++k) {
    const std::string& c = s.channels[k];
    if (!mc.si.count(c)) return 0.0;
    if (tacho && c == "crank_speed_rpm") continue;
    const std::vector<double> m0 = ModelAtSamples(s, mc, c), mp = ModelAtSamples(s, plus, c),
                              mm = ModelAtSamples(s, minus, c);
    const std::vector<double>& y = s.measurement.Channel(c);
    const auto& idx = s.train[k];
    for (std::size_t j = 0; j < idx.size(); ++j) {
      const std::size_t i = idx[j];
      const double sig = s.sigma_train[k][j];
      const double r = (m0[i] - y[i]) / sig, g = (mp[i] - mm[i]) / (2 * h * sig);
      if (!std::isfinite(r) || !std::isfinite(g)) continue;
      rg += r * g;
      gg += g * g;
    }
  }
  if (!(gg > 0)) return 0.0;
  return std::clamp(-rg / gg, -s.refine_offset_max_s, s.refine_offset_max_s);
}

}  // namespace

Residuals EvaluateResiduals(const FitSetup& s, const CaseFile& file, bool keep_model) {
  Residuals r;
  try {
    BenchChannels mc = SimulateBenchChannels(file, s.model_rate_hz, true, s.rtol);
    if (s.refine_offset_max_s > 0 && mc.t.size() > 1) {
      // Held end values over the largest shift (at the model's step, which
      // the moving average of an encoder speed assumes), so that a shifted
      // model still covers every sample.
      const double dt = (mc.t.back() - mc.t.front()) / static_cast<double>(mc.t.size() - 1);
      const std::size_t pad = static_cast<std::size_t>(std::ceil(s.refine_offset_max_s / dt)) + 2;
      BenchChannels padded;
      for (std::size_t i = pad; i > 0; --i) padded.t.push_back(mc.t.front() - static_cast<double>(i) * dt);
      padded.t.insert(padded.t.end(), mc.t.begin(), mc.t.end());
      for (std::size_t i = 1; i <= pad; ++i) padded.t.push_back(mc.t.back() + static_cast<double>(i) * dt);
      for (auto& [name, v] : mc.si) {
        std::vector<double> w(pad, v.front());
        w.insert(w.end(), v.begin(), v.end());
        w.insert(w.end(), pad, v.back());
        padded.si[name] = std::move(w);
      }
      mc = std::move(padded);
      // Gauss-Newton iterated (at most kShiftIterations steps, until a step
      // is below 1 us): one step from the base model's alignment fell short
      // where the effect moves the signal's timing (session-7 blind
      // motor_pulsation(absolute) s1011: the base model aligned at 2.602 ms,
      // the true model at 2.752 ms; from one step the pulsation's fit ended
      // in a local minimum, training chi2/n 31 against 0.80 at the truth).
      constexpr int kShiftIterations = 4;
      for (int it = 0; it < kShiftIterations; ++it) {
        const double d = std::clamp(ProfiledTimeShift(s, mc), -s.refine_offset_max_s - r.time_shift_s,
                                    s.refine_offset_max_s - r.time_shift_s);
        for (auto& t : mc.t) t += d;
        r.time_shift_s += d;
        if (std::abs(d) < 1e-6) break;
      }
    }
    for (std::size_t k = 0; k < s.channels.size(); ++k) {
      const std::string& c = s.channels[k];
      const auto it = mc.si.find(c);
      if (it == mc.si.end()) {
        r.message = "the model has no channel " + c;
        return r;
      }
      const std::vector<double> mod = ModelAtSamples(s, mc, c);
      const std::vector<double>& y = s.measurement.Channel(c);
      for (int part = 0; part < 2; ++part) {
        const auto& idx = part == 0 ? s.train[k] : s.holdout[k];
        const auto& sig = part == 0 ? s.sigma_train[k] : s.sigma_holdout[k];
        auto& out = part == 0 ? r.train : r.holdout;
        for (std::size_t j = 0; j < idx.size(); ++j) {
          const std::size_t i = idx[j];
          const double v = (mod[i] - y[i]) / sig[j];
          if (!std::isfinite(v)) {
            r.message = "the model does not cover t = " + Num6(s.t[i]) + " s of " + c;
            return r;
          }
          out.push_back(v);
        }
      }
    }
    if (keep_model) {
      if (mc.si.count("crank_speed_rpm")) mc.si["crank_speed_rpm"] = ChainSpeedOnModelGrid(s, mc);
      r.model = std::move(mc);
    }
    r.ok = true;
  } catch (const std::exception& e) {
    r.message = e.what();
  }
  return r;
}

namespace {

// Held-out chi2 and mean NRMSE (by the measured range, over the fitted
// channels and all windows) of an evaluated model; HUGE_VAL / NaN if it failed.
void EndFigures(const FitSetup& s, const Residuals& r, double* chi2_holdout, double* nrmse) {
  double c2 = 0, sum = 0;
  int n = 0;
  for (double v : r.holdout) c2 += v * v;
  if (r.ok)
    for (const auto& m : WindowMetrics(s, r.model))
      if (std::isfinite(m.nrmse_range)) sum += m.nrmse_range, ++n;
  *chi2_holdout = r.ok ? c2 : HUGE_VAL;
  *nrmse = r.ok ? (n ? sum / n : 0.0) : NAN;
}

}  // namespace

FitOutcome FitCase(const FitSetup& s, const std::vector<validate::FitParameter>& params,
                   const CaseEdit& edit, const validate::LeastSquaresOptions& options) {
  FitOutcome out;
  std::vector<std::string> failures;
  // The held-out error and NRMSE are wanted at the start point and at the
  // optimum, both of which the fit has simulated already: the first
  // evaluation and the lowest training chi2 so far keep their model (two
  // simulations per fit saved; the optimum is an evaluated point, so unless a
  // Jacobian point had a lower chi2 than the accepted steps it is the one kept).
  struct Kept {
    std::vector<double> x;
    double chi2 = HUGE_VAL;
    Residuals r;
  };
  Kept first, best;
  bool have_first = false;
  validate::BatchResiduals batch = [&](const std::vector<std::vector<double>>& xs,
                                       std::vector<std::vector<double>>* rs,
                                       std::vector<char>* oks) {
    std::vector<Residuals> res(xs.size());
    tbb::parallel_for(std::size_t{0}, xs.size(), [&](std::size_t j) {
      try {
        CaseFile f = s.base;
        edit(f, xs[j]);
        res[j] = EvaluateResiduals(s, f, /*keep_model=*/true);
      } catch (const std::exception& e) {
        res[j].ok = false;
        res[j].message = e.what();
      }
    });
    for (std::size_t j = 0; j < xs.size(); ++j) {
      (*oks)[j] = res[j].ok;
      (*rs)[j] = res[j].train;
      if (!res[j].ok && failures.size() < 3) failures.push_back(res[j].message);
      double c2 = 0;
      for (double v : res[j].train) c2 += v * v;
      if (!have_first) {
        have_first = true;
        first = {xs[j], c2, res[j]};
      }
      if (res[j].ok && c2 < best.chi2) best = {xs[j], c2, std::move(res[j])};
    }
  };
  validate::LeastSquaresOptions lo = options;
  lo.n_eff_ratio = s.n_eff_ratio;
  out.fit = validate::FitLeastSquares(params, batch, lo);
  // Held-out error and NRMSE at the start and at the optimum (simulated again
  // only if the fit did not keep that point).
  const std::vector<double>* ends_x[2] = {&out.fit.x_initial, &out.fit.x};
  const Residuals* kept[2] = {nullptr, nullptr};
  for (int k = 0; k < 2; ++k) {
    if (have_first && first.x == *ends_x[k]) kept[k] = &first.r;
    if (best.r.ok && best.x == *ends_x[k]) kept[k] = &best.r;
  }
  Residuals ends[2];
  tbb::parallel_for(0, 2, [&](int k) {
    if (kept[k]) return;
    try {
      CaseFile f = s.base;
      edit(f, *ends_x[k]);
      ends[k] = EvaluateResiduals(s, f, true);
    } catch (const std::exception& e) {
      ends[k].ok = false;
      ends[k].message = e.what();
    }
  });
  EndFigures(s, kept[0] ? *kept[0] : ends[0], &out.chi2_holdout_initial, &out.mean_nrmse_initial);
  EndFigures(s, kept[1] ? *kept[1] : ends[1], &out.chi2_holdout, &out.mean_nrmse);
  out.time_shift_s = (kept[1] ? *kept[1] : ends[1]).time_shift_s;
  out.message = out.fit.message;
  for (const auto& f : failures) out.message += "; failed evaluation: " + f;
  return out;
}

void AbsolutizeDataPaths(CaseFile& file, const std::filesystem::path& case_file) {
  const auto dir = std::filesystem::absolute(case_file).parent_path();
  std::vector<std::string> keys = {"gas.map",
                                   "gas.file",
                                   "motor.file",
                                   "drive.file",
                                   "meshes.pump_unit",
                                   "meshes.shell",
                                   "spring_law.axial.file",
                                   "spring_law.lateral.file"};
  for (int i = 0; i < 32; ++i) {
    const std::string sp = "spring[" + std::to_string(i) + "]";
    if (!file.Exists(sp + ".point")) break;
    keys.push_back(sp + ".axial.file");
    keys.push_back(sp + ".lateral.file");
  }
  for (const auto& k : keys) {
    if (!file.Exists(k)) continue;
    const std::filesystem::path p(file.Get(k));
    if (p.is_relative()) file.SetString(k, (dir / p).lexically_normal().string());
  }
}

std::vector<validate::ChannelMetrics> WindowMetrics(const FitSetup& s, const BenchChannels& model) {
  std::vector<validate::ChannelMetrics> out;
  validate::MetricOptions mo;
  mo.iso_rating = false;  // the O(N^2) phase search is not needed here
  // Nor the spectra of the dominant frequency: callers read NRMSE and RMSE
  // (measured: the FFTs were 5 % of diagnose's CPU time).
  mo.dominant_frequency = false;
  for (const auto& c : s.channels) {
    const auto mod = validate::InterpolateLinear(model.t, model.si.at(c), s.t);
    auto ms =
        validate::CompareChannelWindows(c, s.t, mod, s.measurement.Channel(c), s.all_windows, mo);
    out.insert(out.end(), ms.begin(), ms.end());
  }
  return out;
}

}  // namespace sprung::validate
