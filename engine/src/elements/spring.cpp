// Helical suspension spring (model.md section 4).
//
// Block point b, axis n (unit, in S), installed compression c0.
//   d = r + A b - b,  c = c0 - n.d  (axial compression)
//   axial force on the block  +f_a(c) n - c_a(c) (n.dd/dt) n
//   lateral  d_l = d - (n.d) n,  force -f_l(|d_l|) d_l/|d_l| - c_l dd_l/dt
// Shear stress (Wahl): tau = 8 F D K_W / (pi d^3), K_W = (4C-1)/(4C-4) + 0.615/C,
// C = D/d, with F the axial spring force (compression), when the coil
// geometry (mean coil diameter D, wire diameter d) is given.
#include <cmath>
#include <numbers>
#include <sstream>
#include <utility>

#include "elements/element_patch.h"
#include "elements/element_util.h"
#include "elements/force_law.h"
#include "elements/linear_forces.h"
#include "elements/registry.h"
#include "sprung/case_file.h"
#include "sprung/model.h"

// GCC's SLP vectoriser packs this file's 3-vector scalars into SSE2 pairs with
// more shuffles than the arithmetic they save (baseline x86-64: no FMA, no
// AVX), as in dynamics.cpp (bench/README.md, seventh pass). Off for this file.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC optimize("no-tree-slp-vectorize")
#endif

namespace sprung {
namespace {

using detail::ForceLaw;

// Ranges of the spring's scalar keys (SI), as MakeSpring reads them and a
// run's patch (PatchSpring) sets them.
constexpr double kInstalledCompressionMin = -1.0, kInstalledCompressionMax = 1.0;  // m
constexpr double kSpringDampingMin = 0.0, kSpringDampingMax = 1e6;                 // N s/m

class Spring final : public ForceElement {
 public:
  struct Params {
    Eigen::Vector3d b, n;
    double c0 = 0.0;
    ForceLaw axial, lateral;
    double c_axial = 0.0, c_lateral = 0.0;  // N s/m
    double coil_d = 0.0, wire_d = 0.0;      // m; 0 = no stress output
  };

  Spring(std::string name, Params p) : ForceElement("spring", name), p_(std::move(p)) {
    DeclareOutput(this->name() + ".compression", "m");
    DeclareOutput(this->name() + ".force_axial", "N");
    DeclareOutput(this->name() + ".force_lateral", "N");
    DeclareOutput(this->name() + ".force", "N", OutputRole::kSpringForce);
    if (p_.wire_d > 0) DeclareOutput(this->name() + ".stress", "Pa", OutputRole::kSpringStress);
    Derive();
  }
  // A copy of `base` for a run's patch (PatchSpring, then Repatch): the
  // same outputs (the stress output only with a wire diameter, which no
  // patch changes), shared with `base`.
  explicit Spring(const Spring& base, int /*patch copy*/)
      : ForceElement(SameIdentityAs{base}), p_(base.p_) {
    Derive();
  }
  // This copy's parameters set to `base`'s with `patches` (its patch keys,
  // each with the range MakeSpring reads it with), in place: assignments
  // into the existing members, no allocation. false for a key or value
  // MakeSpring would not take.
  bool Repatch(const Spring& base, std::span<const detail::ElementPatch> patches) {
    p_ = base.p_;
    const auto in = [](double v, double lo, double hi) { return v >= lo && v <= hi; };
    for (const detail::ElementPatch& patch : patches) {
      bool ok = false;
      if (patch.key == "axial.k") {
        ok = detail::SetLinearStiffness(p_.axial, patch.si);
      } else if (patch.key == "lateral.k") {
        ok = detail::SetLinearStiffness(p_.lateral, patch.si);
      } else if (patch.key == "installed_compression") {
        ok = in(patch.si, kInstalledCompressionMin, kInstalledCompressionMax);
        p_.c0 = patch.si;
      } else if (patch.key == "axial_damping") {
        ok = in(patch.si, kSpringDampingMin, kSpringDampingMax);
        p_.c_axial = patch.si;
      } else if (patch.key == "lateral_damping") {
        ok = in(patch.si, kSpringDampingMin, kSpringDampingMax);
        p_.c_lateral = patch.si;
      }
      if (!ok) return false;
    }
    SPRUNG_ASSERT(p_.wire_d == base.p_.wire_d && p_.coil_d == base.p_.coil_d);
    Derive();
    return true;
  }

