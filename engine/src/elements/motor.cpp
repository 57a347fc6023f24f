// Induction motor torque on the crank (model.md section 5).
//   slip s = 1 - Omega / Omega_sync,  Omega_sync = 2 pi f_line / pole_pairs
//   Kloss: T(s) = 2 T_b s s_b / (s^2 + s_b^2)  (valid at every slip, s > 1 backwards)
//   table: T against speed (or slip) as measured, linear inside and beyond the ends.
// Scale factors: T(Omega) = torque_scale * T0(Omega / speed_scale), i.e. the speed
// axis (and Omega_sync) stretched by speed_scale. Powered on [t_on, t_off).
#include <cmath>
#include <numbers>
#include <sstream>

#include "elements/element_util.h"
#include "elements/registry.h"
#include "sprung/case_file.h"
#include "sprung/csv.h"
#include "sprung/errors.h"
#include "sprung/table1d.h"

namespace sprung {
namespace {

class Motor final : public ForceElement {
 public:
  struct Params {
    bool kloss = true;
    double omega_sync = 0.0;  // rad/s, before speed scaling
    double t_b = 0.0, s_b = 0.0;
    Table1D table;            // torque (N m) against slip (by_slip) or speed (rad/s)
    bool by_slip = false;
    double torque_scale = 1.0, speed_scale = 1.0;
    double t_on = 0.0, t_off = 1.0;
  };
  explicit Motor(Params p) : ForceElement("motor", "motor"), p_(std::move(p)) {
    DeclareOutput("motor.torque", "N m", OutputRole::kMotorTorque);
    DeclareOutput("motor.slip", "1");
  }

  double Slip(double Omega) const { return 1.0 - Omega / (p_.speed_scale * p_.omega_sync); }
  double TorqueAt(double t, double Omega) const {
    if (t < p_.t_on || t >= p_.t_off) return 0.0;
    double T;
    if (p_.kloss) {
      const double s = Slip(Omega);
      T = 2.0 * p_.t_b * s * p_.s_b / (s * s + p_.s_b * p_.s_b);
    } else if (p_.by_slip) {
      T = p_.table(Slip(Omega));
    } else {
      T = p_.table(Omega / p_.speed_scale);
    }
    return p_.torque_scale * T;
  }

 private:
  void DoAddForces(const ElementContext& ctx, std::span<const double>, ForceAccumulator& f,
                   std::span<double>) const override {
    f.AddCrankTorque(TorqueAt(ctx.k.t, ctx.k.Omega));
  }
  void DoOutputs(const ElementContext& ctx, std::span<const double>,
                 std::span<double> out) const override {
    out[0] = TorqueAt(ctx.k.t, ctx.k.Omega);
    out[1] = Slip(ctx.k.Omega);
  }
  std::vector<double> DoDiscontinuityTimes() const override { return {p_.t_on, p_.t_off}; }
  std::string DoDescribe() const override {
    std::ostringstream os;
    if (p_.kloss)
      os << "Kloss motor T_b = " << p_.t_b << " N m, s_b = " << p_.s_b;
    else
      os << "tabulated motor (" << p_.table.x().size() << " points, by "
         << (p_.by_slip ? "slip" : "speed") << ")";
    os << ", synchronous " << p_.omega_sync * p_.speed_scale * 30 / std::numbers::pi
       << " rpm, torque x" << p_.torque_scale << ", on " << p_.t_on << " s, off " << p_.t_off
       << " s";
    return os.str();
  }
  Params p_;
};

std::unique_ptr<ForceElement> MakeMotor(const CaseNode& node, int, const ElementBuildContext& ctx) {
  Motor::Params p;
  const std::string type = node.Choice("type", {"kloss", "table"});
  const double f_line = node.ScalarInRange("line_frequency", "Hz", 1.0, 1000.0);
  const long poles = node.Integer("pole_pairs", 1, 16);
  p.omega_sync = 2.0 * std::numbers::pi * f_line / static_cast<double>(poles);
  p.t_on = ctx.simulation.t_on;
  p.t_off = ctx.simulation.t_off;
  node.Scalar("t_on", "s", 0.0);   // read by the case loader; marked as used here
  node.Scalar("t_off", "s", 0.0);
  p.torque_scale = node.ScalarInRange("torque_scale", "1", 1e-3, 1e3, 1.0);
  p.speed_scale = node.ScalarInRange("speed_scale", "1", 1e-3, 1e3, 1.0);
  if (type == "kloss") {
    p.kloss = true;
    p.t_b = node.ScalarInRange("breakdown_torque", "N m", 1e-6, 1e4);
    p.s_b = node.ScalarInRange("breakdown_slip", "1", 1e-4, 1.0);
  } else {
    p.kloss = false;
    const auto path = node.Path("file");
    const CsvTable t = ReadCsv(path);
    std::vector<double> torque = detail::ColumnInSi(t, "torque", "N m");
    if (t.Find("slip") >= 0) {
      p.by_slip = true;
      std::vector<double> slip = t.Column("slip");
      // Tables are often written from s = 1 (standstill) down to 0: sort by slip.
      std::vector<std::size_t> idx(slip.size());
      for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = i;
      std::sort(idx.begin(), idx.end(), [&](auto a, auto b) { return slip[a] < slip[b]; });
      std::vector<double> xs, ys;
      for (auto i : idx) {
        xs.push_back(slip[i]);
        ys.push_back(torque[i]);
      }
      p.table = Table1D(xs, ys, Table1D::Extrapolation::kLinear, path.string() + " (slip)");
    } else {
      std::vector<double> speed = detail::ColumnInSi(t, "speed", "rad/s");
      p.table = Table1D(std::move(speed), std::move(torque), Table1D::Extrapolation::kLinear,
                        path.string() + " (speed)");
    }
  }
  node.CheckAllKeysUsed();
  return std::make_unique<Motor>(std::move(p));
}

}  // namespace
SPRUNG_ELEMENT_FACTORY(motor, MakeMotor)
}  // namespace sprung
