// Induction motor torque on the crank (model.md section 5).
//   slip s = 1 - Omega / Omega_sync,  Omega_sync = 2 pi f_line / pole_pairs
//   Kloss: T(s) = 2 T_b s s_b / (s^2 + s_b^2)  (valid at every slip, s > 1 backwards)
//   table: T against speed (or slip) as measured, linear inside and beyond the ends.
// Scale factors: T(Omega) = torque_scale * T0(Omega / speed_scale), i.e. the speed
// axis (and Omega_sync) stretched by speed_scale. Powered on [t_on, t_off).
//
// Curves: the curve keys (type, breakdown_torque, breakdown_slip / file) sit in
// [motor] itself, or [motor] curve = "<name>" picks [motor.curves.<name>] (a named
// set, so that the curve is a DoE factor: motor.curve = "low_voltage").
// Single-phase start (docs/thermo.md, "Motor"): start_curve = "<name>" is used
// until the start winding is switched off, either at a time after t_on
// (switch = "time", switch_time; a PTC) or by speed (switch = "speed",
// switch_speed, switch_speed_band; a current relay, reversible):
//   T = (1 - w) T_start + w T_run,  w = (1 + tanh((Omega - Omega_sw) / band)) / 2.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include "elements/element_patch.h"
#include "elements/element_util.h"
#include "elements/linear_forces.h"
#include "elements/registry.h"
#include "sprung/case_file.h"
#include "sprung/csv.h"
#include "sprung/errors.h"
#include "sprung/table1d.h"

namespace sprung {
namespace {

// Range of torque_scale, as MakeMotor reads it and a run's patch sets it.
constexpr double kTorqueScaleMin = 1e-3, kTorqueScaleMax = 1e3;

class Motor final : public ForceElement {
 public:
  struct Curve {
    std::string name;         // "" for the inline curve
    bool kloss = true;
    double t_b = 0.0, s_b = 0.0;
    Table1D table;            // torque (N m) against slip (by_slip) or speed (rad/s)
    bool by_slip = false;
  };
  enum class Switch { kNone, kTime, kSpeed };
  struct Params {
    double omega_sync = 0.0;  // rad/s, before speed scaling
    Curve run, start;
    Switch sw = Switch::kNone;
    double switch_time = 0.0;   // s after t_on
    double switch_speed = 0.0;  // rad/s
    double switch_band = 1.0;   // rad/s
    double torque_scale = 1.0, speed_scale = 1.0;
    double t_on = 0.0, t_off = 1.0;
  };
  explicit Motor(Params p)
      : ForceElement("motor", "motor"),
        p_(std::move(p)),
        inv_sync_(1.0 / (p_.speed_scale * p_.omega_sync)) {
    DeclareOutput("motor.torque", "N m", OutputRole::kMotorTorque);
    DeclareOutput("motor.slip", "1");
  }
  // A copy of `base` for a run's patch (PatchMotor, then Repatch): the
  // same outputs, shared with `base`.
  Motor(const Motor& base, int /*patch copy*/)
      : ForceElement(SameIdentityAs{base}), p_(base.p_), inv_sync_(base.inv_sync_) {}
  // This copy's parameters set to `base`'s with `patches` in place (the
  // curves' tables assigned into their own storage: no allocation after the
  // first run): torque_scale, with MakeMotor's range (speed_scale is not:
  // the switch speed's range depends on it). false for another key or value.
  bool Repatch(const Motor& base, std::span<const detail::ElementPatch> patches) {
    p_ = base.p_;
    for (const detail::ElementPatch& patch : patches) {
      if (patch.key != "torque_scale" ||
          !(patch.si >= kTorqueScaleMin && patch.si <= kTorqueScaleMax))
        return false;
      p_.torque_scale = patch.si;
    }
    inv_sync_ = 1.0 / (p_.speed_scale * p_.omega_sync);  // as the constructor
    return true;
  }
  const Params& params() const { return p_; }

