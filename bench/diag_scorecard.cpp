// diag_scorecard: a blind scorecard of `sprung diagnose` (issue 14).
//
// Generates bench files of the full household event (cases/household-r600a)
// with `sprung synth`, each with one hidden effect (every library candidate,
// and effect forms that differ from the library's) or none, at magnitudes
// from below the detection limit to well above the noise, through randomised
// measurement chains; runs `sprung diagnose CASE --measured FILE` with its
// DEFAULT options on each, as a user would (the built binary, at most two
// processes at a time); and prints a confusion table: right, evidence too
// weak, missed, confident-wrong, false alarm, failed -- overall, per effect,
// per signature/noise bin and per speed source -- and the time per file.
//
// Signature / noise (the "ratio"): every file is synthesised three times
// through the same chain and seed: with the effect (the bench file), with the
// effect but --clean (no noise, drift or quantisation; filters, trigger
// offset, gaps kept), and without the effect --clean. Per channel c of
// diagnose's default set (acc_x/y/z_ms2, crank_speed_rpm), over the samples
// from motor-on (file time >= trigger offset) to the end:
//   signature_c = RMS(clean with - clean without),  noise_c = RMS(bench - clean with)
// and ratio = max_c signature_c / noise_c (the channel where the effect shows most).
//
// Seed ranges: --range tuning (seeds 1..) is for developing diagnosis;
// --range report (seeds 1001..) is the blind one: do not look at it while
// tuning (--first-seed starts a fresh blind sample past seeds already read). Files go under OUT/<range>/<class>-s<seed>/ (atomic writes); a file
// whose score.json exists is not redone (resume).
#include <sys/wait.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>
#include <iostream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <numbers>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "sprung/atomic_file.h"
#include "sprung/case_file.h"
#include "sprung/case_loader.h"
#include "sprung/validate/measurement.h"
#include "sprung/random.h"
#include "sprung/constants.h"

