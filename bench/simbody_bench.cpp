// Issue 8: the household pump unit rebuilt in Simbody 3.7, cross-checked
// against sprung and timed against it.
//
//   bench_simbody --check [case_dir]   cross-check (exit code 1 on failure)
//   bench_simbody [case_dir]           speed at matched accuracy (prints a table)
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
#include <Simbody.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "sprung/case_loader.h"
#include "sprung/simulation.h"

namespace {

using Clock = std::chrono::steady_clock;
constexpr double kPi = std::numbers::pi;

// Household parameters (cases/household-r600a/case.toml), SI.
struct Params {
  double m_b = 3.8;
  SimTK::Vec3 c_b{0.008, 0.0, -0.045};
  double Jxx = 0.011, Jyy = 0.013, Jzz = 0.01, Jxy = 0.0, Jxz = 0.0005, Jyz = 0.0;
  double m_c = 0.75, z_c = -0.04, u_c = 0.0002, beta_c = kPi;
  double I_ct = 4e-4, I_cp = 2.5e-4;
  double e = 0.00725, L = 0.035, bore = 0.025, m_r = 0.055;
  double k_a = 5000, k_l = 3500, c_a = 5, c_l = 4;
  std::vector<SimTK::Vec3> springs{{0.06, 0.055, -0.085},
                                   {-0.06, 0.055, -0.085},
                                   {-0.06, -0.055, -0.085},
                                   {0.06, -0.055, -0.085}};
  SimTK::Vec3 b_t{-0.02, 0.05, 0.0};
  double K_t = 1500, C_t = 1, K_r = 0.5, C_r = 0.001;
  double T_b = 1.0, s_b = 0.3, omega_sync = 2 * kPi * 50.0;
  double t_on = 0.0, t_off = 1.0, t_end = 1.6;
  double c_v = 2e-4, T_c = 0.01, omega_eps = 1.0;
  double p_case = 63000.0, n_ramp = 5.0, theta0 = -kPi;
  double g = -9.81;
  SimTK::Vec3 sensor{0.045, 0.040, 0.020};
  std::vector<double> map_th, map_p;  // rad, Pa (-pi..pi)
  double Area() const { return kPi * bore * bore / 4; }
};

void ReadMap(const std::string& file, Params& p) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error("cannot open " + file);
  std::string line;
  std::getline(in, line);  // header crank_angle_deg,pressure_pa
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    double a, v;
    if (std::sscanf(line.c_str(), "%lf,%lf", &a, &v) == 2) {
      p.map_th.push_back(a * kPi / 180.0);
      p.map_p.push_back(v);
    }
  }
}

double WrapPi(double theta) {
  double phi = std::fmod(theta + kPi, 2.0 * kPi);
  if (phi < 0) phi += 2.0 * kPi;
  return phi - kPi;
}

// Linear interpolation of the map at x in [-pi, pi].
double MapAt(const Params& p, double x) {
  const auto& X = p.map_th;
  if (x <= X.front()) return p.map_p.front();
  if (x >= X.back()) return p.map_p.back();
  const auto it = std::upper_bound(X.begin(), X.end(), x);
  const std::size_t i = static_cast<std::size_t>(it - X.begin()) - 1;
  const double f = (x - X[i]) / (X[i + 1] - X[i]);
  return p.map_p[i] + f * (p.map_p[i + 1] - p.map_p[i]);
}

class PumpForces : public SimTK::Force::Custom::Implementation {
 public:
  PumpForces(const Params& p, const SimTK::MobilizedBody& block, const SimTK::MobilizedBody& crank,
             const SimTK::MobilizedBody& piston)
      : p_(p), block_(block), crank_(crank), piston_(piston) {}
  bool motor_on = true;