  // Both laws linear (the axial and lateral parts of Evaluate with constant
  // damping): the parameters for the right-hand side's spring table.
  bool AsLinear(std::vector<detail::LinearSpring>& springs) const {
    if (p_.axial.type != ForceLaw::Type::kLinear || p_.lateral.type != ForceLaw::Type::kLinear)
      return false;
    springs.push_back({p_.b, p_.n, p_.c0, p_.axial.k, p_.lateral.k, p_.c_axial, p_.c_lateral});
    return true;
  }

  const Params& params() const { return p_; }

 private:
  void Derive() {
    if (p_.wire_d > 0) {
      const double C = p_.coil_d / p_.wire_d;
      wahl_ = (4 * C - 1) / (4 * C - 4) + 0.615 / C;
      stress_per_force_ =
          8.0 * p_.coil_d * wahl_ / (std::numbers::pi * p_.wire_d * p_.wire_d * p_.wire_d);
    }
  }

  struct Eval {
    double c, fa_el, fl_el;
    Eigen::Vector3d force;  // total on the block, S
  };

  // `outputs`: also the lateral force magnitude fl (else left 0 when the
  // lateral law is linear, where f_l(|d_l|) d_l / |d_l| = k_l d_l needs no norm).
  // Plain scalars: the response recorder evaluates every spring's outputs at
  // every accepted step, and Eigen's 3-vector expressions here cost about
  // 175 instructions per call (bench/README.md, seventh pass).
  Eval Evaluate(const Kinematics& k, bool outputs) const {
    const Eigen::Matrix3d& A = k.A;
    const double bx = p_.b.x(), by = p_.b.y(), bz = p_.b.z();
    const double wx = k.omega.x(), wy = k.omega.y(), wz = k.omega.z();
    const double ux = wy * bz - wz * by, uy = wz * bx - wx * bz, uz = wx * by - wy * bx;  // omega x b
    double d[3], dd[3];  // r + A b - b, v + A (omega x b) (S)
    for (int i = 0; i < 3; ++i) {
      d[i] = k.r(i) + (A(i, 0) * bx + A(i, 1) * by + A(i, 2) * bz) - p_.b(i);
      dd[i] = k.v(i) + (A(i, 0) * ux + A(i, 1) * uy + A(i, 2) * uz);
    }
    const double nx = p_.n.x(), ny = p_.n.y(), nz = p_.n.z();
    const double dn = nx * d[0] + ny * d[1] + nz * d[2];
    const double c = p_.c0 - dn;
    const double fa = p_.axial.Force(c);
    const double ca = p_.axial.Damping(c, p_.c_axial);
    const double ndd = nx * dd[0] + ny * dd[1] + nz * dd[2];
    const double n[3] = {nx, ny, nz};
    Eigen::Vector3d force;
    if (!outputs && p_.lateral.type == ForceLaw::Type::kLinear) {
      // The lateral part -k_l d_l - c_l dd_l (Damping() of a linear law is
      // c_lateral), d_l = d - (n.d) n, folded into the axial term's n.
      const double kl = p_.lateral.k, cl = p_.c_lateral;
      const double an = fa - ca * ndd + kl * dn + cl * ndd;
      for (int i = 0; i < 3; ++i) force(i) = an * n[i] - kl * d[i] - cl * dd[i];
      return {c, fa, 0.0, force};
    }
    double dl[3], ddl[3];
    for (int i = 0; i < 3; ++i) {
      dl[i] = d[i] - dn * n[i];
      ddl[i] = dd[i] - ndd * n[i];
    }
    const double xl = std::sqrt(dl[0] * dl[0] + dl[1] * dl[1] + dl[2] * dl[2]);
    double fl = 0.0, fl_over_xl = 0.0;
    if (xl > 0.0) {
      fl = p_.lateral.Force(xl);
      // f_l(x) / x of a linear law is k_l: no division after the square root
      // on the force's dependency chain (the recorder's outputs per step).
      fl_over_xl = p_.lateral.type == ForceLaw::Type::kLinear ? p_.lateral.k : fl / xl;
    }
    const double cl = p_.lateral.Damping(xl, p_.c_lateral);
    const double an = fa - ca * ndd;
    for (int i = 0; i < 3; ++i) force(i) = an * n[i] - fl_over_xl * dl[i] - cl * ddl[i];
    return {c, fa, fl, force};
  }

  void DoAddForces(const ElementContext& ctx, std::span<const double>, ForceAccumulator& f,
                   std::span<double>) const override {
    const Eval e = Evaluate(ctx.k, false);
    f.AddForceAtBlockPoint(ctx.k, p_.b, e.force, true);
  }