namespace {

namespace fs = std::filesystem;
using sprung::CaseFile;
using sprung::Rng;
using sprung::kPi;

std::string Num(double v, int digits = 6) {
  std::ostringstream os;
  os.precision(digits);
  os << v;
  return os.str();
}

std::string Quoted(const std::string& s) { return "\"" + s + "\""; }

std::string Vec(const std::array<double, 3>& v, const std::string& unit) {
  return "[" + Num(v[0], 10) + ", " + Num(v[1], 10) + ", " + Num(v[2], 10) + "] " + unit;
}

// A random unit vector (uniform on the sphere).
std::array<double, 3> RandomDirection(Rng& rng) {
  const double z = 2 * rng.Uniform() - 1, phi = 2 * kPi * rng.Uniform();
  const double r = std::sqrt(1 - z * z);
  return {r * std::cos(phi), r * std::sin(phi), z};
}

// What a file holds: the truth (case edits and synth arguments of the effect).
struct Scenario {
  std::string truth;                  ///< human-readable truth, with units
  std::vector<std::string> synth_args;  ///< effect-side synth arguments (sensor offset, tilt)
  std::map<std::string, std::string> extra_files;  ///< name -> content, next to the case
  /// Text edits of the written truth case (from, to): for what CaseFile::Set
  /// cannot do, e.g. remove a key.
  std::vector<std::pair<std::string, std::string>> text_edits;
};

// One class of hidden effect: the library candidate that is the right answer
// (empty for the null class), the form, and how a magnitude m (log-uniform in
// [lo, hi], in `unit`) is written into the truth case.
struct EffectClass {
  std::string name;
  std::string expected;  ///< "" = null: nothing is the right answer
  std::string form;      ///< "library" or how it differs
  double lo = 1, hi = 1;
  std::string unit;
  std::function<void(CaseFile& c, double m, Rng& rng, const fs::path& dir, Scenario& s)> apply;
  /// A case key (dotted path, TOML value) the engine must know for this
  /// class; empty: none. Classes whose key the engine refuses are left out.
  std::pair<std::string, std::string> needs_key;
  /// Other library effects the file holds besides `expected` (a sensor
  /// offset and a tilt: sensor_position and sensor_orientation). A verdict
  /// that names only held effects is right (rule since session 7).
  std::vector<std::string> also_holds;
};

std::vector<EffectClass> Classes() {
  std::vector<EffectClass> v;
  auto add = [&](std::string name, std::string expected, std::string form, double lo, double hi,
                 std::string unit, auto apply) {
    v.push_back({std::move(name), std::move(expected), std::move(form), lo, hi, std::move(unit),
                 apply, {}, {}});
  };
  const double sign_p = 0.5;
  add("null", "", "none", 1, 1, "-", [](CaseFile&, double, Rng&, const fs::path&, Scenario& s) {
    s.truth = "no effect (the case itself)";
  });
  // Library forms. The household case has the tube, lateral springs and
  // friction on: their "hidden effect" is a different value of the same keys.
  add("tube_stiffness", "tube_stiffness", "library", 0.015, 3.0, "relative change of k",
      [=](CaseFile& c, double m, Rng& rng, const fs::path&, Scenario& s) {
        const double k = rng.Uniform() < sign_p ? 1500 * (1 + m) : 1500 / (1 + m);
        c.Set("discharge_tube.k_translational", Quoted(Vec({k, k, k}, "N/m")));
        s.truth = "tube k_translational " + Num(k, 5) + " N/m (case 1500)";
      });
  add("spring_lateral_stiffness", "spring_lateral_stiffness", "library", 0.0015, 0.5,
      "relative change of k",
      [=](CaseFile& c, double m, Rng& rng, const fs::path&, Scenario& s) {
        const double k = rng.Uniform() < sign_p ? 3500 * (1 + m) : 3500 / (1 + m);
        c.Set("spring_law.lateral", "{ type = \"linear\", k = \"" + Num(k, 8) + " N/m\" }");
        s.truth = "spring lateral k " + Num(k, 5) + " N/m (case 3500)";
      });
  add("spring_stiffening", "spring_stiffening", "library", 0.003, 4.0, "kB/k0 - 1",
      [](CaseFile& c, double m, Rng&, const fs::path&, Scenario& s) {
        c.Set("spring_law.axial", "{ type = \"exponential\", k0 = \"5000 N/m\", kB = \"" +
                                      Num(5000 * (1 + m), 8) + " N/m\", xB = \"5 mm\" }");
        s.truth = "exponential axial law, kB/k0 = " + Num(1 + m, 4) + " at xB = 5 mm";
      });
  auto stoppers = [](double stiffness) {
    return [stiffness](CaseFile& c, double m, Rng&, const fs::path&, Scenario& s) {
      std::string t = "[";
      int i = 0;
      for (const char* p : {"[60, 55, -85] mm", "[-60, 55, -85] mm", "[-60, -55, -85] mm",
                            "[60, -55, -85] mm"})
        t += std::string(i++ ? ", " : "") + "{ type = \"radial\", point = \"" + p +
             "\", axis = [0, 0, 1], clearance = \"" + Num(m, 6) + " mm\", stiffness = \"" +
             Num(stiffness, 3) + " N/m^1.5\" }";
      c.Set("stopper", t + "]", true);
      s.truth = "radial stoppers at the springs, clearance " + Num(m, 4) + " mm, " +
                Num(stiffness, 3) + " N/m^1.5";
    };
  };
  // Stoppers: the magnitude is the clearance (smaller = stronger effect).
  add("stoppers", "stoppers", "library", 0.6, 1.7, "clearance mm", stoppers(2e7));
  add("bearing_friction", "bearing_friction", "library", 2e-4, 0.1, "relative increase",
      [](CaseFile& c, double m, Rng&, const fs::path&, Scenario& s) {
        c.Set("friction.viscous", Quoted(Num(2e-4 * (1 + m), 8) + " N m s/rad"));
        c.Set("friction.coulomb", Quoted(Num(0.01 * (1 + m), 8) + " N m"));
        s.truth = "friction c_v " + Num(2e-4 * (1 + m), 4) + " N m s/rad, T_c " +
                  Num(0.01 * (1 + m), 4) + " N m (case 2e-4, 0.01)";
      });
  add("motor_pulsation", "motor_pulsation", "library", 0.002, 0.4, "amplitude (share of T_m)",
      [](CaseFile& c, double m, Rng& rng, const fs::path&, Scenario& s) {
        const double ph = 2 * kPi * rng.Uniform();
        c.Set("motor_pulsation.amplitude", Num(m, 8), true);
        c.Set("motor_pulsation.phase", Quoted(Num(ph, 8) + " rad"), true);
        s.truth = "pulsation amplitude " + Num(m, 4) + ", phase " + Num(ph * 180 / kPi, 4) + " deg";
      });
  add("motor_torque_lag", "motor_torque_lag", "library", 2e-6, 6e-4, "time constant s",
      [](CaseFile& c, double m, Rng&, const fs::path&, Scenario& s) {
        c.Set("motor_buildup.time_constant", Quoted(Num(m, 8) + " s"), true);
        s.truth = "torque build-up tau " + Num(m * 1e3, 4) + " ms";
      });
  add("crank_unbalance", "crank_unbalance", "library", 0.3, 150, "m e, g mm",
      [](CaseFile& c, double m, Rng& rng, const fs::path&, Scenario& s) {
        const double ph = 2 * kPi * rng.Uniform();
        c.Set("crank_unbalance.mass_radius", Quoted(Num(m * 1e-6, 8) + " kg m"), true);
        c.Set("crank_unbalance.phase", Quoted(Num(ph, 8) + " rad"), true);
        s.truth = "extra unbalance " + Num(m, 4) + " g mm at " + Num(ph * 180 / kPi, 4) + " deg";
      });
  add("oil_damping", "oil_damping", "library", 1, 100, "c, N s/m",
      [](CaseFile& c, double m, Rng&, const fs::path&, Scenario& s) {
        c.Set("oil_damping.point", Quoted("[8, 0, -45] mm"), true);
        c.Set("oil_damping.c", Quoted(Num(m, 8) + " N s/m"), true);
        s.truth = "oil damping " + Num(m, 4) + " N s/m at the block CG";
      });
  add("sensor_position", "sensor_position", "library", 0.2, 12, "offset mm",
      [](CaseFile&, double m, Rng& rng, const fs::path&, Scenario& s) {
        const auto d = RandomDirection(rng);
        const std::array<double, 3> o = {m * d[0], m * d[1], m * d[2]};
        s.synth_args = {"--sensor-offset", Num(o[0], 8) + "," + Num(o[1], 8) + "," + Num(o[2], 8)};
        s.truth = "sensor " + Vec(o, "mm") + " from the stated point (" + Num(m, 4) + " mm)";
      });
  // Forms that differ from the library's (the right answer is the candidate
  // of the same physical effect).
  add("oil_damping+rotation", "oil_damping", "damping also on the block rotation, c_r = c (50 mm)^2",
      0.5, 80, "c, N s/m", [](CaseFile& c, double m, Rng&, const fs::path&, Scenario& s) {
        c.Set("oil_damping.point", Quoted("[8, 0, -45] mm"), true);
        c.Set("oil_damping.c", Quoted(Num(m, 8) + " N s/m"), true);
        c.Set("oil_damping.c_rotational", Quoted(Num(m * 2.5e-3, 8) + " N m s/rad"), true);
        s.truth = "oil damping " + Num(m, 4) + " N s/m and " + Num(m * 2.5e-3, 4) + " N m s/rad";
      });
  add("spring_stiffening(polynomial)", "spring_stiffening",
      "cubic axial law f = k x + k3 x^3 (table), tangent stiffness k (1 + m) at 5 mm", 0.02, 5.0,
      "m", [](CaseFile& c, double m, Rng&, const fs::path& dir, Scenario& s) {
        const double k = 5000, k3 = m * k / (3 * 25e-6);
        std::ostringstream t;
        t << "deflection_mm,force_N\n";
        for (int i = -80; i <= 80; ++i) {
          const double x = i * 0.25e-3;
          t << Num(x * 1e3, 10) << "," << Num(k * x + k3 * x * x * x, 12) << "\n";
        }
        s.extra_files["axial_law.csv"] = t.str();
        c.Set("spring_law.axial",
              "{ type = \"table\", file = \"" + (dir / "axial_law.csv").string() + "\" }");
        s.truth = "cubic axial law, k3 = " + Num(k3, 4) + " N/m^3 (tangent x" + Num(1 + m, 4) +
                  " at 5 mm)";
      });
  add("stoppers(soft)", "stoppers", "Hunt-Crossley stiffness 2e6 N/m^1.5 (library 2e7)", 0.6, 1.7,
      "clearance mm", stoppers(2e6));
  add("tube(rotational)", "tube_stiffness", "tube rotational stiffness k_r (library: translational)",
      0.3, 40, "k_r, N m/rad", [](CaseFile& c, double m, Rng&, const fs::path&, Scenario& s) {
        c.Set("discharge_tube.k_rotational", Quoted(Vec({m, m, m}, "N m/rad")));
        s.truth = "tube k_rotational " + Num(m, 4) + " N m/rad (case 0.5)";
      });
  add("spring_lateral(one spring)", "spring_lateral_stiffness",
      "lateral stiffness of one spring only (library: all four)", 0.006, 2.0, "relative change",
      [](CaseFile& c, double m, Rng&, const fs::path&, Scenario& s) {
        // Every spring gets its own law, and [spring_law] none: the engine
        // refuses a [spring_law] lateral that no spring uses.
        const double k = 3500 * (1 + m);
        for (int i = 0; i < 4; ++i)
          c.Set("spring[" + std::to_string(i) + "].lateral",
                "{ type = \"linear\", k = \"" + Num(i == 0 ? k : 3500.0, 8) + " N/m\" }", true);
        s.text_edits.push_back({"[spring_law]\naxial = { k = \"5000 N/m\", type = \"linear\" }\n"
                                "lateral = { k = \"3500 N/m\", type = \"linear\" }\n",
                                "[spring_law]\naxial = { k = \"5000 N/m\", type = \"linear\" }\n"});
        s.truth = "spring 1 lateral k " + Num(k, 5) + " N/m (others 3500)";
      });
  add("motor_pulsation(absolute)", "motor_pulsation",
      "torque pulsation A cos(4 pi f t + phase) in N m (library: share of the curve torque)",
      0.001, 0.15, "A, N m", [](CaseFile& c, double m, Rng& rng, const fs::path&, Scenario& s) {
        const double ph = 2 * kPi * rng.Uniform();
        c.Set("motor_pulsation.torque_amplitude", Quoted(Num(m, 8) + " N m"), true);
        c.Set("motor_pulsation.phase", Quoted(Num(ph, 8) + " rad"), true);
        s.truth = "pulsation " + Num(m, 4) + " N m absolute, phase " + Num(ph * 180 / kPi, 4) +
                  " deg";
      });
  v.back().needs_key = {"motor_pulsation.torque_amplitude", "\"0.01 N m\""};
  add("sensor_position+tilt", "sensor_position", "sensor offset and tilt (library: offset only)",
      0.1, 8, "offset mm", [](CaseFile&, double m, Rng& rng, const fs::path&, Scenario& s) {
        const auto d = RandomDirection(rng), a = RandomDirection(rng);
        const double tilt = 0.2 + 2.8 * rng.Uniform();  // deg
        const std::array<double, 3> o = {m * d[0], m * d[1], m * d[2]};
        s.synth_args = {"--sensor-offset", Num(o[0], 8) + "," + Num(o[1], 8) + "," + Num(o[2], 8),
                        "--sensor-tilt",
                        Num(a[0] * tilt, 8) + "," + Num(a[1] * tilt, 8) + "," + Num(a[2] * tilt, 8)};
        s.truth = "sensor " + Vec(o, "mm") + " from the stated point, tilted " + Num(tilt, 3) +
                  " deg";
      });
  v.back().also_holds = {"sensor_orientation"};
  return v;
}

// The randomised measurement chain of one file (synth arguments).
struct Chain {
  std::vector<std::string> args;
  std::string speed;  ///< "encoder", "encoder (no header)", "tachometer", "direct", ...
  double trigger_offset_s = 0;
  std::string text;
};

Chain RandomChain(Rng& rng) {
  Chain c;
  auto pick = [&](std::initializer_list<double> v) {
    return *(v.begin() + static_cast<long>(rng.BelowByModulo(v.size())));
  };
  const double u = rng.Uniform();
  if (u < 0.35) {
    c.speed = "encoder";
  } else if (u < 0.55) {
    c.speed = "encoder (no header)";
  } else if (u < 0.65) {
    c.speed = "tachometer";
  } else if (u < 0.70) {
    c.speed = "tachometer (no header)";
  } else {
    c.speed = "direct";
  }
  auto a = [&](const std::string& k, const std::string& v) {
    c.args.push_back(k);
    c.args.push_back(v);
    c.text += k.substr(2) + " " + v + ", ";
  };
  if (c.speed.rfind("encoder", 0) == 0) {
    a("--speed-source", "encoder");
    a("--encoder-counts", Num(pick({1024, 2048, 4096, 8192})));
    a("--speed-smoothing", Num(pick({1e-3, 2e-3, 3e-3, 5e-3})));
  } else if (c.speed.rfind("tachometer", 0) == 0) {
    a("--speed-source", "tachometer");
    a("--tacho-pulses", Num(pick({1, 2, 4, 60})));
  } else {
    a("--speed-source", "direct");
    a("--speed-noise", Num(4.8 * std::exp(std::log(0.5) + rng.Uniform() * std::log(4.0)), 4));
  }
  if (c.speed.find("no header") != std::string::npos) {
    c.args.push_back("--no-chain-header");
    c.text += "no-chain-header, ";
  }
  a("--acc-noise", Num(0.02 * std::exp(rng.Uniform() * std::log(5.0)), 4));
  a("--acc-pink", Num(0.05 * rng.Uniform(), 4));
  a("--acc-bits", Num(pick({12, 16, 24})));
  a("--acc-highpass", Num(pick({0.2, 0.5, 1.0})));
  if (rng.Uniform() < 0.5) {
    c.trigger_offset_s = 5e-3 * rng.Uniform();
    a("--trigger-offset", Num(c.trigger_offset_s, 6));
  }
  a("--drop", Num(static_cast<double>(rng.BelowByModulo(11))));
  if (rng.Uniform() < 0.2) {
    a("--holes", "1");
    a("--hole-length", Num(0.02 + 0.06 * rng.Uniform(), 4));
  }
  if (c.text.size() > 2) c.text.resize(c.text.size() - 2);
  return c;
}

struct Job {
  const EffectClass* cls = nullptr;
  int seed = 0;
  int stratum = 0;  ///< 0..seeds-1: the magnitude's stratum
  int strata = 1;
  fs::path dir;
};

std::string Join(const std::vector<std::string>& v, const std::string& sep = " ") {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : sep) + x;
  return s;
}

