// sprung compare as a library call (validate/compare.h) and its model-revision
// history (compare_history.h): the synthetic bench of the short household
// case with a hidden crank unbalance, compared with the case as given and
// then with diagnose's `<case>-with-crank_unbalance.toml` in one history
// folder. The history names the effect added and its keys, and the mean
// NRMSE falls to the noise of the bench.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <unistd.h>

#include "sprung/atomic_file.h"
#include "sprung/case_file.h"
#include "sprung/errors.h"
#include "sprung/validate/compare.h"
#include "sprung/validate/compare_history.h"
#include "sprung/validate/fit.h"
#include "sprung/validate/measurement.h"
#include "sprung/validate/synth_case.h"

namespace sprung::validate {
namespace {

namespace fs = std::filesystem;

const fs::path kCase = fs::path(SPRUNG_SOURCE_DIR) / "tests/data/validate/hidden/case.toml";
const char* kUnbalance = "\n[crank_unbalance]\nmass_radius = \"3e-4 kg m\"\nphase = \"60 deg\"\n";

std::string Read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

fs::path TempDir(const std::string& name) {
  const fs::path d =
      fs::temp_directory_path() / ("sprung_test_compare_" + name + "_" + std::to_string(getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

TEST(CaseDiff, NamesEffectsAddedAndKeysWithOldAndNewValues) {
  const std::string text = Read(kCase);
  const CaseFile before = CaseFile::Parse(text, kCase);
  std::string t2 = text + kUnbalance;
  const auto at = t2.find("axial_damping = \"5 N s/m\"");
  ASSERT_NE(at, std::string::npos);
  t2.replace(at, 25, "axial_damping = \"6 N s/m\"");
  const CaseFile after = CaseFile::Parse(t2, kCase);
  const CaseChange c = DiffCases(before, after, "case.toml", "case-with-crank_unbalance.toml");
  ASSERT_EQ(c.effects_added.size(), 1u);  // the file name and the new section name the same effect
  EXPECT_EQ(c.effects_added[0], "crank_unbalance");
  ASSERT_EQ(c.keys_changed.size(), 3u);
  // In the order of CaseFile::ValuePaths (tables by name).
  EXPECT_EQ(c.keys_changed[0], "crank_unbalance.mass_radius: (none) -> 3e-4 kg m");
  EXPECT_EQ(c.keys_changed[1], "crank_unbalance.phase: (none) -> 60 deg");
  EXPECT_EQ(c.keys_changed[2], "spring_law.axial_damping: 5 N s/m -> 6 N s/m");
  EXPECT_EQ(c.ShortLabel(), "+crank_unbalance");
  EXPECT_EQ(c.Label(1),
            "added crank_unbalance; crank_unbalance.mass_radius: (none) -> 3e-4 kg m; and 2 more");
  // A section added by hand (no -with- name) is named by its section.
  const CaseChange by_hand = DiffCases(before, after, "case.toml", "case-2.toml");
  ASSERT_EQ(by_hand.effects_added.size(), 1u);
  EXPECT_EQ(by_hand.effects_added[0], "crank_unbalance");
  // An effect whose section has another name: the file's name only.
  const CaseChange lag = DiffCases(before, after, "case.toml", "case-with-motor_torque_lag.toml");
  ASSERT_EQ(lag.effects_added.size(), 1u);
  EXPECT_EQ(lag.effects_added[0], "motor_torque_lag");
  // Backwards: the section's keys are removed, no effect is added.
  const CaseChange back = DiffCases(after, before);
  EXPECT_TRUE(back.effects_added.empty());
  EXPECT_EQ(back.keys_changed.back(), "crank_unbalance.phase: 60 deg -> (removed)");
  EXPECT_TRUE(DiffCases(before, before).empty());
  EXPECT_EQ(DiffCases(before, before).Label(), "no change");
}

TEST(CompareHistory, AddingTheHiddenEffectIsNamedAndTheErrorFalls) {
  const fs::path dir = TempDir("history");
  const std::string text = Read(kCase);
  // The bench: the case with the hidden effect, a non-default chain (tachometer speed).
  SynthCaseOptions so;
  so.seed = 11;
  so.speed_source = "tachometer";
  so.tacho_pulses_per_rev = 60;
  const fs::path bench = dir / "bench.csv";
  WriteMeasurement(bench, SynthesizeCase(CaseFile::Parse(text + kUnbalance, kCase), so));
  // Diagnose's "add it" file: the case with the effect, data-file paths absolute.
  CaseFile with = CaseFile::Parse(text + kUnbalance, kCase);
  AbsolutizeDataPaths(with, kCase);
  const fs::path with_path = dir / "hidden-base-with-crank_unbalance.toml";
  WriteFileAtomic(with_path, with.ToToml());

  const fs::path cmp = dir / "compare";
  auto compare = [&](const fs::path& case_path, const std::string& when) {
    const CompareResult r =
        CompareCase(CaseFile::Load(case_path), ReadMeasurement(bench, {}), CompareOptions{});
    return AppendCompareHistory(cmp, r.compared_case, r.model_revision, "bench.csv",
                                r.mean_nrmse, when);
  };
  const HistoryRow r1 = compare(kCase, "2026-12-17T18:00:00Z");
  const HistoryRow r2 = compare(with_path, "2026-12-17T18:05:00Z");
  const HistoryRow r3 = compare(with_path, "2026-12-17T18:06:00Z");
  EXPECT_EQ(r1.change, "first revision");
  EXPECT_NE(r1.model_revision, r2.model_revision);
  EXPECT_EQ(r2.short_change, "+crank_unbalance");
  EXPECT_EQ(r2.change,
            "added crank_unbalance; crank_unbalance.mass_radius: (none) -> 3e-4 kg m; "
            "crank_unbalance.phase: (none) -> 60 deg");
  EXPECT_EQ(r3.change, "no change");
  EXPECT_TRUE(fs::exists(cmp / "history" / (r1.model_revision + ".toml")));

  // Read back: the rows, their labels and the error falling to the noise.
  const auto rows = HistoryOf(ReadCompareHistory(cmp), "bench.csv");
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[1].case_file, "hidden-base-with-crank_unbalance.toml");
  EXPECT_EQ(rows[1].change, r2.change);
  EXPECT_EQ(rows[1].short_change, "+crank_unbalance");
  std::cout << "[ compare ] mean NRMSE before / after adding crank_unbalance: "
            << rows[0].mean_nrmse << " / " << rows[1].mean_nrmse << "\n";
  EXPECT_GT(rows[0].mean_nrmse, 0.0);
  // The second revision is the bench's own model: what is left is the chain's
  // noise and quantisation (measured 0.106 -> 0.067 with seed 11).
  EXPECT_LT(rows[1].mean_nrmse, 0.75 * rows[0].mean_nrmse);
  EXPECT_DOUBLE_EQ(rows[2].mean_nrmse, rows[1].mean_nrmse);  // same case, same data
  fs::remove_all(dir);
}

TEST(CompareCase, RefusesAMeasurementWithNoChannelInCommon) {
  Measurement m;
  m.source = "empty.csv";
  m.sample_rate_hz = 1000;
  EXPECT_THROW(CompareCase(CaseFile::Load(kCase), m), InputError);
}

}  // namespace
}  // namespace sprung::validate
