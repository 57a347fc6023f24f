// Issue 8: the household pump unit rebuilt in Simbody 3.7, cross-checked
// against sprung and timed against it.
//
// This file: the Simbody model (compiled as C++17). Driver: simbody_bench.cpp.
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
#include <cstdlib>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "simbody_interface.h"

namespace sbx {
namespace {
using Clock = std::chrono::steady_clock;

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

}  // namespace

// One start/stop event in Simbody from sprung's equilibrium state y_eq,
// sampled at `rate_hz`.
namespace {
double g_static_residual = 0;  // set by RunImpl in static mode
SbRun RunImpl(const std::string& map_csv, const std::vector<double>& y_eq, SbMethod method,
              double acc, double rate_hz, bool static_only);
}  // namespace

SbRun RunSimbody(const std::string& map_csv, const std::vector<double>& y_eq, SbMethod method,
                 double acc, double rate_hz) {
  return RunImpl(map_csv, y_eq, method, acc, rate_hz, false);
}

double SimbodyStaticResidual(const std::string& map_csv, const std::vector<double>& y_eq) {
  RunImpl(map_csv, y_eq, SbMethod::kRKM, 1e-8, 0.0, true);
  return g_static_residual;
}

namespace {
SbRun RunImpl(const std::string& map_csv, const std::vector<double>& y_eq, SbMethod method,
              double acc, double rate_hz, bool static_only) {
  Params p;
  ReadMap(map_csv, p);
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

  system.realizeTopology();
  State state = system.getDefaultState();
  system.realizeModel(state);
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

  const double setup_s = std::chrono::duration<double>(Clock::now() - t0).count();
  if (static_only) {
    // Crank locked (as sprung's equilibrium: Q_block = 0 at theta0), motor off.
    impl->motor_on = false;
    State locked = state;
    crank.lock(locked, Motion::Velocity);
    system.realize(locked, Stage::Acceleration);
    const Vector udot = block.getUDotAsVector(locked);
    g_static_residual = 0;
    for (int i = 0; i < udot.size(); ++i)
      g_static_residual = std::max(g_static_residual, std::abs(udot[i]));
    if (std::getenv("SPRUNG_SIMBODY_VERBOSE")) {
      for (int i = 0; i < udot.size(); ++i) std::printf(" %.3e", udot[i]);
      std::printf("  (udot of the Free mobilizer: angular in G, then linear)\n");
    }
    return SbRun{};
  }
  std::unique_ptr<Integrator> integ;
  switch (method) {
    case SbMethod::kRKM: integ = std::make_unique<RungeKuttaMersonIntegrator>(system); break;
    case SbMethod::kRKF: integ = std::make_unique<RungeKuttaFeldbergIntegrator>(system); break;
    case SbMethod::kRK3: integ = std::make_unique<RungeKutta3Integrator>(system); break;
    case SbMethod::kCPodes: integ = std::make_unique<CPodesIntegrator>(system); break;
  }
  SbRun run;
  run.setup_s = setup_s;
  const bool step_mode = rate_hz <= 0;
  auto sample = [&](const State& s) {
    system.realize(s, Stage::Velocity);
    const Vec3 d = block.findStationLocationInGround(s, p.sensor) - p.sensor;
    run.trace.t.push_back(s.getTime());
    run.trace.dx.push_back(d[0]);
    run.trace.dy.push_back(d[1]);
    run.trace.dz.push_back(d[2]);
    if (step_mode) {
      const Vec3 v = block.findStationVelocityInGround(s, p.sensor);
      run.trace.vx.push_back(v[0]);
      run.trace.vy.push_back(v[1]);
      run.trace.vz.push_back(v[2]);
    }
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
      integ->setAllowInterpolation(!step_mode);
      integ->setReturnEveryInternalStep(step_mode);
      integ->initialize(cur);
      const double t_seg_end = seg == 0 ? p.t_off : p.t_end;
      if (seg == 0) sample(integ->getState());
      std::vector<double> reports;
      if (step_mode) {
        // Window edges: start [t_on, t_on + 0.5], steady [t_off - 0.2, t_off], stop [t_off, t_end].
        for (double te : {p.t_on + 0.5, p.t_off - 0.2, p.t_off, p.t_end})
          if (te > integ->getTime() + 1e-12 && te <= t_seg_end + 1e-12) reports.push_back(te);
      } else {
        const double dt = 1.0 / rate_hz;
        const long n_on = std::lround((p.t_off - p.t_on) / dt);
        const long n_all = std::lround((p.t_end - p.t_on) / dt);
        const long i0 = seg == 0 ? 1 : n_on + 1, i1 = seg == 0 ? n_on : n_all;
        for (long i = i0; i <= i1; ++i) reports.push_back(std::min(t_seg_end, p.t_on + i * dt));
      }
      for (const double tr : reports) {
        while (integ->getTime() < tr - 1e-14) {
          const auto st = integ->stepTo(tr, t_seg_end);
          if (st == Integrator::EndOfSimulation) throw std::runtime_error("end of simulation");
          if (step_mode && st != Integrator::ReachedStepLimit) sample(integ->getState());
        }
        if (!step_mode) sample(integ->getState());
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

}  // namespace
}  // namespace sbx
