// Hidden-effect tests of `sprung diagnose` (end to end through the CLI):
// synthetic bench data (`sprung synth`: virtual sensor, noise, quantisation,
// seeded) from the short household case WITH an effect switched on; diagnose
// gets the case with it OFF. The hidden effect must rank first and be
// accepted, its fitted parameters must lie within two standard errors of the
// truth, and the held-out error must fall to the noise level. In the null
// case (data from the case itself) nothing may be accepted, over 5 seeds.
// Then the "add it and watch the error fall" path: compare before and after
// adding the found effect, history.csv shows the error falling.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

const std::string kSrc = SPRUNG_SOURCE_DIR;
const fs::path kCaseOff = fs::path(kSrc) / "tests/data/validate/hidden/case.toml";

std::string Read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void Write(const fs::path& p, const std::string& s) {
  std::ofstream out(p);
  out << s;
}

int Sprung(const std::string& args) {
  const std::string cmd = std::string(SPRUNG_CLI) + " " + args + " -q > /dev/null 2>&1";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

fs::path Tmp(const std::string& name) {
  const fs::path p =
      fs::temp_directory_path() / ("sprung_hidden_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

void Replace(std::string& s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  ASSERT_NE(at, std::string::npos) << from;
  s.replace(at, from.size(), to);
}

// The case with its data path made absolute, so that copies work in a temp dir.
std::string CaseText() {
  std::string s = Read(kCaseOff);
  Replace(s, "../../../../cases/household-r600a/pmap_household.csv",
          kSrc + "/cases/household-r600a/pmap_household.csv");
  return s;
}

struct Hidden {
  std::string candidate;
  std::function<void(std::string&)> switch_on;  // edits the case text
  std::vector<double> truth_si;                 // the candidate's fitted parameters
  std::string competitors;                      // other candidates offered
  std::uint64_t seed;
  std::string extra_args = "";  // e.g. --channels
  /// Empty: every parameter within two standard errors of the truth. Else an
  /// absolute tolerance per parameter (SI), for an ill-conditioned pair.
  std::vector<double> abs_tol = {};
  /// sensor_position: the header line of the true position (replaced by the nominal one).
  std::string true_position_header = "# accelerometer_position_mm: 48, 38, 21.5";
  std::string expected_warning = "";  ///< a phrase the verdict's warnings must contain ("" = none)
};

// The data have no trigger offset, and aligning them on the crank speed of
// the BASE model (which lacks the hidden effect) would bias time-sensitive
// effects by tens of microseconds: --no-align.
nlohmann::json Diagnose(const fs::path& dir, const std::string& measured,
                        const std::string& candidates, const std::string& extra = "") {
  const fs::path out = dir / "diag";
  const int rc =
      Sprung("diagnose " + kCaseOff.string() + " --measured " + measured + " --candidates " +
             candidates + " --no-align " + extra + " -o " + out.string());
  EXPECT_EQ(rc, 0);
  std::ifstream in(out / "diagnose.json");
  if (!in) return {};
  return nlohmann::json::parse(in);
}

void Print(const std::string& title, const nlohmann::json& j) {
  std::cout << "[ hidden ] " << title << ": " << j.value("verdict", "?") << " ("
            << j.value("seconds", 0.0) << " s)\n";
  for (const auto& c : j["candidates"]) {
    std::cout << "    " << c["rank"] << " " << c["name"].get<std::string>() << " dBIC "
              << c["delta_bic"] << " holdout chi2/n " << c["chi2_per_n_holdout"] << " accepted "
              << c["accepted"] << "\n";
  }
}

void RunHidden(const Hidden& h) {
  const fs::path dir = Tmp(h.candidate);
  std::string on = CaseText();
  h.switch_on(on);
  Write(dir / "case_on.toml", on);
  const fs::path meas = dir / "bench.csv";
  ASSERT_EQ(Sprung("synth " + (dir / "case_on.toml").string() + " --chain ideal --seed " +
                   std::to_string(h.seed) + " -o " + meas.string()),
            0);
  if (h.candidate == "sensor_position") {
    // The bench file states the NOMINAL position; the sensor was elsewhere.
    std::string m = Read(meas);
    Replace(m, h.true_position_header, "# accelerometer_position_mm: 45, 40, 20");
    Write(meas, m);
  }
  const nlohmann::json j =
      Diagnose(dir, meas.string(), h.candidate + "," + h.competitors, h.extra_args);
  ASSERT_FALSE(j.is_null());
  Print(h.candidate, j);
  const auto& first = j["candidates"][0];
  EXPECT_EQ(first["name"], h.candidate);
  EXPECT_TRUE(first["accepted"].get<bool>()) << first["reason"];
  EXPECT_EQ(j["verdict"], "one effect found") << j["verdict_sentence"];
  ASSERT_EQ(first["fitted"].size(), h.truth_si.size());
  for (std::size_t i = 0; i < h.truth_si.size(); ++i) {
    const auto& p = first["fitted"][i];
    const double v = p["value_si"], se = p["standard_error_si"];
    std::cout << "    fitted " << p["name"].get<std::string>() << " = " << v << " +- " << se
              << " (SI), truth " << h.truth_si[i]
              << ", |error|/se = " << std::abs(v - h.truth_si[i]) / se << "\n";
    if (h.abs_tol.empty())
      EXPECT_LE(std::abs(v - h.truth_si[i]), 2.0 * se) << p["name"];
    else
      EXPECT_LE(std::abs(v - h.truth_si[i]), h.abs_tol[i]) << p["name"];
    EXPECT_GT(se, 0.0);
  }
  // The held-out error falls to the noise level once the effect is added.
  EXPECT_LE(first["chi2_per_n_holdout"].get<double>(), j["noise_limit_chi2_per_n"].get<double>());
  EXPECT_GT(j["base"]["chi2_per_n_holdout"].get<double>(),
            j["noise_limit_chi2_per_n"].get<double>());
  EXPECT_FALSE(j["add_to_case"].get<std::string>().empty());
  EXPECT_TRUE(fs::exists(j["case_with_effect"].get<std::string>()));
  // One answer, not a list: the forward selection stops after the hidden effect.
  EXPECT_EQ(j["found"].size(), 1u) << j["verdict_sentence"];
  ASSERT_GE(j["steps"].size(), 1u);
  EXPECT_EQ(j["steps"][0]["added"], h.candidate);
  std::string warnings;
  for (const auto& w : j["warnings"]) warnings += w.get<std::string>() + "\n";
  if (h.expected_warning.empty())
    EXPECT_TRUE(warnings.empty()) << warnings;
  else
    EXPECT_NE(warnings.find(h.expected_warning), std::string::npos) << warnings;
  fs::remove_all(dir);
}

const char* kOthers =
    "tube_stiffness,crank_unbalance,motor_pulsation,oil_damping,bearing_friction,sensor_position";

TEST(HiddenEffect, DischargeTubeStiffness) {
  RunHidden({"tube_stiffness",
             [](std::string& s) {
               Replace(s, "enabled = false", "enabled = true");
               Replace(s, "k_translational = \"0 N/m\"", "k_translational = \"1500 N/m\"");
             },
             {1500.0, 0.0},  // k_translational, k_rotational (the tube's general form)
             "oil_damping,sensor_position,placebo_force_y,placebo_drift",
             4});
}

TEST(HiddenEffect, CrankUnbalance) {
  const double me = 1.5e-4, ph = 60.0 * M_PI / 180;
  RunHidden({"crank_unbalance",
             [](std::string& s) {
               s += "\n[crank_unbalance]\nmass_radius = \"1.5e-4 kg m\"\nphase = \"60 deg\"\n";
             },
             {me * std::cos(ph), me * std::sin(ph)},
             "motor_pulsation,tube_stiffness,placebo_force_y,placebo_drift",
             4});
}

TEST(HiddenEffect, MotorPulsation) {
  const double a = 0.15, ph = 30.0 * M_PI / 180;
  RunHidden(
      {"motor_pulsation",
       [](std::string& s) { s += "\n[motor_pulsation]\namplitude = 0.15\nphase = \"30 deg\"\n"; },
       {a * std::cos(ph), a * std::sin(ph)},
       "crank_unbalance,bearing_friction,placebo_force_x,placebo_drift",
       5});
}

TEST(HiddenEffect, OilDamping) {
  RunHidden({"oil_damping",
             [](std::string& s) {
               s += "\n[oil_damping]\npoint = \"[8, 0, -45] mm\"\nc = \"20 N s/m\"\n";
             },
             {20.0, 0.0},  // c, c_rotational (the damping's general form)
             "tube_stiffness,bearing_friction,placebo_force_y,placebo_drift",
             6});
}

TEST(HiddenEffect, BearingFriction) {
  RunHidden({"bearing_friction",
             [](std::string& s) { s += "\n[friction]\nviscous = \"0.0002 N m s/rad\"\n"; },
             // A friction error shifts the crank phase: the accelerations then differ by
             // whole cycles and their least-squares landscape is multimodal. The crank
             // speed is smooth in the friction parameters: fit on it.
             // Viscous and Coulomb torque are nearly collinear in the crank speed
             // (correlation ~ -1): the fit reaches the noise level but stops a few
             // standard errors from the truth along that valley, so the parameters
             // are checked against stated tolerances (1 % of c_v; T_c < 1e-3 N m).
             {2e-4, 0.0},
             "motor_pulsation,oil_damping,placebo_force_y,placebo_drift",
             7,
             "--channels crank_speed_rpm",
             {2e-6, 1e-3}});
}

TEST(HiddenEffect, SensorPositionError) {
  RunHidden({"sensor_position",
             [](std::string& s) {
               Replace(s, "point = \"[45, 40, 20] mm\"", "point = \"[48, 38, 21.5] mm\"");
             },
             {0.003, -0.002, 0.0015},
             "tube_stiffness,oil_damping,placebo_force_y,placebo_drift",
             10});
}

// Form mismatch: the bench's pulsation has a constant amplitude in N m, not a
// share of the curve torque. Both forms are offered; the absolute one is the
// better supported and is named, the relative one is not added on top.
TEST(HiddenEffect, PulsationInNewtonMetresIsNamedInItsForm) {
  const double a = 0.06, ph = 30.0 * M_PI / 180;
  RunHidden({"motor_pulsation_absolute",
             [](std::string& s) {
               s += "\n[motor_pulsation]\ntorque_amplitude = \"0.06 N m\"\nphase = \"30 deg\"\n";
             },
             {a * std::cos(ph), a * std::sin(ph)},
             "motor_pulsation,crank_unbalance,placebo_force_x,placebo_drift",
             5});
}

// A sensor far from its stated point (9.5 mm, beyond the 5 mm physical range):
// the best explanation is accepted, the out-of-range value is a warning.
TEST(HiddenEffect, LargeSensorOffsetIsAcceptedWithAWarning) {
  RunHidden({"sensor_position",
             [](std::string& s) {
               Replace(s, "point = \"[45, 40, 20] mm\"", "point = \"[53, 35, 22] mm\"");
             },
             {0.008, -0.005, 0.002},
             "tube_stiffness,oil_damping,placebo_force_y,placebo_drift",
             12,
             "",
             {},
             "# accelerometer_position_mm: 53, 35, 22",
             "sensor_position: dx = "});
}

// Null data whose crank speed comes from a quantised encoder (1024 counts per
// revolution, differentiated over 1 ms): no noise before motor-on, noise while
// the crank turns. Diagnosed as a user would (alignment on), with the whole
// physical library: nothing may be accepted.
TEST(HiddenEffect, NullWithEncoderSpeedAcceptsNothing) {
  const fs::path dir = Tmp("encoder");
  Write(dir / "case.toml", CaseText());
  ASSERT_EQ(Sprung("synth " + (dir / "case.toml").string() + " --seed 3 -o " +
                   (dir / "noisy.csv").string()),
            0);
  ASSERT_EQ(Sprung("synth " + (dir / "case.toml").string() + " --seed 3 --noise-scale 0 -o " +
                   (dir / "clean.csv").string()),
            0);
  // Encoder chain: quantise the clean angle, differentiate over M = 2 samples (centred).
  const int counts = 1024;
  const double q = 360.0 / counts;
  auto rows = [](const std::string& text, std::vector<std::string>* header,
                 std::vector<std::vector<double>>* data) {
    std::stringstream ss(text);
    std::string line;
    while (std::getline(ss, line)) {
      if (line.empty()) continue;
      if (line[0] == '#' || line.rfind("time_s", 0) == 0) {
        header->push_back(line);
        continue;
      }
      std::vector<double> r;
      std::stringstream ls(line);
      std::string cell;
      while (std::getline(ls, cell, ',')) r.push_back(std::atof(cell.c_str()));
      data->push_back(r);
    }
  };
  std::vector<std::string> hn, hc;
  std::vector<std::vector<double>> noisy, clean;
  rows(Read(dir / "noisy.csv"), &hn, &noisy);
  rows(Read(dir / "clean.csv"), &hc, &clean);
  ASSERT_EQ(noisy.size(), clean.size());
  ASSERT_EQ(hn.back(), "time_s,crank_angle_deg,crank_speed_rpm,cylinder_pressure_bar,acc_x_ms2,"
                       "acc_y_ms2,acc_z_ms2");
  const double dt = clean[1][0] - clean[0][0];
  std::vector<double> theta(clean.size());
  for (std::size_t k = 0; k < clean.size(); ++k) theta[k] = std::floor(clean[k][1] / q) * q;
  std::ostringstream out;
  out.precision(10);
  for (std::size_t i = 0; i + 1 < hn.size(); ++i) out << hn[i] << "\n";
  out << "# speed_source = encoder\n# encoder_counts_per_rev = " << counts
      << "\n# speed_smoothing_s = " << 2 * dt << "\n"
      << hn.back() << "\n";
  for (std::size_t k = 0; k < clean.size(); ++k) {
    const std::size_t a = std::min(clean.size() - 1, k + 1), b = k == 0 ? 0 : k - 1;
    std::vector<double> r = noisy[k];
    r[1] = theta[k];
    r[2] = (theta[a] - theta[b]) / (static_cast<double>(a - b) * dt) / 6.0;  // deg/s -> rpm
    for (std::size_t c = 0; c < r.size(); ++c) out << (c ? "," : "") << r[c];
    out << "\n";
  }
  const fs::path meas = dir / "encoder.csv";
  Write(meas, out.str());
  const fs::path o = dir / "diag";
  ASSERT_EQ(Sprung("diagnose " + kCaseOff.string() + " --measured " + meas.string() +
                   " --candidates " + kOthers +
                   ",motor_torque_lag,motor_pulsation_absolute,placebo_force_y,placebo_drift -o " +
                   o.string()),
            0);
  std::ifstream in(o / "diagnose.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  Print("null, encoder speed", j);
  EXPECT_EQ(j["verdict"], "none found (residual consistent with noise)") << j["verdict_sentence"];
  // The speed's sigma comes from where the motion is (none before motor-on).
  bool motion = false;
  for (const auto& c : j["noise"])
    if (c["channel"] == "crank_speed_rpm") {
      EXPECT_EQ(c["sigma_prestart_si"].get<double>(), 0.0);
      EXPECT_GT(c["sigma_si"].get<double>(), 0.0);
      motion = c["source"] == "motion (second differences)";
    }
  EXPECT_TRUE(motion);
  fs::remove_all(dir);
}

// Null data whose speed comes from a tachometer that the file does not state:
// diagnose detects the chain (pulses per revolution from the held values and
// the crank angle), says so, puts the model's speed through it and finds nothing.
TEST(HiddenEffect, NullWithTachometerSpeedWithoutHeaderAcceptsNothing) {
  const fs::path dir = Tmp("tacho");
  Write(dir / "case.toml", CaseText());
  const fs::path meas = dir / "tacho.csv";
  ASSERT_EQ(Sprung("synth " + (dir / "case.toml").string() +
                   " --speed-source tachometer --tacho-pulses 2 --no-chain-header --seed 5 -o " +
                   meas.string()),
            0);
  EXPECT_EQ(Read(meas).find("speed_source"), std::string::npos);
  const fs::path o = dir / "diag";
  ASSERT_EQ(Sprung("diagnose " + kCaseOff.string() + " --measured " + meas.string() +
                   " --candidates " + kOthers + ",motor_torque_lag,placebo_force_y,placebo_drift -o " +
                   o.string()),
            0);
  std::ifstream in(o / "diagnose.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  Print("null, tachometer speed without header", j);
  EXPECT_EQ(j["verdict"], "none found (residual consistent with noise)") << j["verdict_sentence"];
  bool detected = false;
  for (const auto& n : j["notes"])
    detected = detected || n.get<std::string>().find("detected from the data: tachometer with 2 "
                                                     "pulses/rev") != std::string::npos;
  EXPECT_TRUE(detected);
  bool speed_fitted = false;
  for (const auto& c : j["channels"]) speed_fitted = speed_fitted || c == "crank_speed_rpm";
  EXPECT_TRUE(speed_fitted);
  fs::remove_all(dir);
}

// Null case: data from the case itself. Nothing may be accepted; the
// false-positive rate over the seeds is printed and must be 0.
TEST(HiddenEffect, NullCaseAcceptsNothingOverFiveSeeds) {
  int false_positives = 0, runs = 0;
  for (std::uint64_t seed : {11, 12, 13, 14, 15}) {
    const fs::path dir = Tmp("null" + std::to_string(seed));
    Write(dir / "case.toml", CaseText());
    const fs::path meas = dir / "bench.csv";
    ASSERT_EQ(Sprung("synth " + (dir / "case.toml").string() + " --chain ideal --seed " + std::to_string(seed) +
                     " -o " + meas.string()),
              0);
    const nlohmann::json j =
        Diagnose(dir, meas.string(),
                 std::string(kOthers) + ",placebo_force_y,placebo_force_x,placebo_drift");
    ASSERT_FALSE(j.is_null());
    Print("null seed " + std::to_string(seed), j);
    ++runs;
    bool any = false;
    for (const auto& c : j["candidates"]) any = any || c["accepted"].get<bool>();
    false_positives += any;
    EXPECT_FALSE(any) << j["verdict_sentence"];
    EXPECT_TRUE(j["found"].empty());
    EXPECT_EQ(j["verdict"], "none found (residual consistent with noise)") << j["verdict_sentence"];
    fs::remove_all(dir);
  }
  std::cout << "[ hidden ] null case false-positive rate: " << false_positives << " / " << runs
            << "\n";
  EXPECT_EQ(false_positives, 0);
}

// Add it and watch the error fall: compare keeps history.csv per output
// folder; the case with the found effect gives a lower error than the base.
TEST(HiddenEffect, AddingTheFoundEffectLowersTheCompareError) {
  const fs::path dir = Tmp("history");
  std::string on = CaseText();
  Replace(on, "enabled = false", "enabled = true");
  Replace(on, "k_translational = \"0 N/m\"", "k_translational = \"1500 N/m\"");
  Write(dir / "case_on.toml", on);
  const fs::path meas = dir / "bench.csv";
  ASSERT_EQ(Sprung("synth " + (dir / "case_on.toml").string() + " --chain ideal --seed 9 -o " + meas.string()),
            0);
  const nlohmann::json j =
      Diagnose(dir, meas.string(), "tube_stiffness,oil_damping,placebo_force_y");
  ASSERT_EQ(j["verdict"], "one effect found");
  const std::string with = j["case_with_effect"];
  const fs::path cmp = dir / "compare";
  ASSERT_EQ(Sprung("compare " + kCaseOff.string() + " --measured " + meas.string() + " -o " +
                   cmp.string()),
            0);
  ASSERT_EQ(Sprung("compare " + with + " --measured " + meas.string() + " -o " + cmp.string()), 0);
  std::ifstream in(cmp / "history.csv");
  std::string line;
  std::getline(in, line);
  std::vector<double> err;
  std::vector<std::string> rev;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string f[4];
    for (auto& x : f) std::getline(ss, x, ',');
    rev.push_back(f[1]);
    err.push_back(std::atof(f[3].c_str()));
  }
  ASSERT_EQ(err.size(), 2u);
  EXPECT_NE(rev[0], rev[1]);  // two model revisions
  std::cout << "[ hidden ] compare mean NRMSE before / after adding tube_stiffness: " << err[0]
            << " / " << err[1] << "\n";
  EXPECT_LT(err[1], 0.5 * err[0]);
  fs::remove_all(dir);
}

}  // namespace

namespace {

// sprung calibrate end to end: two spring stiffnesses off by 10-15 % are
// recovered within their 95 % intervals, the error falls, and the calibrated
// case written is a valid case.
TEST(Calibrate, RecoversSpringStiffnessesWithIntervals) {
  const fs::path dir = Tmp("calibrate");
  const std::string truth = CaseText();
  Write(dir / "truth.toml", truth);
  std::string off = truth;
  Replace(off, "axial = { type = \"linear\", k = \"5000 N/m\" }",
          "axial = { type = \"linear\", k = \"4500 N/m\" }");
  Replace(off, "lateral = { type = \"linear\", k = \"3500 N/m\" }",
          "lateral = { type = \"linear\", k = \"3000 N/m\" }");
  Write(dir / "off.toml", off);
  const fs::path meas = dir / "bench.csv";
  ASSERT_EQ(Sprung("synth " + (dir / "truth.toml").string() + " --chain ideal --seed 21 -o " + meas.string()), 0);
  const fs::path out = dir / "cal";
  ASSERT_EQ(Sprung("calibrate " + (dir / "off.toml").string() + " --measured " + meas.string() +
                   " --keys spring_law.axial.k,spring_law.lateral.k --no-align -o " + out.string()),
            0);
  std::ifstream in(out / "calibrate.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  const double truths[] = {5000.0, 3500.0};
  for (int i = 0; i < 2; ++i) {
    const auto& p = j["parameters"][i];
    const double lo = p["ci95"][0], hi = p["ci95"][1];
    std::cout << "[ calibrate ] " << p["key"].get<std::string>() << " = " << p["estimate"] << " +- "
              << p["standard_error"] << " N/m, 95 % [" << lo << ", " << hi << "], truth "
              << truths[i] << "\n";
    EXPECT_LE(lo, truths[i]);
    EXPECT_GE(hi, truths[i]);
    EXPECT_LT(hi - lo, 0.01 * truths[i]);  // informative: the interval is narrow
  }
  EXPECT_GT(j["chi2_per_n_before"].get<double>(), 10.0);
  EXPECT_LT(j["chi2_per_n_after"].get<double>(), 1.3);
  EXPECT_NEAR(std::abs(j["correlation"][0][1].get<double>()),
              std::abs(j["correlation"][1][0].get<double>()), 1e-12);
  // The calibrated case simulates.
  ASSERT_EQ(Sprung("simulate " + j["calibrated_case"].get<std::string>() + " --no-report -o " +
                   (dir / "sim").string()),
            0);
  fs::remove_all(dir);
}

}  // namespace
