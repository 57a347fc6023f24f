// Effect [motor_buildup]: electrical torque build-up at switch-on (docs/thermo.md).
// The air-gap torque reaches the curve value with a first-order response:
//   T_eff = T_m(t, Omega) (1 - exp(-(t - t_on) / tau)),  t >= t_on,
// implemented as the correction T_eff - T_m = -exp(-(t - t_on)/tau) T_m on the
// crank (no extra state). T_m is the motor's curve torque (see
// motor_effects_pulsation.cpp); the motor's own channel motor.torque stays the
// curve value, motor_buildup.torque is the (negative) correction.
#include <algorithm>
#include <cmath>
#include <sstream>

#include "elements/registry.h"
#include "sprung/case_file.h"

namespace sprung {

double MotorCurveTorqueForEffects(const ElementContext& ctx);  // motor_effects_pulsation.cpp

namespace {

class MotorBuildup final : public ForceElement {
 public:
  MotorBuildup(double tau, double t_on)
      : ForceElement("motor_buildup", "motor_buildup"), tau_(tau), t_on_(t_on) {
    DeclareOutput("motor_buildup.torque", "N m");
  }

 private:
  double Torque(const ElementContext& ctx) const {
    if (ctx.k.t < t_on_) return 0.0;
    return -std::exp(-(ctx.k.t - t_on_) / tau_) * MotorCurveTorqueForEffects(ctx);
  }
  void DoAddForces(const ElementContext& ctx, std::span<const double>, ForceAccumulator& f,
                   std::span<double>) const override {
    f.AddCrankTorque(Torque(ctx));
  }
  void DoOutputs(const ElementContext& ctx, std::span<const double>,
                 std::span<double> out) const override {
    out[0] = Torque(ctx);
  }
  std::string DoDescribe() const override {
    std::ostringstream os;
    os << "motor torque build-up, time constant " << tau_ << " s from t_on = " << t_on_ << " s";
    return os.str();
  }
  double tau_, t_on_;
};

std::unique_ptr<ForceElement> MakeMotorBuildup(const CaseNode& node, int,
                                               const ElementBuildContext& ctx) {
  const double tau = node.ScalarInRange("time_constant", "s", 1e-6, 10.0);
  node.CheckAllKeysUsed();
  return std::make_unique<MotorBuildup>(tau, ctx.simulation.t_on);
}

// Declaration: what it models, its keys, its fit forms (sprung/effect_form.h).
std::string AdaptBuildup(const CaseFile& base, EffectForm& form) {
  double tau = 1e-6;
  if (effect_form::Enabled(base, "motor_buildup") && base.Exists("motor_buildup.time_constant")) {
    tau = effect_form::Values(base, "motor_buildup.time_constant", "s")[0];
    form.refit = true;
  }
  form.parameters[0].start = std::clamp(tau, 1e-6, 0.1);
  // From the 1 us "off" start the residual hardly depends on tau (a 1 us
  // lag is invisible at 5 kHz): the fit stayed there (scorecard session 6,
  // motor_torque_lag s1004, tau 0.144 ms). Other starts one per decade of
  // the physical range, one simulation each; the fit refines the best on
  // log(tau) (EffectParameter::log_scale).
  for (const double t : {1e-5, 1e-4, 1e-3, 1e-2})
    if (std::abs(std::log10(t / form.parameters[0].start)) > 0.5) form.start_grid.push_back({t});
  return "";
}

std::vector<CaseAssignment> AssignBuildup(const CaseFile&, std::span<const double> x,
                                          bool display) {
  return {{"motor_buildup.time_constant", display ? effect_form::QuotedQuantity(x[0], "ms", 4)
                                                  : effect_form::QuotedQuantity(x[0], "s")}};
}

EffectDeclaration DeclareBuildup() {
  EffectDeclaration d;
  d.section = "motor_buildup";
  d.models =
      "effect: electrical torque build-up at switch-on, T_m (1 - exp(-(t - t_on)/tau))";
  d.keys = {{"time_constant", "s", "", "\"5 ms\"", "time constant tau of the build-up"}};
  EffectForm f;
  f.name = "motor_torque_lag";
  f.description = "electrical torque build-up at switch-on, time constant tau";
  f.order = 70;
  // The electrical time constant L/R of a small single-phase motor is a few
  // ms; 50 ms is the slowest plausible.
  f.parameters = {{"time_constant", "s", 1e-6, 1e-6, 0.1, 1e-6, 0.05,
                   "electrical time constant of a small motor, below 50 ms", /*log_scale=*/true}};
  f.adapt = &AdaptBuildup;
  f.assign = &AssignBuildup;
  d.forms = {f};
  return d;
}

}  // namespace
SPRUNG_ELEMENT_FACTORY(motor_buildup, MakeMotorBuildup)
SPRUNG_ELEMENT_DECLARATION(motor_buildup, DeclareBuildup)
}  // namespace sprung
