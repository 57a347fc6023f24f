// Issue 8: the household pump unit rebuilt in Simbody 3.7, cross-checked
// against sprung and timed against it.
//
//   bench_simbody --check [case_dir]   cross-check (exit code 1 on failure)
//   bench_simbody [case_dir]           speed at matched accuracy (prints a table)
//   bench_simbody --sprung [case_dir]  the same, sprung's tolerances only (no Simbody ladder)
//
// Simbody model (model.md sections 1-7, household parameters of
// cases/household-r600a/case.toml, SI):
//   block   MobilizedBody::Free from Ground, body frame = B, 3.8 kg, CG (8,0,-45) mm,
//           inertia tensor about the CG as in the case;
//   crank   MobilizedBody::Pin about z_B through the axis point (q = theta),
//           0.75 kg, CG (u_c/m_c cos(beta_c), u_c/m_c sin(beta_c), -40 mm) in the
//           crank frame, diag(4e-4, 4e-4, 2.5e-4) kg m^2 about the CG;
//   piston  MobilizedBody::Slider along x_B (q = s), point mass 55 g;
//   rod     Constraint::Rod of length L between the crank pin (e, 0, 0) on the
//           crank and the piston pin: |P - C| = L, i.e. exactly
//           s = e cos(theta) + sqrt(L^2 - (e sin(theta))^2) (positive branch);
//   forces  Force::UniformGravity, and one Force::Custom with the four springs,
//           the discharge tube, the Kloss motor + bearing friction (mobility
//           force on the pin) and the gas force (mobility force on the slider:
//           -(p - p_case) A_p, whose virtual work is -(p - p_case) A_p ds/dtheta
//           dtheta, the Q_theta of model.md section 3).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "sprung/case_loader.h"
#include "sprung/hermite.h"
#include "sprung/simulation.h"

#include "simbody_interface.h"

namespace {
using namespace sbx;
using sprung::HermiteExtremum;
using Clock = std::chrono::steady_clock;

// Windows of the household case (start, steady, stop), s.
struct Params {
  double t_on = 0.0, t_off = 1.0, t_end = 1.6;
  std::string map_csv;
};

// Peak-to-peak of the sampled sensor displacement per window and axis, mm
// (windows: start [t_on, t_on + 0.5], steady [t_off - 0.2, t_off], stop [t_off, t_end]).
struct Peaks {
  double v[3][3] = {};  // [window][axis], mm
  double rpm_steady = 0;
};

Peaks PeaksOf(const Trace& tr, const Params& p) {
  Peaks out;
  const double w[3][2] = {{p.t_on, p.t_on + 0.5}, {p.t_off - 0.2, p.t_off}, {p.t_off, p.t_end}};
  const std::vector<double>* ax[3] = {&tr.dx, &tr.dy, &tr.dz};
  const std::vector<double>* vel[3] = {&tr.vx, &tr.vy, &tr.vz};
  const bool hermite = tr.vx.size() == tr.t.size();
  auto in = [&](int k, std::size_t i) {
    return tr.t[i] >= w[k][0] - 1e-12 && tr.t[i] <= w[k][1] + 1e-12;
  };
  for (int k = 0; k < 3; ++k)
    for (int a = 0; a < 3; ++a) {
      double lo = 1e300, hi = -1e300;
      const auto& x = *ax[a];
      for (std::size_t i = 0; i < tr.t.size(); ++i) {
        if (!in(k, i)) continue;
        lo = std::min(lo, x[i]);
        hi = std::max(hi, x[i]);
        double xe;
        if (hermite && i > 0 && in(k, i - 1) &&
            HermiteExtremum(tr.t[i - 1], tr.t[i], x[i - 1], x[i], (*vel[a])[i - 1], (*vel[a])[i],
                            &xe)) {
          lo = std::min(lo, xe);
          hi = std::max(hi, xe);
        }
      }
      out.v[k][a] = (hi - lo) * 1e3;
    }
  // Time average of the crank speed over the steady window (trapezoidal rule).
  double sum = 0, span = 0;
  for (std::size_t i = 1; i < tr.t.size(); ++i)
    if (in(1, i - 1) && in(1, i)) {
      const double h = tr.t[i] - tr.t[i - 1];
      sum += 0.5 * h * (tr.rpm[i] + tr.rpm[i - 1]);
      span += h;
    }
  out.rpm_steady = span > 0 ? sum / span : 0;
  return out;
}

double MaxRelDiff(const Peaks& a, const Peaks& b) {
  double m = 0;
  for (int k = 0; k < 3; ++k)
    for (int j = 0; j < 3; ++j) m = std::max(m, std::abs(a.v[k][j] - b.v[k][j]) / std::abs(b.v[k][j]));
  return m;
}

const char* Name(SbMethod m) {
  switch (m) {
    case SbMethod::kRKM: return "sb-rkm";
    case SbMethod::kRKF: return "sb-rkf";
    case SbMethod::kRK3: return "sb-rk3";
    case SbMethod::kCPodes: return "sb-cpodes";
  }
  return "?";
}

Trace FromSprung(const sprung::SimulationResult& r) {
  Trace tr;
  tr.t = r.series["t_s"];
  tr.dx = r.series["sensor_d_x_mm"];
  tr.dy = r.series["sensor_d_y_mm"];
  tr.dz = r.series["sensor_d_z_mm"];
  for (auto* v : {&tr.dx, &tr.dy, &tr.dz})
    for (double& x : *v) x *= 1e-3;
  tr.rpm = r.series["crank_speed_rpm"];
  return tr;
}

// Peaks from sprung's own responses (steps + Hermite extrema, no time series).
Peaks SprungPeaks(const sprung::SimulationResult& r) {
  Peaks out;
  const char* wn[3] = {"start", "steady", "stop"};
  const char* an[3] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k)
    for (int a = 0; a < 3; ++a)
      out.v[k][a] = r.Get(std::string("sensor_") + wn[k] + "_pp_" + an[a] + "_mm");
  out.rpm_steady = r.Get("crank_speed_steady_rpm");
  return out;
}