  // By a product with the reciprocal built once: a division per right-hand
  // side on the crank torque's path to the solve (latency).
  double Slip(double Omega) const { return 1.0 - Omega * inv_sync_; }
  double CurveTorque(const Curve& c, double Omega) const {
    if (c.kloss) {
      const double s = Slip(Omega);
      return 2.0 * c.t_b * s * c.s_b / (s * s + c.s_b * c.s_b);
    }
    if (c.by_slip) return c.table(Slip(Omega));
    return c.table(Omega / p_.speed_scale);
  }
  double TorqueAt(double t, double Omega) const {
    if (t < p_.t_on || t >= p_.t_off) return 0.0;
    double T = 0.0;
    switch (p_.sw) {
      case Switch::kNone: T = CurveTorque(p_.run, Omega); break;
      case Switch::kTime:
        T = t < p_.t_on + p_.switch_time ? CurveTorque(p_.start, Omega) : CurveTorque(p_.run, Omega);
        break;
      case Switch::kSpeed: {
        const double w =
            0.5 * (1.0 + detail::SaturatingTanh((Omega - p_.switch_speed) / p_.switch_band));
        T = (1.0 - w) * CurveTorque(p_.start, Omega) + w * CurveTorque(p_.run, Omega);
        break;
      }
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
  std::vector<double> DoDiscontinuityTimes() const override {
    if (p_.sw == Switch::kTime) return {p_.t_on, p_.t_on + p_.switch_time, p_.t_off};
    return {p_.t_on, p_.t_off};
  }
  std::string DoDescribe() const override {
    std::ostringstream os;
    auto curve = [&](const Curve& c) {
      if (!c.name.empty()) os << "curve '" << c.name << "': ";
      if (c.kloss)
        os << "Kloss motor T_b = " << c.t_b << " N m, s_b = " << c.s_b;
      else
        os << "tabulated motor (" << c.table.x().size() << " points, by "
           << (c.by_slip ? "slip" : "speed") << ")";
    };
    curve(p_.run);
    if (p_.sw != Switch::kNone) {
      os << "; start ";
      curve(p_.start);
      if (p_.sw == Switch::kTime) os << " until " << p_.switch_time << " s after t_on";
      else os << " below " << p_.switch_speed * 30 / std::numbers::pi << " rpm";
    }
    os << ", synchronous " << p_.omega_sync * p_.speed_scale * 30 / std::numbers::pi
       << " rpm, torque x" << p_.torque_scale << ", on " << p_.t_on << " s, off " << p_.t_off
       << " s";
    return os.str();
  }
  Params p_;
  double inv_sync_;  // 1 / (speed_scale omega_sync), s/rad
};

// Reads one torque-speed curve from `node` ([motor] itself or [motor.curves.<name>]).
void ReadCurve(const CaseNode& node, Motor::Curve& c) {
  const std::string type = node.Choice("type", {"kloss", "table"});
  if (type == "kloss") {
    c.kloss = true;
    c.t_b = node.ScalarInRange("breakdown_torque", "N m", 1e-6, 1e4);
    c.s_b = node.ScalarInRange("breakdown_slip", "1", 1e-4, 1.0);
    return;
  }
  c.kloss = false;
  const auto path = node.Path("file");
  const CsvTable t = ReadCsv(path);
  std::vector<double> torque = detail::ColumnInSi(t, "torque", "N m");
  if (t.Find("slip") >= 0) {
    c.by_slip = true;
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
    c.table = Table1D(xs, ys, Table1D::Extrapolation::kLinear, path.string() + " (slip)");
  } else {
    std::vector<double> speed = detail::ColumnInSi(t, "speed", "rad/s");
    c.table = Table1D(std::move(speed), std::move(torque), Table1D::Extrapolation::kLinear,
                      path.string() + " (speed)");
  }
}

std::unique_ptr<ForceElement> MakeMotor(const CaseNode& node, int, const ElementBuildContext& ctx) {
  Motor::Params p;
  const double f_line = node.ScalarInRange("line_frequency", "Hz", 1.0, 1000.0);
  const long poles = node.Integer("pole_pairs", 1, 16);
  p.omega_sync = 2.0 * std::numbers::pi * f_line / static_cast<double>(poles);
  p.t_on = ctx.simulation.t_on;
  p.t_off = ctx.simulation.t_off;
  node.Scalar("t_on", "s", 0.0);   // read by the case loader; marked as used here
  node.Scalar("t_off", "s", 0.0);
  p.torque_scale = node.ScalarInRange("torque_scale", "1", kTorqueScaleMin, kTorqueScaleMax, 1.0);
  p.speed_scale = node.ScalarInRange("speed_scale", "1", 1e-3, 1e3, 1.0);

  // Named curves: every one is read (and checked), the selected ones are used.
  std::vector<Motor::Curve> named;
  std::vector<std::string> names;
  if (auto curves = node.OptionalTable("curves")) {
    for (const auto& key : curves->Keys()) {
      Motor::Curve c;
      c.name = key;
      ReadCurve(curves->Table(key), c);
      named.push_back(std::move(c));
      names.push_back(key);
    }
  }
  auto pick = [&](const char* key) {
    const std::string want = node.String(key);
    for (const auto& c : named)
      if (c.name == want) return c;
    std::string known;
    for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
    node.Fail(key, known.empty() ? std::string("a curve defined in [motor.curves.<name>] (none defined)")
                                 : "one of the curves in [motor.curves]: " + known);
  };
  if (node.Has("curve")) {
    if (node.Has("type"))
      node.Fail("type", "either inline curve keys (type, ...) or curve = \"<name>\", not both");
    p.run = pick("curve");
  } else {
    ReadCurve(node, p.run);
  }
  if (node.Has("start_curve")) {
    p.start = pick("start_curve");
    const std::string sw = node.Choice("switch", {"time", "speed"});
    if (sw == "time") {
      p.sw = Motor::Switch::kTime;
      p.switch_time = node.ScalarInRange("switch_time", "s", 0.0, 1e4);
    } else {
      p.sw = Motor::Switch::kSpeed;
      const double sync = p.omega_sync * p.speed_scale;
      p.switch_speed = node.ScalarInRange("switch_speed", "rad/s", 0.0, 2.0 * sync);
      p.switch_band = node.ScalarInRange("switch_speed_band", "rad/s", 1e-3, sync, 0.005 * sync);
    }
  } else {
    for (const char* key : {"switch", "switch_time", "switch_speed", "switch_speed_band"})
      if (node.Has(key)) node.Fail(key, "a start_curve to switch from (single-phase start)");
  }
  node.CheckAllKeysUsed();
  return std::make_unique<Motor>(std::move(p));
}

// Declaration: what it models, its keys, its fit forms (sprung/effect_form.h).
EffectDeclaration DeclareMotor() {
  EffectDeclaration d;
  d.section = "motor";
  d.models =
      "induction motor: Kloss or tabulated torque-speed curve, on/off times, scale factors";
  d.keys = {{"type", "", "", "\"kloss\"", "curve: kloss (breakdown torque and slip) or table (file)"},
            {"line_frequency", "Hz", "", "\"50 Hz\"", "line frequency"},
            {"pole_pairs", "1", "", "1", "pole pairs (synchronous speed 2 pi f / p)"},
            {"breakdown_torque", "N m", "", "\"1.0 N m\"", "Kloss breakdown torque T_b"},
            {"breakdown_slip", "1", "", "0.3", "Kloss breakdown slip s_b"},
            {"file", "", "", "", "table curve: CSV of speed and torque"},
            {"t_on", "s", "\"0 s\"", "\"0 s\"", "switch-on time"},
            {"t_off", "s", "\"0 s\" (never)", "", "switch-off time"},
            {"torque_scale", "1", "1", "", "factor on the curve torque"},
            {"speed_scale", "1", "1", "", "factor on the curve speed"},
            {"curve", "", "", "", "name of a curve in [motor.curves.<name>] instead of inline keys"},
            {"start_curve", "", "", "", "start winding curve (single-phase start), with switch = time | speed"}};
  return d;
}

}  // namespace

// The key of a built motor a run may set (element_patch.h, Motor::Repatch).
bool detail::PatchMotor(const ForceElement& element, std::span<const ElementPatch> patches,
                        std::shared_ptr<ForceElement>& copy) {
  const auto* motor = dynamic_cast<const Motor*>(&element);
  if (motor == nullptr) return false;
  if (!copy) copy = std::make_shared<Motor>(*motor, 0);
  auto* out = dynamic_cast<Motor*>(copy.get());
  SPRUNG_ASSERT(out != nullptr);  // a copy PatchMotor made of `element`
  return out->Repatch(*motor, patches);
}

bool detail::KlossMotorOf(const ForceElement& element, KlossMotorLaw& law) {
  const auto* motor = dynamic_cast<const Motor*>(&element);
  if (motor == nullptr) return false;
  const Motor::Params& p = motor->params();
  if (p.sw != Motor::Switch::kNone || !p.run.kloss) return false;
  law.t_on = p.t_on;
  law.t_off = p.t_off;
  law.inv_sync = 1.0 / (p.speed_scale * p.omega_sync);  // as Motor::inv_sync_
  law.t_b = p.run.t_b;
  law.s_b = p.run.s_b;
  law.torque_scale = p.torque_scale;
  return true;
}

SPRUNG_ELEMENT_FACTORY(motor, MakeMotor)
SPRUNG_ELEMENT_DECLARATION(motor, DeclareMotor)
}  // namespace sprung
