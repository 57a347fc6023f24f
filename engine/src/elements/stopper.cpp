// Stopper (model.md section 4): block point b with a clearance g.
//   radial: pin inside a spring coil, axis n (S): consumed = |d_l|, d_l the
//           displacement of b normal to n; force along -d_l/|d_l|;
//   planar: bumper facing the shell along normal n (S): consumed = n.d; force -n.
// Penetration x = consumed - g; force k_h x^1.5 (1 + 1.5 alpha_h dx/dt) for
// x > 0 (Hunt-Crossley), clamped at 0 (a contact can only push).
#include <algorithm>
#include <cmath>
#include <optional>
#include <sstream>

#include "elements/element_util.h"
#include "elements/registry.h"
#include "sprung/case_file.h"
#include "sprung/case_loader.h"
#include "sprung/simulation.h"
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

// Hunt-Crossley stiffness, a quantity in N/m^1.5 ("2e7 N/m^1.5", "630
// N/mm^1.5": the unit grammar takes half powers), >= 0, in SI; nullopt if
// the text is not one.
std::optional<double> ParseHuntCrossleyStiffness(const std::string& text) {
  try {
    const Quantity q = ParseQuantity(text, "N/m^1.5");
    if (q.rank != 0 || q.si_values.size() != 1) return std::nullopt;
    const double si = q.si_values[0];
    if (!(si >= 0 && std::isfinite(si))) return std::nullopt;
    return si;
  } catch (const InputError&) {
    return std::nullopt;
  }
}