sprung::SimulationOptions SprungOpts(double rtol, bool series, double rate) {
  sprung::SimulationOptions o;
  o.integrator.method = sprung::IntegratorOptions::Method::kDp5;
  o.integrator.rtol = rtol;
  o.integrator.atol_scale = rtol;
  o.time_series = series;
  o.output_rate_hz = rate;
  return o;
}

void PrintPeaks(const char* label, const Peaks& a) {
  std::printf("%-22s", label);
  for (int k = 0; k < 3; ++k)
    for (int j = 0; j < 3; ++j) std::printf(" %8.5f", a.v[k][j]);
  std::printf("  %8.2f\n", a.rpm_steady);
}

int Check(const Params& p, const sprung::Model& model) {
  const double rate = 20000.0;
  const auto rs = sprung::Simulate(model, SprungOpts(1e-9, true, rate));
  if (!rs.ok) {
    std::printf("sprung failed: %s\n", rs.message.c_str());
    return 1;
  }
  // sprung's equilibrium must be one of the Simbody model too (motor off).
  const double res = SimbodyStaticResidual(p.map_csv, rs.equilibrium.y);
  std::printf("Simbody block acceleration at sprung's equilibrium (crank locked, motor off): %.2e (m/s^2, "
              "rad/s^2); sprung's equilibrium residual %.2e N or N m after %d iterations\n", res,
              rs.equilibrium.residual, rs.equilibrium.iterations);
  bool pass = res < 1e-6;
  const SbRun sb = RunSimbody(p.map_csv, rs.equilibrium.y, SbMethod::kRKM, 1e-8, rate);
  if (!sb.ok) return 1;
  const Trace ts = FromSprung(rs);
  const Peaks ps = PeaksOf(ts, p), pb = PeaksOf(sb.trace, p);
  std::printf("sensor (45, 40, 20) mm, peak-to-peak displacement, mm (sampled at %.0f Hz)\n", rate);
  std::printf("%-22s %8s %8s %8s %8s %8s %8s %8s %8s %8s  %8s\n", "", "start x", "start y",
              "start z", "stdy x", "stdy y", "stdy z", "stop x", "stop y", "stop z", "rpm stdy");
  PrintPeaks("sprung dp5 1e-9", ps);
  PrintPeaks("simbody RKM 1e-8", pb);
  std::printf("%-22s", "rel. difference, %");
  for (int k = 0; k < 3; ++k)
    for (int j = 0; j < 3; ++j) {
      const double d = std::abs(ps.v[k][j] - pb.v[k][j]) / std::abs(ps.v[k][j]);
      pass &= d <= 5e-3;
      std::printf(" %8.4f", 100 * d);
    }
  std::printf("  %8.4f\n", 100 * std::abs(ps.rpm_steady - pb.rpm_steady) / ps.rpm_steady);
  pass &= std::abs(ps.rpm_steady - pb.rpm_steady) / ps.rpm_steady <= 5e-3;
  // Trajectories on the common grid.
  const std::size_t n = std::min(ts.t.size(), sb.trace.t.size());
  double dmax[3] = {0, 0, 0}, amax[3] = {0, 0, 0}, rpm_d = 0, rpm_max = 0, tmax = 0;
  for (std::size_t i = 0; i < n; ++i) {
    tmax = std::max(tmax, std::abs(ts.t[i] - sb.trace.t[i]));
    const double a[3] = {ts.dx[i], ts.dy[i], ts.dz[i]}, b[3] = {sb.trace.dx[i], sb.trace.dy[i],
                                                                  sb.trace.dz[i]};
    for (int j = 0; j < 3; ++j) {
      dmax[j] = std::max(dmax[j], std::abs(a[j] - b[j]));
      amax[j] = std::max(amax[j], std::abs(a[j]));
    }
    rpm_d = std::max(rpm_d, std::abs(ts.rpm[i] - sb.trace.rpm[i]));
    rpm_max = std::max(rpm_max, std::abs(ts.rpm[i]));
  }
  std::printf("trajectory max |diff| over %zu samples (grid offset %.1e s): x %.2e mm (%.3f %% of "
              "max |d|), y %.2e mm (%.3f %%), z %.2e mm (%.3f %%), crank speed %.3f rpm (%.4f %% "
              "of its max %.1f rpm)\n",
              n, tmax, 1e3 * dmax[0], 100 * dmax[0] / amax[0], 1e3 * dmax[1],
              100 * dmax[1] / amax[1], 1e3 * dmax[2], 100 * dmax[2] / amax[2], rpm_d,
              100 * rpm_d / rpm_max, rpm_max);
  pass &= rpm_d / rpm_max <= 5e-3;
  std::printf("sprung %.3f s wall, simbody %.3f s wall (%ld steps)\n", rs.wall_time_s, sb.wall_s,
              sb.steps);
  std::printf("%s (limit 0.5 %% per window and axis, and on the crank speed)\n",
              pass ? "PASS" : "FAIL");
  return pass ? 0 : 1;
}

