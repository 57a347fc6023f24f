// Gravity on the block, the crank assembly and the reciprocating mass. The
// right-hand side of a free crank adds the same generalised forces from the
// mass moments it has (DynamicsWorkspace::AddGravity, detail::GravityOf).
#include "elements/linear_forces.h"
#include "elements/registry.h"
#include "sprung/case_file.h"

namespace sprung {
namespace {

class Gravity final : public ForceElement {
 public:
  explicit Gravity(const Eigen::Vector3d& g) : ForceElement("gravity", "gravity"), g_(g) {}
  const Eigen::Vector3d& g() const { return g_; }  ///< m/s^2, S

 private:
  void DoAddForces(const ElementContext& ctx, std::span<const double>, ForceAccumulator& f,
                   std::span<double>) const override {
    const Parts& p = ctx.model.parts();
    const Kinematics& k = ctx.k;
    // The three weights as one force m g at the system CG S/m, which moves
    // with theta as D/m (S = sum m_i p_i, D = sum m_i dp_i/dtheta): the same
    // generalised forces (sum m_i g, sum m_i p_i x A^T g, sum m_i dp_i . A^T g)
    // with one rotation of g instead of three.
    const double m = p.block.mass + p.crank.mass + p.reciprocating_mass;
    if (!(m > 0)) return;
    const Eigen::Vector3d S =
        p.block.mass * p.block.cg + p.crank.mass * k.p_crank + p.reciprocating_mass * k.p_piston;
    const Eigen::Vector3d D = p.crank.mass * k.dp_crank + p.reciprocating_mass * k.dp_piston;
    f.AddForceAtCrankPoint(k, S / m, D / m, m * g_);
  }
  double DoPotentialEnergy(const ElementContext& ctx, std::span<const double>) const override {
    const Parts& p = ctx.model.parts();
    const Kinematics& k = ctx.k;
    return -g_.dot(p.block.mass * k.PointPosition(p.block.cg) +
                   p.crank.mass * k.PointPosition(k.p_crank) +
                   p.reciprocating_mass * k.PointPosition(k.p_piston));
  }
  std::string DoDescribe() const override {
    return "gravity g = (" + std::to_string(g_.x()) + ", " + std::to_string(g_.y()) + ", " +
           std::to_string(g_.z()) + ") m/s^2";
  }
  Eigen::Vector3d g_;
};

}  // namespace

bool detail::GravityOf(const ForceElement& element, Eigen::Vector3d& g) {
  const auto* gravity = dynamic_cast<const Gravity*>(&element);
  if (gravity == nullptr) return false;
  g += gravity->g();
  return true;
}

namespace {

std::unique_ptr<ForceElement> MakeGravity(const CaseNode& node, int, const ElementBuildContext&) {
  const Eigen::Vector3d g = node.Vector3("g", "m/s^2", Eigen::Vector3d(0, 0, -9.81));
  if (g.norm() > 100.0) node.Fail("g", "a gravity vector below 100 m/s^2");
  node.CheckAllKeysUsed();
  return std::make_unique<Gravity>(g);
}

// Declaration: what it models, its keys, its fit forms (sprung/effect_form.h).
EffectDeclaration DeclareGravity() {
  EffectDeclaration d;
  d.section = "gravity";
  d.models = "gravity on the three parts; g vector (default 9.81 m/s^2 down)";
  d.keys = {{"g", "m/s^2", "\"[0, 0, -9.81] m/s^2\"", "\"[0, 0, -9.81] m/s^2\"",
             "gravitational acceleration in the shell frame S"}};
  return d;
}

}  // namespace
SPRUNG_ELEMENT_FACTORY(gravity, MakeGravity)
SPRUNG_ELEMENT_DECLARATION(gravity, DeclareGravity)
}  // namespace sprung
