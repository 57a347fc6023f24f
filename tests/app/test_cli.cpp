// End-to-end tests of the `sprung` command: exit codes and one-line messages
// for bad input, the files a simulation writes, and sweeps that give the same
// table whatever the thread count and after an interrupted run.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <thread>

namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

struct CliRun {
  int code = -1;
  std::string err;
};

// Runs the CLI with arguments; captures stderr.
CliRun Sprung(const std::string& args) {
  const fs::path err = fs::temp_directory_path() / ("sprung_cli_err_" + std::to_string(::getpid()));
  const std::string cmd = std::string(SPRUNG_CLI) + " " + args + " 2> " + err.string() + " > /dev/null";
  const int status = std::system(cmd.c_str());
  CliRun r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream in(err);
  std::stringstream ss;
  ss << in.rdbuf();
  r.err = ss.str();
  return r;
}

std::string Read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

const std::string kSrc = SPRUNG_SOURCE_DIR;
fs::path Tmp(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("sprung_cli_" + name);
  fs::remove_all(p);
  return p;
}

// Without --verbose a bad input gives exactly one line; with it, the same
// first line and then the command, the error type and what the code means.
TEST(Cli, VerboseAddsDetailAfterTheOneLineError) {
  const std::string bad = kSrc + "/tests/data/cli/does_not_exist.toml";
  const CliRun quiet = Sprung("simulate " + bad);
  EXPECT_EQ(quiet.code, 2);
  EXPECT_EQ(std::count(quiet.err.begin(), quiet.err.end(), '\n'), 1) << quiet.err;
  const CliRun loud = Sprung("simulate " + bad + " --verbose");
  EXPECT_EQ(loud.code, 2);
  EXPECT_EQ(loud.err.substr(0, loud.err.find('\n')), quiet.err.substr(0, quiet.err.find('\n')));
  EXPECT_THAT(loud.err, HasSubstr("detail: command: "));
  EXPECT_THAT(loud.err, HasSubstr("error type sprung::InputError"));
  EXPECT_THAT(loud.err, HasSubstr("exit code 2 (bad input"));
}

// `sprung effects CASE`: the registry's sections, then every diagnose
// candidate for the case with its parameters (units, fit bounds, physical
// range) and the TOML lines that switch it on.
TEST(Cli, EffectsListsTheDiagnoseCandidatesOfACase) {
  const fs::path dir = Tmp("effects");
  fs::create_directories(dir);
  const fs::path out = dir / "effects.txt";
  auto run = [&](const std::string& args) {
    const int st = std::system((std::string(SPRUNG_CLI) + " " + args + " > " + out.string() +
                                " 2> /dev/null")
                                   .c_str());
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  };
  ASSERT_EQ(run("effects " + kSrc + "/tests/data/validate/hidden/case.toml"), 0);
  const std::string text = Read(out);
  EXPECT_THAT(text, HasSubstr("oil_damping: "));
  EXPECT_THAT(text, HasSubstr("motor_pulsation_absolute [group motor_pulsation]"));
  EXPECT_THAT(text, HasSubstr("c_rotational (N m s/rad): start 0 N m s/rad, fit 0 N m s/rad .. "
                              "0.5 N m s/rad, physical 0 N m s/rad .. 0.3 N m s/rad"));
  EXPECT_THAT(text, HasSubstr("    torque_amplitude = \"0 N m\""));
  ASSERT_EQ(run("effects"), 0);
  EXPECT_THAT(Read(out), HasSubstr("oil_damping: "));
  EXPECT_THAT(Read(out), ::testing::Not(HasSubstr("diagnose candidates")));
  fs::remove_all(dir);
}

