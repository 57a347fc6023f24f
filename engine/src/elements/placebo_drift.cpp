// Placebo candidate [placebo_drift]: a deliberately NON-physical force for the
// diagnosis of missing effects, growing linearly with time on the block at its
// CG along a fixed direction n (unit, shell frame S):
//   F(t) = a t n,  a in N/s, t the simulation time (s; F(0) = 0, so the static
//   equilibrium is unchanged).
// It is an external load, not a suspension load (not transmitted to the shell).
#include <sstream>

#include "elements/element_util.h"
#include "elements/registry.h"
#include "sprung/case_file.h"

namespace sprung {
namespace {

class PlaceboDrift final : public ForceElement {
 public:
  PlaceboDrift(double rate, const Eigen::Vector3d& direction)
      : ForceElement("placebo_drift", "placebo_drift"), a_(rate), n_(direction) {
    DeclareOutput("placebo_drift.force", "N");
  }

 private:
  void DoAddForces(const ElementContext& ctx, std::span<const double>, ForceAccumulator& f,
                   std::span<double>) const override {
    f.AddForceAtBlockPoint(ctx.k, ctx.model.parts().block.cg, a_ * ctx.k.t * n_,
                           /*to_shell=*/false);
  }
  void DoOutputs(const ElementContext& ctx, std::span<const double>,
                 std::span<double> out) const override {
    out[0] = a_ * ctx.k.t;
  }
  std::string DoDescribe() const override {
    std::ostringstream os;
    os << "placebo (non-physical): drifting force " << a_ << " N/s x t at the block CG along ("
       << n_.x() << ", " << n_.y() << ", " << n_.z() << ")";
    return os.str();
  }
  double a_;
  Eigen::Vector3d n_;
};

std::unique_ptr<ForceElement> MakePlaceboDrift(const CaseNode& node, int,
                                               const ElementBuildContext&) {
  const double a = node.ScalarInRange("amplitude", "N/s", -1e4, 1e4);
  const Eigen::Vector3d n = detail::UnitAxis(node, "direction", Eigen::Vector3d(0, 1, 0));
  node.CheckAllKeysUsed();
  return std::make_unique<PlaceboDrift>(a, n);
}

// Declaration: what it models, its keys, its fit forms (sprung/effect_form.h).
std::vector<CaseAssignment> AssignPlaceboDrift(const CaseFile&, std::span<const double> x, bool) {
  return {{"placebo_drift.amplitude", effect_form::QuotedQuantity(x[0], "N/s")},
          {"placebo_drift.direction", "[0, 0, 1]"}};
}

EffectDeclaration DeclarePlaceboDrift() {
  EffectDeclaration d;
  d.section = "placebo_drift";
  d.models =
      "placebo (non-physical, for diagnose): force a t on the block CG growing linearly in time "
      "along a fixed direction";
  d.keys = {{"amplitude", "N/s", "", "\"1 N/s\"", "growth rate a of the force"},
            {"direction", "1", "[0, 1, 0]", "[0, 0, 1]", "direction in S (normalised)"}};
  EffectForm f;
  f.name = "placebo_drift";
  f.description = "PLACEBO: force on the block growing linearly in time along z";
  f.placebo = true;
  f.order = 202;
  f.parameters = {{"amplitude", "N/s", 0, -20, 20, -20, 20, "a control: any amplitude"}};
  f.assign = &AssignPlaceboDrift;
  f.snippet = &effect_form::PlaceboSnippet;
  d.forms = {f};
  return d;
}

}  // namespace
SPRUNG_ELEMENT_FACTORY(placebo_drift, MakePlaceboDrift)
SPRUNG_ELEMENT_DECLARATION(placebo_drift, DeclarePlaceboDrift)
}  // namespace sprung
