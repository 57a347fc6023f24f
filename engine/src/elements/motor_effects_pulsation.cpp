// Effect [motor_pulsation]: double-line-frequency pulsating torque of a
// single-phase induction motor (docs/thermo.md, "Motor effects").
//   T_puls(t) = (a T_m(t, Omega) + A on(t)) cos(2 (2 pi f_line) t + phi)
// T_m is the motor's curve torque (the channel with role kMotorTorque of the
// [motor] element, zero while the motor is off), so the relative part `a`
// (key amplitude) scales with the load and vanishes at the stop; the absolute
// part A (key torque_amplitude, N m) is constant while the motor is on
// (on(t) = 1 for t_on <= t < t_off). Internal torque crank/block, exactly as
// the motor torque: Q_theta += T_puls (its reaction on the block is implied).
#include <cmath>
#include <numbers>
#include <sstream>
#include <vector>

#include "elements/registry.h"
#include "sprung/case_file.h"
#include "sprung/constants.h"

namespace sprung {
namespace {

using sprung::kPi;

/// Torque of the model's motor curve at this state (0 if there is no motor), N m.
double MotorCurveTorque(const ElementContext& ctx) {
  const ForceElement* m = ctx.model.FindElementByType("motor");
  if (!m || m->NumStates() != 0) return 0.0;
  const auto& ch = m->OutputChannels();
  double out[8] = {0};
  if (ch.size() > 8) return 0.0;
  m->Outputs(ctx, {}, std::span<double>(out, ch.size()));
  for (std::size_t i = 0; i < ch.size(); ++i)
    if (ch[i].role == OutputRole::kMotorTorque) return out[i];
  return 0.0;
}

class MotorPulsation final : public ForceElement {
 public:
  MotorPulsation(double a, double a_abs, double f_line, double phase, double t_on, double t_off)
      : ForceElement("motor_pulsation", "motor_pulsation"),
        a_(a),
        a_abs_(a_abs),
        f_(f_line),
        phase_(phase),
        t_on_(t_on),
        t_off_(t_off) {
    DeclareOutput("motor_pulsation.torque", "N m");
  }

