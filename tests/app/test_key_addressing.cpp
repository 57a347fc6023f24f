// Key addressing end to end (issue 19): `sprung calibrate` fits the
// discharge-tube stiffness, a vector key set isotropically, on a `sprung
// synth` file whose case has another tube stiffness, and its 95 % interval
// covers the true value; and every front end (sweep --factors, sweep
// --design, optimize --variables, calibrate --keys, diagnose --calibrate)
// refuses a misspelt key with the same one-line message naming the nearest
// existing keys.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

namespace {

namespace fs = std::filesystem;

const std::string kSrc = SPRUNG_SOURCE_DIR;

std::string Read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void Replace(std::string& s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  ASSERT_NE(at, std::string::npos) << from;
  s.replace(at, from.size(), to);
}

// Runs the CLI; returns the exit code, stderr in *err.
int Sprung(const std::string& args, std::string* err = nullptr) {
  const fs::path e = fs::temp_directory_path() / ("sprung_keys_err_" + std::to_string(::getpid()));
  const std::string cmd = std::string(SPRUNG_CLI) + " " + args + " -q > /dev/null 2> " + e.string();
  const int status = std::system(cmd.c_str());
  if (err) *err = Read(e);
  fs::remove(e);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

class KeyAddressingCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("sprung_keys_cli_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    // The short household case of the hidden-effect tests, tube enabled.
    std::string s = Read(kSrc + "/tests/data/validate/hidden/case.toml");
    Replace(s, "../../../../cases/household-r600a/pmap_household.csv",
            kSrc + "/cases/household-r600a/pmap_household.csv");
    Replace(s, "enabled = false", "enabled = true");
    std::string truth = s, base = s;
    Replace(truth, "k_translational = \"0 N/m\"", "k_translational = \"[1.5, 1.5, 1.5] N/mm\"");
    Replace(base, "k_translational = \"0 N/m\"", "k_translational = \"[1000, 1000, 1000] N/m\"");
    std::ofstream(dir_ / "truth.toml") << truth;
    std::ofstream(dir_ / "case.toml") << base;
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(KeyAddressingCli, CalibratesTheTubeStiffnessOnASynthFile) {
  const fs::path bench = dir_ / "bench.csv";
  ASSERT_EQ(Sprung("synth " + (dir_ / "truth.toml").string() + " --seed 7 -o " + bench.string()), 0);
  const fs::path out = dir_ / "cal";
  std::string err;
  ASSERT_EQ(Sprung("calibrate " + (dir_ / "case.toml").string() + " --measured " + bench.string() +
                       " --keys discharge_tube.k_translational:500:6000 --no-align -o " +
                       out.string(),
                   &err),
            0)
      << err;
  const auto j = nlohmann::json::parse(Read(out / "calibrate.json"));
  ASSERT_EQ(j["parameters"].size(), 1u);
  const auto& p = j["parameters"][0];
  EXPECT_EQ(p["key"], "discharge_tube.k_translational");
  EXPECT_EQ(p["unit"], "N/m");
  EXPECT_DOUBLE_EQ(p["initial"].get<double>(), 1000.0);
  const double lo = p["ci95"][0], hi = p["ci95"][1];
  std::cout << "[ keys ] discharge_tube.k_translational = " << p["estimate"] << " N/m, 95 %: "
            << lo << " .. " << hi << " (truth 1500)\n";
  EXPECT_LE(lo, 1500.0);
  EXPECT_GE(hi, 1500.0);
  EXPECT_LT(hi - lo, 100.0);  // and the interval is informative
  // The calibrated case holds the estimate in every component.
  const std::string cal = Read(out / "hidden-base-calibrated.toml");
  EXPECT_NE(cal.find("k_translational = \"["), std::string::npos) << cal;
}

TEST_F(KeyAddressingCli, EveryFrontEndNamesTheNearestKeys) {
  const std::string bad = "discharge_tube.k_translationl";
  const std::string near = "key '" + bad +
                           "' does not exist in the case; nearest existing keys: "
                           "discharge_tube.k_translational";
  const fs::path factors = dir_ / "factors.csv", design = dir_ / "design.csv",
                 vars = dir_ / "variables.csv";
  std::ofstream(factors) << "name,key,low,high,unit\nk," << bad << ",1,2,N/mm\n";
  std::ofstream(design) << bad << " [N/mm]\n1.5\n";
  std::ofstream(vars) << "name,key,low,high,unit\na,shell.a,75,100,mm\nk," << bad
                      << ",0.8,3,N/mm\n";
  const fs::path bench = dir_ / "bench.csv";
  ASSERT_EQ(Sprung("synth " + (dir_ / "case.toml").string() + " --seed 3 -o " + bench.string()), 0);
  const std::string c = (dir_ / "case.toml").string(), o = " -o " + (dir_ / "out").string();
  const std::string runs[] = {
      "sweep " + c + " --factors " + factors.string() + " -n 2 --no-report" + o,
      "sweep " + c + " --design " + design.string() + " --no-report" + o,
      "optimize " + kSrc + "/cases/household-r600a-optim --variables " + vars.string() +
          " --no-report" + o,
      "calibrate " + c + " --measured " + bench.string() + " --keys " + bad + ":500:6000" + o,
      "diagnose " + c + " --measured " + bench.string() + " --candidates placebo_drift --calibrate " +
          bad + o,
  };
  for (const auto& args : runs) {
    std::string err;
    EXPECT_EQ(Sprung(args, &err), 2) << args << "\n" << err;
    EXPECT_NE(err.find(near), std::string::npos) << args << "\n" << err;
    EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << args << "\n" << err;
  }
}

}  // namespace