TEST(Cli, SimulateWritesResultsAndExitsZero) {
  const fs::path out = Tmp("simulate");
  const CliRun r = Sprung("simulate " + kSrc + "/cases/compact-3spring -q -o " + out.string());
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f : {"timeseries.csv", "responses.json", "equilibrium.json", "report.html"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  EXPECT_THAT(Read(out / "report.html"), HasSubstr("<svg"));
  EXPECT_THAT(Read(out / "timeseries.csv").substr(0, 40), HasSubstr("t_s,theta_deg,crank_speed_rpm"));
}

// `sprung gap` on the household case: the minimum gap (fast path, exact for
// the global minimum; 8.2162 mm at t = 1.336 s, equal to brute force in
// bench_gap), the ParaView and report files, the extruded envelope by
// default; an unknown envelope method is a usage error.
TEST(Cli, GapWritesMinimumGapEnvelopesAndReport) {
  const fs::path out = Tmp("gap");
  const CliRun r = Sprung("gap " + kSrc + "/cases/household-r600a -q -o " + out.string());
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f : {"gap.json", "report.html", "shell_gap.vtk", "pump_gap.vtk", "envelope.vtk",
                        "envelope_offset.vtk", "gap_map.csv"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  const std::string j = Read(out / "gap.json");
  EXPECT_THAT(j, HasSubstr("\"method\": \"extrude\""));
  const auto at = j.find("\"min_gap_mm\":");
  ASSERT_NE(at, std::string::npos);
  const double min_gap = std::stod(j.substr(at + 13));
  EXPECT_NEAR(min_gap, 8.2162, 1e-3);
  EXPECT_THAT(Read(out / "pump_gap.vtk"), HasSubstr("min_gap_mm"));
  // -j 1: the same files (the all-vertex walks are deterministic for any
  // thread count).
  const fs::path one = Tmp("gap-j1");
  ASSERT_EQ(Sprung("gap " + kSrc + "/cases/household-r600a -q -j 1 -o " + one.string()).code, 0);
  for (const char* f : {"shell_gap.vtk", "pump_gap.vtk", "envelope.vtk", "envelope_offset.vtk", "gap_map.csv"})
    EXPECT_EQ(Read(one / f), Read(out / f)) << f;
  EXPECT_EQ(Sprung("gap " + kSrc + "/cases/household-r600a -q --envelope hull -o " + out.string()).code, 2);
}

TEST(Cli, BadInputExitsTwoWithOneLineNamingTheFile) {
  const fs::path dir = Tmp("bad");
  fs::create_directories(dir);
  std::string text = Read(kSrc + "/cases/compact-3spring/case.toml");
  const std::string from = "mass = \"3.1 kg\"";
  text.replace(text.find(from), from.size(), "mass = \"3.1 N\"");
  { std::ofstream(dir / "case.toml") << text; }
  fs::copy(kSrc + "/cases/compact-3spring/pmap.csv", dir / "pmap.csv");
  fs::copy(kSrc + "/cases/compact-3spring/motor_curve.csv", dir / "motor_curve.csv");
  const CliRun r = Sprung("simulate " + dir.string() + " -q -o " + (dir / "out").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("case.toml"));
  EXPECT_THAT(r.err, HasSubstr("mass"));
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out" / "responses.json"));
}

TEST(Cli, MissingCaseAndBadArgumentsExitTwo) {
  EXPECT_EQ(Sprung("simulate /no/such/case -q").code, 2);
  EXPECT_EQ(Sprung("simulate").code, 2);
  EXPECT_EQ(Sprung("no-such-command").code, 2);
  EXPECT_EQ(Sprung("--version").code, 0);
}

TEST(Cli, SweepIsIdenticalOnOneAndTwoThreadsAndAfterAnInterruption) {
  const std::string base = "sweep " + kSrc + "/cases/compact-3spring --factors " + kSrc +
                           "/tests/data/cli/factors_compact.csv -n 6 --seed 11 --no-report -q";
  const fs::path a = Tmp("sweep1"), b = Tmp("sweep2");
  ASSERT_EQ(Sprung(base + " -j 1 -o " + a.string()).code, 0);
  ASSERT_EQ(Sprung(base + " -j 2 -o " + b.string()).code, 0);
  const std::string ta = Read(a / "results.csv"), tb = Read(b / "results.csv");
  EXPECT_EQ(ta, tb) << "thread count changed the table";
  EXPECT_EQ(std::count(ta.begin(), ta.end(), '\n'), 7);  // header + 6 runs
  // Interrupt: keep the header, two finished rows and half of a third line
  // (what a kill -9 mid-write leaves), then rerun the same command.
  const fs::path c = Tmp("sweep3");
  fs::create_directories(c);
  const std::string stream = Read(a / "results.partial.csv");
  std::size_t cut = 0;
  for (int lines = 0; lines < 3; ++lines) cut = stream.find('\n', cut) + 1;
  { std::ofstream(c / "results.partial.csv") << stream.substr(0, cut + 25); }
  const CliRun r = Sprung(base + " -j 2 -o " + c.string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(Read(c / "results.csv"), ta) << "resumed table differs";
}

// A sweep killed with SIGKILL at some point, then rerun with the same command,
// ends with the same table as an uninterrupted sweep; the final table is never
// half-written (absent or complete after the kill).
TEST(Cli, SweepKilledWithSigkillResumesToTheSameTable) {
  const std::string args = kSrc + "/cases/compact-3spring --factors " + kSrc +
                           "/tests/data/cli/factors_compact.csv -n 80 --seed 21 --no-report -q -j 2";
  const fs::path ref = Tmp("kill_ref");
  ASSERT_EQ(CliRun{Sprung("sweep " + args + " -o " + ref.string())}.code, 0);
  const std::string expected = Read(ref / "results.csv");
  int interrupted = 0;
  for (int delay_ms : {120, 300, 500}) {
    const fs::path out = Tmp("kill_" + std::to_string(delay_ms));
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      const std::string o = out.string();
      const std::string cmd = std::string(SPRUNG_CLI) + " sweep " + args + " -o " + o +
                              " > /dev/null 2>&1";
      execl("/bin/sh", "sh", "-c", ("exec " + cmd).c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
    kill(pid, SIGKILL);
    int status = 0;
    waitpid(pid, &status, 0);
    // Whatever was written is whole: the final table is absent or complete.
    if (fs::exists(out / "results.csv")) EXPECT_EQ(Read(out / "results.csv"), expected);
    else ++interrupted;
    const CliRun r = Sprung("sweep " + args + " -o " + out.string());
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(Read(out / "results.csv"), expected) << "killed after " << delay_ms << " ms";
  }
  EXPECT_GE(interrupted, 1) << "no kill landed before the sweep finished";
}

TEST(Cli, SynthThenCompareRecoversTheTriggerOffset) {
  const fs::path out = Tmp("compare");
  fs::create_directories(out);
  ASSERT_EQ(Sprung("synth " + kSrc + "/cases/compact-3spring -q --seed 5 --trigger-offset 0.0071 -o " +
                   (out / "bench.csv").string()).code, 0);
  const CliRun r = Sprung("compare " + kSrc + "/cases/compact-3spring --measured " +
                       (out / "bench.csv").string() + " -o " + (out / "cmp").string());
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string j = Read(out / "cmp" / "compare.json");
  // The offset is found to a fraction of a sample (0.2 ms at 5 kHz).
  const auto pos = j.find("\"trigger_offset_s\":");
  ASSERT_NE(pos, std::string::npos);
  const double offset = std::stod(j.substr(pos + 19));
  EXPECT_NEAR(offset, 0.0071, 2e-5);
  EXPECT_TRUE(fs::exists(out / "cmp" / "history.csv"));
}

}  // namespace