std::string ShellQuote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

int Run(const std::string& cmd) {
  const int st = std::system(cmd.c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

// RMS per default diagnose channel over file times >= t0.
struct Ratio {
  std::map<std::string, double> signature, noise;
  double max_ratio = 0;
  std::string channel;
};

Ratio SignatureRatio(const fs::path& bench, const fs::path& with, const fs::path& without,
                     double t0) {
  namespace v = sprung::validate;
  const v::Measurement b = v::ReadMeasurement(bench), w = v::ReadMeasurement(with),
                       o = v::ReadMeasurement(without);
  Ratio r;
  for (const char* ch : {"acc_x_ms2", "acc_y_ms2", "acc_z_ms2", "crank_speed_rpm"}) {
    if (!b.Has(ch) || b.size() != w.size() || w.size() != o.size()) continue;
    const auto &yb = b.Channel(ch), &yw = w.Channel(ch), &yo = o.Channel(ch);
    double ss = 0, nn = 0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < b.size(); ++i) {
      if (b.t[i] < t0 || !std::isfinite(yb[i]) || !std::isfinite(yw[i]) || !std::isfinite(yo[i]))
        continue;
      ss += (yw[i] - yo[i]) * (yw[i] - yo[i]);
      nn += (yb[i] - yw[i]) * (yb[i] - yw[i]);
      ++n;
    }
    if (n == 0) continue;
    r.signature[ch] = std::sqrt(ss / static_cast<double>(n));
    r.noise[ch] = std::sqrt(nn / static_cast<double>(n));
    const double q = r.noise[ch] > 0 ? r.signature[ch] / r.noise[ch] : 0.0;
    if (q > r.max_ratio) r.max_ratio = q, r.channel = ch;
  }
  return r;
}

// The outcome category of a diagnose result against the truth.
std::string Categorise(const std::string& expected, const std::vector<std::string>& also_holds,
                       int exit_code, const nlohmann::json& j, std::string* detail) {
  if (exit_code != 0 || j.is_null()) {
    *detail = "diagnose exit code " + std::to_string(exit_code);
    return "failed";
  }
  const std::string verdict = j.value("verdict", std::string("?"));
  std::vector<std::string> found;
  if (j.contains("found") && j["found"].is_array())
    for (const auto& f : j["found"]) found.push_back(f.get<std::string>());
  *detail = verdict + (found.empty() ? "" : ": " + Join(found, ","));
  const bool accepted = verdict.rfind("one effect", 0) == 0 || verdict.rfind("several", 0) == 0;
  if (verdict.rfind("evidence too weak", 0) == 0) return "too_weak";
  if (expected.empty()) {
    if (verdict.rfind("none found", 0) == 0) return "right";
    return "false_alarm";  // an accepted effect or an "unexplained residual" on clean data
  }
  if (!accepted) return "missed";  // none found / unexplained residual
  // Right: exactly one effect, the expected candidate (or a form of it, e.g.
  // a name that starts with it: "motor_pulsation_absolute"), or only effects
  // the file holds (also_holds: an offset and a tilt, in either order).
  auto held = [&](const std::string& f) {
    if (f.rfind(expected, 0) == 0) return true;
    for (const auto& h : also_holds)
      if (f.rfind(h, 0) == 0) return true;
    return false;
  };
  std::size_t n_held = 0;
  for (const auto& f : found) n_held += held(f);
  if (n_held == found.size() && (found.size() == 1 || !also_holds.empty())) return "right";
  if (n_held > 0) return "wrong_list";  // among others
  return "confident_wrong";
}

const std::vector<std::string> kCategories = {"right",      "too_weak",        "missed",
                                              "wrong_list", "confident_wrong", "false_alarm",
                                              "failed"};

struct Tally {
  std::map<std::string, int> n;
  int total = 0;
  void Add(const std::string& cat) { ++n[cat], ++total; }
};

void PrintTable(const std::string& title, const std::map<std::string, Tally>& rows,
                const std::vector<std::string>& order) {
  std::cout << "\n" << title << "\n";
  std::cout << std::left << std::setw(32) << "" << std::right << std::setw(6) << "files";
  for (const auto& c : kCategories) std::cout << std::setw(c.size() > 8 ? c.size() + 2 : 10) << c;
  std::cout << std::setw(9) << "right %" << "\n";
  for (const auto& key : order) {
    auto it = rows.find(key);
    if (it == rows.end()) continue;
    const Tally& t = it->second;
    std::cout << std::left << std::setw(32) << key.substr(0, 31) << std::right << std::setw(6)
              << t.total;
    for (const auto& c : kCategories) {
      const auto f = t.n.find(c);
      std::cout << std::setw(c.size() > 8 ? c.size() + 2 : 10) << (f == t.n.end() ? 0 : f->second);
    }
    const auto r = t.n.find("right");
    std::cout << std::setw(9) << std::fixed << std::setprecision(1)
              << 100.0 * (r == t.n.end() ? 0 : r->second) / std::max(1, t.total) << "\n";
    std::cout.unsetf(std::ios::fixed);
  }
}

std::string RatioBin(double r) {
  if (r < 0.1) return "ratio < 0.1";
  if (r < 0.3) return "0.1 <= ratio < 0.3";
  if (r < 1) return "0.3 <= ratio < 1";
  if (r < 3) return "1 <= ratio < 3";
  if (r < 10) return "3 <= ratio < 10";
  return "ratio >= 10";
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Blind scorecard of `sprung diagnose` on synthetic household bench files"};
  std::string range = "tuning";
  int seeds = 5;
  int first_seed = 0;  // 0: the range's first (1 or 1001)
  std::string effects;
  std::size_t max_files = 0;
  int jobs = 2;
  bool no_diagnose = false;
  std::string sprung = SPRUNG_CLI;
  fs::path case_dir = fs::path(SPRUNG_SOURCE_DIR) / "cases/household-r600a";
  fs::path out = "results/diag_scorecard";
  app.add_option("--range", range,
                 "Seed range: tuning (seeds 1..) or report (seeds 1001..; blind: do not look at "
                 "it while tuning)")
      ->check(CLI::IsMember({"tuning", "report"}));
  app.add_option("--seeds", seeds, "Seeds per effect class (default 5)")->check(CLI::Range(1, 1000));
  app.add_option("--first-seed", first_seed,
                 "First seed (default: 1 for tuning, 1001 for report; report seeds are >= 1001): "
                 "a fresh blind sample after earlier report seeds have been read")
      ->check(CLI::Range(1, 1000000));
  app.add_option("--effects", effects, "Only these classes (comma list; default all)");
  app.add_option("--files", max_files, "Only the first N files (interleaved over the classes)");
  app.add_option("-j,--jobs", jobs, "Parallel diagnose processes (1 or 2)")->check(CLI::Range(1, 2));
  app.add_flag("--no-diagnose", no_diagnose,
               "Only synthesise and print the signature/noise ratios (to set magnitudes)");
  app.add_option("--sprung", sprung, "The sprung binary");
  app.add_option("--case", case_dir, "Case folder (default cases/household-r600a)");
  app.add_option("-o,--out", out, "Results folder (default results/diag_scorecard)");
  CLI11_PARSE(app, argc, argv);

  std::vector<EffectClass> classes = Classes();
  {
    // Leave out the classes whose keys this engine does not have (e.g. a
    // pulsation absolute in N m before the engine offers it).
    const CaseFile base = CaseFile::Load(case_dir / "case.toml");
    std::vector<EffectClass> kept;
    for (auto& c : classes) {
      if (!c.needs_key.first.empty()) {
        CaseFile probe = base;
        probe.Set("gas.map", Quoted((case_dir / "pmap_household.csv").string()));
        try {
          probe.Set(c.needs_key.first, c.needs_key.second, true);
          (void)sprung::BuildModel(probe);
        } catch (const std::exception& e) {
          std::cout << "diag_scorecard: class " << c.name << " left out: the engine refuses "
                    << c.needs_key.first << " (" << e.what() << ")\n";
          continue;
        }
      }
      kept.push_back(std::move(c));
    }
    classes = std::move(kept);
  }
  std::set<std::string> only;
  {
    std::stringstream ss(effects);
    std::string item;
    while (std::getline(ss, item, ','))
      if (!item.empty()) only.insert(item);
    for (const auto& n : only) {
      bool ok = false;
      for (const auto& c : classes) ok = ok || c.name == n;
      if (!ok) {
        std::string list;
        for (const auto& c : classes) list += (list.empty() ? "" : ", ") + c.name;
        std::cerr << "diag_scorecard: --effects: unknown class '" << n << "'; classes: " << list
                  << "\n";
        return 2;
      }
    }
  }
  const int seed0 = first_seed > 0 ? first_seed : range == "report" ? 1001 : 1;
  if ((range == "report") != (seed0 >= 1001) || (range == "tuning" && seed0 + seeds - 1 > 1000)) {
    std::cerr << "diag_scorecard: --first-seed " << seed0 << " is outside the " << range
              << " range (tuning: seeds 1..1000, report: 1001..)\n";
    return 2;
  }
  const fs::path root = out / range;
  std::vector<Job> list;
  for (int s = 0; s < seeds; ++s)  // interleaved: the first N files cover many classes
    for (const auto& c : classes) {
      if (!only.empty() && !only.count(c.name)) continue;
      std::string dn = c.name;
      for (char& ch : dn)
        if (ch == '(' || ch == ')' || ch == '+' || ch == ' ') ch = '_';
      list.push_back({&c, seed0 + s, s, seeds, root / (dn + "-s" + std::to_string(seed0 + s))});
    }
  if (max_files > 0 && list.size() > max_files) list.resize(max_files);
  fs::create_directories(root);
  const fs::path base_case = case_dir / "case.toml";
  std::cout << "diag_scorecard: " << list.size() << " files, range " << range << " (seeds "
            << seed0 << ".." << seed0 + seeds - 1 << "), case " << base_case.string() << ", "
            << jobs << " parallel processes, sprung " << sprung << "\n";

  std::mutex mu;
  std::atomic<std::size_t> next{0};
  std::vector<nlohmann::json> scores(list.size());
  auto work = [&]() {
    for (std::size_t k = next++; k < list.size(); k = next++) {
      const Job& job = list[k];
      const fs::path score_path = job.dir / "score.json";
      try {
        if (fs::exists(score_path) && !no_diagnose) {  // resume: score again from diagnose.json
          std::ifstream in(score_path);
          nlohmann::json s = nlohmann::json::parse(in);
          nlohmann::json dj;
          std::ifstream din(job.dir / "diagnose" / "diagnose.json");
          if (s.value("diagnose_exit_code", -1) == 0 && din) dj = nlohmann::json::parse(din, nullptr, false);
          if (dj.is_discarded()) dj = nlohmann::json();
          if (!s.contains("effective_expected"))
            s["effective_expected"] =
                s.value("ratio", 0.0) > 0 ? s.value("expected", std::string()) : std::string();
          std::string detail;
          s["category"] = Categorise(s["effective_expected"].get<std::string>(),
                                     job.cls->also_holds, s.value("diagnose_exit_code", -1), dj,
                                     &detail);
          scores[k] = s;
          continue;
        }
        fs::create_directories(job.dir);
        // Per-file stream: the class index and seed (not the thread).
        std::uint64_t st = 0x5C0FECA4D0000000ULL ^ (static_cast<std::uint64_t>(job.seed) << 20);
        for (char ch : job.cls->name) st = st * 1099511628211ULL + static_cast<unsigned char>(ch);
        Rng rng(sprung::SplitMix64(st));
        // Magnitude: log-uniform within the job's stratum of [lo, hi].
        const double u = (job.stratum + rng.Uniform()) / job.strata;
        const double m = job.cls->lo * std::exp(u * std::log(job.cls->hi / job.cls->lo));
        CaseFile truth = CaseFile::Load(base_case);
        truth.Set("gas.map", Quoted((case_dir / "pmap_household.csv").string()));
        if (truth.Exists("meshes.pump_unit")) {
          truth.Set("meshes.pump_unit", Quoted((case_dir / "meshes/pump_unit.ply").string()));
          truth.Set("meshes.shell", Quoted((case_dir / "meshes/shell.off").string()));
        }
        // Synthetic data at least as accurate as the fits (docs/measurements.md).
        truth.Set("solver.rtol", "1e-8", true);
        CaseFile without = truth;
        Scenario sc;
        job.cls->apply(truth, m, rng, fs::absolute(job.dir), sc);
        for (const auto& [name, text] : sc.extra_files) sprung::WriteFileAtomic(job.dir / name, text);
        std::string truth_text = truth.ToToml();
        for (const auto& [from, to] : sc.text_edits) {
          const auto at = truth_text.find(from);
          if (at == std::string::npos)
            throw std::runtime_error("truth case: text to edit not found: " + from);
          truth_text.replace(at, from.size(), to);
        }
        sprung::WriteFileAtomic(job.dir / "truth.toml", truth_text);
        sprung::WriteFileAtomic(job.dir / "without.toml", without.ToToml());
        const Chain chain = RandomChain(rng);
        const std::uint64_t synth_seed = rng.Next() % 1000000007ULL;
        const std::string common = " -q --seed " + std::to_string(synth_seed) + " " +
                                   Join(chain.args) + " ";
        const std::string effect_args = " " + Join(sc.synth_args) + " ";
        const fs::path bench = job.dir / "bench.csv";
        const auto log = ShellQuote((job.dir / "synth.log").string());
        int rc = Run(sprung + " synth " + ShellQuote((job.dir / "truth.toml").string()) + common +
                     effect_args + "-o " + ShellQuote(bench.string()) + " > " + log + " 2>&1");
        rc = rc ? rc
                : Run(sprung + " synth " + ShellQuote((job.dir / "truth.toml").string()) + common +
                      effect_args + "--clean -o " + ShellQuote((job.dir / "clean_with.csv").string()) +
                      " >> " + log + " 2>&1");
        rc = rc ? rc
                : Run(sprung + " synth " + ShellQuote((job.dir / "without.toml").string()) +
                      common + "--clean -o " +
                      ShellQuote((job.dir / "clean_without.csv").string()) + " >> " + log + " 2>&1");
        nlohmann::json s;
        s["class"] = job.cls->name;
        s["expected"] = job.cls->expected;
        s["also_holds"] = job.cls->also_holds;
        s["form"] = job.cls->form;
        s["seed"] = job.seed;
        s["magnitude"] = m;
        s["magnitude_unit"] = job.cls->unit;
        s["truth"] = sc.truth;
        s["chain"] = chain.text;
        s["speed_source"] = chain.speed;
        s["synth_seed"] = synth_seed;
        if (rc != 0) throw std::runtime_error("sprung synth failed (exit " + std::to_string(rc) +
                                              "), see " + (job.dir / "synth.log").string());
        const Ratio ratio = SignatureRatio(bench, job.dir / "clean_with.csv",
                                           job.dir / "clean_without.csv", chain.trigger_offset_s);
        s["ratio"] = job.cls->expected.empty() ? 0.0 : ratio.max_ratio;
        // An effect that leaves no trace at all (stoppers never touched) makes
        // a null file: the right answer is then "none found".
        s["effective_expected"] = ratio.max_ratio > 0 ? job.cls->expected : std::string();
        s["ratio_channel"] = ratio.channel;
        s["signature_rms_si"] = ratio.signature;
        s["noise_rms_si"] = ratio.noise;
        if (no_diagnose) {
          scores[k] = s;
          continue;
        }
        const fs::path ddir = job.dir / "diagnose";
        const auto t0 = std::chrono::steady_clock::now();
        const int drc = Run(sprung + " diagnose " + ShellQuote(case_dir.string()) + " --measured " +
                            ShellQuote(bench.string()) + " -o " + ShellQuote(ddir.string()) +
                            " -q > " + ShellQuote((job.dir / "diagnose.log").string()) + " 2>&1");
        const double secs =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        nlohmann::json dj;
        if (drc == 0 && fs::exists(ddir / "diagnose.json")) {
          std::ifstream in(ddir / "diagnose.json");
          dj = nlohmann::json::parse(in, nullptr, false);
          if (dj.is_discarded()) dj = nlohmann::json();
        }
        std::string detail;
        s["category"] = Categorise(s["effective_expected"].get<std::string>(),
                                   job.cls->also_holds, drc, dj, &detail);
        s["outcome"] = detail;
        s["diagnose_exit_code"] = drc;
        s["seconds"] = secs;
        if (drc != 0) {
          std::ifstream in(job.dir / "diagnose.log");
          std::string line, last;
          while (std::getline(in, line))
            if (!line.empty()) last = line;
          s["diagnose_message"] = last;
        }
        sprung::WriteFileAtomic(score_path, s.dump(1));
        scores[k] = s;
        std::lock_guard<std::mutex> lock(mu);
        std::cout << "[" << std::setw(3) << k + 1 << "/" << list.size() << "] " << std::left
                  << std::setw(30) << job.cls->name << std::right << " seed " << job.seed
                  << " ratio " << std::setw(8) << Num(s["ratio"].get<double>(), 3) << "  "
                  << s["category"].get<std::string>() << " (" << detail << ", "
                  << Num(secs, 3) << " s)" << std::endl;
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(mu);
        std::cerr << "diag_scorecard: " << job.dir.string() << ": " << e.what() << "\n";
      }
    }
  };
  std::vector<std::thread> pool;
  for (int i = 0; i < jobs; ++i) pool.emplace_back(work);
  for (auto& t : pool) t.join();

  if (no_diagnose) {
    std::cout << "\nclass, seed, magnitude, ratio (max over channels), channel, speed source\n";
    for (const auto& s : scores) {
      if (s.is_null()) continue;
      std::cout << std::left << std::setw(30) << s["class"].get<std::string>() << std::right
                << std::setw(6) << s["seed"].get<int>() << std::setw(12)
                << Num(s["magnitude"].get<double>(), 4) << " " << std::setw(24)
                << s["magnitude_unit"].get<std::string>() << std::setw(10)
                << Num(s["ratio"].get<double>(), 3) << "  " << s["ratio_channel"].get<std::string>()
                << "  " << s["speed_source"].get<std::string>() << "\n";
    }
    return 0;
  }

  // Confusion tables.
  std::map<std::string, Tally> overall, per_class, per_bin, per_speed, null_speed;
  std::vector<double> times;
  std::vector<std::string> class_order, bin_order = {"ratio < 0.1",     "0.1 <= ratio < 0.3",
                                                     "0.3 <= ratio < 1", "1 <= ratio < 3",
                                                     "3 <= ratio < 10",  "ratio >= 10"};
  for (const auto& c : classes) class_order.push_back(c.name);
  int strong = 0, strong_right = 0, confident_wrong = 0, nulls = 0, null_alarms = 0;
  nlohmann::json all = nlohmann::json::array();
  std::string csv =
      "class,expected,seed,magnitude,magnitude_unit,ratio,ratio_channel,speed_source,category,"
      "outcome,seconds,diagnose_exit_code\n";
  for (const auto& s : scores) {
    if (s.is_null() || !s.contains("category")) continue;
    all.push_back(s);
    const std::string cat = s["category"], cls = s["class"],
                      exp = s.value("effective_expected", s["expected"].get<std::string>());
    const double r = s["ratio"];
    overall["all files"].Add(cat);
    per_class[cls].Add(cat);
    if (!exp.empty()) per_bin[RatioBin(r)].Add(cat);
    (exp.empty() ? null_speed : per_speed)[s["speed_source"].get<std::string>()].Add(cat);
    if (cat != "failed") times.push_back(s["seconds"]);
    if (!exp.empty() && r >= 3) ++strong, strong_right += cat == "right";
    confident_wrong += cat == "confident_wrong" || cat == "wrong_list";
    if (exp.empty()) ++nulls, null_alarms += cat == "false_alarm";
    std::string outcome = s["outcome"];
    std::replace(outcome.begin(), outcome.end(), ',', ';');
    csv += cls + "," + exp + "," + std::to_string(s["seed"].get<int>()) + "," +
           Num(s["magnitude"].get<double>(), 6) + "," + s["magnitude_unit"].get<std::string>() +
           "," + Num(r, 4) + "," + s["ratio_channel"].get<std::string>() + "," +
           s["speed_source"].get<std::string>() + "," + cat + "," + outcome + "," +
           Num(s["seconds"].get<double>(), 4) + "," +
           std::to_string(s["diagnose_exit_code"].get<int>()) + "\n";
  }
  sprung::WriteFileAtomic(root / "scorecard.csv", csv);
  sprung::WriteFileAtomic(root / "scorecard.json", all.dump(1));
  std::cout << "\nCategories: right = exactly the hidden effect (or none on a null file; or only "
               "effects the file holds: sensor_position and/or sensor_orientation on "
               "sensor_position+tilt); "
               "too_weak = \"evidence too weak\"; missed = none found / unexplained residual on "
               "a file with an effect; wrong_list = the hidden effect among others; "
               "confident_wrong = other effects only; false_alarm = anything but none found / too "
               "weak on a null file; failed = diagnose refused the file (exit code != 0).\n";
  PrintTable("Overall", overall, {"all files"});
  PrintTable("Per effect class (expected answer: the library candidate of that effect)", per_class,
             class_order);
  PrintTable("Files with an effect, per signature/noise ratio (max over channels of RMS(clean "
             "with - clean without) / RMS(bench - clean with))",
             per_bin, bin_order);
  std::vector<std::string> speed_order = {"direct", "encoder", "encoder (no header)",
                                          "tachometer", "tachometer (no header)"};
  PrintTable("Files with an effect, per speed source", per_speed, speed_order);
  PrintTable("Null files, per speed source", null_speed, speed_order);
  std::sort(times.begin(), times.end());
  std::cout << "\nTime per diagnosed file (wall, s, " << jobs << " processes at a time): ";
  if (times.empty()) {
    std::cout << "none\n";
  } else {
    double sum = 0;
    for (double t : times) sum += t;
    std::cout << "median " << Num(times[times.size() / 2], 3) << ", mean "
              << Num(sum / static_cast<double>(times.size()), 3) << ", max "
              << Num(times.back(), 3) << " (" << times.size() << " files)\n";
  }
  const auto pct = [](int a, int b) { return b ? Num(100.0 * a / b, 3) + " %" : std::string("n/a"); };
  std::cout << "\nGoals (issue 14):\n"
            << "  right where ratio >= 3:       " << strong_right << " / " << strong << " = "
            << pct(strong_right, strong) << "   (goal >= 95 %)\n"
            << "  confident-wrong (incl. lists): " << confident_wrong << "   (goal 0)\n"
            << "  false alarms on null files:   " << null_alarms << " / " << nulls << " = "
            << pct(null_alarms, nulls) << "   (goal <= 5 %)\n"
            << "  time per file:                max "
            << (times.empty() ? std::string("n/a") : Num(times.back(), 3) + " s")
            << "   (goal <= 60 s on 2 cores)\n"
            << "Files: " << (root / "scorecard.csv").string() << ", per file <dir>/score.json\n";
  return 0;
}
