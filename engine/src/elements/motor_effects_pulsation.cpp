// Effect [motor_pulsation]: double-line-frequency pulsating torque of a
// single-phase induction motor (docs/thermo.md, "Motor effects").
//   T_puls(t) = a T_m(t, Omega) cos(2 (2 pi f_line) t + phi)
// T_m is the motor's curve torque (the channel with role kMotorTorque of the
// [motor] element, zero while the motor is off), so the pulsation scales with
// the load and vanishes at the stop. Internal torque crank/block, exactly as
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
  MotorPulsation(double a, double f_line, double phase)
      : ForceElement("motor_pulsation", "motor_pulsation"), a_(a), f_(f_line), phase_(phase) {
    DeclareOutput("motor_pulsation.torque", "N m");
  }

 private:
  double Torque(const ElementContext& ctx) const {
    return a_ * MotorCurveTorque(ctx) * std::cos(2.0 * 2.0 * kPi * f_ * ctx.k.t + phase_);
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
    os << "pulsating motor torque " << a_ << " x T_m at " << 2 * f_ << " Hz, phase "
       << phase_ * 180 / kPi << " deg";
    return os.str();
  }
  double a_, f_, phase_;
};

std::unique_ptr<ForceElement> MakeMotorPulsation(const CaseNode& node, int,
                                                 const ElementBuildContext& ctx) {
  const double a = node.ScalarInRange("amplitude", "1", 0.0, 10.0);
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
  return std::make_unique<MotorPulsation>(a, f_line, phase);
}

}  // namespace

double MotorCurveTorqueForEffects(const ElementContext& ctx) { return MotorCurveTorque(ctx); }

SPRUNG_ELEMENT_FACTORY(motor_pulsation, MakeMotorPulsation)
}  // namespace sprung
