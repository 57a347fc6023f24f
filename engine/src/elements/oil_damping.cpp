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

}  // namespace
SPRUNG_ELEMENT_FACTORY(oil_damping, MakeOilDamping)
}  // namespace sprung
