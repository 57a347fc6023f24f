// Bench files as they come, end to end through the CLI: a record that covers
// only the start (written with CRLF line ends, a UTF-8 BOM, semicolons and
// decimal commas) and a record with a hole. compare, calibrate and diagnose
// work on the windows the record covers, say which are not covered, list the
// hole, and name the file in each of those messages; a hole enters no metric.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

const std::string kSrc = SPRUNG_SOURCE_DIR;
// The short household case (motor on 0 to 0.5 s, end 0.8 s; windows start
// [0, 0.3), steady [0.4, 0.5), stop [0.5, 0.8) s; 2 kHz sensor).
const fs::path kCase = fs::path(kSrc) / "tests/data/validate/hidden/case.toml";

std::string Read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void Write(const fs::path& p, const std::string& s) {
  std::ofstream out(p, std::ios::binary);
  out << s;
}

struct CliRun {
  int code = -1;
  std::string err;
};

CliRun Sprung(const std::string& args, const fs::path& dir) {
  const fs::path err = dir / "stderr.txt";
  const std::string cmd = std::string(SPRUNG_CLI) + " " + args + " > /dev/null 2> " + err.string();
  const int status = std::system(cmd.c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, Read(err)};
}

nlohmann::json Json(const fs::path& p) {
  std::ifstream in(p);
  return in ? nlohmann::json::parse(in) : nlohmann::json();
}

// Rows of a section 9 file whose time passes `keep`; the comment lines and the
// column names unchanged.
template <class Keep>
std::string Rows(const std::string& text, Keep keep) {
  std::stringstream in(text);
  std::string line, out;
  bool names = false;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || !names) {
      names |= !line.empty() && line[0] != '#';
      out += line + "\n";
      continue;
    }
    if (keep(std::stod(line.substr(0, line.find(','))))) out += line + "\n";
  }
  return out;
}

// The same file as a spreadsheet in a decimal-comma locale writes it: UTF-8
// BOM, CRLF, ';' between fields and ',' as the decimal mark (comments kept).
std::string AsSpreadsheet(const std::string& text) {
  std::stringstream in(text);
  std::string line, out = "\xEF\xBB\xBF";
  while (std::getline(in, line)) {
    if (!line.empty() && line[0] != '#') {
      for (char& c : line) c = c == ',' ? ';' : c == '.' ? ',' : c;
    }
    out += line + "\r\n";
  }
  return out;
}

class BenchRecords : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("sprung_records_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    std::string c = Read(kCase);
    const std::string rel = "../../../../cases/household-r600a/pmap_household.csv";
    c.replace(c.find(rel), rel.size(), kSrc + "/cases/household-r600a/pmap_household.csv");
    Write(dir_ / "truth.toml", c);
    const std::string k = "axial = { type = \"linear\", k = \"5000 N/m\" }";
    c.replace(c.find(k), k.size(), "axial = { type = \"linear\", k = \"4600 N/m\" }");
    Write(dir_ / "off.toml", c);
    ASSERT_EQ(Sprung("synth " + (dir_ / "truth.toml").string() + " -q --seed 8 -o " +
                         (dir_ / "full.csv").string(),
                     dir_)
                  .code,
              0);
    const std::string full = Read(dir_ / "full.csv");
    // Only the start: 0.05 s before motor-on to 0.35 s.
    Write(dir_ / "partial.csv",
          AsSpreadsheet(Rows(full, [](double t) { return t >= -0.05 && t < 0.35; })));
    // A 0.1 s hole in the stop window: [0.6, 0.7) s missing.
    Write(dir_ / "holed.csv", Rows(full, [](double t) { return t < 0.6 - 1e-9 || t >= 0.7 - 1e-9; }));
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  static fs::path dir_;
};
fs::path BenchRecords::dir_;

const nlohmann::json* Metric(const nlohmann::json& j, const std::string& channel,
                             const std::string& window) {
  for (const auto& m : j["metrics"])
    if (m["channel"] == channel && m["window"] == window) return &m;
  return nullptr;
}

TEST_F(BenchRecords, CompareWorksOnTheWindowsAPartialRecordCovers) {
  const CliRun r = Sprung("compare " + (dir_ / "truth.toml").string() + " --measured " +
                              (dir_ / "partial.csv").string() + " --no-align -o " +
                              (dir_ / "cmp_partial").string(),
                          dir_);
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string file = (dir_ / "partial.csv").string();
  EXPECT_THAT(r.err, HasSubstr(file + ": window 'steady' [0.4, 0.5) s is not covered"));
  EXPECT_THAT(r.err, HasSubstr(file + ": window 'stop' [0.5, 0.8) s is not covered"));
  EXPECT_THAT(r.err, ::testing::Not(HasSubstr("window 'start'")));
  const nlohmann::json j = Json(dir_ / "cmp_partial" / "compare.json");
  ASSERT_EQ(j["windows"].size(), 3u);
  EXPECT_TRUE(j["windows"][0]["covered"].get<bool>());
  EXPECT_FALSE(j["windows"][1]["covered"].get<bool>());
  EXPECT_FALSE(j["windows"][2]["covered"].get<bool>());
  // The start window is compared as on the full record: the data are the
  // model's own (plus bench noise), so the error is small.
  const auto* start = Metric(j, "acc_y_ms2", "start");
  ASSERT_NE(start, nullptr);
  EXPECT_GT((*start)["covered_fraction"].get<double>(), 0.99);
  EXPECT_LT((*start)["nrmse_range"].get<double>(), 0.05);
  const auto* steady = Metric(j, "acc_y_ms2", "steady");
  ASSERT_NE(steady, nullptr);
  EXPECT_FALSE((*steady)["covered"].get<bool>());
  EXPECT_TRUE(j["holes"].empty());
}

