#include "sprung/simulation.h"

#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>

#include "sprung/dynamics.h"
#include "sprung/errors.h"
#include "sprung/hermite.h"
#include "sprung/state.h"
#include "sprung/constants.h"

namespace sprung {

namespace {

using sprung::kPi;

struct MinMax {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  double max_abs_dev = 0.0;
  void Add(double v, double ref) {
    lo = std::min(lo, v);
    hi = std::max(hi, v);
    max_abs_dev = std::max(max_abs_dev, std::abs(v - ref));
  }
  double pp() const { return hi >= lo ? hi - lo : std::numeric_limits<double>::quiet_NaN(); }
  double dev() const { return hi >= lo ? max_abs_dev : std::numeric_limits<double>::quiet_NaN(); }
};

enum Window { kStart = 0, kSteady = 1, kStop = 2 };

// The output roles ResponseRecorder turns into responses (its OnStep switch).
bool IsRecordedRole(OutputRole role) {
  switch (role) {
    case OutputRole::kSpringForce:
    case OutputRole::kSpringStress:
    case OutputRole::kStopperForce:
    case OutputRole::kCylinderPressure:
    case OutputRole::kMotorTorque: return true;
    default: return false;
  }
}
constexpr const char* kWindowNames[3] = {"start", "steady", "stop"};

// Scalar responses of model.md section 7, accumulated at accepted steps.
class ResponseRecorder {
 public:
  // `shared`: the workspace whose right-hand sides the integrator evaluates;
  // where its last one was at the accepted step's (t, y) (dp5 is FSAL: the
  // last stage is f at the step's end), its kinematics and forces are used
  // instead of being recomputed (DynamicsWorkspace::HoldsState).
  ResponseRecorder(const Model& model, const Equilibrium& eq, const DynamicsWorkspace* shared)
      : model_(model), ws_(model), shared_(shared), points_(model.responses().points) {
    const auto& sim = model.simulation();
    win_[kStart] = {sim.t_on, std::min(sim.t_off, sim.t_on + model.responses().start_window)};
    win_[kSteady] = {sim.t_off - model.responses().steady_window, sim.t_off};
    win_[kStop] = {sim.t_off, sim.t_end};
    // Window edges get interpolated samples, so that a signal's value at an
    // edge does not depend on where the integrator happened to step.
    for (const auto& w : win_) {
      edges_.push_back(w.first);
      edges_.push_back(w.second);
    }
    step_edges_.reserve(edges_.size());
    Kinematics k;
    ComputeKinematics(model, 0.0, eq.y.data(), k);
    // Signals: the points' displacements (3 per point), then the rotation
    // vector (3), each with its equilibrium value.
    for (const auto& p : points_) {
      const Eigen::Vector3d d = k.PointDisplacement(p.b);
      for (int a = 0; a < 3; ++a) ref_.push_back(d(a));
    }
    const Eigen::Vector3d phi_eq = k.RotationVector();
    for (int a = 0; a < 3; ++a) ref_.push_back(phi_eq(a));
    const std::size_t ns = ref_.size();
    x_.resize(ns);
    v_.resize(ns);
    px_.resize(ns);
    pv_.resize(ns);
    mm_.resize(3 * ns);
    // Element output channels with the roles the responses take (not the
    // tube's force or a stopper's penetration: no response of theirs, so
    // their elements' outputs are not evaluated per step).
    const auto& el = model.elements();
    for (std::size_t i = 0; i < el.size(); ++i) {
      const auto& ch = el[i]->OutputChannels();
      RoleOutputs ro{i, ch.size(), {}};
      for (std::size_t c = 0; c < ch.size(); ++c)
        if (IsRecordedRole(ch[c].role)) ro.channels.push_back({c, ch[c].role});
      if (!ro.channels.empty()) with_roles_.push_back(std::move(ro));
    }
  }

