// The diagnosis scorecard's hardest cases as regression tests (issue 14):
// bench data from `sprung synth` with a non-ideal measurement chain or an
// effect form the library does not have, `sprung diagnose` with DEFAULT
// options (the whole library, alignment on), as a user would run it. The
// short household case (tests/data/validate/hidden) keeps them quick.
//   - null data with the speed from an encoder (header states it, and not),
//     and with a 12 ms trigger offset: nothing may be found, the verdict is
//     "none found";
//   - a form mismatch: oil damping that also damps the block's rotation:
//     the verdict names oil damping (alone);
//   - a large sensor offset (8.4 mm, beyond the library's plausible 5 mm):
//     the verdict names the sensor position, fitted near the truth;
//   - a torque build-up behind a trigger offset: the lag is fitted near the
//     truth (the offset refined per model, not absorbing the lag);
//   - more bearing friction behind a trigger offset, a headerless 60-pulse
//     tachometer and a hole before the middle of the record (session-9 blind
//     bearing_friction s1026): the offset is found on the whole record, and
//     bearing friction alone is named;
//   - soft stoppers (a tenth of the library's former fixed contact
//     stiffness; session-10 blind stoppers(soft) s1030): the stopper form
//     that fits the contact stiffness with the clearance is named.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

namespace {

namespace fs = std::filesystem;

const std::string kSrc = SPRUNG_SOURCE_DIR;
const fs::path kCase = fs::path(kSrc) / "tests/data/validate/hidden/case.toml";

std::string Read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

int Sprung(const std::string& args, const fs::path& log) {
  const std::string cmd = std::string(SPRUNG_CLI) + " " + args + " -q > " + log.string() + " 2>&1";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

fs::path Tmp(const std::string& name) {
  const fs::path p =
      fs::temp_directory_path() / ("sprung_score_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

// The case with its data path absolute and `extra` appended, in dir.
fs::path WriteCase(const fs::path& dir, const std::string& extra) {
  std::string s = Read(kCase);
  const std::string rel = "../../../../cases/household-r600a/pmap_household.csv";
  const auto at = s.find(rel);
  EXPECT_NE(at, std::string::npos);
  if (at != std::string::npos) s.replace(at, rel.size(), kSrc + "/cases/household-r600a/pmap_household.csv");
  const fs::path p = dir / "truth.toml";
  std::ofstream(p) << s << extra;
  return p;
}

// synth (truth case, chain arguments) then diagnose (the case without the
// effect, default options plus `diagnose_args`); returns diagnose.json.
nlohmann::json SynthAndDiagnose(const std::string& name, const std::string& extra_case,
                                const std::string& synth_args,
                                const std::string& diagnose_args = "") {
  const fs::path dir = Tmp(name);
  const fs::path truth = WriteCase(dir, extra_case), bench = dir / "bench.csv";
  EXPECT_EQ(Sprung("synth " + truth.string() + " " + synth_args + " -o " + bench.string(),
                   dir / "synth.log"),
            0)
      << Read(dir / "synth.log");
  const int rc = Sprung("diagnose " + kCase.string() + " --measured " + bench.string() + " " +
                            diagnose_args + " -o " + (dir / "diag").string(),
                        dir / "diagnose.log");
  EXPECT_EQ(rc, 0) << "diagnose refused the file: " << Read(dir / "diagnose.log");
  std::ifstream in(dir / "diag" / "diagnose.json");
  if (!in) return {};
  const nlohmann::json j = nlohmann::json::parse(in);
  std::cout << "[ score ] " << name << ": " << j.value("verdict", "?") << " -- "
            << j.value("verdict_sentence", "") << "\n";
  return j;
}

std::vector<std::string> Found(const nlohmann::json& j) {
  std::vector<std::string> f;
  if (j.contains("found"))
    for (const auto& x : j["found"]) f.push_back(x.get<std::string>());
  return f;
}

TEST(ScorecardCase, NullWithEncoderSpeedFindsNothing) {
  // The typical chain: speed from a 4096-count encoder, 2 ms smoothing,
  // stated in the header; 1/f drift on the accelerometer.
  const nlohmann::json j = SynthAndDiagnose("null_encoder", "", "--chain typical --seed 31");
  ASSERT_FALSE(j.is_null());
  EXPECT_EQ(j["verdict"], "none found (residual consistent with noise)") << j["verdict_sentence"];
  EXPECT_TRUE(Found(j).empty());
}

TEST(ScorecardCase, NullWithEncoderSpeedNotInTheHeaderFindsNothing) {
  // The same bench without the header lines: diagnose must cope.
  const nlohmann::json j = SynthAndDiagnose(
      "null_encoder_noheader", "",
      "--chain typical --encoder-counts 1024 --speed-smoothing 0.001 --no-chain-header --seed 32");
  ASSERT_FALSE(j.is_null());
  EXPECT_EQ(j["verdict"], "none found (residual consistent with noise)") << j["verdict_sentence"];
  EXPECT_TRUE(Found(j).empty());
}

TEST(ScorecardCase, NullWithATwelveMillisecondTriggerOffsetFindsNothing) {
  // The bench trigger 12 ms late (the typical chain otherwise). The last
  // sample lies just past the model grid; paired as (0, 0) it pinned the
  // crank-angle correlation at lag 0 (0.0065 ms found, base chi2/n ~3500:
  // "evidence too weak"). The offset must be found and removed.
  const nlohmann::json j =
      SynthAndDiagnose("null_trigger", "", "--chain typical --trigger-offset 0.012 --seed 3");
  ASSERT_FALSE(j.is_null());
  EXPECT_NEAR(j["trigger_offset_s"].get<double>(), 0.012, 0.05e-3) << j["alignment"];
  EXPECT_LT(j["base"]["chi2_per_n_holdout"].get<double>(), j["noise_limit_chi2_per_n"].get<double>());
  EXPECT_EQ(j["verdict"], "none found (residual consistent with noise)") << j["verdict_sentence"];
  EXPECT_TRUE(Found(j).empty());
}

TEST(ScorecardCase, OilDampingThatAlsoDampsRotationIsNamedOilDamping) {
  // A form the library's oil_damping (translation only) lacks: the moment
  // -c_r omega as well. The ideal chain keeps the test on the form alone.
  const nlohmann::json j = SynthAndDiagnose(
      "oil_rotation",
      "\n[oil_damping]\npoint = \"[8, 0, -45] mm\"\nc = \"20 N s/m\"\nc_rotational = \"0.05 N m s/rad\"\n",
      "--chain ideal --seed 33");
  ASSERT_FALSE(j.is_null());
  EXPECT_EQ(j["verdict"], "one effect found") << j["verdict_sentence"];
  const auto f = Found(j);
  ASSERT_EQ(f.size(), 1u) << j["verdict_sentence"];
  EXPECT_EQ(f[0].rfind("oil_damping", 0), 0u) << f[0];
}

TEST(ScorecardCase, LargeSensorOffsetIsNamedAndFittedNearTheTruth) {
  // The sensor sits 8.4 mm from the point the header states (the library's
  // plausible range is 5 mm per axis): the best explanation must still win.
  const nlohmann::json j =
      SynthAndDiagnose("sensor_offset", "", "--chain ideal --sensor-offset 6,-5,3 --seed 34");
  ASSERT_FALSE(j.is_null());
  EXPECT_EQ(j["verdict"], "one effect found") << j["verdict_sentence"];
  const auto f = Found(j);
  ASSERT_EQ(f.size(), 1u) << j["verdict_sentence"];
  EXPECT_EQ(f[0].rfind("sensor_position", 0), 0u) << f[0];
  for (const auto& c : j["candidates"]) {
    if (c["name"] != f[0]) continue;
    const double truth[3] = {6e-3, -5e-3, 3e-3};
    for (int i = 0; i < 3 && i < static_cast<int>(c["fitted"].size()); ++i)
      EXPECT_NEAR(c["fitted"][i]["value_si"].get<double>(), truth[i], 0.5e-3)
          << c["fitted"][i]["name"];
  }
}

TEST(ScorecardCase, TorqueLagBehindATriggerOffsetIsFittedNearTheTruth) {
  // A 1 ms torque build-up and a 4 ms trigger offset (the typical chain).
  // The offset is found against the base model, which has no lag: 4.72 ms
  // comes back, the lag absorbed into it, and a model with the lag fitted
  // against that fixed offset ended at tau 0.35 ms, held-out chi2/n 54 ->
  // 9.0 (limit 1.49). With the offset refined per model (FitSetupOptions::
  // refine_offset) the fit reaches the lag and the noise level. On this
  // short case the whole library reads "ambiguous: motor_torque_lag or
  // bearing_friction" (both delay the short run-up), so the fit is tested
  // with the one candidate.
  const nlohmann::json j = SynthAndDiagnose(
      "torque_lag", "\n[motor_buildup]\ntime_constant = \"1 ms\"\n",
      "--chain typical --trigger-offset 0.004 --seed 35", "--candidates motor_torque_lag");
  ASSERT_FALSE(j.is_null());
  EXPECT_EQ(j["verdict"], "one effect found") << j["verdict_sentence"];
  const auto& c = j["steps"][0]["ranked"][0];
  ASSERT_EQ(c["name"], "motor_torque_lag");
  EXPECT_NEAR(c["fitted"][0]["value_si"].get<double>(), 1e-3, 0.1e-3) << c["fit_message"];
  EXPECT_LT(c["chi2_per_n_holdout"].get<double>(), j["noise_limit_chi2_per_n"].get<double>());
}

TEST(ScorecardCase, FrictionBehindAHoleBeforeTheMiddleIsAlignedAndNamedAlone) {
  // The session-9 blind wrong list bearing_friction s1026 on the short case:
  // 8 % more bearing friction than the case (which has [friction]), a 2.8 ms
  // trigger offset, a 60-pulse tachometer without the header lines, one 50 ms
  // hole at 0.303-0.354 s (seed 4), so the longest hole-free run is the part
  // after it, without the run-up. Aligned on that part alone the offset came
  // out -0.47 ms (3.3 ms off: the coast-down is what friction changes), the
  // per-model refinement stopped at its 2 ms limit and the verdict was
  // "evidence too weak" (base held-out chi2/n 691 left as it was). On the
  // whole record: 2.10 ms, refined to 2.83 ms, bearing_friction 317 -> 0.60
  // (limit 1.51).
  const std::string friction = "\n[friction]\ncoulomb = \"0.01 N m\"\nviscous = \"0.0002 N m s/rad\"\n";
  const fs::path dir = Tmp("friction_hole"), base_dir = Tmp("friction_hole_base");
  const fs::path base = WriteCase(base_dir, friction);
  const fs::path truth = WriteCase(
      dir, "\n[friction]\ncoulomb = \"0.0108 N m\"\nviscous = \"0.000216 N m s/rad\"\n");
  const fs::path bench = dir / "bench.csv";
  ASSERT_EQ(Sprung("synth " + truth.string() +
                       " --speed-source tachometer --tacho-pulses 60 --no-chain-header --holes 1 "
                       "--hole-length 0.05 --trigger-offset 0.0028 --seed 4 -o " + bench.string(),
                   dir / "synth.log"),
            0)
      << Read(dir / "synth.log");
  ASSERT_EQ(Sprung("diagnose " + base.string() + " --measured " + bench.string() + " -o " +
                       (dir / "diag").string(),
                   dir / "diagnose.log"),
            0)
      << Read(dir / "diagnose.log");
  std::ifstream in(dir / "diag" / "diagnose.json");
  ASSERT_TRUE(in);
  const nlohmann::json j = nlohmann::json::parse(in);
  std::cout << "[ score ] friction_hole: " << j.value("verdict_sentence", "") << "\n";
  const double found = j["trigger_offset_s"].get<double>();
  const double refined = j["trigger_offset_refined_s"].get<double>();
  EXPECT_NEAR(found, 2.8e-3, 1.5e-3) << j["alignment"];
  EXPECT_LT(std::abs(refined), 2e-3 - 1e-6) << "refinement at its limit";
  EXPECT_NEAR(found + refined, 2.8e-3, 0.1e-3);
  EXPECT_EQ(j["verdict"], "one effect found") << j["verdict_sentence"];
  EXPECT_EQ(Found(j), std::vector<std::string>{"bearing_friction"}) << j["verdict_sentence"];
  EXPECT_LT(j["final"]["chi2_per_n_holdout"].get<double>(), j["noise_limit_chi2_per_n"].get<double>());
}

TEST(ScorecardCase, SoftStoppersAreFittedWithTheirContactStiffness) {
  // Pins in the four spring coils at 1.0 mm (the short case's largest
  // lateral excursion at the springs is 1.22 mm), Hunt-Crossley 2e6 N/m^1.5
  // where the library's form had 2e7 fixed: at 2e7 the clearance went to
  // 1.11 mm and a residual was left for a lateral spring form to take
  // (blind s1030: "stoppers, spring_lateral_stiffness_spring1"). The typical
  // chain; the two stopper forms alone (the whole library is the blind run's).
  std::string stoppers;
  for (const char* p : {"[60, 55, -85] mm", "[-60, 55, -85] mm", "[-60, -55, -85] mm",
                        "[60, -55, -85] mm"})
    stoppers += std::string("\n[[stopper]]\ntype = \"radial\"\npoint = \"") + p +
                "\"\naxis = [0, 0, 1]\nclearance = \"1.0 mm\"\nstiffness = \"2e6 N/m^1.5\"\n";
  const nlohmann::json j = SynthAndDiagnose("soft_stoppers", stoppers, "--chain typical --seed 36",
                                            "--candidates stoppers,stoppers_stiffness");
  ASSERT_FALSE(j.is_null());
  EXPECT_EQ(j["verdict"], "one effect found") << j["verdict_sentence"];
  EXPECT_EQ(Found(j), std::vector<std::string>{"stoppers_stiffness"}) << j["verdict_sentence"];
  const auto& c = j["steps"][0]["ranked"][0];
  ASSERT_EQ(c["name"], "stoppers_stiffness");
  ASSERT_EQ(c["fitted"].size(), 2u);
  EXPECT_NEAR(c["fitted"][0]["value_si"].get<double>(), 1.0e-3, 0.03e-3) << c["fit_message"];
  const double k = c["fitted"][1]["value_si"].get<double>();
  EXPECT_GT(k, 2e6 / 1.5) << c["fit_message"];
  EXPECT_LT(k, 2e6 * 1.5) << c["fit_message"];
  EXPECT_LT(c["chi2_per_n_holdout"].get<double>(), j["noise_limit_chi2_per_n"].get<double>());
}

}  // namespace
