// Discharge tube (model.md section 4): block port b_t,
//   force  -K_t d_t - C_t dd_t/dt   at b_t (K_t, C_t diagonal in S),
//   moment -K_r phi - C_r omega_S   (phi rotation vector of A, omega_S in S).
// The rotational potential 1/2 phi^T K_r phi is exact for isotropic K_r.
#include <sstream>

#include "elements/element_patch.h"
#include "elements/linear_forces.h"
#include "elements/registry.h"
#include "sprung/case_file.h"
#include "sprung/errors.h"

namespace sprung {
namespace {

class DischargeTube final : public ForceElement {
 public:
  struct Params {
    Eigen::Vector3d b, kt, ct, kr, cr;
  };
  explicit DischargeTube(Params p) : ForceElement("discharge_tube", "discharge_tube"), p_(p) {
    DeclareOutput("tube.force_x", "N", OutputRole::kTubeForce);
    DeclareOutput("tube.force_y", "N", OutputRole::kTubeForce);
    DeclareOutput("tube.force_z", "N", OutputRole::kTubeForce);
    Derive();
  }
  // A copy of `base` for a run's patch (PatchDischargeTube, then Repatch):
  // the same outputs, shared with `base`.
  DischargeTube(const DischargeTube& base, int /*patch copy*/)
      : ForceElement(SameIdentityAs{base}), p_(base.p_) {
    Derive();
  }
  // This copy's parameters set to `base`'s with `patches` in place: the
  // four diagonals, one value for all three entries, non-negative as
  // MakeTube's NonNegative reads them. false for another key or value.
  bool Repatch(const DischargeTube& base, std::span<const detail::ElementPatch> patches) {
    p_ = base.p_;
    for (const detail::ElementPatch& patch : patches) {
      Eigen::Vector3d* v = patch.key == "k_translational"   ? &p_.kt
                           : patch.key == "c_translational" ? &p_.ct
                           : patch.key == "k_rotational"    ? &p_.kr
                           : patch.key == "c_rotational"    ? &p_.cr
                                                            : nullptr;
      if (v == nullptr || !(patch.si >= 0.0)) return false;
      v->setConstant(patch.si);
    }
    Derive();
    return true;
  }
  const Params& params() const { return p_; }

  // Isotropic translational and rotational laws (the household tube): the
  // parameters for the right-hand side's compiled linear forces
  // (detail::LinearTubeOf).
  bool AsLinear(std::vector<detail::LinearSpring>& springs, double& k_rot, double& c_rot) const {
    const bool isotropic_trans = p_.kt.x() == p_.kt.y() && p_.kt.x() == p_.kt.z() &&
                                 p_.ct.x() == p_.ct.y() && p_.ct.x() == p_.ct.z();
    if (!isotropic_trans || !isotropic_rot_) return false;
    springs.push_back({p_.b, Eigen::Vector3d::UnitZ(), 0.0, p_.kt.x(), p_.kt.x(), p_.ct.x(),
                       p_.ct.x()});
    k_rot += p_.kr.x();
    c_rot += p_.cr.x();
    return true;
  }