  // Sample x of signal s at time ts (an extremum or a window edge inside a step).
  void AddSample(double ts, std::size_t s, double x) {
    for (int w = 0; w < 3; ++w)
      if (ts >= win_[w].first && ts <= win_[w].second) mm_[3 * s + w].Add(x, ref_[s]);
    if (s >= rot0()) rot_all_[s - rot0()].Add(x, ref_[s]);
  }

  void OnStep(double t, const double* y) {
    const bool reuse = shared_ != nullptr && shared_->HoldsState(t, y);
    if (!reuse) ComputeKinematics(model_, t, y, k_);
    const Kinematics& k = reuse ? shared_->kinematics() : k_;
    // Values and rates of the signals at t.
    std::size_t s = 0;
    for (const NamedPoint& p : points_) {
      const Eigen::Vector3d d = k.PointDisplacement(p.b), v = k.PointVelocity(p.b);
      for (int a = 0; a < 3; ++a, ++s) {
        x_[s] = d(a);
        v_[s] = v(a);
      }
    }
    const Eigen::Vector3d phi = k.RotationVector();
    // d(phi)/dt = J_l^-1(phi) omega_S, to second order in |phi| (mrad here).
    const Eigen::Vector3d wS = k.OmegaInShell();
    const Eigen::Vector3d phi_rate = wS - 0.5 * phi.cross(wS) + phi.cross(phi.cross(wS)) / 12.0;
    for (int a = 0; a < 3; ++a, ++s) {
      x_[s] = phi(a);
      v_[s] = phi_rate(a);
    }
    const std::size_t ns = s;
    if (have_prev_) {
      // The window edges inside this step, found once for all signals (at
      // most a few steps of an event have any), and the extrema of the
      // cubic Hermite interpolants inside it.
      step_edges_.clear();
      for (double tb : edges_)
        if (tb > t_prev_ && tb < t) step_edges_.push_back(tb);
      for (std::size_t i = 0; i < ns; ++i) {
        double xe, te;
        if (HermiteExtremum(t_prev_, t, px_[i], x_[i], pv_[i], v_[i], &xe, &te))
          AddSample(te, i, xe);
        for (double tb : step_edges_)
          AddSample(tb, i, HermiteValue(t_prev_, t, px_[i], x_[i], pv_[i], v_[i], tb));
      }
    }
    // The samples at t itself: the windows that hold t, found once.
    for (int w = 0; w < 3; ++w) {
      if (!(t >= win_[w].first && t <= win_[w].second)) continue;
      for (std::size_t i = 0; i < ns; ++i) mm_[3 * i + w].Add(x_[i], ref_[i]);
    }
    for (int a = 0; a < 3; ++a) rot_all_[a].Add(x_[rot0() + a], ref_[rot0() + a]);
    px_.swap(x_);
    pv_.swap(v_);
    t_prev_ = t;
    have_prev_ = true;
    // Element outputs with roles.
    const ElementContext ctx{model_, k};
    const auto& el = model_.elements();
    for (const RoleOutputs& ro : with_roles_) {
      const std::size_t i = ro.element;
      out_.resize(ro.num_channels);
      std::span<const double> x(y + model_.StateOffset(i), el[i]->NumStates());
      el[i]->Outputs(ctx, x, out_);
      for (const auto& [c, role] : ro.channels) {
        const double v = out_[c];
        switch (role) {
          case OutputRole::kSpringForce: spring_force_ = std::max(spring_force_, v); break;
          case OutputRole::kSpringStress: spring_stress_ = std::max(spring_stress_, v); have_stress_ = true; break;
          case OutputRole::kStopperForce: stopper_force_ = std::max(stopper_force_, v); break;
          case OutputRole::kCylinderPressure: p_max_ = std::max(p_max_, v); break;
          case OutputRole::kMotorTorque: torque_max_ = std::max(torque_max_, v); break;
          default: break;
        }
      }
    }
    crank_t_.push_back(t);
    crank_w_.push_back(k.Omega);
    if (t >= win_[kSteady].first && t <= win_[kSteady].second) {
      steady_t_.push_back(t);
      steady_th_.push_back(k.theta);
      if (reuse) {
        steady_f_.push_back(shared_->forces().SuspensionForce());
      } else {
        ForceAccumulator f;
        ws_.GeneralisedForces(k, y, f, nullptr);
        steady_f_.push_back(f.SuspensionForce());
      }
    }
    if (t >= win_[kStop].first) min_speed_after_stop_ = std::min(min_speed_after_stop_, k.Omega);
  }