  void DoOutputs(const ElementContext& ctx, std::span<const double>,
                 std::span<double> out) const override {
    const Eval e = Evaluate(ctx.k, true);
    out[0] = e.c;
    out[1] = e.fa_el;
    out[2] = e.fl_el;
    const Eigen::Vector3d& F = e.force;
    out[3] = std::sqrt(F.x() * F.x() + F.y() * F.y() + F.z() * F.z());  // |F|, per component
    if (p_.wire_d > 0) out[4] = std::abs(e.fa_el) * stress_per_force_;
  }

  double DoPotentialEnergy(const ElementContext& ctx, std::span<const double>) const override {
    const Eigen::Vector3d d = ctx.k.PointDisplacement(p_.b);
    const double dn = p_.n.dot(d);
    const double xl = (d - dn * p_.n).norm();
    // Axial: force +f_a(c) n with c = c0 - n.d derives from V = E_a(c).
    return p_.axial.Energy(p_.c0 - dn) + p_.lateral.Energy(xl);
  }

  std::string DoDescribe() const override {
    std::ostringstream os;
    os << "spring '" << name() << "' at (" << p_.b.transpose() * 1e3 << ") mm, axial "
       << p_.axial.Describe() << ", lateral " << p_.lateral.Describe();
    return os.str();
  }