 private:
  void Derive() {
    isotropic_rot_ = p_.kr.x() == p_.kr.y() && p_.kr.x() == p_.kr.z() &&
                     p_.cr.x() == p_.cr.y() && p_.cr.x() == p_.cr.z();
  }
  Eigen::Vector3d Force(const Kinematics& k) const {
    const Eigen::Vector3d d = k.PointDisplacement(p_.b);
    const Eigen::Vector3d dd = k.PointVelocity(p_.b);
    return -(p_.kt.cwiseProduct(d) + p_.ct.cwiseProduct(dd));
  }
  void DoAddForces(const ElementContext& ctx, std::span<const double>, ForceAccumulator& f,
                   std::span<double>) const override {
    const Kinematics& k = ctx.k;
    f.AddForceAtBlockPoint(k, p_.b, Force(k), true);
    const Eigen::Vector3d phi = k.RotationVector();
    if (isotropic_rot_) {
      // A^T phi = phi (phi is A's axis times its angle) and A^T omega_S =
      // omega: the moment in B axes without the two rotations.
      f.AddBlockMomentInBlockAxes(-(p_.kr.x() * phi + p_.cr.x() * k.omega));
      return;
    }
    const Eigen::Vector3d m = -(p_.kr.cwiseProduct(phi) + p_.cr.cwiseProduct(k.OmegaInShell()));
    f.AddBlockMoment(k, m, true);
  }
  void DoOutputs(const ElementContext& ctx, std::span<const double>,
                 std::span<double> out) const override {
    const Eigen::Vector3d F = Force(ctx.k);
    out[0] = F.x();
    out[1] = F.y();
    out[2] = F.z();
  }
  double DoPotentialEnergy(const ElementContext& ctx, std::span<const double>) const override {
    const Eigen::Vector3d d = ctx.k.PointDisplacement(p_.b);
    const Eigen::Vector3d phi = ctx.k.RotationVector();
    return 0.5 * d.dot(p_.kt.cwiseProduct(d)) + 0.5 * phi.dot(p_.kr.cwiseProduct(phi));
  }
  std::string DoDescribe() const override {
    std::ostringstream os;
    os << "discharge tube at (" << p_.b.transpose() * 1e3 << ") mm, K_t = ("
       << p_.kt.transpose() << ") N/m, K_r = (" << p_.kr.transpose() << ") N m/rad";
    return os.str();
  }
  Params p_;
  bool isotropic_rot_ = false;  // K_r and C_r multiples of the identity
};

}  // namespace

bool detail::LinearTubeOf(const ForceElement& element, std::vector<detail::LinearSpring>& springs,
                          double& k_rot, double& c_rot) {
  const auto* tube = dynamic_cast<const DischargeTube*>(&element);
  return tube != nullptr && tube->AsLinear(springs, k_rot, c_rot);
}

namespace {

// A diagonal given as "[kx, ky, kz] N/m" or as one isotropic value "1500 N/m".
Eigen::Vector3d NonNegative(const CaseNode& node, const char* key, const char* unit) {
  if (!node.Has(key)) return Eigen::Vector3d::Zero();
  Eigen::Vector3d v;
  if (node.IsList(key)) {
    v = node.Vector3(key, unit);  // the diagonal (Scalar refuses a list)
  } else {
    try {
      v.setConstant(node.Scalar(key, unit));  // one isotropic value
    } catch (const InputError&) {
      v = node.Vector3(key, unit);  // the diagonal; its message if neither fits
    }
  }
  if ((v.array() < 0).any()) node.Fail(key, "non-negative entries");
  return v;
}

std::unique_ptr<ForceElement> MakeTube(const CaseNode& node, int, const ElementBuildContext&) {
  DischargeTube::Params p;
  p.b = node.Vector3("point", "m");
  p.kt = NonNegative(node, "k_translational", "N/m");
  p.ct = NonNegative(node, "c_translational", "N s/m");
  p.kr = NonNegative(node, "k_rotational", "N m/rad");
  p.cr = NonNegative(node, "c_rotational", "N m s/rad");
  node.CheckAllKeysUsed();
  return std::make_unique<DischargeTube>(p);
}

// Declaration: what it models, its keys, its fit forms (sprung/effect_form.h).
// Mean of a vector key (the isotropic value the fit starts from), 0 if absent.
double MeanOfKey(const CaseFile& base, const std::string& key, const std::string& unit) {
  if (!base.Exists(key)) return 0;
  const auto v = effect_form::Values(base, key, unit);
  double m = 0;
  for (double x : v) m += x / static_cast<double>(v.size());
  return m;
}

std::string AdaptTube(const CaseFile& base, EffectForm& form) {
  if (!effect_form::Enabled(base, "discharge_tube")) return "";
  for (int i = 0; i < 2; ++i) {
    const std::string key = "discharge_tube." + form.parameters[i].name;
    if (!base.Exists(key)) continue;
    effect_form::StartFromCase(form.parameters[i], MeanOfKey(base, key, form.parameters[i].unit));
    form.refit = true;
  }
  return "";
}

std::vector<CaseAssignment> AssignTube(const CaseFile& base, std::span<const double> x,
                                       bool display) {
  const int digits = display ? 4 : 10;
  std::vector<CaseAssignment> a;
  // A tube without a port in the case is placed at the block CG.
  if (!base.Exists("discharge_tube.point"))
    a.push_back({"discharge_tube.point",
                 effect_form::Quoted(effect_form::VectorText(effect_form::BlockCg(base), "mm"))});
  a.push_back({"discharge_tube.k_translational", effect_form::QuotedQuantity(x[0], "N/m", digits)});
  a.push_back({"discharge_tube.k_rotational", effect_form::QuotedQuantity(x[1], "N m/rad", digits)});
  return a;
}

EffectDeclaration DeclareTube() {
  EffectDeclaration d;
  d.section = "discharge_tube";
  d.models = "discharge tube: translational and rotational stiffness and damping at a block port";
  d.keys = {{"point", "m", "", "\"[-20, 50, 0] mm\"", "tube port on the block (B)"},
            {"k_translational", "N/m", "\"0 N/m\"", "\"1500 N/m\"",
             "translational stiffness: one value (isotropic) or the diagonal [kx, ky, kz]"},
            {"c_translational", "N s/m", "\"0 N s/m\"", "", "translational damping, same forms"},
            {"k_rotational", "N m/rad", "\"0 N m/rad\"", "\"0.5 N m/rad\"",
             "rotational stiffness, same forms"},
            {"c_rotational", "N m s/rad", "\"0 N m s/rad\"", "", "rotational damping, same forms"}};
  EffectForm f;
  f.name = "tube_stiffness";
  f.description =
      "discharge tube stiffness at the tube port: translational k (isotropic) and rotational k_r";
  f.order = 10;
  // A household tube is 1-3 kN/m and about 0.5 N m/rad (the household case);
  // a case value widens the ranges (3x bounds, 2x plausible). The fit bounds
  // are for the optimiser, not physics: they sit far outside the plausible
  // range, which only warns (issue 14). k_rotational's bound was 5 N m/rad,
  // below tubes of 12-25 N m/rad that the blind scorecard writes: the right
  // form could not reach the data and spring_lateral_stiffness won
  // (bench/README.md, session 7 blind run).
  f.parameters = {{"k_translational", "N/m", 0, 0, 1e4, 0, 5e3,
                   "household tubes 1-3 kN/m, or 2x the case's value"},
                  {"k_rotational", "N m/rad", 0, 0, 50.0, 0, 2.0,
                   "household tubes about 0.5 N m/rad, or 2x the case's value"}};
  f.adapt = &AdaptTube;
  f.assign = &AssignTube;
  d.forms = {f};
  return d;
}

}  // namespace

// The keys of a built tube a run may set (element_patch.h,
// DischargeTube::Repatch).
bool detail::PatchDischargeTube(const ForceElement& element, std::span<const ElementPatch> patches,
                                std::shared_ptr<ForceElement>& copy) {
  const auto* tube = dynamic_cast<const DischargeTube*>(&element);
  if (tube == nullptr) return false;
  if (!copy) copy = std::make_shared<DischargeTube>(*tube, 0);
  auto* out = dynamic_cast<DischargeTube*>(copy.get());
  SPRUNG_ASSERT(out != nullptr);  // a copy PatchDischargeTube made of `element`
  return out->Repatch(*tube, patches);
}

SPRUNG_ELEMENT_FACTORY(discharge_tube, MakeTube)
SPRUNG_ELEMENT_DECLARATION(discharge_tube, DeclareTube)
}  // namespace sprung