  // The responses with their names and descriptions.
  std::vector<Response> Finish() const {
    std::vector<Response> r;
    r.reserve(kResponsesPerPoint * points_.size() + kOtherResponses);
    Emit([&r](double v, auto&& name, auto&& desc) { r.push_back({name(), v, desc()}); });
    return r;
  }
  // Their values alone, in the same order (a sweep names them once: no
  // string per response per run).
  std::vector<double> FinishValues() const {
    std::vector<double> r;
    r.reserve(kResponsesPerPoint * points_.size() + kOtherResponses);
    Emit([&r](double v, auto&&, auto&&) { r.push_back(v); });
    return r;
  }

 private:
  static constexpr std::size_t kResponsesPerPoint = 3 * 3 * 2 + 3, kOtherResponses = 9 + 3 + 5 + 3 + 4;

  // The responses of model.md section 7 in their fixed order:
  // add(value, name, description), the name and the description as
  // callables that build the strings (Finish calls them, FinishValues not).
// One response of Emit: the name and the description built only when asked for.
#define SPRUNG_ADD_RESPONSE(name, value, desc) \
  add_response((value), [&] { return std::string(name); }, [&] { return std::string(desc); })
  template <class Add>
  void Emit(Add&& add_response) const {
    const char axes[3] = {'x', 'y', 'z'};
    for (std::size_t p = 0; p < points_.size(); ++p) {
      const std::string& pn = points_[p].name;
      for (int w = 0; w < 3; ++w)
        for (int a = 0; a < 3; ++a) {
          SPRUNG_ADD_RESPONSE(pn + "_" + kWindowNames[w] + "_pp_" + axes[a] + "_mm",
              mm_[3 * (3 * p + a) + w].pp() * 1e3,
              "peak-to-peak displacement of " + pn + " along " + axes[a] + " in the " +
                  kWindowNames[w] + " window, mm");
          SPRUNG_ADD_RESPONSE(pn + "_" + kWindowNames[w] + "_max_" + axes[a] + "_mm",
              mm_[3 * (3 * p + a) + w].dev() * 1e3,
              "maximum |displacement from static equilibrium| of " + pn + " along " + axes[a] +
                  " in the " + kWindowNames[w] + " window, mm");
        }
      for (int a = 0; a < 3; ++a)
        SPRUNG_ADD_RESPONSE(pn + "_start_steady_ratio_" + axes[a],
            mm_[3 * (3 * p + a) + kStart].pp() / mm_[3 * (3 * p + a) + kSteady].pp(),
            "start/steady peak-to-peak amplitude ratio of " + pn + " along " + axes[a]);
    }
    const char* rn[3] = {"roll", "pitch", "yaw"};
    for (int w = 0; w < 3; ++w)
      for (int a = 0; a < 3; ++a)
        SPRUNG_ADD_RESPONSE(std::string("rot_") + kWindowNames[w] + "_pp_" + rn[a] + "_mrad",
            mm_[3 * (rot0() + a) + w].pp() * 1e3,
            std::string("peak-to-peak ") + rn[a] + " rotation in the " + kWindowNames[w] +
                " window, mrad");
    for (int a = 0; a < 3; ++a)
      SPRUNG_ADD_RESPONSE(std::string("rot_max_") + rn[a] + "_mrad", rot_all_[a].dev() * 1e3,
          std::string("peak |") + rn[a] + " rotation from equilibrium| over the event, mrad");
    SPRUNG_ADD_RESPONSE("spring_force_max_N", spring_force_, "peak spring force over all springs, N");
    SPRUNG_ADD_RESPONSE("spring_stress_max_MPa", have_stress_ ? spring_stress_ * 1e-6 : std::nan(""),
        "peak spring shear stress (Wahl), MPa");
    SPRUNG_ADD_RESPONSE("stopper_force_max_N", stopper_force_, "peak stopper contact force, N");
    SPRUNG_ADD_RESPONSE("p_cyl_max_bar", p_max_ * 1e-5, "peak cylinder pressure, bar");
    SPRUNG_ADD_RESPONSE("motor_torque_max_Nm", torque_max_, "peak motor torque, N m");

    // Crank speed: steady mean, time to 95 %, backward rocking.
    double steady_speed = std::nan("");
    {
      double num = 0, den = 0;
      for (std::size_t i = 1; i < crank_t_.size(); ++i) {
        const double t0 = crank_t_[i - 1], t1 = crank_t_[i];
        if (t0 < win_[kSteady].first || t1 > win_[kSteady].second) continue;
        num += 0.5 * (crank_w_[i] + crank_w_[i - 1]) * (t1 - t0);
        den += t1 - t0;
      }
      if (den > 0) steady_speed = num / den;
    }
    double t95 = std::nan("");
    for (std::size_t i = 0; i < crank_t_.size(); ++i)
      if (crank_t_[i] >= win_[kStart].first && crank_w_[i] >= 0.95 * steady_speed) {
        t95 = crank_t_[i] - win_[kStart].first;
        if (i > 0 && crank_w_[i] != crank_w_[i - 1]) {  // interpolate within the step
          const double f = (0.95 * steady_speed - crank_w_[i - 1]) / (crank_w_[i] - crank_w_[i - 1]);
          t95 = crank_t_[i - 1] + f * (crank_t_[i] - crank_t_[i - 1]) - win_[kStart].first;
        }
        break;
      }
    SPRUNG_ADD_RESPONSE("crank_speed_steady_rpm", steady_speed * 30 / kPi, "mean crank speed in the steady window, rpm");
    SPRUNG_ADD_RESPONSE("t95_s", t95, "time from motor on to 95 % of the steady crank speed, s");
    SPRUNG_ADD_RESPONSE("crank_speed_min_after_stop_rpm",
        std::isfinite(min_speed_after_stop_) ? min_speed_after_stop_ * 30 / kPi : std::nan(""),
        "lowest crank speed after the stop (negative: the crank rocks backwards), rpm");

    // Force transmitted to the shell: RMS of its fluctuation over the last
    // whole revolutions before the stop.
    Eigen::Vector3d rms = Eigen::Vector3d::Constant(std::nan(""));
    double rms_total = std::nan("");
    if (steady_t_.size() > 2) {
      const double th_end = steady_th_.back();
      const double revs = std::floor((th_end - steady_th_.front()) / (2 * kPi));
      std::size_t i0 = 0;
      if (revs >= 1) {
        const double th_start = th_end - revs * 2 * kPi;
        while (i0 + 1 < steady_th_.size() && steady_th_[i0] < th_start) ++i0;
      }
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      double T = 0;
      for (std::size_t i = i0 + 1; i < steady_t_.size(); ++i) {
        const double dt = steady_t_[i] - steady_t_[i - 1];
        mean += 0.5 * (steady_f_[i] + steady_f_[i - 1]) * dt;
        T += dt;
      }
      if (T > 0) {
        mean /= T;
        Eigen::Vector3d acc = Eigen::Vector3d::Zero();
        for (std::size_t i = i0 + 1; i < steady_t_.size(); ++i) {
          const double dt = steady_t_[i] - steady_t_[i - 1];
          const Eigen::Vector3d a = steady_f_[i] - mean, b = steady_f_[i - 1] - mean;
          acc += 0.5 * (a.cwiseProduct(a) + b.cwiseProduct(b)) * dt;
        }
        rms = (acc / T).cwiseSqrt();
        rms_total = std::sqrt((acc / T).sum());
      }
    }
    SPRUNG_ADD_RESPONSE("shell_force_rms_N", rms_total,
        "RMS of the fluctuating force transmitted to the shell, last whole revolutions before the stop, N");
    SPRUNG_ADD_RESPONSE("shell_force_rms_x_N", rms.x(), "same, x component, N");
    SPRUNG_ADD_RESPONSE("shell_force_rms_y_N", rms.y(), "same, y component, N");
    SPRUNG_ADD_RESPONSE("shell_force_rms_z_N", rms.z(), "same, z component, N");
  }
#undef SPRUNG_ADD_RESPONSE

