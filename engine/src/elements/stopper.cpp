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
#include "sprung/errors.h"
#include "sprung/units.h"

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

// Hunt-Crossley stiffness "<value> <force unit>/<length unit>^1.5" (a unit with
// a half-integer power, which the general unit parser does not take).
double ReadHuntCrossleyStiffness(const CaseNode& node, const char* key) {
  const std::string text = node.String(key);
  const auto bad = [&]() -> double {
    node.Fail(key, "a Hunt-Crossley stiffness such as \"2e7 N/m^1.5\" or \"630 N/mm^1.5\"");
  };
  const auto sp = text.find_first_of(" \t");
  const auto slash = text.find('/');
  const auto pw = text.find("^1.5");
  if (sp == std::string::npos || slash == std::string::npos || pw == std::string::npos ||
      pw + 4 != text.size() || slash < sp)
    return bad();
  double value;
  try {
    std::size_t used = 0;
    value = std::stod(text.substr(0, sp), &used);
    if (used != sp) return bad();
  } catch (...) {
    return bad();
  }
  try {
    const Unit force = ParseUnit(text.substr(sp + 1, slash - sp - 1));
    const Unit length = ParseUnit(text.substr(slash + 1, pw - slash - 1));
    if (!(force.dim == ParseUnit("N").dim) || !(length.dim == ParseUnit("m").dim)) return bad();
    const double si = value * force.factor / std::pow(length.factor, 1.5);
    if (!(si >= 0 && std::isfinite(si))) return bad();
    return si;
  } catch (const InputError&) {
    return bad();
  }
}

std::unique_ptr<ForceElement> MakeStopper(const CaseNode& node, int index,
                                          const ElementBuildContext&) {
  Stopper::Params p;
  const std::string name = node.String("name", "stopper" + std::to_string(index + 1));
  p.radial = node.Choice("type", {"radial", "planar"}) == "radial";
  p.b = node.Vector3("point", "m");
  p.n = detail::UnitAxis(node, p.radial ? "axis" : "normal", Eigen::Vector3d::UnitZ());
  p.gap = node.ScalarInRange("clearance", "m", 0.0, 0.1);
  p.k_h = ReadHuntCrossleyStiffness(node, "stiffness");
  p.alpha_h = node.ScalarInRange("hunt_crossley_alpha", "s/m", 0.0, 100.0, 0.0);
  node.CheckAllKeysUsed();
  return std::make_unique<Stopper>(name, p);
}

}  // namespace
SPRUNG_ELEMENT_FACTORY(stopper, MakeStopper)
}  // namespace sprung