TEST_F(BenchRecords, CompareListsAHoleAndLeavesItOutOfEveryMetric) {
  const CliRun full = Sprung("compare " + (dir_ / "truth.toml").string() + " --measured " +
                                 (dir_ / "full.csv").string() + " --no-align -o " +
                                 (dir_ / "cmp_full").string(),
                             dir_);
  ASSERT_EQ(full.code, 0) << full.err;
  const CliRun r = Sprung("compare " + (dir_ / "truth.toml").string() + " --measured " +
                              (dir_ / "holed.csv").string() + " --no-align -o " +
                              (dir_ / "cmp_holed").string(),
                          dir_);
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string file = (dir_ / "holed.csv").string();
  // 2 kHz: the last sample before is 0.5995 s, the first after 0.7 s.
  EXPECT_THAT(r.err, HasSubstr(file + ": hole of 0.1005 s after t = 0.5995 s"));
  EXPECT_THAT(r.err, HasSubstr("200 samples missing"));
  EXPECT_THAT(r.err, HasSubstr(file + ": window 'stop' [0.5, 0.8) s is only partly covered"));
  const nlohmann::json j = Json(dir_ / "cmp_holed" / "compare.json");
  const nlohmann::json jf = Json(dir_ / "cmp_full" / "compare.json");
  ASSERT_EQ(j["holes"].size(), 1u);
  EXPECT_NEAR(j["holes"][0]["duration_s"].get<double>(), 0.1005, 1e-9);
  EXPECT_EQ(j["holes"][0]["missing_samples"].get<int>(), 200);
  EXPECT_TRUE(jf["holes"].empty());
  for (const char* ch : {"acc_x_ms2", "acc_y_ms2", "crank_speed_rpm"}) {
    // Windows without the hole: the same numbers as the full record.
    for (const char* w : {"start", "steady"}) {
      const auto* a = Metric(j, ch, w);
      const auto* b = Metric(jf, ch, w);
      ASSERT_TRUE(a && b);
      EXPECT_DOUBLE_EQ((*a)["nrmse_range"].get<double>(), (*b)["nrmse_range"].get<double>())
          << ch << " " << w;
    }
    // The stop window: covered 2/3, its metrics from the samples there are.
    const auto* stop = Metric(j, ch, "stop");
    ASSERT_NE(stop, nullptr);
    EXPECT_NEAR((*stop)["covered_fraction"].get<double>(), 0.2 / 0.3, 0.01) << ch;
    EXPECT_TRUE(std::isfinite((*stop)["nrmse_range"].get<double>())) << ch;
  }
}

TEST_F(BenchRecords, CalibrateFitsTheWindowsAPartialRecordCovers) {
  const CliRun r = Sprung("calibrate " + (dir_ / "off.toml").string() + " --measured " +
                              (dir_ / "partial.csv").string() +
                              " --keys spring_law.axial.k --no-align -o " +
                              (dir_ / "cal").string(),
                          dir_);
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string file = (dir_ / "partial.csv").string();
  EXPECT_THAT(r.err, HasSubstr(file + ": window 'steady' [0.4, 0.5) s is not covered"));
  const nlohmann::json j = Json(dir_ / "cal" / "calibrate.json");
  const auto& p = j["parameters"][0];
  // Recovered from the start alone (truth 5000 N/m, start 4600 N/m).
  EXPECT_LE(p["ci95"][0].get<double>(), 5000.0);
  EXPECT_GE(p["ci95"][1].get<double>(), 5000.0);
  EXPECT_LT(j["chi2_per_n_after"].get<double>(), 1.3);
  bool noted = false;
  for (const auto& n : j["notes"]) noted |= n.get<std::string>().find(file + ": window 'stop'") == 0;
  EXPECT_TRUE(noted) << j["notes"];
}

TEST_F(BenchRecords, DiagnoseListsTheHoleAndFitsAroundIt) {
  const CliRun r = Sprung("diagnose " + (dir_ / "truth.toml").string() + " --measured " +
                              (dir_ / "holed.csv").string() +
                              " --candidates oil_damping,placebo_force_y --no-align -o " +
                              (dir_ / "diag").string(),
                          dir_);
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string file = (dir_ / "holed.csv").string();
  EXPECT_THAT(r.err, HasSubstr(file + ": hole of 0.1005 s after t = 0.5995 s"));
  const nlohmann::json j = Json(dir_ / "diag" / "diagnose.json");
  bool noted = false;
  for (const auto& n : j["notes"]) noted |= n.get<std::string>().find(file + ": hole of") == 0;
  EXPECT_TRUE(noted) << j["notes"];
  // Data from the case itself: nothing to add. (Forward selection ranks the
  // physical candidates, with the placebo as their yardstick: a library of
  // placebos alone has no step, hence one physical candidate here.)
  ASSERT_FALSE(j["candidates"].empty());
  for (const auto& c : j["candidates"]) EXPECT_FALSE(c["accepted"].get<bool>()) << c["name"];
  EXPECT_TRUE(j["found"].empty()) << j["found"];
  EXPECT_LT(j["base"]["chi2_per_n_holdout"].get<double>(), 1.5);
  // Every decision option of the run is in the file (defaults here), so that
  // the verdict can be reproduced from it.
  const auto& t = j["thresholds"];
  EXPECT_TRUE(t["later_step_needs_free_offset"].get<bool>()) << t;
  EXPECT_EQ(t["max_steps"].get<int>(), 4) << t;
  EXPECT_EQ(t["noise_sigmas"].get<double>(), 3.0) << t;
  EXPECT_EQ(t["ambiguity_min_sigmas"].get<double>(), 2.0) << t;
}

}  // namespace