  void calcForce(const SimTK::State& s, SimTK::Vector_<SimTK::SpatialVec>& body_forces,
                 SimTK::Vector_<SimTK::Vec3>&, SimTK::Vector& mobility_forces) const override {
    using SimTK::Vec3;
    const SimTK::Transform& X = block_.getBodyTransform(s);
    // Springs: K = diag(k_l, k_l, k_a), C = diag(c_l, c_l, c_a) in S (axis z_S).
    for (const Vec3& b : p_.springs) {
      const Vec3 d = X * b - b;
      const Vec3 dd = block_.findStationVelocityInGround(s, b);
      const Vec3 F(-p_.k_l * d[0] - p_.c_l * dd[0], -p_.k_l * d[1] - p_.c_l * dd[1],
                   -p_.k_a * d[2] - p_.c_a * dd[2]);
      block_.applyForceToBodyPoint(s, b, F, body_forces);
    }
    // Discharge tube.
    {
      const Vec3 d = X * p_.b_t - p_.b_t;
      const Vec3 dd = block_.findStationVelocityInGround(s, p_.b_t);
      block_.applyForceToBodyPoint(s, p_.b_t, -p_.K_t * d - p_.C_t * dd, body_forces);
      SimTK::Quaternion q = X.R().convertRotationToQuaternion();
      double w = q[0];
      Vec3 v(q[1], q[2], q[3]);
      if (w < 0) { w = -w; v = -v; }
      const double sn = v.norm();
      const Vec3 phi = sn < 1e-12 ? 2.0 * v : (2.0 * std::atan2(sn, w) / sn) * v;
      const Vec3& om = block_.getBodyAngularVelocity(s);
      block_.applyBodyTorque(s, -p_.K_r * phi - p_.C_r * om, body_forces);
    }
    // Motor and bearing friction on the pin.
    const double th = crank_.getOneQ(s, 0);
    const double Om = crank_.getOneU(s, 0);
    double T = -(p_.c_v * Om + p_.T_c * std::tanh(Om / p_.omega_eps));
    if (motor_on && s.getTime() >= p_.t_on) {
      const double sl = 1.0 - Om / p_.omega_sync;
      T += 2.0 * p_.T_b * sl * p_.s_b / (sl * sl + p_.s_b * p_.s_b);
    }
    crank_.applyOneMobilityForce(s, 0, T, mobility_forces);
    // Gas: map with ramp and direction-dependent branch (gas.cpp, delta = 0).
    const double sn = std::sin(th), cs = std::cos(th);
    const double rt = std::sqrt(p_.L * p_.L - p_.e * p_.e * sn * sn);
    const double ds = -p_.e * sn - p_.e * p_.e * sn * cs / rt;
    const double u = ds * Om;
    const double wgt = 0.5 * (1.0 + std::tanh(u / 0.01));
    const double aphi = std::abs(WrapPi(th));
    const double pb = wgt * MapAt(p_, -aphi) + (1.0 - wgt) * MapAt(p_, aphi);
    const double N = std::max(0.0, th - p_.theta0) / (2.0 * kPi);
    const double ramp = p_.n_ramp > 0 ? std::min(1.0, N / p_.n_ramp) : 1.0;
    const double pc = p_.p_case + (pb - p_.p_case) * ramp;
    piston_.applyOneMobilityForce(s, 0, -(pc - p_.p_case) * p_.Area(), mobility_forces);
  }
  SimTK::Real calcPotentialEnergy(const SimTK::State&) const override { return 0; }

 private:
  const Params& p_;
  const SimTK::MobilizedBody& block_;
  const SimTK::MobilizedBody& crank_;
  const SimTK::MobilizedBody& piston_;
};

// Sampled outputs: time, sensor displacement (m, S), crank speed (rpm).
struct Trace {
  std::vector<double> t, dx, dy, dz, rpm;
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
  double sum = 0;
  int n = 0;
  for (int k = 0; k < 3; ++k)
    for (int a = 0; a < 3; ++a) {
      double lo = 1e300, hi = -1e300;
      for (std::size_t i = 0; i < tr.t.size(); ++i)
        if (tr.t[i] >= w[k][0] - 1e-12 && tr.t[i] <= w[k][1] + 1e-12) {
          lo = std::min(lo, (*ax[a])[i]);
          hi = std::max(hi, (*ax[a])[i]);
        }
      out.v[k][a] = (hi - lo) * 1e3;
    }
  for (std::size_t i = 0; i < tr.t.size(); ++i)
    if (tr.t[i] >= w[1][0] && tr.t[i] <= w[1][1]) { sum += tr.rpm[i]; ++n; }
  out.rpm_steady = n ? sum / n : 0;
  return out;
}

double MaxRelDiff(const Peaks& a, const Peaks& b) {
  double m = 0;
  for (int k = 0; k < 3; ++k)
    for (int j = 0; j < 3; ++j) m = std::max(m, std::abs(a.v[k][j] - b.v[k][j]) / std::abs(b.v[k][j]));
  return m;
}

enum class SbMethod { kRKM, kRKF, kRK3, kCPodes };
const char* Name(SbMethod m) {
  switch (m) {
    case SbMethod::kRKM: return "sb-rkm";
    case SbMethod::kRKF: return "sb-rkf";
    case SbMethod::kRK3: return "sb-rk3";
    case SbMethod::kCPodes: return "sb-cpodes";
  }
  return "?";
}

struct SbRun {
  bool ok = false;
  Trace trace;
  long steps = 0, realizations = 0;
  double wall_s = 0;
};