  std::size_t rot0() const { return 3 * points_.size(); }  // first rotation signal

  const Model& model_;
  DynamicsWorkspace ws_;
  const DynamicsWorkspace* shared_;
  Kinematics k_;
  std::vector<NamedPoint> points_;
  std::pair<double, double> win_[3];
  std::vector<double> edges_;
  std::vector<double> step_edges_;  // edges_ inside the current step (t_prev_, t)
  // Per signal (3 per point, then 3 rotations): equilibrium value, value and
  // rate at t and at the previous step, and its extremes per window
  // (mm_[3 s + window]).
  std::vector<double> ref_, x_, v_, px_, pv_;
  std::vector<MinMax> mm_;
  MinMax rot_all_[3];
  bool have_prev_ = false;
  double t_prev_ = 0.0;
  // The elements with output channels that have roles, and those channels
  // (found once, not per step).
  struct RoleOutputs {
    std::size_t element, num_channels;
    std::vector<std::pair<std::size_t, OutputRole>> channels;
  };
  std::vector<RoleOutputs> with_roles_;
  std::vector<double> out_;
  double spring_force_ = 0, spring_stress_ = 0, stopper_force_ = 0, p_max_ = 0, torque_max_ = 0;
  bool have_stress_ = false;
  double min_speed_after_stop_ = std::numeric_limits<double>::infinity();
  std::vector<double> crank_t_, crank_w_;
  std::vector<double> steady_t_, steady_th_;
  std::vector<Eigen::Vector3d> steady_f_;
};

// Time-series columns of model.md section 7.
class SeriesRecorder {
 public:
  SeriesRecorder(const Model& model, TimeSeries& ts) : model_(model), ws_(model), ts_(ts) {
    auto col = [&](std::string n) { ts_.names.push_back(std::move(n)); };
    col("t_s");
    col("theta_deg");
    col("crank_speed_rpm");
    for (const char* c : {"r_x_mm", "r_y_mm", "r_z_mm", "rot_roll_mrad", "rot_pitch_mrad",
                          "rot_yaw_mrad"})
      col(c);
    for (const auto& p : model.responses().points)
      for (const char* q : {"d", "v", "a"})
        for (char ax : {'x', 'y', 'z'}) {
          const std::string unit = q[0] == 'd' ? "mm" : q[0] == 'v' ? "m_s" : "m_s2";
          col(p.name + "_" + q + "_" + ax + "_" + unit);
        }
    for (char ax : {'x', 'y', 'z'}) col(std::string("sensor_sf_") + ax + "_m_s2");
    for (char ax : {'x', 'y', 'z'}) col(std::string("shell_force_") + ax + "_N");
    if (model.drive()) col("drive_torque_Nm");  // prescribed mode: torque the drive adds
    for (const auto& e : model.elements())
      for (const auto& o : e->OutputChannels()) {
        std::string unit = o.unit == "N m" ? "Nm" : o.unit;
        if (unit == "Pa") {
          col(o.name + "_bar");
          scale_.push_back(1e-5);
        } else if (unit == "m") {
          col(o.name + "_mm");
          scale_.push_back(1e3);
        } else if (unit == "1") {
          col(o.name);
          scale_.push_back(1.0);
        } else {
          // CSV-friendly unit suffix: "kg/s" -> "kg_s", "m^3" -> "m3", "N m" -> "Nm".
          std::string u;
          for (char ch : unit) {
            if (ch == '/') u += '_';
            else if (ch != '^' && ch != ' ' && ch != '*') u += ch;
          }
          col(o.name + "_" + u);
          scale_.push_back(1.0);
        }
      }
    ts_.columns.assign(ts_.names.size(), {});
    ydot_.resize(model.NumStates());
  }

