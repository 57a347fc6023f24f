#include "sprung/validate/candidates.h"

#include <cmath>
#include <numbers>
#include <sstream>

#include "sprung/errors.h"
#include "sprung/units.h"

#include "format.h"

namespace sprung::validate {

namespace {

constexpr double kPi = std::numbers::pi;

std::string Num(double v, int digits = 10) { return internal::Fmt(v, digits); }

std::string Quoted(const std::string& s) { return "\"" + s + "\""; }

// "<value in unit> <unit>" (unit "1" or "" -> the bare number).
std::string QuantityText(double si, const std::string& unit, int digits = 10) {
  if (unit.empty() || unit == "1") return Num(si, digits);
  return Num(FromSi(si, unit), digits) + " " + unit;
}

void SetSi(CaseFile& f, const std::string& path, double si, const std::string& unit,
           bool create = true) {
  f.Set(path, Quoted(QuantityText(si, unit)), create);
}

std::string VectorText(const std::vector<double>& si, const std::string& unit) {
  std::ostringstream os;
  os.precision(10);
  os << "[";
  for (std::size_t i = 0; i < si.size(); ++i) os << (i ? ", " : "") << FromSi(si[i], unit);
  os << "] " << unit;
  return os.str();
}

std::vector<double> GetSi(const CaseFile& f, const std::string& path, const std::string& unit) {
  return ParseQuantity(f.Get(path), unit).si_values;
}

bool Enabled(const CaseFile& f, const std::string& section) {
  if (!f.Exists(section)) return false;
  if (!f.Exists(section + ".enabled")) return true;
  return f.Get(section + ".enabled") == "true";
}

CandidateParameter P(std::string name, std::string unit, double start, double lo, double hi,
                     double plo, double phi) {
  return {std::move(name), std::move(unit), start, lo, hi, plo, phi};
}

// Amplitude and phase of the Cartesian pair (a cos phi, a sin phi).
std::vector<std::pair<std::string, std::string>> Polar(const std::vector<double>& x,
                                                       const std::string& what,
                                                       const std::string& unit) {
  const double a = std::hypot(x[0], x[1]);
  const double ph = std::atan2(x[1], x[0]) * 180 / kPi;
  return {{what, FormatInUnit(a, unit)}, {"phase", Num(ph, 4) + " deg"}};
}

}  // namespace

std::string FormatInUnit(double value_si, const std::string& unit, int digits) {
  return QuantityText(value_si, unit, digits);
}

std::vector<Candidate> BuiltinCandidates(const CaseFile& base, std::vector<std::string>* notes) {
  auto note = [&](const std::string& s) {
    if (notes) notes->push_back(s);
  };
  std::vector<Candidate> lib;
  const std::vector<double> cg =
      base.Exists("block.cg") ? GetSi(base, "block.cg", "m") : std::vector<double>{0, 0, 0};

  // 1. Discharge tube stiffness (isotropic translational k).
  {
    Candidate c;
    c.name = "tube_stiffness";
    c.section = "discharge_tube";
    c.description =
        "discharge tube stiffness at the tube port: translational k (isotropic) and rotational k_r";
    const bool on = Enabled(base, "discharge_tube");
    std::vector<double> point = cg;
    if (base.Exists("discharge_tube.point")) point = GetSi(base, "discharge_tube.point", "m");
    double k0 = 0;
    if (on && base.Exists("discharge_tube.k_translational")) {
      const auto k = GetSi(base, "discharge_tube.k_translational", "N/m");
      for (double v : k) k0 += v / static_cast<double>(k.size());
      c.refit = true;
    }
    double kr0 = 0;
    if (on && base.Exists("discharge_tube.k_rotational")) {
      const auto k = GetSi(base, "discharge_tube.k_rotational", "N m/rad");
      for (double v : k) kr0 += v / static_cast<double>(k.size());
      c.refit = true;
    }
    // Ranges: a household tube is 1-3 kN/m and about 0.5 N m/rad (the
    // household case); a case value widens them (3x bounds, 2x plausible).
    c.parameters = {
        P("k_translational", "N/m", k0, 0, std::max(1e4, 3 * k0), 0, std::max(5e3, 2 * k0)),
        P("k_rotational", "N m/rad", kr0, 0, std::max(5.0, 3 * kr0), 0, std::max(2.0, 2 * kr0))};
    const bool had_section = base.Exists("discharge_tube");
    const bool had_enabled = base.Exists("discharge_tube.enabled");
    const bool had_point = base.Exists("discharge_tube.point");
    c.apply = [=](CaseFile& f, const std::vector<double>& x) {
      if (had_enabled) f.Set("discharge_tube.enabled", "true");
      if (!had_point) f.Set("discharge_tube.point", Quoted(VectorText(point, "mm")), true);
      SetSi(f, "discharge_tube.k_translational", x[0], "N/m");
      SetSi(f, "discharge_tube.k_rotational", x[1], "N m/rad");
    };
    c.snippet = [=](const std::vector<double>& x) {
      std::string s = "[discharge_tube]\n";
      if (had_section && had_enabled) s += "enabled = true\n";
      if (!had_point) s += "point = \"" + VectorText(point, "mm") + "\"\n";
      return s + "k_translational = \"" + QuantityText(x[0], "N/m", 4) + "\"\nk_rotational = \"" +
             QuantityText(x[1], "N m/rad", 4) + "\"\n";
    };
    lib.push_back(c);
  }

  // 2. Spring lateral stiffness (shared law).
  {
    Candidate c;
    c.name = "spring_lateral_stiffness";
    c.section = "spring_law";
    c.description = "lateral (shear) stiffness of the helical springs, linear law in [spring_law]";
    double k0 = 0;
    bool linear = true;
    if (base.Exists("spring_law.lateral.type")) {
      linear = base.Get("spring_law.lateral.type") == "linear";
      if (linear && base.Exists("spring_law.lateral.k"))
        k0 = GetSi(base, "spring_law.lateral.k", "N/m")[0];
      c.refit = true;
    }
    if (!linear) {
      note("spring_lateral_stiffness left out: the lateral law is not linear");
    } else {
      c.parameters = {P("k", "N/m", k0, 0, std::max(2e4, 3 * k0), 0, std::max(1.5e4, 2 * k0))};
      const bool exists = base.Exists("spring_law.lateral");
      c.apply = [=](CaseFile& f, const std::vector<double>& x) {
        if (exists)
          SetSi(f, "spring_law.lateral.k", x[0], "N/m");
        else
          f.Set("spring_law.lateral",
                "{ type = \"linear\", k = \"" + QuantityText(x[0], "N/m") + "\" }", true);
      };
      c.snippet = [](const std::vector<double>& x) {
        return "[spring_law]\nlateral = { type = \"linear\", k = \"" +
               QuantityText(x[0], "N/m", 4) + "\" }\n";
      };
      lib.push_back(c);
    }
  }

  // 3. Spring stiffening: exponential axial law k(x) = k0 (kB/k0)^|x/xB|.
  if (base.Exists("spring_law.axial.type") && base.Get("spring_law.axial.type") == "linear" &&
      base.Exists("spring_law.axial.k")) {
    Candidate c;
    c.name = "spring_stiffening";
    c.section = "spring_law";
    c.description =
        "progressive springs: exponential axial law, stiffness ratio kB/k0 at xB = 5 mm";
    const double k0 = GetSi(base, "spring_law.axial.k", "N/m")[0];
    c.parameters = {P("kB_over_k0", "1", 1.0, 1.0, 10.0, 1.0, 5.0)};
    const auto law = [k0](double r) {
      return "{ type = \"exponential\", k0 = \"" + QuantityText(k0, "N/m") + "\", kB = \"" +
             QuantityText(k0 * r, "N/m") + "\", xB = \"5 mm\" }";
    };
    c.apply = [=](CaseFile& f, const std::vector<double>& x) {
      if (x[0] > 1.0 + 1e-12) f.Set("spring_law.axial", law(x[0]));
    };
    c.snippet = [=](const std::vector<double>& x) {
      return "[spring_law]\naxial = " + law(x[0]) + "\n";
    };
    lib.push_back(c);
  } else {
    note("spring_stiffening left out: the axial spring law is not a linear [spring_law] axial law");
  }

  // 4. Stoppers: radial pins in the spring coils (clearance fitted).
  {
    Candidate c;
    c.name = "stoppers";
    c.section = "stopper";
    c.description =
        "radial stoppers (pins in the spring coils), Hunt-Crossley 2e7 N/m^1.5; clearance fitted";
    std::vector<std::vector<double>> points;
    for (int i = 0; i < 16 && base.Exists("spring[" + std::to_string(i) + "].point"); ++i)
      points.push_back(GetSi(base, "spring[" + std::to_string(i) + "].point", "m"));
    const bool exists = base.Exists("stopper[*].clearance");
    c.refit = exists;
    double c0 = 2.5e-3;
    if (exists) c0 = GetSi(base, "stopper[0].clearance", "m")[0];
    c.parameters = {P("clearance", "mm", std::clamp(c0, 2e-4, 5e-3), 2e-4, 5e-3, 3e-4, 5e-3)};
    auto table = [points](double cl) {
      std::string s = "[";
      for (std::size_t i = 0; i < points.size(); ++i)
        s += std::string(i ? ", " : "") + "{ type = \"radial\", point = \"" +
             VectorText(points[i], "mm") + "\", axis = [0, 0, 1], clearance = \"" +
             QuantityText(cl, "mm") + "\", stiffness = \"2e7 N/m^1.5\" }";
      return s + "]";
    };
    if (!exists && points.empty()) {
      note("stoppers left out: no [[spring]] points to place them at");
    } else {
      c.apply = [=](CaseFile& f, const std::vector<double>& x) {
        if (exists)
          SetSi(f, "stopper[*].clearance", x[0], "mm", false);
        else
          f.Set("stopper", table(x[0]), true);
      };
      c.snippet = [=](const std::vector<double>& x) {
        if (exists)
          return "[[stopper]] (every one)\nclearance = \"" + QuantityText(x[0], "mm", 4) + "\"\n";
        std::string s;
        for (const auto& p : points)
          s += "[[stopper]]\ntype = \"radial\"\npoint = \"" + VectorText(p, "mm") +
               "\"\naxis = [0, 0, 1]\nclearance = \"" + QuantityText(x[0], "mm", 4) +
               "\"\nstiffness = \"2e7 N/m^1.5\"\n";
        return s;
      };
      lib.push_back(c);
    }
  }

  // 5. Bearing friction: viscous and Coulomb torque on the crank.
  {
    Candidate c;
    c.name = "bearing_friction";
    c.section = "friction";
    c.description = "bearing friction on the crank: viscous c_v and Coulomb T_c";
    double cv = 0, tc = 0;
    if (Enabled(base, "friction")) {
      if (base.Exists("friction.viscous")) cv = GetSi(base, "friction.viscous", "N m s/rad")[0];
      if (base.Exists("friction.coulomb")) tc = GetSi(base, "friction.coulomb", "N m")[0];
      c.refit = cv > 0 || tc > 0;
    }
    c.parameters = {
        P("viscous", "N m s/rad", cv, 0, std::max(2e-3, 3 * cv), 0, std::max(1.5e-3, 2 * cv)),
        P("coulomb", "N m", tc, 0, std::max(0.05, 3 * tc), 0, std::max(0.04, 2 * tc))};
    const bool had_enabled = base.Exists("friction.enabled");
    c.apply = [=](CaseFile& f, const std::vector<double>& x) {
      if (had_enabled) f.Set("friction.enabled", "true");
      SetSi(f, "friction.viscous", x[0], "N m s/rad");
      SetSi(f, "friction.coulomb", x[1], "N m");
    };
    c.snippet = [](const std::vector<double>& x) {
      return "[friction]\nviscous = \"" + QuantityText(x[0], "N m s/rad", 4) + "\"\ncoulomb = \"" +
             QuantityText(x[1], "N m", 4) + "\"\n";
    };
    lib.push_back(c);
  }

  // 6. Motor double-line-frequency torque pulsation (Cartesian amplitude pair).
  if (!Enabled(base, "motor_pulsation")) {
    Candidate c;
    c.name = "motor_pulsation";
    c.section = "motor_pulsation";
    c.description =
        "single-phase motor torque pulsation a T_m cos(4 pi f_line t + phase); fitted as a cos, a "
        "sin";
    c.parameters = {P("a_cos", "1", 0, -0.5, 0.5, -0.4, 0.4),
                    P("a_sin", "1", 0, -0.5, 0.5, -0.4, 0.4)};
    const bool had = base.Exists("motor_pulsation");
    c.apply = [=](CaseFile& f, const std::vector<double>& x) {
      if (had && f.Exists("motor_pulsation.enabled")) f.Set("motor_pulsation.enabled", "true");
      f.Set("motor_pulsation.amplitude", Num(std::hypot(x[0], x[1]), 12), true);
      f.Set("motor_pulsation.phase", Quoted(Num(std::atan2(x[1], x[0]), 12) + " rad"), true);
    };
    c.snippet = [](const std::vector<double>& x) {
      return "[motor_pulsation]\namplitude = " + Num(std::hypot(x[0], x[1]), 4) + "\nphase = \"" +
             Num(std::atan2(x[1], x[0]) * 180 / kPi, 4) + " deg\"\n";
    };
    c.derived = [](const std::vector<double>& x) { return Polar(x, "amplitude", "1"); };
    c.joint_plausibility = [](const std::vector<double>& x) {
      return std::hypot(x[0], x[1]) > 0.4 ? std::string("amplitude above 0.4 of the curve torque")
                                          : std::string();
    };
    c.group = "motor_pulsation";
    lib.push_back(c);
    // The same pulsation with a constant amplitude A in N m while the motor
    // is on (key torque_amplitude): the better-supported form wins.
    Candidate a = c;
    a.name = "motor_pulsation_absolute";
    a.description =
        "motor torque pulsation of constant amplitude A (N m) while the motor is on, A cos(4 pi "
        "f_line t + phase); fitted as A cos, A sin";
    a.parameters = {P("A_cos", "N m", 0, -0.5, 0.5, -0.3, 0.3),
                    P("A_sin", "N m", 0, -0.5, 0.5, -0.3, 0.3)};
    a.apply = [=](CaseFile& f, const std::vector<double>& x) {
      if (had && f.Exists("motor_pulsation.enabled")) f.Set("motor_pulsation.enabled", "true");
      f.Set("motor_pulsation.amplitude", "0", true);
      SetSi(f, "motor_pulsation.torque_amplitude", std::hypot(x[0], x[1]), "N m");
      f.Set("motor_pulsation.phase", Quoted(Num(std::atan2(x[1], x[0]), 12) + " rad"), true);
    };
    a.snippet = [](const std::vector<double>& x) {
      return "[motor_pulsation]\ntorque_amplitude = \"" +
             QuantityText(std::hypot(x[0], x[1]), "N m", 4) + "\"\nphase = \"" +
             Num(std::atan2(x[1], x[0]) * 180 / kPi, 4) + " deg\"\n";
    };
    a.derived = [](const std::vector<double>& x) { return Polar(x, "torque_amplitude", "N m"); };
    // A household motor's curve torque is 0.3-1 N m near its operating speed.
    a.joint_plausibility = [](const std::vector<double>& x) {
      return std::hypot(x[0], x[1]) > 0.3 ? std::string("amplitude above 0.3 N m") : std::string();
    };
    lib.push_back(a);
  } else {
    note("motor_pulsation left out: already on in the case");
  }

  // 7. Motor torque lag at switch-on.
  {
    Candidate c;
    c.name = "motor_torque_lag";
    c.section = "motor_buildup";
    c.description = "electrical torque build-up at switch-on, time constant tau";
    double tau = 1e-6;
    if (Enabled(base, "motor_buildup") && base.Exists("motor_buildup.time_constant")) {
      tau = GetSi(base, "motor_buildup.time_constant", "s")[0];
      c.refit = true;
    }
    c.parameters = {P("time_constant", "s", std::clamp(tau, 1e-6, 0.1), 1e-6, 0.1, 1e-6, 0.05)};
    const bool had_enabled = base.Exists("motor_buildup.enabled");
    c.apply = [=](CaseFile& f, const std::vector<double>& x) {
      if (had_enabled) f.Set("motor_buildup.enabled", "true");
      SetSi(f, "motor_buildup.time_constant", x[0], "s");
    };
    c.snippet = [](const std::vector<double>& x) {
      return "[motor_buildup]\ntime_constant = \"" + QuantityText(x[0], "ms", 4) + "\"\n";
    };
    lib.push_back(c);
  }

  // 8. Crank unbalance (Cartesian pair of m e).
  if (!Enabled(base, "crank_unbalance")) {
    Candidate c;
    c.name = "crank_unbalance";
    c.section = "crank_unbalance";
    c.description =
        "extra static unbalance m e on the crank at angle phase from the pin; fitted as m e cos, m "
        "e sin";
    c.parameters = {P("me_cos", "kg m", 0, -1e-3, 1e-3, -5e-4, 5e-4),
                    P("me_sin", "kg m", 0, -1e-3, 1e-3, -5e-4, 5e-4)};
    const bool had_enabled = base.Exists("crank_unbalance.enabled");
    c.apply = [=](CaseFile& f, const std::vector<double>& x) {
      if (had_enabled) f.Set("crank_unbalance.enabled", "true");
      SetSi(f, "crank_unbalance.mass_radius", std::hypot(x[0], x[1]), "kg m");
      f.Set("crank_unbalance.phase", Quoted(Num(std::atan2(x[1], x[0]), 12) + " rad"), true);
    };
    c.snippet = [](const std::vector<double>& x) {
      return "[crank_unbalance]\nmass_radius = \"" +
             QuantityText(std::hypot(x[0], x[1]), "g mm", 4) + "\"\nphase = \"" +
             Num(std::atan2(x[1], x[0]) * 180 / kPi, 4) + " deg\"\n";
    };
    c.derived = [](const std::vector<double>& x) { return Polar(x, "mass_radius", "g mm"); };
    c.joint_plausibility = [](const std::vector<double>& x) {
      return std::hypot(x[0], x[1]) > 5e-4 ? std::string("m e above 500 g mm") : std::string();
    };
    lib.push_back(c);
  } else {
    note("crank_unbalance left out: already on in the case");
  }

  // 9. Oil damping of the block (at the block CG).
  {
    Candidate c;
    c.name = "oil_damping";
    c.section = "oil_damping";
    c.description =
        "viscous damping of the block by the oil sump: -c v at the block CG and -c_r omega";
    double c0 = 0;
    std::vector<double> point = cg;
    const bool on = Enabled(base, "oil_damping");
    if (on) {
      c0 = GetSi(base, "oil_damping.c", "N s/m")[0];
      point = GetSi(base, "oil_damping.point", "m");
      c.refit = true;
    }
    double cr0 = 0;
    if (on && base.Exists("oil_damping.c_rotational"))
      cr0 = GetSi(base, "oil_damping.c_rotational", "N m s/rad")[0];
    // c = 20 N s/m acting 5 cm from the axes is 0.05 N m s/rad: the
    // rotational range follows from the translational one and the block size.
    c.parameters = {
        P("c", "N s/m", c0, 0, std::max(100.0, 3 * c0), 0, std::max(60.0, 2 * c0)),
        P("c_rotational", "N m s/rad", cr0, 0, std::max(0.5, 3 * cr0), 0, std::max(0.3, 2 * cr0))};
    const bool had_enabled = base.Exists("oil_damping.enabled");
    c.apply = [=](CaseFile& f, const std::vector<double>& x) {
      if (had_enabled) f.Set("oil_damping.enabled", "true");
      if (!on) f.Set("oil_damping.point", Quoted(VectorText(point, "mm")), true);
      SetSi(f, "oil_damping.c", x[0], "N s/m");
      SetSi(f, "oil_damping.c_rotational", x[1], "N m s/rad");
    };
    c.snippet = [=](const std::vector<double>& x) {
      return "[oil_damping]\npoint = \"" + VectorText(point, "mm") + "\"\nc = \"" +
             QuantityText(x[0], "N s/m", 4) + "\"\nc_rotational = \"" +
             QuantityText(x[1], "N m s/rad", 4) + "\"\n";
    };
    lib.push_back(c);
  }

  // 10. Sensor position error: offset of the accelerometer from its nominal point.
  {
    Candidate c;
    c.name = "sensor_position";
    c.section = "sensor";
    c.description = "accelerometer position error: offset (dx, dy, dz) from the nominal point in B";
    const std::vector<double> p0 = base.Exists("sensor.point") ? GetSi(base, "sensor.point", "m")
                                                               : std::vector<double>{0, 0, 0};
    for (const char* n : {"dx", "dy", "dz"})
      c.parameters.push_back(P(n, "mm", 0, -0.01, 0.01, -0.005, 0.005));
    c.apply = [=](CaseFile& f, const std::vector<double>& x) {
      const std::vector<double> p = {p0[0] + x[0], p0[1] + x[1], p0[2] + x[2]};
      f.Set("sensor.point", Quoted(VectorText(p, "mm")), true);
    };
    c.snippet = [=](const std::vector<double>& x) {
      const std::vector<double> p = {p0[0] + x[0], p0[1] + x[1], p0[2] + x[2]};
      return "[sensor]\npoint = \"" + VectorText(p, "mm") + "\"   # was " + VectorText(p0, "mm") +
             "\n";
    };
    lib.push_back(c);
  }

  // 11. Sensor orientation error: the accelerometer axes tilted against B.
  {
    Candidate c;
    c.name = "sensor_orientation";
    c.section = "sensor";
    c.description =
        "accelerometer mounting error: rotation (rx, ry, rz) of its axes against the block's";
    const std::vector<double> o0 = base.Exists("sensor.orientation")
                                       ? GetSi(base, "sensor.orientation", "rad")
                                       : std::vector<double>{0, 0, 0};
    c.refit = base.Exists("sensor.orientation");
    // A sensor glued or screwed by hand sits within a few degrees.
    for (std::size_t i = 0; i < 3; ++i)
      c.parameters.push_back(P(std::string("r") + "xyz"[i], "deg", o0[i], o0[i] - 0.2,
                               o0[i] + 0.2, o0[i] - 0.1, o0[i] + 0.1));
    c.apply = [](CaseFile& f, const std::vector<double>& x) {
      f.Set("sensor.orientation", Quoted(VectorText(x, "deg")), true);
    };
    c.snippet = [](const std::vector<double>& x) {
      return "[sensor]\norientation = \"" + VectorText(x, "deg") + "\"\n";
    };
    lib.push_back(c);
  }

  // Placebos: non-physical controls.
  auto placebo_force = [&](const std::string& name, const std::string& dir, int seed) {
    Candidate c;
    c.name = name;
    c.section = "placebo_force";
    c.placebo = true;
    c.description = "PLACEBO: seeded band-limited random force on the block along " + dir;
    c.parameters = {P("amplitude", "N", 0, -20, 20, -20, 20)};
    c.apply = [=](CaseFile& f, const std::vector<double>& x) {
      SetSi(f, "placebo_force.amplitude", x[0], "N");
      f.Set("placebo_force.direction", dir, true);
      f.Set("placebo_force.seed", std::to_string(seed), true);
    };
    c.snippet = [](const std::vector<double>&) { return std::string("(placebo: do not add)\n"); };
    lib.push_back(c);
  };
  placebo_force("placebo_force_y", "[0, 1, 0]", 1);
  placebo_force("placebo_force_x", "[1, 0, 0]", 7);
  {
    Candidate c;
    c.name = "placebo_drift";
    c.section = "placebo_drift";
    c.placebo = true;
    c.description = "PLACEBO: force on the block growing linearly in time along z";
    c.parameters = {P("amplitude", "N/s", 0, -20, 20, -20, 20)};
    c.apply = [](CaseFile& f, const std::vector<double>& x) {
      SetSi(f, "placebo_drift.amplitude", x[0], "N/s");
      f.Set("placebo_drift.direction", "[0, 0, 1]", true);
    };
    c.snippet = [](const std::vector<double>&) { return std::string("(placebo: do not add)\n"); };
    lib.push_back(c);
  }
  return lib;
}

std::vector<Candidate> SelectCandidates(const std::vector<Candidate>& library,
                                        const std::vector<std::string>& names) {
  if (names.empty()) return library;
  for (const auto& n : names) {
    bool found = false;
    for (const auto& c : library) found = found || c.name == n;
    if (!found) {
      std::string list;
      for (const auto& c : library) list += (list.empty() ? "" : ", ") + c.name;
      throw InputError("diagnose: unknown candidate '" + n +
                       "'; the library for this case has: " + list);
    }
  }
  std::vector<Candidate> out;
  for (const auto& c : library)
    for (const auto& n : names)
      if (c.name == n) out.push_back(c);
  return out;
}

std::string CheckPlausibility(const Candidate& c, const std::vector<double>& x) {
  for (std::size_t i = 0; i < c.parameters.size() && i < x.size(); ++i) {
    const auto& p = c.parameters[i];
    if (x[i] < p.plausible_low || x[i] > p.plausible_high)
      return p.name + " = " + FormatInUnit(x[i], p.unit) + " outside the plausible range [" +
             FormatInUnit(p.plausible_low, p.unit) + ", " + FormatInUnit(p.plausible_high, p.unit) +
             "]";
  }
  if (c.joint_plausibility) return c.joint_plausibility(x);
  return "";
}

}  // namespace sprung::validate