// One start/stop event in Simbody from sprung's equilibrium state y_eq,
// sampled at `rate_hz`.
SbRun RunSimbody(const Params& p, const std::vector<double>& y_eq, SbMethod method, double acc,
                 double rate_hz) {
  using namespace SimTK;
  const auto t0 = Clock::now();
  MultibodySystem system;
  SimbodyMatterSubsystem matter(system);
  GeneralForceSubsystem forces(system);
  Force::UniformGravity gravity(forces, matter, Vec3(0, 0, p.g));

  const Inertia Jb_cm(p.Jxx, p.Jyy, p.Jzz, p.Jxy, p.Jxz, p.Jyz);
  const MassProperties mp_b(p.m_b, p.c_b, Jb_cm.shiftFromMassCenter(p.c_b, p.m_b));
  MobilizedBody::Free block(matter.Ground(), Transform(), Body::Rigid(mp_b), Transform());

  const double off = p.u_c / p.m_c;
  const Vec3 c_c(off * std::cos(p.beta_c), off * std::sin(p.beta_c), p.z_c);
  const Inertia Jc_cm(p.I_ct, p.I_ct, p.I_cp);
  const MassProperties mp_c(p.m_c, c_c, Jc_cm.shiftFromMassCenter(c_c, p.m_c));
  MobilizedBody::Pin crank(block, Transform(), Body::Rigid(mp_c), Transform());

  const MassProperties mp_r(p.m_r, Vec3(0), Inertia(0));
  MobilizedBody::Slider piston(block, Transform(), Body::Rigid(mp_r), Transform());
  Constraint::Rod rod(crank, Vec3(p.e, 0, 0), piston, Vec3(0), p.L);

  auto* impl = new PumpForces(p, block, crank, piston);
  Force::Custom custom(forces, impl);

  State state = system.realizeTopology();
  const Quaternion q_eq(y_eq[3], y_eq[4], y_eq[5], y_eq[6]);
  block.setQToFitTransform(state, Transform(Rotation(q_eq), Vec3(y_eq[0], y_eq[1], y_eq[2])));
  const double th0 = y_eq[7];
  crank.setOneQ(state, 0, th0);
  piston.setOneQ(state, 0,
                 p.e * std::cos(th0) +
                     std::sqrt(p.L * p.L - std::pow(p.e * std::sin(th0), 2)));
  state.updU() = 0;
  state.setTime(0);
  system.realize(state, Stage::Position);

  std::unique_ptr<Integrator> integ;
  switch (method) {
    case SbMethod::kRKM: integ = std::make_unique<RungeKuttaMersonIntegrator>(system); break;
    case SbMethod::kRKF: integ = std::make_unique<RungeKuttaFeldbergIntegrator>(system); break;
    case SbMethod::kRK3: integ = std::make_unique<RungeKutta3Integrator>(system); break;
    case SbMethod::kCPodes: integ = std::make_unique<CPodesIntegrator>(system); break;
  }
  SbRun run;
  const double dt = 1.0 / rate_hz;
  const long n_on = std::lround((p.t_off - p.t_on) / dt);
  const long n_all = std::lround((p.t_end - p.t_on) / dt);
  auto sample = [&](const State& s) {
    system.realize(s, Stage::Velocity);
    const Vec3 d = block.findStationLocationInGround(s, p.sensor) - p.sensor;
    run.trace.t.push_back(s.getTime());
    run.trace.dx.push_back(d[0]);
    run.trace.dy.push_back(d[1]);
    run.trace.dz.push_back(d[2]);
    run.trace.rpm.push_back(crank.getOneU(s, 0) * 30 / kPi);
  };
  try {
    // Two segments: motor on until t_off, then a fresh start with the motor off
    // (the torque is discontinuous in t at t_off).
    State cur = state;
    for (int seg = 0; seg < 2; ++seg) {
      impl->motor_on = seg == 0;
      integ->setAccuracy(acc);
      integ->setConstraintTolerance(acc);
      integ->setAllowInterpolation(true);
      integ->initialize(cur);
      const double t_seg_end = seg == 0 ? p.t_off : p.t_end;
      if (seg == 0) sample(integ->getState());
      const long i0 = seg == 0 ? 1 : n_on + 1, i1 = seg == 0 ? n_on : n_all;
      for (long i = i0; i <= i1; ++i) {
        const double tr = std::min(t_seg_end, p.t_on + i * dt);
        while (integ->getTime() < tr - 1e-14) {
          const auto st = integ->stepTo(tr, t_seg_end);
          if (st == Integrator::EndOfSimulation) throw std::runtime_error("end of simulation");
        }
        sample(integ->getState());
      }
      run.steps += integ->getNumStepsTaken();
      run.realizations += integ->getNumRealizations();
      cur = integ->getState();
    }
    run.ok = true;
  } catch (const std::exception& ex) {
    std::fprintf(stderr, "simbody run failed: %s\n", ex.what());
  }
  run.wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
  return run;
}