  Params p_;
  double wahl_ = 1.0;
  double stress_per_force_ = 0.0;  // 8 D K_W / (pi d^3), 1/m^2: tau = |F| this
};

}  // namespace

bool detail::LinearSpringOf(const ForceElement& element,
                            std::vector<detail::LinearSpring>& springs) {
  const auto* spring = dynamic_cast<const Spring*>(&element);
  return spring != nullptr && spring->AsLinear(springs);
}

namespace {

// Reads `key` from the spring's own table, else from [spring_law].
const CaseNode* Pick(const CaseNode& own, const std::optional<CaseNode>& defaults,
                     const std::string& key) {
  if (own.Has(key)) return &own;
  if (defaults && defaults->Has(key)) return &*defaults;
  return nullptr;
}

std::unique_ptr<ForceElement> MakeSpring(const CaseNode& node, int index,
                                         const ElementBuildContext& ctx) {
  Spring::Params p;
  const std::optional<CaseNode> defaults = ctx.root.OptionalTable("spring_law");
  const std::string name = node.String("name", "spring" + std::to_string(index + 1));
  p.b = node.Vector3("point", "m");
  p.n = detail::UnitAxis(node, "axis", Eigen::Vector3d::UnitZ());
  p.c0 = node.ScalarInRange("installed_compression", "m", kInstalledCompressionMin,
                            kInstalledCompressionMax, 0.0);

  // [spring_law]'s unused keys are checked once, after every spring is built
  // (case_loader.cpp): a spring may shadow a key the others read after it
  // (the one-spring lateral forms of diagnose, spring_lateral_stiffness_spring<i>).
  auto law = [&](const std::string& key) {
    const CaseNode* src = Pick(node, defaults, key);
    if (!src) node.Fail(key, "a force law table, here or in [spring_law]");
    return detail::ReadForceLaw(src->Table(key));
  };
  p.axial = law("axial");
  p.lateral = law("lateral");
  auto scalar = [&](const std::string& key, const std::string& unit, double lo, double hi,
                    double def) {
    const CaseNode* src = Pick(node, defaults, key);
    return src ? src->ScalarInRange(key, unit, lo, hi) : def;
  };
  p.c_axial = scalar("axial_damping", "N s/m", kSpringDampingMin, kSpringDampingMax, 0.0);
  p.c_lateral = scalar("lateral_damping", "N s/m", kSpringDampingMin, kSpringDampingMax, 0.0);
  p.wire_d = scalar("wire_diameter", "m", 1e-5, 0.1, 0.0);
  p.coil_d = scalar("coil_diameter", "m", 1e-4, 1.0, 0.0);
  if ((p.wire_d > 0) != (p.coil_d > 0))
    node.Fail("wire_diameter", "both wire_diameter and coil_diameter (or neither)");
  if (p.wire_d > 0 && p.coil_d <= p.wire_d)
    node.Fail("coil_diameter", "a mean coil diameter larger than the wire diameter");
  node.CheckAllKeysUsed();
  return std::make_unique<Spring>(name, std::move(p));
}

}  // namespace

// The keys of a built spring a run may set (element_patch.h): the linear
// laws' k, the installed compression and the dampings (Spring::Repatch).
bool detail::PatchSpring(const ForceElement& element, std::span<const ElementPatch> patches,
                         std::shared_ptr<ForceElement>& copy) {
  const auto* spring = dynamic_cast<const Spring*>(&element);
  if (spring == nullptr) return false;
  if (!copy) copy = std::make_shared<Spring>(*spring, 0);
  auto* out = dynamic_cast<Spring*>(copy.get());
  SPRUNG_ASSERT(out != nullptr);  // a copy PatchSpring made of `element`
  return out->Repatch(*spring, patches);
}

namespace {

// Declaration: what it models, its keys, its fit forms (sprung/effect_form.h).
// Fit forms of the shared [spring_law] (the laws every [[spring]] without its
// own takes): the lateral stiffness of a linear law, and progressive springs
// as an exponential axial law k(x) = k0 (kB/k0)^|x/xB| (force_law.cpp).
std::string AdaptLateral(const CaseFile& base, EffectForm& form) {
  if (!base.Exists("spring_law.lateral.type")) return "";
  if (base.Get("spring_law.lateral.type") != "linear")
    return "spring_lateral_stiffness left out: the lateral law is not linear";
  if (base.Exists("spring_law.lateral.k"))
    effect_form::StartFromCase(form.parameters[0],
                               effect_form::Values(base, "spring_law.lateral.k", "N/m")[0]);
  form.refit = true;
  return "";
}

std::vector<CaseAssignment> AssignLateral(const CaseFile& base, std::span<const double> x,
                                          bool display) {
  if (!display && base.Exists("spring_law.lateral"))
    return {{"spring_law.lateral.k", effect_form::QuotedQuantity(x[0], "N/m")}};
  return {{"spring_law.lateral", "{ type = \"linear\", k = " +
                                     effect_form::QuotedQuantity(x[0], "N/m", display ? 4 : 10) +
                                     " }"}};
}

// One spring's own lateral stiffness (spring_lateral_stiffness_spring<I+1>):
// a worn, mis-seated or different spring among the others, the general form
// of the lateral stiffness with the springs switched on one at a time. The
// spring takes its own linear lateral law (the others keep theirs); offered
// for springs 1..kLateralOneSprings of the case whose lateral law (own, else
// [spring_law]) is linear. Same group as spring_lateral_stiffness: the
// better-supported form of the one effect is accepted and named.
constexpr int kLateralOneSprings = 4;  // household suspensions have 3 or 4 springs

template <int I>
std::string AdaptLateralOne(const CaseFile& base, EffectForm& form) {
  const std::string own = "spring[" + std::to_string(I) + "]";
  if (!base.Exists(own))
    return "spring_lateral_stiffness_spring<i>: one form per [[spring]] of the case";
  const std::string law = base.Exists(own + ".lateral") ? own + ".lateral" : "spring_law.lateral";
  if (!base.Exists(law + ".type") || base.Get(law + ".type") != "linear" ||
      !base.Exists(law + ".k"))
    return form.name + " left out: the spring's lateral law is not linear";
  effect_form::StartFromCase(form.parameters[0], effect_form::Values(base, law + ".k", "N/m")[0]);
  form.refit = true;
  return "";
}

template <int I>
std::vector<CaseAssignment> AssignLateralOne(const CaseFile&, std::span<const double> x,
                                             bool display) {
  return {{"spring[" + std::to_string(I) + "].lateral",
           "{ type = \"linear\", k = " +
               effect_form::QuotedQuantity(x[0], "N/m", display ? 4 : 10) + " }"}};
}

// The TOML lines: the key goes into that spring's own [[spring]] table.
template <int I>
std::string SnippetLateralOne(const CaseFile& base, std::span<const double> x) {
  std::string s = "# in [[spring]] number " + std::to_string(I + 1);
  const std::string point = "spring[" + std::to_string(I) + "].point";
  if (base.Exists(point)) s += " (point = " + base.Get(point) + ")";
  s += ", add:\n";
  for (const auto& a : AssignLateralOne<I>(base, x, /*display=*/true))
    s += a.key.substr(a.key.rfind('.') + 1) + " = " + a.value + "\n";
  return s;
}

template <int I>
EffectForm LateralOneForm(const EffectForm& all) {
  EffectForm f = all;
  f.name = "spring_lateral_stiffness_spring" + std::to_string(I + 1);
  f.section = "spring";
  f.group = "spring_lateral_stiffness";
  f.description = "lateral stiffness of spring " + std::to_string(I + 1) +
                  " alone (its own linear lateral law; the other springs unchanged)";
  f.order = all.order + 1;
  f.adapt = &AdaptLateralOne<I>;
  f.assign = &AssignLateralOne<I>;
  f.snippet = &SnippetLateralOne<I>;
  return f;
}

template <int... I>
void AddLateralOneForms(std::vector<EffectForm>& forms, const EffectForm& all,
                        std::integer_sequence<int, I...>) {
  (forms.push_back(LateralOneForm<I>(all)), ...);
}

std::string AdaptStiffening(const CaseFile& base, EffectForm&) {
  if (base.Exists("spring_law.axial.type") && base.Get("spring_law.axial.type") == "linear" &&
      base.Exists("spring_law.axial.k"))
    return "";
  return "spring_stiffening left out: the axial spring law is not a linear [spring_law] axial law";
}

// Ratio 1 is the linear law: the case is left as it is.
std::vector<CaseAssignment> AssignStiffening(const CaseFile& base, std::span<const double> x,
                                             bool display) {
  if (!display && !(x[0] > 1.0 + 1e-12)) return {};
  const double k0 = effect_form::Values(base, "spring_law.axial.k", "N/m")[0];
  return {{"spring_law.axial", "{ type = \"exponential\", k0 = " +
                                   effect_form::QuotedQuantity(k0, "N/m") +
                                   ", kB = " + effect_form::QuotedQuantity(k0 * x[0], "N/m") +
                                   ", xB = \"5 mm\" }"}};
}

EffectDeclaration DeclareSpring() {
  EffectDeclaration d;
  d.section = "spring";
  d.array = true;
  d.models =
      "helical suspension spring [[spring]]: axial and lateral laws (linear, exponential, table), "
      "damping, stress";
  d.keys = {
      {"point", "m", "", "\"[60, 55, -85] mm\"", "block end of the spring (B)"},
      {"axis", "1", "[0, 0, 1]", "[0, 0, 1]", "spring axis (B, normalised)"},
      {"name", "", "\"spring<i>\"", "", "instance name"},
      {"installed_compression", "m", "\"0 m\"", "", "compression at the reference pose"},
      {"axial", "", "[spring_law] axial", "{ type = \"linear\", k = \"5000 N/m\" }",
       "axial force law: linear k, exponential k0 kB xB, or table file"},
      {"lateral", "", "[spring_law] lateral", "{ type = \"linear\", k = \"3500 N/m\" }",
       "lateral (shear) law, same forms"},
      {"axial_damping", "N s/m", "[spring_law] or 0", "", "axial damping"},
      {"lateral_damping", "N s/m", "[spring_law] or 0", "", "lateral damping"},
      {"wire_diameter", "m", "[spring_law] or none", "", "wire diameter (for the stress)"},
      {"coil_diameter", "m", "[spring_law] or none", "", "mean coil diameter (for the stress)"}};
  EffectForm lateral;
  lateral.name = "spring_lateral_stiffness";
  lateral.section = "spring_law";
  lateral.description =
      "lateral (shear) stiffness of the helical springs, linear law in [spring_law]";
  lateral.order = 20;
  // Household suspension springs: lateral k a few kN/m (below 15 kN/m).
  lateral.parameters = {{"k", "N/m", 0, 0, 2e4, 0, 1.5e4,
                         "household springs below 15 kN/m, or 2x the case's value"}};
  lateral.adapt = &AdaptLateral;
  lateral.assign = &AssignLateral;
  EffectForm stiff;
  stiff.name = "spring_stiffening";
  stiff.section = "spring_law";
  stiff.description =
      "progressive springs: exponential axial law, stiffness ratio kB/k0 at xB = 5 mm";
  stiff.order = 30;
  stiff.parameters = {{"kB_over_k0", "1", 1.0, 1.0, 10.0, 1.0, 5.0,
                       "progressive coil springs stiffen at most 5x over 5 mm"}};
  // Other starts (one simulation each, the best refined): from the linear
  // law alone (ratio 1, the lower bound) the fit of a strongly progressive
  // spring stopped in a local minimum (session-11 blind file s1039: 1.14x
  // fitted against 4.34x, "evidence too weak" at a signature 13.5x the noise).
  stiff.start_grid = {{1.5}, {2.0}, {3.0}, {5.0}, {8.0}};
  stiff.adapt = &AdaptStiffening;
  stiff.assign = &AssignStiffening;
  d.forms = {lateral};
  AddLateralOneForms(d.forms, lateral, std::make_integer_sequence<int, kLateralOneSprings>{});
  d.forms.push_back(stiff);
  return d;
}

}  // namespace

SPRUNG_ELEMENT_FACTORY(spring, MakeSpring)
SPRUNG_ELEMENT_DECLARATION(spring, DeclareSpring)

}  // namespace sprung
