// Cylinder pressure, thermo mode (model.md section 6; equations in docs/thermo.md).
//
// Single-zone ideal-gas control volume with suction and discharge check valves
// (isentropic nozzles through effective areas) and an isothermal discharge
// plenum that empties into the condenser through a one-way line conductance.
//   V(theta) = V_c + A_p (s_max - s(theta)),  dV/dt = -A_p ds/dtheta Omega
//   dm/dt   = mdot_s - mdot_d
//   dT/dt   = [mdot_s (gamma T_s - T) - mdot_d (gamma - 1) T] / m - (gamma - 1) T dV/dt / V
//   dp_pl/dt = R T_pl / V_pl (mdot_d - mdot_line),  mdot_line = C (p_pl - p_d)_+
//   p = m R T / V,  Q_theta += -(p - p_case) A_p ds/dtheta,  p_case = p_s.
// States (scaled to O(1) for the integrator's absolute tolerance):
//   x0 = m / m_ref (m_ref = p_s V_swept / (R T_s)), x1 = T / T_s, x2 = p_pl / p_d.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include "elements/refrigerant.h"
#include "elements/registry.h"
#include "sprung/case_file.h"
#include "sprung/errors.h"

namespace sprung {
namespace {

// C1 opening of a check valve over [0, dp_open]: 0 below, 1 above, 3x^2 - 2x^3 in between.
double Opening(double dp, double dp_open) {
  if (dp <= 0.0) return 0.0;
  if (dp >= dp_open) return 1.0;
  const double x = dp / dp_open;
  return x * x * (3.0 - 2.0 * x);
}

class GasThermo final : public ForceElement {
 public:
  struct Params {
    std::string fluid;
    double R = 0, gamma = 0;             // J/(kg K), 1
    double p_s = 0, p_d = 0, T_s = 0;    // Pa, Pa, K
    double T_pl = 0;                     // plenum temperature, K
    double area = 0, s_max = 0, v_clear = 0, v_swept = 0;  // m^2, m, m^3, m^3
    double a_suc = 0, a_dis = 0;         // effective valve areas, m^2
    double dp_suc = 0, dp_dis = 0;       // opening pressure differences, Pa
    double v_pl = 0;                     // plenum volume, m^3 (0 = fixed discharge pressure)
    double c_line = 0;                   // line conductance, kg/(s Pa)
    double dp_line = 0;                  // line regularisation, Pa
    bool loaded = false;                 // start with the plenum at p_d
    double m0_ratio = 1.0;               // initial m / m_ref = V(theta0) / V_swept
    SliderCrankGeometry sc;
  };

  explicit GasThermo(Params p) : ForceElement("gas", "gas", 3), p_(std::move(p)) {
    m_ref_ = p_.p_s * p_.v_swept / (p_.R * p_.T_s);
    const double g = p_.gamma;
    pr_crit_ = std::pow(2.0 / (g + 1.0), g / (g - 1.0));
    inv_gamma_ = 1.0 / g;
    psi_factor_ = 2.0 * g / (g - 1.0);
    DeclareOutput("gas.p_cyl", "Pa", OutputRole::kCylinderPressure);
    DeclareOutput("gas.torque", "N m");
    DeclareOutput("gas.T_cyl", "K");
    DeclareOutput("gas.mdot_suction", "kg/s");
    DeclareOutput("gas.mdot_discharge", "kg/s");
    DeclareOutput("gas.p_plenum", "Pa");
    DeclareOutput("gas.volume", "m^3");
    DeclareOutput("gas.indicated_power", "W");
    DeclareOutput("gas.mass", "kg");
  }

  struct Eval {
    double V, dVdt, m, T, p, p_pl, mdot_s, mdot_d, mdot_line, torque;
  };

  double Volume(double s) const { return p_.v_clear + p_.area * (p_.s_max - s); }

  // Isentropic nozzle from (p_up, T_up) to p_down through area a, kg/s (>= 0).
  double Nozzle(double a, double p_up, double T_up, double p_down, double dp_open) const {
    if (a <= 0.0 || !(p_up > p_down)) return 0.0;
    const double pr = std::max(p_down / p_up, pr_crit_);
    // pr^(2/g) - pr^((g+1)/g) = pr^(2/g) (1 - pr^((g-1)/g)) with
    // pr^((g-1)/g) = pr / pr^(1/g): one pow instead of two, in every
    // right-hand side with a valve open.
    const double pr_1g = std::pow(pr, inv_gamma_);
    const double psi2 = psi_factor_ * pr_1g * pr_1g * (1.0 - pr / pr_1g);
    return a * p_up / std::sqrt(p_.R * T_up) * std::sqrt(std::max(0.0, psi2)) *
           Opening(p_up - p_down, dp_open);
  }

