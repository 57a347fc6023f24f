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

namespace sprung {
namespace {

constexpr double kPi = std::numbers::pi;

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

}  // namespace

double MotorCurveTorqueForEffects(const ElementContext& ctx) { return MotorCurveTorque(ctx); }

SPRUNG_ELEMENT_FACTORY(motor_pulsation, MakeMotorPulsation)
}  // namespace sprung
