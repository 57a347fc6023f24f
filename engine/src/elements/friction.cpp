// Bearing friction on the crank (model.md section 3):
//   Q_theta += -(c_v Omega + T_c tanh(Omega / Omega_eps)).
#include <cmath>
#include <sstream>

#include "elements/element_util.h"
#include "elements/linear_forces.h"
#include "elements/registry.h"
#include "sprung/case_file.h"

namespace sprung {
namespace {

class BearingFriction final : public ForceElement {
 public:
  BearingFriction(double cv, double tc, double eps)
      : ForceElement("friction", "friction"), cv_(cv), tc_(tc), eps_(eps), inv_eps_(1.0 / eps) {
    DeclareOutput("friction.torque", "N m");
  }
  detail::BearingFrictionLaw Law() const { return {cv_, tc_, inv_eps_}; }

 private:
  double Torque(double Omega) const {
    // Omega / eps by a product with the reciprocal (latency, as the motor's slip).
    return -(cv_ * Omega + tc_ * detail::SaturatingTanh(Omega * inv_eps_));
  }
  void DoAddForces(const ElementContext& ctx, std::span<const double>, ForceAccumulator& f,
                   std::span<double>) const override {
    f.AddCrankTorque(Torque(ctx.k.Omega));
  }
  void DoOutputs(const ElementContext& ctx, std::span<const double>,
                 std::span<double> out) const override {
    out[0] = Torque(ctx.k.Omega);
  }
  std::string DoDescribe() const override {
    std::ostringstream os;
    os << "bearing friction c_v = " << cv_ << " N m s/rad, T_c = " << tc_
       << " N m, Omega_eps = " << eps_ << " rad/s";
    return os.str();
  }
  double cv_, tc_, eps_;
  double inv_eps_;  // 1 / eps, s/rad
};

std::unique_ptr<ForceElement> MakeFriction(const CaseNode& node, int, const ElementBuildContext&) {
  const double cv = node.ScalarInRange("viscous", "N m s/rad", 0.0, 10.0, 0.0);
  const double tc = node.ScalarInRange("coulomb", "N m", 0.0, 100.0, 0.0);
  const double eps = node.ScalarInRange("omega_eps", "rad/s", 1e-6, 1e3, 1.0);
  node.CheckAllKeysUsed();
  return std::make_unique<BearingFriction>(cv, tc, eps);
}

// Declaration: what it models, its keys, its fit forms (sprung/effect_form.h).
std::string AdaptFriction(const CaseFile& base, EffectForm& form) {
  if (effect_form::Enabled(base, "friction")) {
    double cv = 0, tc = 0;
    if (base.Exists("friction.viscous")) cv = effect_form::Values(base, "friction.viscous", "N m s/rad")[0];
    if (base.Exists("friction.coulomb")) tc = effect_form::Values(base, "friction.coulomb", "N m")[0];
    effect_form::StartFromCase(form.parameters[0], cv);
    effect_form::StartFromCase(form.parameters[1], tc);
    form.refit = cv > 0 || tc > 0;
    // A refit starts from the case's values, but chi2 is multi-modal a few
    // per cent away: the friction sets the run-up's timing, and a shifted
    // run-up moves the phase of the block's oscillation (scorecard session 6,
    // bearing_friction s1004, truth 1.087x the case: from the case's values
    // the fit stopped at 0.98x, chi2/n 229 against 1.2 at the truth). So the
    // fit also tries both values scaled together by 0.85-1.15 (one simulation
    // each) and refines the best.
    if (form.refit)
      for (const double s : {0.85, 0.9, 0.95, 0.975, 1.025, 1.05, 1.1, 1.15})
        form.start_grid.push_back({s * cv, s * tc});
  }
  return "";
}

std::vector<CaseAssignment> AssignFriction(const CaseFile&, std::span<const double> x,
                                           bool display) {
  const int digits = display ? 4 : 10;
  return {{"friction.viscous", effect_form::QuotedQuantity(x[0], "N m s/rad", digits)},
          {"friction.coulomb", effect_form::QuotedQuantity(x[1], "N m", digits)}};
}

EffectDeclaration DeclareFriction() {
  EffectDeclaration d;
  d.section = "friction";
  d.models = "bearing friction: viscous and regularised Coulomb torque on the crank";
  d.keys = {{"viscous", "N m s/rad", "\"0 N m s/rad\"", "\"0.0002 N m s/rad\"",
             "viscous torque coefficient c_v: T = -c_v Omega"},
            {"coulomb", "N m", "\"0 N m\"", "\"0.01 N m\"",
             "Coulomb torque T_c: T = -T_c tanh(Omega / omega_eps)"},
            {"omega_eps", "rad/s", "\"1 rad/s\"", "", "regularisation speed of the Coulomb term"}};
  EffectForm f;
  f.name = "bearing_friction";
  f.description = "bearing friction on the crank: viscous c_v and Coulomb T_c";
  f.order = 50;
  // A household crank turns freely by hand: c_v below 1.5e-3 N m s/rad, T_c
  // below 0.04 N m (0.5 % and 8 % of the breakdown torque); a case value
  // widens the range (StartFromCase).
  f.parameters = {{"viscous", "N m s/rad", 0, 0, 2e-3, 0, 1.5e-3,
                   "household bearings, or 2x the case's value"},
                  {"coulomb", "N m", 0, 0, 0.05, 0, 0.04,
                   "household bearings, or 2x the case's value"}};
  f.adapt = &AdaptFriction;
  f.assign = &AssignFriction;
  d.forms = {f};
  return d;
}

}  // namespace

bool detail::BearingFrictionOf(const ForceElement& element, BearingFrictionLaw& law) {
  const auto* friction = dynamic_cast<const BearingFriction*>(&element);
  if (friction == nullptr) return false;
  law = friction->Law();
  return true;
}

SPRUNG_ELEMENT_FACTORY(friction, MakeFriction)
SPRUNG_ELEMENT_DECLARATION(friction, DeclareFriction)
}  // namespace sprung