  Eval Evaluate(const Kinematics& k, std::span<const double> x) const {
    Eval e;
    e.V = Volume(k.sc.s);
    e.dVdt = -p_.area * k.sc.ds * k.Omega;
    e.m = std::max(0.0, x[0]) * m_ref_;
    e.T = std::max(1e-3, x[1]) * p_.T_s;
    e.p = e.m * p_.R * e.T / e.V;
    e.p_pl = p_.v_pl > 0 ? x[2] * p_.p_d : p_.p_d;
    e.mdot_s = Nozzle(p_.a_suc, p_.p_s, p_.T_s, e.p, p_.dp_suc);
    e.mdot_d = Nozzle(p_.a_dis, e.p, e.T, e.p_pl, p_.dp_dis);
    const double dl = e.p_pl - p_.p_d;
    e.mdot_line = p_.c_line * dl * Opening(dl, p_.dp_line);
    e.torque = -(e.p - p_.p_s) * p_.area * k.sc.ds;
    return e;
  }

 private:
  void DoInitialStates(const Model&, std::span<double> x0) const override {
    // Cylinder at the suction state at the start angle; plenum equalised or loaded.
    x0[0] = p_.m0_ratio;
    x0[1] = 1.0;
    x0[2] = p_.loaded || p_.v_pl <= 0 ? 1.0 : p_.p_s / p_.p_d;
  }

  void DoAddForces(const ElementContext& ctx, std::span<const double> x, ForceAccumulator& f,
                   std::span<double> xdot) const override {
    const Eval e = Evaluate(ctx.k, x);
    f.AddCrankTorque(e.torque);
    if (xdot.empty()) return;
    const double g = p_.gamma;
    xdot[0] = (e.mdot_s - e.mdot_d) / m_ref_;
    const double m = std::max(e.m, 1e-12 * m_ref_);
    const double dTdt = (e.mdot_s * (g * p_.T_s - e.T) - e.mdot_d * (g - 1.0) * e.T) / m -
                        (g - 1.0) * e.T * e.dVdt / e.V;
    xdot[1] = dTdt / p_.T_s;
    xdot[2] = p_.v_pl > 0 ? p_.R * p_.T_pl / p_.v_pl * (e.mdot_d - e.mdot_line) / p_.p_d : 0.0;
  }

  // With a valve open the cylinder pressure relaxes towards the upstream one
  // in V / (R T dmdot/dp), tens of microseconds (docs/thermo.md section 3).
  bool DoHasStiffStates() const override { return true; }

  void DoOutputs(const ElementContext& ctx, std::span<const double> x,
                 std::span<double> out) const override {
    const Eval e = Evaluate(ctx.k, x);
    out[0] = e.p;
    out[1] = e.torque;
    out[2] = e.T;
    out[3] = e.mdot_s;
    out[4] = e.mdot_d;
    out[5] = e.p_pl;
    out[6] = e.V;
    out[7] = -(e.p - p_.p_s) * e.dVdt;
    out[8] = e.m;
  }

  std::string DoDescribe() const override {
    std::ostringstream os;
    os << "cylinder pressure, thermo mode: " << p_.fluid << " (R = " << p_.R
       << " J/(kg K), gamma = " << p_.gamma << "), p_s = " << p_.p_s << " Pa, p_d = " << p_.p_d
       << " Pa, T_s = " << p_.T_s << " K, V_c = " << p_.v_clear * 1e6 << " cm^3, valves "
       << p_.a_suc * 1e6 << " / " << p_.a_dis * 1e6 << " mm^2, plenum " << p_.v_pl * 1e6
       << " cm^3, start " << (p_.loaded ? "loaded" : "equalised");
    return os.str();
  }

