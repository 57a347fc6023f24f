// Cylinder pressure on the piston (model.md sections 3 and 6).
//   Q_theta += -(p_cyl - p_case) A_p ds/dtheta
// Modes:
//   prescribed: p_cyl(t) from a time series (linear, held beyond its ends);
//   map: p_map(theta) periodic over one revolution with a start-up ramp
//        p = p_case + (p_b - p_case) min(1, N / n_ramp), N = max(0, theta - theta0)/2pi,
//        p_b = w p_map(-|phi|) + (1 - w) p_map(|phi|), w = (1 + tanh(u / 0.01 m/s))/2,
//        phi = theta wrapped to [-pi, pi), u = ds/dtheta Omega (piston speed towards
//        the head). With a pin offset (delta != 0) the branches are taken at the same
//        cylinder volume: p_b = w P_c(s) + (1 - w) P_e(s), P_c / P_e the map on the
//        compression (s rising) and expansion (s falling) half-revolutions.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <vector>

#include "elements/element_util.h"
#include "elements/registry.h"
#include "elements/uniform_table.h"
#include "sprung/case_file.h"
#include "sprung/csv.h"
#include "sprung/errors.h"
#include "sprung/table1d.h"
#include "sprung/constants.h"

namespace sprung {

// Thermo mode: ideal-gas cylinder with valves and a plenum (gas_thermo.cpp).
std::unique_ptr<ForceElement> MakeGasThermo(const CaseNode& node, const ElementBuildContext& ctx);

namespace {

using sprung::kPi;

double WrapPi(double theta) {
  // floor rather than fmod: fmod's exact reduction costs ~100 instructions,
  // 3 % of a right-hand side; the difference is rounding (1e-14 rad at 300 rad).
  // A product with 1 / (2 pi) rather than a division (latency; rounding).
  constexpr double kInvTwoPi = 1.0 / (2.0 * kPi);
  const double a = theta + kPi;
  double phi = a - 2.0 * kPi * std::floor(a * kInvTwoPi);
  if (phi >= 2.0 * kPi) phi -= 2.0 * kPi;
  if (phi < 0) phi += 2.0 * kPi;
  return phi - kPi;
}

// Corners of a periodic, linearly interpolated map p(theta) (knots in rad over
// [-pi, pi], last = first): knots whose slope jump exceeds the smaller of the
// two neighbouring knots' jumps by more than kGasMapCornerFraction of the map's
// largest slope, i.e. a corner rather than the curvature of a smooth stretch
// (whose jumps vary smoothly from knot to knot). Both knots of a valve event
// that falls between two knots are kept: a step ending on one and straddling
// the other 0.5 deg further was still rejected several times in a row
// (bench/README.md). Household map (0.5 deg knots): -30.5, -30 deg (discharge
// valve opens), 0, 0.5 deg (the flat discharge ends, re-expansion), 50.5,
// 51 deg (suction valve opens).
constexpr double kGasMapCornerFraction = 0.01;

std::vector<double> GasMapCornerAngles(const Table1D& map) {
  const std::vector<double>& x = map.x();
  const std::vector<double>& y = map.y();
  const int m = static_cast<int>(x.size()) - 1;  // intervals; knot m == knot 0
  std::vector<double> corners;
  if (m < 3) return corners;
  std::vector<double> slope(m), jump(m);
  double max_slope = 0.0;
  for (int i = 0; i < m; ++i) {
    slope[i] = (y[i + 1] - y[i]) / (x[i + 1] - x[i]);
    max_slope = std::max(max_slope, std::abs(slope[i]));
  }
  for (int i = 0; i < m; ++i) jump[i] = std::abs(slope[i] - slope[(i + m - 1) % m]);
  std::vector<double> excess(m);
  for (int i = 0; i < m; ++i)
    excess[i] = jump[i] - std::min(jump[(i + m - 1) % m], jump[(i + 1) % m]);
  const double threshold = kGasMapCornerFraction * max_slope;
  for (int i = 0; i < m; ++i)
    if (excess[i] > threshold) corners.push_back(x[i]);
  return corners;
}

class GasPressure final : public ForceElement {
 public:
  struct Params {
    bool map = true;
    double p_case = 0.0, n_ramp = 0.0, theta0 = -kPi, area = 0.0;
    bool offset = false;
    Table1D p_map;                  // Pa against crank angle (rad), periodic
    Table1D p_comp, p_exp;          // Pa against s (m), for a pin offset
    Table1D p_time;                 // Pa against time (s)
    SliderCrankGeometry sc;
  };
  explicit GasPressure(Params p)
      : ForceElement("gas", "gas"),
        p_(std::move(p)),
        map_(p_.p_map, detail::UniformTable::Mode::kPeriodic),
        inv_ramp_angle_(p_.n_ramp > 0 ? 1.0 / (2.0 * kPi * p_.n_ramp) : 0.0) {
    // The map's corners are corners of p(theta) (each half-revolution reads
    // its own branch); not with a pin offset (branches against s).
    if (p_.map && !p_.offset) kinks_ = GasMapCornerAngles(p_.p_map);
    DeclareOutput("gas.p_cyl", "Pa", OutputRole::kCylinderPressure);
    DeclareOutput("gas.torque", "N m");
  }