int Bench(const Params& p, const sprung::Model& model, bool sprung_only) {
  // Reference solutions.
  const auto rs_ref = sprung::Simulate(model, SprungOpts(1e-11, false, 0));
  const auto& y_eq = rs_ref.equilibrium.y;
  const SbRun sb_ref = RunSimbody(p.map_csv, y_eq, SbMethod::kRKM, 1e-10, 0.0);
  if (!rs_ref.ok || !sb_ref.ok) return 1;
  const Peaks P_sp = SprungPeaks(rs_ref), P_sb = PeaksOf(sb_ref.trace, p);
  std::printf("references: sprung dp5 rtol 1e-11 (%.2f s), simbody RKM accuracy 1e-10 (%.2f s)\n",
              rs_ref.wall_time_s, sb_ref.wall_s);
  std::printf("%-22s %8s %8s %8s %8s %8s %8s %8s %8s %8s  %8s\n", "pp, mm", "start x", "start y",
              "start z", "stdy x", "stdy y", "stdy z", "stop x", "stop y", "stop z", "rpm stdy");
  PrintPeaks("sprung ref", P_sp);
  PrintPeaks("simbody ref", P_sb);
  std::printf("references differ by %.4f %% (max over the 9 window/axis peaks)\n\n",
              100 * MaxRelDiff(P_sb, P_sp));

  struct Row {
    std::string code, method;
    double tol, events_s, events_s_median, err_own, err_other;
    long steps, runs;
  };
  // Time per event of each code: every run timed alone on the wall clock
  // (Simbody's RunSimbody times itself so, building its system included),
  // the fastest run taken (the one the other processes on the core
  // disturbed least), the median printed next to it. sprung's event takes
  // 1-3 ms: it is repeated until kSprungSeconds of runs and at least
  // kSprungRuns runs (three runs of it, 5 ms on the clock, one mean, as
  // before session 11, were one figure at the mercy of a time slice);
  // Simbody's, 0.2-4 s, three times.
  constexpr double kSprungSeconds = 0.3;
  constexpr int kSprungRuns = 10, kSimbodyRuns = 3;
  const auto fastest_and_median = [](std::vector<double> t) {
    std::sort(t.begin(), t.end());
    const std::size_t m = t.size() / 2;
    return std::pair<double, double>{t.front(), t.size() % 2 ? t[m] : 0.5 * (t[m - 1] + t[m])};
  };
  std::vector<Row> rows;
  for (double rtol : {1e-4, 1e-5, 1e-6, 1e-7, 1e-8}) {
    sprung::SimulationResult r;
    std::vector<double> times;
    double total = 0.0;
    while (static_cast<int>(times.size()) < kSprungRuns || total < kSprungSeconds) {
      const auto t0 = Clock::now();
      r = sprung::Simulate(model, SprungOpts(rtol, false, 0));
      times.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
      total += times.back();
      if (!r.ok) break;
    }
    if (!r.ok) continue;
    const auto [fast, med] = fastest_and_median(times);
    const Peaks pk = SprungPeaks(r);
    rows.push_back({"sprung", "dp5", rtol, 1.0 / fast, 1.0 / med, MaxRelDiff(pk, P_sp),
                    MaxRelDiff(pk, P_sb), r.stats.steps, static_cast<long>(times.size())});
  }
  for (SbMethod m : {SbMethod::kRKM, SbMethod::kRKF, SbMethod::kRK3}) {
    if (sprung_only) break;
    for (double acc : {1e-3, 1e-4, 1e-5, 1e-6, 1e-7}) {
      if (m == SbMethod::kRK3 && acc < 1e-6) continue;
      SbRun r;
      std::vector<double> times;
      for (int i = 0; i < kSimbodyRuns; ++i) {
        r = RunSimbody(p.map_csv, y_eq, m, acc, 0.0);  // step mode: peaks as sprung finds them
        times.push_back(r.wall_s);
      }
      if (!r.ok) continue;
      const auto [fast, med] = fastest_and_median(times);
      const Peaks pk = PeaksOf(r.trace, p);
      rows.push_back({"simbody", Name(m), acc, 1.0 / fast, 1.0 / med, MaxRelDiff(pk, P_sb),
                      MaxRelDiff(pk, P_sp), r.steps, kSimbodyRuns});
    }
  }
  std::printf("%-8s %-10s %8s %10s %10s %5s %8s %12s %12s\n", "code", "method", "tol", "events/s",
              "median", "runs", "steps", "err own ref", "err other");
  for (const auto& r : rows)
    std::printf("%-8s %-10s %8.0e %10.2f %10.2f %5ld %8ld %11.4f%% %11.4f%%\n", r.code.c_str(),
                r.method.c_str(), r.tol, r.events_s, r.events_s_median, r.runs, r.steps,
                100 * r.err_own, 100 * r.err_other);
  std::printf("\nevents/s = 1 / the fastest run's wall time (median: 1 / the median run's). err = max "
              "over the 9 sensor peak-to-peak values (3 windows x 3 axes) of the relative difference "
              "to the reference.\n");
  // Matched accuracy: fastest run of each code within the error level (own reference).
  for (double level : {1e-2, 1e-3, 1e-4}) {
    double best_sp = 0, best_sb = 0;
    const Row *rsp = nullptr, *rsb = nullptr;
    for (const auto& r : rows) {
      if (r.err_own > level) continue;
      if (r.code == "sprung" && r.events_s > best_sp) { best_sp = r.events_s; rsp = &r; }
      if (r.code == "simbody" && r.events_s > best_sb) { best_sb = r.events_s; rsb = &r; }
    }
    if (rsp && rsb)
      std::printf("error <= %.2g %%: sprung %s %.0e %.2f events/s, simbody %s %.0e %.2f "
                  "events/s: ratio %.1fx\n",
                  100 * level, rsp->method.c_str(), rsp->tol, best_sp, rsb->method.c_str(),
                  rsb->tol, best_sb, best_sp / best_sb);
    else
      std::printf("error <= %.2g %%: not reached by both codes\n", 100 * level);
  }
  std::printf("events/s per core (single thread). Both record the sensor at every accepted step "
              "and find peaks between steps by cubic Hermite interpolation; simbody's time "
              "includes building the system (%.2f ms of it).\n", 1e3 * sb_ref.setup_s);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  bool check = false, sprung_only = false;
  std::string dir = std::string(SPRUNG_SOURCE_DIR) + "/cases/household-r600a";
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--check") == 0) check = true;
    else if (std::strcmp(argv[i], "--sprung") == 0) sprung_only = true;
    else dir = argv[i];
  }
  try {
    Params p;
    p.map_csv = dir + "/pmap_household.csv";
    const auto model = sprung::LoadModel(dir);
    return check ? Check(p, *model) : Bench(p, *model, sprung_only);
  } catch (const std::exception& ex) {
    std::fprintf(stderr, "bench_simbody: %s\n", ex.what());
    return 2;
  }
}
