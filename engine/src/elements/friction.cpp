// Bearing friction on the crank (model.md section 3):
//   Q_theta += -(c_v Omega + T_c tanh(Omega / Omega_eps)).
#include <cmath>
#include <sstream>

#include "elements/registry.h"
#include "sprung/case_file.h"

namespace sprung {
namespace {

class BearingFriction final : public ForceElement {
 public:
  BearingFriction(double cv, double tc, double eps)
      : ForceElement("friction", "friction"), cv_(cv), tc_(tc), eps_(eps) {
    DeclareOutput("friction.torque", "N m");
  }

 private:
  double Torque(double Omega) const { return -(cv_ * Omega + tc_ * std::tanh(Omega / eps_)); }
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
};

std::unique_ptr<ForceElement> MakeFriction(const CaseNode& node, int, const ElementBuildContext&) {
  const double cv = node.ScalarInRange("viscous", "N m s/rad", 0.0, 10.0, 0.0);
  const double tc = node.ScalarInRange("coulomb", "N m", 0.0, 100.0, 0.0);
  const double eps = node.ScalarInRange("omega_eps", "rad/s", 1e-6, 1e3, 1.0);
  node.CheckAllKeysUsed();
  return std::make_unique<BearingFriction>(cv, tc, eps);
}

}  // namespace
SPRUNG_ELEMENT_FACTORY(friction, MakeFriction)
}  // namespace sprung