 private:
  double Torque(const ElementContext& ctx) const {
    const double on = ctx.k.t >= t_on_ && ctx.k.t < t_off_ ? 1.0 : 0.0;
    const double amp = (a_ != 0 ? a_ * MotorCurveTorque(ctx) : 0.0) + a_abs_ * on;
    return amp * std::cos(2.0 * 2.0 * kPi * f_ * ctx.k.t + phase_);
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
    os << "pulsating motor torque (" << a_ << " x T_m + " << a_abs_ << " N m) at " << 2 * f_
       << " Hz, phase " << phase_ * 180 / kPi << " deg";
    return os.str();
  }
  double a_, a_abs_, f_, phase_, t_on_, t_off_;
};

std::unique_ptr<ForceElement> MakeMotorPulsation(const CaseNode& node, int,
                                                 const ElementBuildContext& ctx) {
  const double a = node.ScalarInRange("amplitude", "1", 0.0, 10.0, 0.0);
  const double a_abs = node.ScalarInRange("torque_amplitude", "N m", 0.0, 1e3, 0.0);
  double f_line;
  if (node.Has("line_frequency")) {
    f_line = node.ScalarInRange("line_frequency", "Hz", 1.0, 1000.0);
  } else if (ctx.root.Has("motor") && ctx.root.Table("motor").Has("line_frequency")) {
    f_line = ctx.root.Table("motor").ScalarInRange("line_frequency", "Hz", 1.0, 1000.0);
  } else {
    node.Fail("line_frequency", "the line frequency (e.g. \"50 Hz\"; default: [motor] line_frequency)");
  }
  const double phase = node.Scalar("phase", "rad", 0.0);
  node.CheckAllKeysUsed();
  return std::make_unique<MotorPulsation>(a, a_abs, f_line, phase, ctx.simulation.t_on,
                                          ctx.simulation.t_off);
}

// Declaration: what it models, its keys, its fit forms (sprung/effect_form.h).
std::string AdaptPulsation(const CaseFile& base, EffectForm&) {
  return effect_form::Enabled(base, "motor_pulsation")
             ? "motor_pulsation left out: already on in the case"
             : "";
}

// Relative form: amplitude a (share of the curve torque) and phase.
std::vector<CaseAssignment> AssignPulsation(const CaseFile&, std::span<const double> x,
                                            bool display) {
  const double a = std::hypot(x[0], x[1]), phase = std::atan2(x[1], x[0]);
  if (display)
    return {{"motor_pulsation.amplitude", effect_form::Quantity(a, "1", 4)},
            {"motor_pulsation.phase", effect_form::QuotedQuantity(phase, "deg", 4)}};
  return {{"motor_pulsation.amplitude", effect_form::Quantity(a, "1", 12)},
          {"motor_pulsation.phase", effect_form::Quoted(effect_form::Quantity(phase, "1", 12) + " rad")}};
}

// Absolute form: torque_amplitude A (N m) while the motor is on, and phase.
std::vector<CaseAssignment> AssignPulsationAbsolute(const CaseFile&, std::span<const double> x,
                                                    bool display) {
  const double a = std::hypot(x[0], x[1]), phase = std::atan2(x[1], x[0]);
  if (display)
    return {{"motor_pulsation.torque_amplitude", effect_form::QuotedQuantity(a, "N m", 4)},
            {"motor_pulsation.phase", effect_form::QuotedQuantity(phase, "deg", 4)}};
  return {{"motor_pulsation.amplitude", "0"},
          {"motor_pulsation.torque_amplitude", effect_form::QuotedQuantity(a, "N m")},
          {"motor_pulsation.phase", effect_form::Quoted(effect_form::Quantity(phase, "1", 12) + " rad")}};
}

EffectDeclaration DeclarePulsation() {
  EffectDeclaration d;
  d.section = "motor_pulsation";
  d.models =
      "effect: double-line-frequency pulsating torque of a single-phase motor, (a T_m + A) "
      "cos(4 pi f_line t + phase)";
  d.keys = {{"amplitude", "1", "0", "0.15", "relative amplitude a (share of the curve torque T_m)"},
            {"torque_amplitude", "N m", "\"0 N m\"", "",
             "absolute amplitude A while the motor is on"},
            {"phase", "rad", "\"0 rad\"", "\"30 deg\"", "phase at t = 0"},
            {"line_frequency", "Hz", "[motor] line_frequency", "", "line frequency f_line"}};
  EffectForm f;
  f.name = "motor_pulsation";
  f.description =
      "single-phase motor torque pulsation a T_m cos(4 pi f_line t + phase); fitted as a cos, a "
      "sin";
  f.group = "motor_pulsation";
  f.order = 60;
  // The pulsating torque of a single-phase motor with a run capacitor is a
  // fraction of its mean torque: at most 0.4 T_m.
  f.parameters = {{"a_cos", "1", 0, -0.5, 0.5, -0.4, 0.4, "capacitor-run motors, |a| <= 0.4"},
                  {"a_sin", "1", 0, -0.5, 0.5, -0.4, 0.4, "capacitor-run motors, |a| <= 0.4"}};
  f.polar = true;
  f.pair = {"amplitude", "1", 0.4, "amplitude above 0.4 of the curve torque"};
  f.adapt = &AdaptPulsation;
  f.assign = &AssignPulsation;
  // The same pulsation with a constant amplitude A in N m while the motor is
  // on: the better-supported form wins. A household motor's curve torque is
  // 0.3-1 N m near its operating speed.
  EffectForm a = f;
  a.name = "motor_pulsation_absolute";
  a.description =
      "motor torque pulsation of constant amplitude A (N m) while the motor is on, A cos(4 pi "
      "f_line t + phase); fitted as A cos, A sin";
  a.order = 61;
  a.parameters = {{"A_cos", "N m", 0, -0.5, 0.5, -0.3, 0.3, "household curve torque 0.3-1 N m"},
                  {"A_sin", "N m", 0, -0.5, 0.5, -0.3, 0.3, "household curve torque 0.3-1 N m"}};
  a.pair = {"torque_amplitude", "N m", 0.3, "amplitude above 0.3 N m"};
  a.assign = &AssignPulsationAbsolute;
  d.forms = {f, a};
  return d;
}

}  // namespace

double MotorCurveTorqueForEffects(const ElementContext& ctx) { return MotorCurveTorque(ctx); }

SPRUNG_ELEMENT_FACTORY(motor_pulsation, MakeMotorPulsation)
SPRUNG_ELEMENT_DECLARATION(motor_pulsation, DeclarePulsation)
}  // namespace sprung