  double Pressure(const Kinematics& k) const {
    if (!p_.map) return p_.p_time(k.t);
    const double u = k.sc.ds * k.Omega;
    const double w = 0.5 * (1.0 + detail::SaturatingTanh(u * 100.0));  // u / (0.01 m/s)
    double pb;
    if (!p_.offset) {
      const double aphi = std::abs(WrapPi(k.theta));
      // Away from TDC and BDC (|u| > 0.19 m/s) tanh is exactly +-1 and the
      // other branch's weight exactly 0: skip its lookup (same value, bit for
      // bit, since the map is finite).
      if (w == 1.0)
        pb = map_(-aphi);
      else if (w == 0.0)
        pb = map_(aphi);
      else
        pb = w * map_(-aphi) + (1.0 - w) * map_(aphi);
    } else {
      pb = w * p_.p_comp(k.sc.s) + (1.0 - w) * p_.p_exp(k.sc.s);
    }
    // N / n_ramp = max(0, theta - theta0) / (2 pi n_ramp), by a product with
    // the reciprocal built once (two divisions per right-hand side before).
    const double ramp =
        p_.n_ramp > 0 ? std::min(1.0, std::max(0.0, k.theta - p_.theta0) * inv_ramp_angle_) : 1.0;
    return p_.p_case + (pb - p_.p_case) * ramp;
  }