Trace FromSprung(const sprung::SimulationResult& r) {
  Trace tr;
  tr.t = r.series["t_s"];
  tr.dx = r.series["sensor_d_x_mm"];
  tr.dy = r.series["sensor_d_y_mm"];
  tr.dz = r.series["sensor_d_z_mm"];
  for (auto* v : {&tr.dx, &tr.dy, &tr.dz])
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
  o.integrator.method = sprung::IntegratorOptions::Method::kArkodeDp5;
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
  const SbRun sb = RunSimbody(p, rs.equilibrium.y, SbMethod::kRKM, 1e-8, rate);
  if (!sb.ok) return 1;
  const Trace ts = FromSprung(rs);
  const Peaks ps = PeaksOf(ts, p), pb = PeaksOf(sb.trace, p);
  std::printf("sensor (45, 40, 20) mm, peak-to-peak displacement, mm (sampled at %.0f Hz)\n", rate);
  std::printf("%-22s %8s %8s %8s %8s %8s %8s %8s %8s %8s  %8s\n", "", "start x", "start y",
              "start z", "stdy x", "stdy y", "stdy z", "stop x", "stop y", "stop z", "rpm stdy");
  PrintPeaks("sprung dp5 1e-9", ps);
  PrintPeaks("simbody RKM 1e-8", pb);
  bool pass = true;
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
              "of max)\n",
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

int Bench(const Params& p, const sprung::Model& model) {
  const double rate = 20000.0;  // Simbody sampling rate for the peaks
  // Reference solutions.
  const auto rs_ref = sprung::Simulate(model, SprungOpts(1e-11, false, 0));
  const auto& y_eq = rs_ref.equilibrium.y;
  const SbRun sb_ref = RunSimbody(p, y_eq, SbMethod::kRKM, 1e-10, rate);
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
    double tol, events_s, err_own, err_other;
    long steps;
  };
  std::vector<Row> rows;
  const int repeats = 3;
  for (double rtol : {1e-4, 1e-5, 1e-6, 1e-7, 1e-8}) {
    sprung::SimulationResult r;
    const auto t0 = Clock::now();
    for (int i = 0; i < repeats; ++i) r = sprung::Simulate(model, SprungOpts(rtol, false, 0));
    const double s = std::chrono::duration<double>(Clock::now() - t0).count() / repeats;
    if (!r.ok) continue;
    const Peaks pk = SprungPeaks(r);
    rows.push_back({"sprung", "dp5", rtol, 1.0 / s, MaxRelDiff(pk, P_sp), MaxRelDiff(pk, P_sb),
                    r.stats.steps});
  }
  for (SbMethod m : {SbMethod::kRKM, SbMethod::kRKF, SbMethod::kRK3, SbMethod::kCPodes}) {
    for (double acc : {1e-3, 1e-4, 1e-5, 1e-6, 1e-7}) {
      if (m == SbMethod::kRK3 && acc < 1e-6) continue;
      const SbRun r = RunSimbody(p, y_eq, m, acc, rate);
      if (!r.ok) continue;
      const Peaks pk = PeaksOf(r.trace, p);
      rows.push_back({"simbody", Name(m), acc, 1.0 / r.wall_s, MaxRelDiff(pk, P_sb),
                      MaxRelDiff(pk, P_sp), r.steps});
    }
  }
  std::printf("%-8s %-10s %8s %10s %8s %12s %12s\n", "code", "method", "tol", "events/s", "steps",
              "err own ref", "err other");
  for (const auto& r : rows)
    std::printf("%-8s %-10s %8.0e %10.2f %8ld %11.4f%% %11.4f%%\n", r.code.c_str(),
                r.method.c_str(), r.tol, r.events_s, r.steps, 100 * r.err_own,
                100 * r.err_other);
  std::printf("\nerr = max over the 9 sensor peak-to-peak values (3 windows x 3 axes) of the "
              "relative difference to the reference.\n");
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
  std::printf("events/s per core (single thread); simbody timing includes building the system "
              "and sampling the sensor at %.0f Hz.\n", rate);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  bool check = false;
  std::string dir = std::string(SPRUNG_SOURCE_DIR) + "/cases/household-r600a";
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--check") == 0) check = true;
    else dir = argv[i];
  }
  try {
    Params p;
    ReadMap(dir + "/pmap_household.csv", p);
    const auto model = sprung::LoadModel(dir);
    return check ? Check(p, *model) : Bench(p, *model);
  } catch (const std::exception& ex) {
    std::fprintf(stderr, "bench_simbody: %s\n", ex.what());
    return 2;
  }
}
