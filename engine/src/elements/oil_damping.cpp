// Viscous damping of the block by the oil sump: force -c v_P at a block point P
// and moment -c_r omega_S.
#include <sstream>

#include "elements/registry.h"
#include "sprung/case_file.h"

namespace sprung {
namespace {

class OilDamping final : public ForceElement {
 public:
  OilDamping(Eigen::Vector3d point, double c, double c_rot)
      : ForceElement("oil_damping", "oil_damping"), b_(point), c_(c), c_rot_(c_rot) {
    DeclareOutput("oil_damping.force", "N");          // appears in the time series
  }

 private:
  void DoAddForces(const ElementContext& ctx, std::span<const double> /*x*/,
                   ForceAccumulator& f, std::span<double> /*xdot*/) const override {
    const Kinematics& k = ctx.k;
    f.AddForceAtBlockPoint(k, b_, -c_ * k.PointVelocity(b_), /*to_shell=*/true);
    f.AddBlockMoment(k, -c_rot_ * k.OmegaInShell(), /*to_shell=*/true);
  }
  void DoOutputs(const ElementContext& ctx, std::span<const double>,
                 std::span<double> out) const override {
    out[0] = c_ * ctx.k.PointVelocity(b_).norm();
  }
  std::string DoDescribe() const override {
    std::ostringstream os;
    os << "oil damping c = " << c_ << " N s/m";
    return os.str();
  }
  Eigen::Vector3d b_;
  double c_, c_rot_;
};

std::unique_ptr<ForceElement> MakeOilDamping(const CaseNode& node, int,
                                             const ElementBuildContext&) {
  const Eigen::Vector3d b = node.Vector3("point", "m");
  const double c = node.ScalarInRange("c", "N s/m", 0.0, 1e4);
  const double c_rot = node.ScalarInRange("c_rotational", "N m s/rad", 0.0, 1e2, 0.0);
  node.CheckAllKeysUsed();            // unknown keys are errors, with a suggestion
  return std::make_unique<OilDamping>(b, c, c_rot);
}

// Declaration: what it models, its keys, its fit forms (sprung/effect_form.h).
std::string AdaptOilDamping(const CaseFile& base, EffectForm& form) {
  if (!effect_form::Enabled(base, "oil_damping")) return "";
  effect_form::StartFromCase(form.parameters[0],
                             effect_form::Values(base, "oil_damping.c", "N s/m")[0]);
  if (base.Exists("oil_damping.c_rotational"))
    effect_form::StartFromCase(
        form.parameters[1], effect_form::Values(base, "oil_damping.c_rotational", "N m s/rad")[0]);
  form.refit = true;
  return "";
}

std::vector<CaseAssignment> AssignOilDamping(const CaseFile& base, std::span<const double> x,
                                             bool display) {
  const int digits = display ? 4 : 10;
  const bool on = effect_form::Enabled(base, "oil_damping");
  std::vector<CaseAssignment> a;
  // A new damper acts at the block CG; an existing one keeps its point.
  if (!on || display) {
    const auto p = on ? effect_form::Values(base, "oil_damping.point", "m")
                      : effect_form::BlockCg(base);
    a.push_back({"oil_damping.point", effect_form::Quoted(effect_form::VectorText(p, "mm"))});
  }
  a.push_back({"oil_damping.c", effect_form::QuotedQuantity(x[0], "N s/m", digits)});
  a.push_back({"oil_damping.c_rotational", effect_form::QuotedQuantity(x[1], "N m s/rad", digits)});
  return a;
}

EffectDeclaration DeclareOilDamping() {
  EffectDeclaration d;
  d.section = "oil_damping";
  d.models = "viscous damping of the block by the oil sump (effect, off unless present)";
  d.keys = {{"point", "m", "", "\"[8, 0, -45] mm\"", "block point P where the force acts (B)"},
            {"c", "N s/m", "", "\"15 N s/m\"", "translational damping: F = -c v_P"},
            {"c_rotational", "N m s/rad", "\"0 N m s/rad\"", "\"0.05 N m s/rad\"",
             "rotational damping: M = -c_r omega"}};
  EffectForm f;
  f.name = "oil_damping";
  f.description =
      "viscous damping of the block by the oil sump: -c v at the block CG and -c_r omega";
  f.order = 90;
  // c = 20 N s/m acting 5 cm from the axes is 0.05 N m s/rad: the rotational
  // range follows from the translational one and the block size.
  f.parameters = {{"c", "N s/m", 0, 0, 100.0, 0, 60.0,
                   "a household sump, below 60 N s/m, or 2x the case's value"},
                  {"c_rotational", "N m s/rad", 0, 0, 0.5, 0, 0.3,
                   "the translational range times a 5-10 cm block, or 2x the case's value"}};
  f.adapt = &AdaptOilDamping;
  f.assign = &AssignOilDamping;
  d.forms = {f};
  return d;
}

}  // namespace
SPRUNG_ELEMENT_FACTORY(oil_damping, MakeOilDamping)
SPRUNG_ELEMENT_DECLARATION(oil_damping, DeclareOilDamping)
}  // namespace sprung