 private:
  void DoAddForces(const ElementContext& ctx, std::span<const double>, ForceAccumulator& f,
                   std::span<double>) const override {
    f.AddCrankTorque(-(Pressure(ctx.k) - p_.p_case) * p_.area * ctx.k.sc.ds);
  }
  void DoOutputs(const ElementContext& ctx, std::span<const double>,
                 std::span<double> out) const override {
    const double p = Pressure(ctx.k);
    out[0] = p;
    out[1] = -(p - p_.p_case) * p_.area * ctx.k.sc.ds;
  }
  std::vector<double> DoCrankAngleKinks() const override { return kinks_; }
  std::string DoDescribe() const override {
    std::ostringstream os;
    os << "cylinder pressure, " << (p_.map ? "map" : "time series") << " mode, p_case = "
       << p_.p_case << " Pa";
    if (p_.map) os << ", ramp over " << p_.n_ramp << " revolutions";
    return os.str();
  }
  Params p_;
  detail::UniformTable map_;  // O(1) lookup in p_.p_map
  double inv_ramp_angle_;      // 1 / (2 pi n_ramp), 1/rad (0 without a ramp)
  std::vector<double> kinks_;  // rad, the map's corners (GasMapCornerAngles)
};

// Branch tables of the map against piston position, for a pin offset.
void BuildOffsetBranches(GasPressure::Params& p) {
  const int n = 7200;
  double s_min = 1e300, s_max = -1e300, th_min = 0, th_max = 0;
  for (int i = 0; i < n; ++i) {
    const double th = -kPi + 2.0 * kPi * i / n;
    const double s = EvalSliderCrank(p.sc, th).s;
    if (s < s_min) { s_min = s; th_min = th; }
    if (s > s_max) { s_max = s; th_max = th; }
  }
  // Compression: theta from BDC (s_min) up to TDC (s_max), s increasing.
  double th_end = th_max;
  while (th_end <= th_min) th_end += 2.0 * kPi;
  std::vector<double> sc, pc, se, pe;
  const int m = 1440;
  for (int i = 0; i <= m; ++i) {
    const double th = th_min + (th_end - th_min) * i / m;
    const double s = EvalSliderCrank(p.sc, th).s;
    if (!sc.empty() && s <= sc.back()) continue;
    sc.push_back(s);
    pc.push_back(p.p_map(WrapPi(th)));
  }
  double th_e = th_min;
  while (th_e <= th_max) th_e += 2.0 * kPi;
  for (int i = 0; i <= m; ++i) {
    const double th = th_e - (th_e - th_max) * i / m;  // from BDC back to TDC: s increasing
    const double s = EvalSliderCrank(p.sc, th).s;
    if (!se.empty() && s <= se.back()) continue;
    se.push_back(s);
    pe.push_back(p.p_map(WrapPi(th)));
  }
  p.p_comp = Table1D(sc, pc, Table1D::Extrapolation::kClamp, "compression branch");
  p.p_exp = Table1D(se, pe, Table1D::Extrapolation::kClamp, "expansion branch");
}

std::unique_ptr<ForceElement> MakeGas(const CaseNode& node, int, const ElementBuildContext& ctx) {
  GasPressure::Params p;
  const std::string mode = node.Choice("mode", {"map", "prescribed", "thermo", "measured"});
  if (mode == "thermo") return MakeGasThermo(node, ctx);
  p.p_case = node.ScalarInRange("p_case", "Pa", 0.0, 1e8);
  p.theta0 = ctx.simulation.theta0;
  p.area = ctx.parts.slider_crank.PistonArea();
  p.sc = ctx.parts.slider_crank;
  // Descriptive keys of how a map was made (kept for the report).
  for (const char* key : {"p_suction", "p_discharge"}) node.Scalar(key, "Pa", 0.0);
  node.Scalar("polytropic_exponent", "1", 1.0);
  node.Scalar("clearance_fraction", "1", 0.0);
  if (mode == "map") {
    p.map = true;
    p.n_ramp = node.ScalarInRange("n_ramp", "1", 0.0, 1000.0, 0.0);
    const auto path = node.Path("map");
    const CsvTable t = ReadCsv(path);
    std::vector<double> angle = detail::ColumnInSi(t, "crank_angle", "rad");
    std::vector<double> pressure = detail::ColumnInSi(t, "pressure", "Pa");
    const double span = angle.back() - angle.front();
    if (std::abs(span - 2.0 * kPi) > 1e-6)
      throw InputError(path.string() + ": the pressure map must cover one revolution " +
                       "(-180..180 deg), it covers " + std::to_string(span * 180 / kPi) + " deg");
    if (std::abs(angle.front() + kPi) > 1e-6)
      throw InputError(path.string() + ": the pressure map must start at -180 deg");
    for (std::size_t i = 0; i < pressure.size(); ++i)
      if (!(pressure[i] > 0))
        throw InputError(path.string() + ":" + std::to_string(t.line_of_row[i]) +
                         ": pressure must be positive (absolute), got " +
                         std::to_string(pressure[i]) + " Pa");
    p.p_map = Table1D(std::move(angle), std::move(pressure), Table1D::Extrapolation::kPeriodic,
                      path.string() + " (crank_angle)");
    p.offset = std::abs(p.sc.pin_offset) > 0.0;
    if (p.offset) BuildOffsetBranches(p);
  } else if (mode == "measured") {
    // p_cyl(t) from a test-bench file (model.md section 9): the column
    // cylinder_pressure_<unit> (e.g. _bar, absolute) against time_s from motor
    // on, t = t_on + time_offset + time_s; rows with a missing value skipped.
    // The file defaults to [drive] file (the prescribed drive's measurement).
    p.map = false;
    // The map mode's keys are ignored here, so that switching a case to the
    // measured pressure is one key (mode).
    if (node.Has("map")) node.String("map");
    node.Scalar("n_ramp", "1", 0.0);
    std::filesystem::path path;
    double offset = 0.0;
    if (node.Has("file")) {
      path = node.Path("file");
    } else if (auto d = ctx.root.OptionalTable("drive"); d && d->Has("file")) {
      path = d->Path("file");
      offset = d->Scalar("time_offset", "s", 0.0);
    } else {
      node.Fail("file", "a test-bench file with time_s and cylinder_pressure_bar (or a [drive] "
                        "file to take it from)");
    }
    offset = node.ScalarInRange("time_offset", "s", -1e4, 1e4, offset);
    CsvReadOptions ro;
    ro.allow_missing = true;
    ro.required_columns = {"time_s"};
    const CsvTable t = ReadCsv(path, ro);
    const std::vector<double>& time = t.Column("time_s");
    const std::vector<double> pressure = detail::ColumnInSi(t, "cylinder_pressure", "Pa");
    std::vector<double> tt, pp;
    for (std::size_t i = 0; i < t.rows(); ++i) {
      if (!std::isfinite(time[i]) || !std::isfinite(pressure[i])) continue;
      if (!(pressure[i] > 0))
        throw InputError(path.string() + ":" + std::to_string(t.line_of_row[i]) +
                         ": cylinder pressure must be positive (absolute), got " +
                         std::to_string(pressure[i]) + " Pa");
      tt.push_back(ctx.simulation.t_on + offset + time[i]);
      pp.push_back(pressure[i]);
    }
    if (tt.size() < 2)
      throw InputError(path.string() + ": fewer than 2 samples with both time_s and a cylinder "
                       "pressure");
    p.p_time = Table1D(std::move(tt), std::move(pp), Table1D::Extrapolation::kClamp,
                       path.string() + " (time_s)");
  } else {
    p.map = false;
    const auto path = node.Path("file");
    const CsvTable t = ReadCsv(path);
    std::vector<double> time = detail::ColumnInSi(t, "time", "s");
    std::vector<double> pressure = detail::ColumnInSi(t, "pressure", "Pa");
    p.p_time = Table1D(std::move(time), std::move(pressure), Table1D::Extrapolation::kClamp,
                       path.string() + " (time)");
  }
  node.CheckAllKeysUsed();
  return std::make_unique<GasPressure>(std::move(p));
}

// Declaration: what it models, its keys, its fit forms (sprung/effect_form.h).
EffectDeclaration DeclareGas() {
  EffectDeclaration d;
  d.section = "gas";
  d.models =
      "cylinder pressure on the piston: prescribed time series, indicator-diagram map, or thermo "
      "(ideal-gas cylinder, valves, plenum)";
  d.keys = {{"mode", "", "", "\"map\"", "map, prescribed, thermo or measured"},
            {"p_case", "Pa", "", "\"0.63 bar\"", "shell (crankcase) pressure behind the piston"},
            {"map", "", "", "\"pmap_household.csv\"",
             "map mode: CSV of crank angle and cylinder pressure (relative to the case file)"},
            {"n_ramp", "1", "0", "5", "map mode: revolutions over which the pressure ramps in"},
            {"file", "", "", "", "prescribed/measured mode: time series of cylinder pressure"},
            {"time_offset", "s", "\"0 s\"", "", "prescribed mode: time shift of the series"},
            {"refrigerant", "", "\"R600a\"", "", "thermo mode: the gas (docs/thermo.md for the rest)"}};
  return d;
}

}  // namespace
SPRUNG_ELEMENT_FACTORY(gas, MakeGas)
SPRUNG_ELEMENT_DECLARATION(gas, DeclareGas)
}  // namespace sprung