  void OnOutput(double t, const double* y) {
    ws_.Rhs(t, y, ydot_.data());
    const Kinematics& k = ws_.kinematics();
    const Vector7d& udot = ws_.accelerations();
    std::size_t c = 0;
    auto put = [&](double v) { ts_.columns[c++].push_back(v); };
    put(t);
    put(k.theta * 180 / kPi);
    put(k.Omega * 30 / kPi);
    for (int i = 0; i < 3; ++i) put(k.r(i) * 1e3);
    const Eigen::Vector3d phi = k.RotationVector();
    for (int i = 0; i < 3; ++i) put(phi(i) * 1e3);
    for (const auto& p : model_.responses().points) {
      const Eigen::Vector3d d = k.PointDisplacement(p.b), v = k.PointVelocity(p.b),
                            a = PointAcceleration(k, udot, p.b);
      for (int i = 0; i < 3; ++i) put(d(i) * 1e3);
      for (int i = 0; i < 3; ++i) put(v(i));
      for (int i = 0; i < 3; ++i) put(a(i));
    }
    const Eigen::Vector3d sf =
        SpecificForce(k, udot, model_.sensor().point, model_.simulation().gravity);
    for (int i = 0; i < 3; ++i) put(sf(i));
    const Eigen::Vector3d fs = -ws_.forces().SuspensionForce();
    for (int i = 0; i < 3; ++i) put(fs(i));
    if (model_.drive()) put(ws_.drive_torque());
    const ElementContext ctx{model_, k};
    std::size_t s = 0;
    const auto& el = model_.elements();
    for (std::size_t i = 0; i < el.size(); ++i) {
      out_.resize(el[i]->OutputChannels().size());
      if (out_.empty()) continue;
      el[i]->Outputs(ctx, std::span<const double>(y + model_.StateOffset(i), el[i]->NumStates()),
                     out_);
      for (double v : out_) put(v * scale_[s++]);
    }
  }
  long rhs() const { return ws_.rhs_count(); }