 private:
  Params p_;
  double m_ref_ = 0.0, pr_crit_ = 0.5;
  double inv_gamma_ = 1.0, psi_factor_ = 1.0;  // 1/gamma, 2 gamma / (gamma - 1)
};

}  // namespace

// Called by the gas factory (gas.cpp) for mode = "thermo".
std::unique_ptr<ForceElement> MakeGasThermo(const CaseNode& node, const ElementBuildContext& ctx) {
  GasThermo::Params p;
  const std::string name = node.String("refrigerant", "R600a");
  const refrigerant::Fluid* fluid = refrigerant::Find(name);
  if (!fluid) {
    std::string known;
    for (const auto& n : refrigerant::Names()) known += (known.empty() ? "" : ", ") + n;
    node.Fail("refrigerant", "one of " + known);
  }
  p.fluid = fluid->name;
  p.R = fluid->GasConstant();
  p.gamma = node.ScalarInRange("gamma", "1", 1.01, 1.7, fluid->gamma);
  if (node.Has("p_case"))
    node.Fail("p_case", "no p_case in thermo mode: the shell is at the suction pressure "
                        "(give p_suction or evaporating_temperature)");
  auto pressure = [&](const char* pkey, const char* tkey) {
    if (node.Has(pkey) && node.Has(tkey))
      node.Fail(tkey, std::string("either ") + pkey + " or " + tkey + ", not both");
    if (node.Has(pkey)) return node.ScalarInRange(pkey, "Pa", 100.0, 0.9 * fluid->p_crit);
    if (!node.Has(tkey))
      node.Fail(tkey, std::string("a saturation temperature (e.g. \"-23.3 degC\") or ") + pkey);
    const double T = node.ScalarInRange(tkey, "K", fluid->t_min, 0.97 * fluid->t_crit);
    return fluid->SaturationPressure(T);
  };
  p.p_s = pressure("p_suction", "evaporating_temperature");
  p.p_d = pressure("p_discharge", "condensing_temperature");
  if (!(p.p_d > p.p_s)) node.Fail("p_discharge", "a discharge pressure above the suction pressure");
  p.T_s = node.ScalarInRange("suction_temperature", "K", 150.0, 500.0, 305.35);  // 32.2 degC
  const double T_dis_isentropic = p.T_s * std::pow(p.p_d / p.p_s, (p.gamma - 1.0) / p.gamma);
  p.T_pl = node.ScalarInRange("plenum_temperature", "K", 150.0, 700.0, T_dis_isentropic);

  p.sc = ctx.parts.slider_crank;
  p.area = p.sc.PistonArea();
  const double e = p.sc.eccentricity, L = p.sc.rod_length, d = p.sc.pin_offset;
  p.s_max = std::sqrt((L + e) * (L + e) - d * d);
  const double s_min = std::sqrt((L - e) * (L - e) - d * d);
  p.v_swept = p.area * (p.s_max - s_min);
  if (node.Has("clearance_volume") && node.Has("clearance_fraction"))
    node.Fail("clearance_volume", "either clearance_volume or clearance_fraction, not both");
  if (node.Has("clearance_volume"))
    p.v_clear = node.ScalarInRange("clearance_volume", "m^3", 1e-12, 10.0 * p.v_swept);
  else
    p.v_clear = node.ScalarInRange("clearance_fraction", "1", 1e-5, 1.0, 0.025) * p.v_swept;

  p.a_suc = node.ScalarInRange("suction_valve_area", "m^2", 0.0, 1.0);
  p.a_dis = node.ScalarInRange("discharge_valve_area", "m^2", 0.0, 1.0);
  p.dp_suc = node.ScalarInRange("suction_valve_opening_dp", "Pa", 1.0, 1e6, 2000.0);
  p.dp_dis = node.ScalarInRange("discharge_valve_opening_dp", "Pa", 1.0, 1e6, 5000.0);
  p.v_pl = node.ScalarInRange("plenum_volume", "m^3", 0.0, 1.0);
  if (p.v_pl > 0) {
    p.c_line = node.ScalarInRange("line_conductance", "kg/(s Pa)", 0.0, 1.0);
  } else {
    node.Scalar("line_conductance", "kg/(s Pa)", 0.0);  // unused with a fixed discharge pressure
  }
  p.dp_line = node.ScalarInRange("line_opening_dp", "Pa", 1.0, 1e6, 1000.0);
  p.loaded = node.Choice("start", {"equalised", "loaded"}, "equalised") == "loaded";
  // Keys of the map mode that mean nothing here.
  for (const char* key : {"map", "file", "n_ramp", "polytropic_exponent"})
    if (node.Has(key)) node.Fail(key, "no such key in thermo mode (it belongs to the map/prescribed modes)");
  node.CheckAllKeysUsed();

  const double s0 = EvalSliderCrank(p.sc, ctx.simulation.theta0).s;
  p.m0_ratio = (p.v_clear + p.area * (p.s_max - s0)) / p.v_swept;
  return std::make_unique<GasThermo>(std::move(p));
}

}  // namespace sprung
