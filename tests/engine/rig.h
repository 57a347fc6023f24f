// Test rigs written as case-file text (the engine is always driven through
// its case format, as users drive it).
#pragma once

#include <cstdio>
#include <memory>
#include <sstream>
#include <string>

#include "sprung/case_file.h"
#include "sprung/case_loader.h"

namespace sprung::test {

/// Parts of a symmetric rig: all CGs in the plane z = 0, y = 0 so that the
/// unit's inertia is principal in B axes.
struct RigOptions {
  double spring_k_axial = 5000.0;    // N/m
  double spring_k_lateral = 3500.0;  // N/m
  double spring_a = 0.06, spring_b = 0.055;  // m, half-spacings around the system CG
  double spring_z = 0.0;             // m, height of the spring points
  double axial_damping = 0.0, lateral_damping = 0.0;
  bool springs = true;
  bool gravity = true;
  bool tube = false;
  bool motor = false;
  bool friction = false;
  double unbalance = 0.0;            // kg m
  double pin_offset = 0.0;           // m
  double theta0_deg = -180.0;
  double t_end = 2.0;
  std::string extra;                 // appended verbatim
};

inline double RigPistonS(const RigOptions& o) {
  // s(theta0) for e = 7.25 mm, L = 35 mm
  const double e = 0.00725, L = 0.035, th = o.theta0_deg * 3.14159265358979323846 / 180;
  const double w = e * std::sin(th) - o.pin_offset;
  return e * std::cos(th) + std::sqrt(L * L - w * w);
}

/// System CG x of the rig at theta0 (block and crank at x = 0, piston at s).
inline double RigCgX(const RigOptions& o) { return 0.055 * RigPistonS(o) / (3.8 + 0.75 + 0.055); }

inline std::string RigToml(const RigOptions& o) {
  std::ostringstream s;
  s.precision(17);
  s << "[block]\nmass = \"3.8 kg\"\ncg = \"[0, 0, 0] m\"\n"
       "inertia = \"[[0.011, 0, 0], [0, 0.013, 0], [0, 0, 0.010]] kg m^2\"\n"
       "[crank]\nmass = \"0.75 kg\"\ncg_height = \"0 m\"\nunbalance = \""
    << o.unbalance << " kg m\"\nunbalance_angle = \"180 deg\"\n"
       "inertia_transverse = \"0.0004 kg m^2\"\ninertia_polar = \"0.00025 kg m^2\"\n"
       "[slider_crank]\neccentricity = \"7.25 mm\"\nrod_length = \"35 mm\"\npin_offset = \""
    << o.pin_offset << " m\"\nbore = \"25 mm\"\nreciprocating_mass = \"55 g\"\n"
    << "[simulation]\nt_end = \"" << o.t_end << " s\"\ntheta0 = \"" << o.theta0_deg << " deg\"\n";
  s << "[gravity]\nenabled = " << (o.gravity ? "true" : "false") << "\n";
  if (o.springs) {
    const double cx = RigCgX(o);
    s << "[spring_law]\naxial = { type = \"linear\", k = \"" << o.spring_k_axial << " N/m\" }\n"
      << "lateral = { type = \"linear\", k = \"" << o.spring_k_lateral << " N/m\" }\n"
      << "axial_damping = \"" << o.axial_damping << " N s/m\"\nlateral_damping = \""
      << o.lateral_damping << " N s/m\"\n";
    const int sx[4] = {1, -1, -1, 1}, sy[4] = {1, 1, -1, -1};
    for (int i = 0; i < 4; ++i)
      s << "[[spring]]\npoint = \"[" << cx + sx[i] * o.spring_a << ", " << sy[i] * o.spring_b
        << ", " << o.spring_z << "] m\"\n";
  }
  if (o.tube)
    s << "[discharge_tube]\npoint = \"[-20, 50, 0] mm\"\nk_translational = \"[1500, 1500, 1500] N/m\"\n"
         "k_rotational = \"[0.5, 0.5, 0.5] N m/rad\"\n";
  if (o.motor)
    s << "[motor]\ntype = \"kloss\"\nline_frequency = \"50 Hz\"\npole_pairs = 1\n"
         "breakdown_torque = \"1 N m\"\nbreakdown_slip = 0.3\nt_on = \"0 s\"\nt_off = \""
      << o.t_end / 2 << " s\"\n";
  if (o.friction)
    s << "[friction]\nviscous = \"0.0002 N m s/rad\"\ncoulomb = \"0.01 N m\"\nomega_eps = \"1 rad/s\"\n";
  s << o.extra;
  return s.str();
}

/// Builds a model from case text; `dir` anchors relative paths (data files).
inline std::shared_ptr<const Model> ModelFromToml(const std::string& toml,
                                                  const std::string& dir = ".",
                                                  CaseSolverSettings* solver = nullptr) {
  const CaseFile f = CaseFile::Parse(toml, std::filesystem::path(dir) / "rig.toml");
  return BuildModel(f, solver);
}

inline std::string HouseholdCase() {
  return std::string(SPRUNG_SOURCE_DIR) + "/cases/household-r600a/case.toml";
}

}  // namespace sprung::test