 private:
  const Model& model_;
  DynamicsWorkspace ws_;
  TimeSeries& ts_;
  std::vector<double> scale_;
  std::vector<double> ydot_, out_;
};

}  // namespace

int ModelOde::Size() const { return model_.NumStates(); }
void ModelOde::Rhs(double t, const double* y, double* ydot) { ws_.Rhs(t, y, ydot); }
void ModelOde::TypicalScale(double* s) const {
  using namespace state;
  for (int i = 0; i < model_.NumStates(); ++i) s[i] = 1.0;
  for (int i = 0; i < 3; ++i) s[kR + i] = 1e-3;     // mm-scale motion
  for (int i = 0; i < 4; ++i) s[kQuat + i] = 1e-3;  // mrad-scale rotation
  s[kTheta] = 1.0;
  for (int i = 0; i < 3; ++i) s[kV + i] = 1e-2;
  for (int i = 0; i < 3; ++i) s[kOmegaBlock + i] = 1e-1;
  s[kOmegaCrank] = 10.0;
}

// A corner closer to the step's start than this fraction of the step's
// predicted crank travel is taken as the one just landed on (the quadratic
// prediction lands within ~0.3 % of a step's travel) and left inside the
// step, rather than ending a sliver of a step on it.
constexpr double kKinkStartMargin = 0.01;

double ModelOde::LimitStep(double, const double* y, const double* f, double h,
                           int* corner) const {
  using namespace state;
  *corner = -1;
  if (kinks_.empty() || model_.drive() != nullptr || !(h > 0)) return h;
  // theta(t + s) = theta + Omega s + alpha s^2 / 2 over the step.
  const double W = y[kOmegaCrank], alpha = f[kOmegaCrank];
  const double travel = W * h + 0.5 * alpha * h * h;  // rad
  const double reach = std::abs(travel);
  if (!(reach > 0)) return h;
  const double dir = travel > 0 ? 1.0 : -1.0;
  const double two_pi = 2.0 * kPi;
  const double margin = kKinkStartMargin * reach;
  // theta reduced to [0, 2 pi) once, then each corner's distance ahead in
  // (-2 pi, 2 pi) brought into [0, 2 pi) by one comparison (a floor per
  // corner before: about 250 instructions per call on the household's six).
  const double th = y[kTheta] - two_pi * std::floor(y[kTheta] / two_pi);
  double d = std::numeric_limits<double>::infinity();  // rad to the next corner ahead
  int next = -1;
  for (std::size_t i = 0; i < kinks_.size(); ++i) {
    double dk = dir * (kinks_[i] - th);
    if (dk < 0.0) dk += two_pi;
    if (dk <= margin) dk += two_pi;
    if (dk < d) {
      d = dk;
      next = static_cast<int>(i);
    }
  }
  if (!(d < reach)) return h;
  // Smallest root in (0, h] of alpha/2 s^2 + Omega s - dir d (stable form).
  const double a = 0.5 * alpha, b = W, c = -dir * d;
  double s = h;
  if (a == 0.0) {
    s = -c / b;
  } else {
    const double disc = b * b - 4.0 * a * c;
    if (disc < 0.0) return h;
    const double q = -0.5 * (b + std::copysign(std::sqrt(disc), b));
    const double r1 = q / a, r2 = q != 0.0 ? c / q : -1.0;
    s = std::numeric_limits<double>::infinity();
    for (double r : {r1, r2})
      if (r > 0.0 && r < s) s = r;
  }
  if (!(s > 0.0 && s < h)) return h;
  // The corner and the direction the crank passes it in (it rocks back
  // after the stop): what follows a corner differs with the direction.
  *corner = 2 * next + (dir > 0 ? 0 : 1);
  return s;
}

ModelOde::ModelOde(const Model& model, DynamicsWorkspace& ws)
    : model_(model), ws_(ws), kinks_(model.CrankAngleKinks()) {
  for (double& kink : kinks_)
    if (kink < 0.0) kink += 2.0 * kPi;
  const auto& elements = model.elements();
  for (std::size_t i = 0; i < elements.size(); ++i)
    if (elements[i]->HasStiffStates() && elements[i]->NumStates() > 0)
      stiff_.push_back({elements[i].get(), model.StateOffset(i), elements[i]->NumStates()});
}

std::vector<int> ModelOde::StiffComponents() const {
  std::vector<int> idx;
  for (const StiffSlot& s : stiff_)
    for (int j = 0; j < s.size; ++j) idx.push_back(s.offset + j);
  return idx;
}

void ModelOde::StiffRhs(double t, const double* y, double* ydot_stiff, bool same_nonstiff) {
  if (!same_nonstiff) ComputeKinematics(model_, t, y, stiff_k_);
  const ElementContext ctx{model_, stiff_k_};
  ForceAccumulator unused;  // the generalised forces are the explicit part's
  for (const StiffSlot& s : stiff_) {
    const auto n = static_cast<std::size_t>(s.size);
    s.element->AddForces(ctx, std::span<const double>(y + s.offset, n), unused,
                         std::span<double>(ydot_stiff, n));
    ydot_stiff += n;
  }
}

void SimulationOptions::Validate() const {
  integrator.Validate();
  if (output_rate_hz < 0) throw InputError("output_rate_hz must be >= 0 Hz");
}

const std::vector<double>& TimeSeries::operator[](std::string_view name) const {
  const int i = Find(name);
  if (i < 0) throw std::out_of_range("no time-series column '" + std::string(name) + "'");
  return columns[i];
}

int TimeSeries::Find(std::string_view name) const {
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return static_cast<int>(i);
  return -1;
}

double SimulationResult::Get(std::string_view name) const {
  for (const auto& r : responses)
    if (r.name == name) return r.value;
  return std::numeric_limits<double>::quiet_NaN();
}

Eigen::Vector3d SpecificForce(const Kinematics& k, const Eigen::Matrix<double, 7, 1>& udot,
                              const Eigen::Vector3d& b, const Eigen::Vector3d& g) {
  return k.A.transpose() * (PointAcceleration(k, udot, b) - g);
}

SimulationResult Simulate(const Model& model, const SimulationOptions& options) {
  options.Validate();
  const auto wall0 = std::chrono::steady_clock::now();
  SimulationResult result;
  result.equilibrium = SolveEquilibrium(model);
  if (!result.equilibrium.ok) {
    result.message = result.equilibrium.message;
    return result;
  }
  DynamicsWorkspace ws(model);
  ModelOde ode(model, ws);
  std::vector<double> y = result.equilibrium.y;
  ResponseRecorder responses(model, result.equilibrium, &ws);
  const double t_end = model.simulation().t_end;

  std::vector<double> out_times;
  std::unique_ptr<SeriesRecorder> series;
  if (options.time_series) {
    const double rate =
        options.output_rate_hz > 0 ? options.output_rate_hz : model.responses().output_rate;
    const long n = static_cast<long>(std::floor(t_end * rate + 1e-9));
    for (long i = 0; i <= n; ++i) out_times.push_back(i / rate);
    series = std::make_unique<SeriesRecorder>(model, result.series);
    for (auto& column : result.series.columns) column.reserve(out_times.size());
  }
  auto last_report = wall0;
  responses.OnStep(0.0, y.data());
  if (options.record_poses) {
    Kinematics k;
    ComputeKinematics(model, 0.0, y.data(), k);
    result.poses.push_back({0.0, k.A, k.r});
  }
  const StepCallback on_step = [&](double t, const double* yy) {
    responses.OnStep(t, yy);
    if (options.record_poses) {
      Kinematics k;
      ComputeKinematics(model, t, yy, k);
      result.poses.push_back({t, k.A, k.r});
    }
    if (options.progress) {
      const auto now = std::chrono::steady_clock::now();
      if (now - last_report > std::chrono::milliseconds(500)) {
        options.progress(t, t_end);
        last_report = now;
      }
    }
    return true;
  };
  OutputCallback on_output;
  if (series) on_output = [&](double t, const double* yy) { series->OnOutput(t, yy); };

  const IntegrationResult ir = Integrate(ode, 0.0, t_end, y, model.DiscontinuityTimes(),
                                         options.integrator, on_step, out_times, on_output);
  result.stats = ir.stats;
  result.final_state = y;
  result.rhs_evals_total = ws.rhs_count() + (series ? series->rhs() : 0);
  if (options.progress) options.progress(ir.t_reached, t_end);
  if (!ir.ok) {
    result.message = ir.message;
  } else {
    result.ok = true;
    result.status = "ok";
    if (options.name_responses) result.responses = responses.Finish();
    else result.response_values = responses.FinishValues();
  }
  result.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return result;
}

}  // namespace sprung
