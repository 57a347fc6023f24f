// Effect [friction_ripple]: second-order (twice per revolution) ripple of the
// crank's Coulomb friction torque (docs/adding-an-effect.md, the worked
// example).
//
// The journal bearings and the piston carry a load that varies with the crank
// angle theta: the gas force and the inertia of the reciprocating mass have a
// strong second-order part (the rod obliquity), so the Coulomb torque they
// cause varies twice per revolution. Its ripple around the mean (the mean is
// [friction] coulomb) is
//   T_r(theta, Omega) = -T_2 cos(2 theta + phase) tanh(Omega / omega_eps)   [N m]
// with T_2 the ripple amplitude (N m), phase (rad) its crank-angle phase and
// omega_eps (rad/s) the regularisation of the sign of the crank speed Omega
// (rad/s), as in [friction]. It is an internal torque between crank and
// block: Q_theta += T_r (its reaction on the block is implied, as for the
// motor). Its frequency follows the crank speed (2 Omega / 2 pi Hz), which
// tells it apart from the motor's pulsation at twice the line frequency.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include "elements/element_util.h"
#include "elements/registry.h"
#include "sprung/case_file.h"
#include "sprung/constants.h"

namespace sprung {
namespace {

using sprung::kPi;

class FrictionRipple final : public ForceElement {
 public:
  FrictionRipple(double t2, double phase, double eps)
      : ForceElement("friction_ripple", "friction_ripple"), t2_(t2), phase_(phase), eps_(eps) {
    DeclareOutput("friction_ripple.torque", "N m");
  }

 private:
  double Torque(const Kinematics& k) const {
    return -t2_ * std::cos(2.0 * k.theta + phase_) * detail::SaturatingTanh(k.Omega / eps_);
  }
  void DoAddForces(const ElementContext& ctx, std::span<const double>, ForceAccumulator& f,
                   std::span<double>) const override {
    f.AddCrankTorque(Torque(ctx.k));
  }
  void DoOutputs(const ElementContext& ctx, std::span<const double>,
                 std::span<double> out) const override {
    out[0] = Torque(ctx.k);
  }
  std::string DoDescribe() const override {
    std::ostringstream os;
    os << "second-order friction ripple T_2 = " << t2_ << " N m, phase "
       << phase_ * 180 / kPi << " deg, omega_eps = " << eps_ << " rad/s";
    return os.str();
  }
  double t2_, phase_, eps_;
};

std::unique_ptr<ForceElement> MakeFrictionRipple(const CaseNode& node, int,
                                                 const ElementBuildContext&) {
  const double t2 = node.ScalarInRange("torque_amplitude", "N m", 0.0, 100.0);
  const double phase = node.Scalar("phase", "rad", 0.0);
  const double eps = node.ScalarInRange("omega_eps", "rad/s", 1e-6, 1e3, 1.0);
  node.CheckAllKeysUsed();
  return std::make_unique<FrictionRipple>(t2, phase, eps);
}

// Declaration: what it models, its keys, its fit form (sprung/effect_form.h).

// Offered unless already on. The ripple of a Coulomb torque cannot exceed the
// torque itself: its range is that of [friction] coulomb (below 0.04 N m for
// a household crank), or the case's own Coulomb torque if that is larger.
std::string AdaptFrictionRipple(const CaseFile& base, EffectForm& form) {
  if (effect_form::Enabled(base, "friction_ripple"))
    return "friction_ripple left out: already on in the case";
  if (effect_form::Enabled(base, "friction") && base.Exists("friction.coulomb")) {
    const double tc = effect_form::Values(base, "friction.coulomb", "N m")[0];
    form.pair.max_amplitude = std::max(form.pair.max_amplitude, tc);
    for (auto& p : form.parameters) {
      p.plausible_low = -form.pair.max_amplitude;
      p.plausible_high = form.pair.max_amplitude;
      p.lower = std::min(p.lower, -1.25 * form.pair.max_amplitude);
      p.upper = std::max(p.upper, 1.25 * form.pair.max_amplitude);
    }
  }
  return "";
}

std::vector<CaseAssignment> AssignFrictionRipple(const CaseFile&, std::span<const double> x,
                                                 bool display) {
  const double t2 = std::hypot(x[0], x[1]), phase = std::atan2(x[1], x[0]);
  const int digits = display ? 4 : 12;
  return {{"friction_ripple.torque_amplitude", effect_form::QuotedQuantity(t2, "N m", digits)},
          {"friction_ripple.phase", effect_form::QuotedQuantity(phase, display ? "deg" : "rad",
                                                                digits)}};
}

EffectDeclaration DeclareFrictionRipple() {
  EffectDeclaration d;
  d.section = "friction_ripple";
  d.models =
      "effect: second-order ripple of the crank's Coulomb friction, -T_2 cos(2 theta + phase) "
      "tanh(Omega / omega_eps)";
  d.keys = {{"torque_amplitude", "N m", "", "\"0.02 N m\"", "ripple amplitude T_2"},
            {"phase", "rad", "\"0 rad\"", "\"45 deg\"", "crank-angle phase of the ripple"},
            {"omega_eps", "rad/s", "\"1 rad/s\"", "",
             "regularisation speed of the sign of Omega"}};
  EffectForm f;
  f.name = "friction_ripple";
  f.description =
      "second-order ripple of the bearing friction, -T_2 cos(2 theta + phase) sgn(Omega); "
      "fitted as T_2 cos, T_2 sin";
  f.order = 55;
  f.parameters = {{"T2_cos", "N m", 0, -0.05, 0.05, -0.04, 0.04,
                   "below the Coulomb torque: 0.04 N m or the case's [friction] coulomb"},
                  {"T2_sin", "N m", 0, -0.05, 0.05, -0.04, 0.04,
                   "below the Coulomb torque: 0.04 N m or the case's [friction] coulomb"}};
  f.polar = true;
  f.pair = {"torque_amplitude", "N m", 0.04, "ripple amplitude above the Coulomb torque"};
  f.adapt = &AdaptFrictionRipple;
  f.assign = &AssignFrictionRipple;
  d.forms = {f};
  return d;
}

}  // namespace
SPRUNG_ELEMENT_FACTORY(friction_ripple, MakeFrictionRipple)
SPRUNG_ELEMENT_DECLARATION(friction_ripple, DeclareFrictionRipple)
}  // namespace sprung