double ReadHuntCrossleyStiffness(const CaseNode& node, const char* key) {
  const std::optional<double> k = ParseHuntCrossleyStiffness(node.String(key));
  if (!k) node.Fail(key, "a Hunt-Crossley stiffness such as \"2e7 N/m^1.5\" or \"630 N/mm^1.5\"");
  return *k;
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

// Declaration: what it models, its keys, its fit forms (sprung/effect_form.h).
// Fit form: radial stoppers (pins in the spring coils) of a fitted clearance,
// at the [[spring]] points when the case has none, else the case's stoppers.
std::vector<std::vector<double>> SpringPoints(const CaseFile& base) {
  std::vector<std::vector<double>> points;
  for (int i = 0; i < 16 && base.Exists("spring[" + std::to_string(i) + "].point"); ++i)
    points.push_back(effect_form::Values(base, "spring[" + std::to_string(i) + "].point", "m"));
  return points;
}

// Largest lateral (x, y of S) excursion of the points over the case's event
// without stoppers, m (small-angle pose: d = r + phi x b; 0 if it cannot be
// simulated). The fit needs a start in contact: from a clearance the block
// never reaches, the residual does not depend on it (no gradient) and the fit
// stays there, so a stopper the data show was never found (scorecard,
// session 5: start 2.5 mm, contact from 0.72 mm).
double StopperMaxLateralExcursion(const CaseFile& base,
                                  const std::vector<std::vector<double>>& points) {
  try {
    CaseSolverSettings solver;
    const auto model = BuildModel(base, &solver);
    SimulationOptions opt;
    opt.integrator = solver.integrator;
    opt.integrator.rtol = std::max(opt.integrator.rtol, 1e-5);  // a start value, not a result
    opt.time_series = true;
    opt.output_rate_hz = 1000.0;
    const SimulationResult r = Simulate(*model, opt);
    if (!r.ok) return 0.0;
    const TimeSeries& ts = r.series;
    const std::vector<double>&rx = ts["r_x_mm"], &ry = ts["r_y_mm"], &ph_x = ts["rot_roll_mrad"],
                          &ph_y = ts["rot_pitch_mrad"], &ph_z = ts["rot_yaw_mrad"];
    double best = 0.0;
    for (std::size_t i = 0; i < ts.size(); ++i)
      for (const auto& b : points) {
        // (phi x b)_x = phi_y b_z - phi_z b_y, (phi x b)_y = phi_z b_x - phi_x b_z.
        const double dx = rx[i] * 1e-3 + (ph_y[i] * b[2] - ph_z[i] * b[1]) * 1e-3;
        const double dy = ry[i] * 1e-3 + (ph_z[i] * b[0] - ph_x[i] * b[2]) * 1e-3;
        best = std::max(best, std::hypot(dx, dy));
      }
    return best;
  } catch (const std::exception&) {
    return 0.0;
  }
}

// The Hunt-Crossley contact stiffness of the fit form's stoppers: fitted
// (parameter 1), N/m^1.5; the library's value before session 11 was fixed.
constexpr double kStopperFormStiffness = 2e7;

// The contact stiffness of a case's first stopper, N/m^1.5 (read as the
// stopper's factory reads it; kStopperFormStiffness if it is not readable).
double CaseStopperStiffness(const CaseFile& base) {
  try {
    std::string text = base.Get("stopper[0].stiffness");
    if (text.size() >= 2 && text.front() == '"' && text.back() == '"')
      text = text.substr(1, text.size() - 2);
    return ParseHuntCrossleyStiffness(text).value_or(kStopperFormStiffness);
  } catch (const InputError&) {
    return kStopperFormStiffness;
  }
}

std::string AdaptStoppers(const CaseFile& base, EffectForm& form) {
  const bool exists = base.Exists("stopper[*].clearance");
  form.refit = exists;
  EffectParameter& p = form.parameters[0];
  // The form with the contact stiffness fitted (stoppers_stiffness) starts
  // soft (2e6) or at the case's value; the clearance-only form (stoppers)
  // keeps 2e7.
  const bool fitted_k = form.parameters.size() > 1;
  double k_start = kStopperFormStiffness;
  if (fitted_k) {
    EffectParameter& pk = form.parameters[1];
    if (exists) pk.start = std::clamp(CaseStopperStiffness(base), pk.lower, pk.upper);
    k_start = pk.start;
  }
  auto start_at = [&](double c) {
    std::vector<double> v = {std::clamp(c, p.lower, p.upper)};
    if (fitted_k) v.push_back(k_start);
    return v;
  };
  const auto points = SpringPoints(base);
  if (!exists && points.empty()) return "stoppers left out: no [[spring]] points to place them at";
  double c0 = exists ? effect_form::Values(base, "stopper[0].clearance", "m")[0] : 2.5e-3;
  if (!exists) {
    // Start in contact: at 70 % of the largest lateral excursion the case's
    // event reaches at the spring points (0.3 of it in contact at the peak).
    const double e = StopperMaxLateralExcursion(base, points);
    if (e > 0) {
      c0 = 0.7 * e;
      p.range_source += "; fit start 70 % of the case's largest lateral excursion at the "
                        "springs, " + effect_form::Quantity(e, "mm", 3);
      // Deeper and shallower contact as other starts (one simulation each):
      // from 70 % a clearance just under the excursion ended in a local
      // minimum inside contact (scorecard session 6, stoppers s1004: truth
      // 1.114 mm of 1.17 mm, fit 0.848 mm, chi2/n 84.7 against the base's 2.33).
      // Deep in contact the minimum is a narrow well: scorecard session 7,
      // stoppers s1007 (truth 0.658 mm = 0.56 of the excursion), the fit
      // reaches it from 0.60-0.66 mm and not from 0.70 mm (chi2/n 1852, 485,
      // 9.8, 1213 at 0.60, 0.64, 0.66, 0.70 mm), so the starts are 5 % apart
      // 5 % apart from 41 % to 94 % of the excursion (0.7 x 1.05^k, k = -11..6;
      // 17 besides the 70 % start).
      // The same clearances for the stiffness-fitted form, at its soft start
      // (a soft contact's well is narrow too: with soft starts 10 % apart
      // the short household case at 0.82 of its excursion, 2e6, went from a
      // grazing contact to 1.15 mm, 3.6e7, held-out 26.5 -> 8.5).
      for (int k = -11; k <= 6; ++k)
        if (k != 0) form.start_grid.push_back(start_at(0.7 * std::pow(1.05, k) * e));
    }
  }
  p.start = std::clamp(c0, p.lower, p.upper);
  return "";
}

std::string StopperStiffnessText(double k, int digits) {
  return effect_form::QuotedQuantity(k, "N/m^1.5", digits);
}

std::string StopperTable(const std::vector<double>& point, double clearance, double stiffness,
                         int digits, bool inline_table) {
  const std::string kv[] = {"type = \"radial\"",
                            "point = \"" + effect_form::VectorText(point, "mm") + "\"",
                            "axis = [0, 0, 1]",
                            "clearance = " + effect_form::QuotedQuantity(clearance, "mm", digits),
                            "stiffness = " + StopperStiffnessText(stiffness, digits)};
  std::string s;
  for (const auto& x : kv) s += inline_table ? (s.empty() ? "{ " : ", ") + x : x + "\n";
  return inline_table ? s + " }" : "[[stopper]]\n" + s;
}

std::vector<CaseAssignment> AssignStoppers(const CaseFile& base, std::span<const double> x,
                                           bool display) {
  if (base.Exists("stopper[*].clearance")) {
    std::vector<CaseAssignment> a = {
        {"stopper[*].clearance", effect_form::QuotedQuantity(x[0], "mm", display ? 4 : 10),
         /*create=*/false}};
    if (x.size() > 1)
      a.push_back({"stopper[*].stiffness", StopperStiffnessText(x[1], display ? 4 : 10),
                   /*create=*/false});
    return a;
  }
  const double k = x.size() > 1 ? x[1] : kStopperFormStiffness;
  std::string table = "[";
  for (const auto& p : SpringPoints(base))
    table += (table.size() > 1 ? ", " : "") + StopperTable(p, x[0], k, 10, true);
  return {{"stopper", table + "]"}};
}

std::string StopperSnippet(const CaseFile& base, std::span<const double> x) {
  if (base.Exists("stopper[*].clearance"))
    return "[[stopper]] (every one)\nclearance = " + effect_form::QuotedQuantity(x[0], "mm", 4) +
           "\n" + (x.size() > 1 ? "stiffness = " + StopperStiffnessText(x[1], 4) + "\n" : "");
  const double k = x.size() > 1 ? x[1] : kStopperFormStiffness;
  std::string s;
  for (const auto& p : SpringPoints(base)) s += StopperTable(p, x[0], k, 4, false);
  return s;
}

EffectDeclaration DeclareStopper() {
  EffectDeclaration d;
  d.section = "stopper";
  d.array = true;
  d.models = "stopper [[stopper]]: radial or planar clearance, Hunt-Crossley contact";
  d.keys = {{"type", "", "", "\"radial\"", "radial (pin in a coil) or planar"},
            {"point", "m", "", "\"[60, 55, -85] mm\"", "stopper point on the block (B)"},
            {"axis", "1", "[0, 0, 1]", "[0, 0, 1]", "pin axis of a radial stopper (B)"},
            {"normal", "1", "[0, 0, 1]", "", "contact normal of a planar stopper (B)"},
            {"clearance", "m", "", "\"2.5 mm\"", "gap before contact"},
            {"stiffness", "N/m^1.5", "", "\"2e7 N/m^1.5\"", "Hunt-Crossley contact stiffness"},
            {"hunt_crossley_alpha", "s/m", "\"0 s/m\"", "", "Hunt-Crossley damping factor"},
            {"name", "", "\"stopper<i>\"", "", "instance name"}};
  EffectForm f;
  f.name = "stoppers";
  f.group = "stoppers";
  f.description =
      "radial stoppers (pins in the spring coils), Hunt-Crossley 2e7 N/m^1.5; clearance fitted";
  f.order = 40;
  f.parameters = {{"clearance", "mm", 2.5e-3, 2e-4, 5e-3, 3e-4, 5e-3,
                   "pins in household spring coils: 0.3-5 mm"}};
  f.adapt = &AdaptStoppers;
  f.assign = &AssignStoppers;
  f.snippet = &StopperSnippet;
  // The general form: the contact stiffness fitted too (log scale), started
  // soft. One form with both parameters started stiff did not replace the
  // clearance-only one: from the stiff starts it stayed near 2e7 on soft pins
  // (scorecard session 10, stoppers(soft) s1028: truth 0.609 mm at 2e6
  // N/m^1.5, fitted 0.739 mm, 1.72e7, held-out chi2/n 181 -> 35.7), and on
  // stiff ones its two-parameter Levenberg-Marquardt stopped in the curved
  // clearance-stiffness valley above the one-parameter minimum (stoppers
  // s1028: 640 -> 2.51 against 640 -> 1.09). Both forms are offered, one
  // group: the better-supported is accepted and named.
  EffectForm g = f;
  g.name = "stoppers_stiffness";
  g.description =
      "radial stoppers (pins in the spring coils), Hunt-Crossley contact; clearance and contact "
      "stiffness fitted (soft pins)";
  g.parameters.push_back({"stiffness", "N/m^1.5", 0.1 * kStopperFormStiffness, 3e5, 3e8, 1e6,
                          1e8,
                          "Hunt-Crossley contact of a pin in a coil: about 1e6 N/m^1.5 (polymer "
                          "sleeve) to 1e8 N/m^1.5 (bare steel), 2e7 typical",
                          /*log_scale=*/true});
  d.forms = {f, g};
  return d;
}

}  // namespace
SPRUNG_ELEMENT_FACTORY(stopper, MakeStopper)
SPRUNG_ELEMENT_DECLARATION(stopper, DeclareStopper)
}  // namespace sprung
