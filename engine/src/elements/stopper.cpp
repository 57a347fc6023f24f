// Stopper (model.md section 4): block point b with a clearance g.
//   radial: pin inside a spring coil, axis n (S): consumed = |d_l|, d_l the
//           displacement of b normal to n; force along -d_l/|d_l|;
//   planar: bumper facing the shell along normal n (S): consumed = n.d; force -n.
// Penetration x = consumed - g; force k_h x^1.5 (1 + 1.5 alpha_h dx/dt) for
// x > 0 (Hunt-Crossley), clamped at 0 (a contact can only push).
#include <cmath>
#include <sstream>

#include "elements/element_util.h"
#include "elements/registry.h"
#include "sprung/case_file.h"

namespace sprung {
namespace {

class Stopper final : public ForceElement {
 public:
  struct Params {
    bool radial = true;
    Eigen::Vector3d b, n;
    double gap = 0.0, k_h = 0.0, alpha_h = 0.0;
  };
  Stopper(std::string name, Params p) : ForceElement("stopper", std::move(name)), p_(p) {
    DeclareOutput(this->name() + ".penetration", "m", OutputRole::kStopperPenetration);
    DeclareOutput(this->name() + ".force", "N", OutputRole::kStopperForce);
  }

 private:
  struct Eval {
    double x, force_mag;
    Eigen::Vector3d dir;  // unit, direction of the force on the block
  };
  Eval Evaluate(const Kinematics& k) const {
    const Eigen::Vector3d d = k.PointDisplacement(p_.b);
    const Eigen::Vector3d dd = k.PointVelocity(p_.b);
    double consumed, rate;
    Eigen::Vector3d dir;
    if (p_.radial) {
      const Eigen::Vector3d dl = d - p_.n.dot(d) * p_.n;
      consumed = dl.norm();
      if (consumed > 0) {
        const Eigen::Vector3d u = dl / consumed;
        rate = u.dot(dd);
        dir = -u;
      } else {
        rate = 0.0;
        dir.setZero();
      }
    } else {
      consumed = p_.n.dot(d);
      rate = p_.n.dot(dd);
      dir = -p_.n;
    }
    const double x = consumed - p_.gap;
    double fm = 0.0;
    if (x > 0) fm = std::max(0.0, p_.k_h * std::pow(x, 1.5) * (1.0 + 1.5 * p_.alpha_h * rate));
    return {x, fm, dir};
  }
  void DoAddForces(const ElementContext& ctx, std::span<const double>, ForceAccumulator& f,
                   std::span<double>) const override {
    const Eval e = Evaluate(ctx.k);
    if (e.force_mag > 0) f.AddForceAtBlockPoint(ctx.k, p_.b, e.force_mag * e.dir, true);
  }
  void DoOutputs(const ElementContext& ctx, std::span<const double>,
                 std::span<double> out) const override {
    const Eval e = Evaluate(ctx.k);
    out[0] = std::max(0.0, e.x);
    out[1] = e.force_mag;
  }
  double DoPotentialEnergy(const ElementContext& ctx, std::span<const double>) const override {
    const double x = Evaluate(ctx.k).x;
    return x > 0 ? 0.4 * p_.k_h * std::pow(x, 2.5) : 0.0;
  }
  std::string DoDescribe() const override {
    std::ostringstream os;
    os << (p_.radial ? "radial" : "planar") << " stopper '" << name() << "' at ("
       << p_.b.transpose() * 1e3 << ") mm, clearance " << p_.gap * 1e3 << " mm";
    return os.str();
  }
  Params p_;
};

std::unique_ptr<ForceElement> MakeStopper(const CaseNode& node, int index,
                                          const ElementBuildContext&) {
  Stopper::Params p;
  const std::string name = node.String("name", "stopper" + std::to_string(index + 1));
  p.radial = node.Choice("type", {"radial", "planar"}) == "radial";
  p.b = node.Vector3("point", "m");
  p.n = detail::UnitAxis(node, p.radial ? "axis" : "normal", Eigen::Vector3d::UnitZ());
  p.gap = node.ScalarInRange("clearance", "m", 0.0, 0.1);
  p.k_h = node.ScalarInRange("stiffness", "N/m^1.5", 0.0, 1e12);
  p.alpha_h = node.ScalarInRange("hunt_crossley_alpha", "s/m", 0.0, 100.0, 0.0);
  node.CheckAllKeysUsed();
  return std::make_unique<Stopper>(name, p);
}

}  // namespace
SPRUNG_ELEMENT_FACTORY(stopper, MakeStopper)
}  // namespace sprung
