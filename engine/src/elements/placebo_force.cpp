// Placebo candidate [placebo_force]: a deliberately NON-physical force for
// the diagnosis of missing effects (a candidate that should never win; if it
// competes with the winner, the evidence is too weak). It acts on the block at
// its CG along a fixed direction n (unit, shell frame S):
//   F(t) = a s(t) n,
//   s(t) = r(t) / sqrt(10) sum_{i=1..20} sin(2 pi f_i t + phi_i),
//   r(t) = 1 - exp(-(t / 50 ms)^2),
// with f_i in [1, 40] Hz and phi_i in [0, 2 pi) drawn from SplitMix64(seed),
// so s is smooth, deterministic, band-limited and of unit RMS over long times
// (20 sines of amplitude 1/sqrt(10) each contribute 1/20 of the power). The
// ramp r makes F(0) = dF/dt(0) = 0, so the static equilibrium is unchanged.
// It is an external load, not a suspension load (not transmitted to the shell).
#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <sstream>

#include "elements/element_util.h"
#include "elements/registry.h"
#include "sprung/case_file.h"
#include "sprung/random.h"
#include "sprung/constants.h"

namespace sprung {
namespace {

using sprung::kPi;
constexpr int kNumSines = 20;

// Uniform in [0, 1) from the top 53 bits of the SplitMix64 stream.
double Uniform01(std::uint64_t& state) { return UnitInterval(SplitMix64(state)); }

class PlaceboForce final : public ForceElement {
 public:
  PlaceboForce(double amplitude, const Eigen::Vector3d& direction, long seed)
      : ForceElement("placebo_force", "placebo_force"), a_(amplitude), n_(direction), seed_(seed) {
    std::uint64_t s = static_cast<std::uint64_t>(seed);
    for (int i = 0; i < kNumSines; ++i) {
      freq_[i] = 1.0 + 39.0 * Uniform01(s);
      phase_[i] = 2.0 * kPi * Uniform01(s);
    }
    DeclareOutput("placebo_force.force", "N");
  }

  /// The unit-RMS signal s(t) (dimensionless), t in s.
  double Signal(double t) const {
    double sum = 0.0;
    for (int i = 0; i < kNumSines; ++i) sum += std::sin(2.0 * kPi * freq_[i] * t + phase_[i]);
    const double x = t / 0.05;
    return (1.0 - std::exp(-x * x)) * sum / std::sqrt(0.5 * kNumSines);
  }

 private:
  void DoAddForces(const ElementContext& ctx, std::span<const double>, ForceAccumulator& f,
                   std::span<double>) const override {
    f.AddForceAtBlockPoint(ctx.k, ctx.model.parts().block.cg, a_ * Signal(ctx.k.t) * n_,
                           /*to_shell=*/false);
  }
  void DoOutputs(const ElementContext& ctx, std::span<const double>,
                 std::span<double> out) const override {
    out[0] = a_ * Signal(ctx.k.t);
  }
  std::string DoDescribe() const override {
    std::ostringstream os;
    os << "placebo (non-physical): random force " << a_ << " N RMS at the block CG along ("
       << n_.x() << ", " << n_.y() << ", " << n_.z() << "), 20 sines in 1-40 Hz, seed " << seed_;
    return os.str();
  }
  double a_;
  Eigen::Vector3d n_;
  long seed_;
  std::array<double, kNumSines> freq_{}, phase_{};
};

std::unique_ptr<ForceElement> MakePlaceboForce(const CaseNode& node, int,
                                               const ElementBuildContext&) {
  const double a = node.ScalarInRange("amplitude", "N", -1e4, 1e4);
  const Eigen::Vector3d n = detail::UnitAxis(node, "direction", Eigen::Vector3d(0, 1, 0));
  const long seed = node.Integer("seed", 0, 2147483647L, 1);
  node.CheckAllKeysUsed();
  return std::make_unique<PlaceboForce>(a, n, seed);
}

// Declaration: what it models, its keys, its fit forms (sprung/effect_form.h).
// The two placebo forms differ in direction and seed only.
template <int kAxis>
std::vector<CaseAssignment> AssignPlaceboForce(const CaseFile&, std::span<const double> x, bool) {
  return {{"placebo_force.amplitude", effect_form::QuotedQuantity(x[0], "N")},
          {"placebo_force.direction", kAxis == 1 ? "[0, 1, 0]" : "[1, 0, 0]"},
          {"placebo_force.seed", kAxis == 1 ? "1" : "7"}};
}

EffectDeclaration DeclarePlaceboForce() {
  EffectDeclaration d;
  d.section = "placebo_force";
  d.models =
      "placebo (non-physical, for diagnose): seeded band-limited random force a s(t) on the "
      "block CG along a fixed direction";
  d.keys = {{"amplitude", "N", "", "\"1 N\"", "amplitude a of the force"},
            {"direction", "1", "[0, 1, 0]", "[0, 1, 0]", "direction in S (normalised)"},
            {"seed", "1", "1", "", "seed of the random signal s(t)"}};
  EffectForm f;
  f.section = "placebo_force";
  f.placebo = true;
  f.parameters = {{"amplitude", "N", 0, -20, 20, -20, 20, "a control: any amplitude"}};
  f.snippet = &effect_form::PlaceboSnippet;
  f.name = "placebo_force_y";
  f.description = "PLACEBO: seeded band-limited random force on the block along [0, 1, 0]";
  f.order = 200;
  f.assign = &AssignPlaceboForce<1>;
  EffectForm x = f;
  x.name = "placebo_force_x";
  x.description = "PLACEBO: seeded band-limited random force on the block along [1, 0, 0]";
  x.order = 201;
  x.assign = &AssignPlaceboForce<0>;
  d.forms = {f, x};
  return d;
}

}  // namespace
SPRUNG_ELEMENT_FACTORY(placebo_force, MakePlaceboForce)
SPRUNG_ELEMENT_DECLARATION(placebo_force, DeclarePlaceboForce)
}  // namespace sprung
