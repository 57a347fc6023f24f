// `sprung optimize`: the quick two-variable household problem (shell semi-axes
// a, b with the gap margin) solved by Ipopt against a brute-force grid, the
// smooth gap against the exact mesh gap at the optimum, failed evaluations,
// the CLI end to end and resume after an interrupted run.
#include <gtest/gtest.h>
#include <chrono>
#include <thread>
#include <unistd.h>
#include <sys/wait.h>
#include <signal.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "sprung/study/optimize_problem.h"
#include "sprung/geometry/gap.h"
#include "sprung/geometry/meshgen.h"
#include "sprung/optim/evaluator.h"
#include "sprung/optim/solver.h"

namespace fs = std::filesystem;

namespace sprung::study {
namespace {

const fs::path kCase = fs::path(SPRUNG_SOURCE_DIR) / "cases" / "household-r600a-optim";

fs::path TempDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() /
                     ("sprung_optimize_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

int RunCli(const std::string& args) {
  const std::string cmd = std::string(SPRUNG_CLI) + " " + args;
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

nlohmann::json ReadJson(const fs::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

// One shared model (the base simulation takes about a second).
const OptimizeModel& QuickModel() {
  static const OptimizeModel model(kCase, "", kCase / "variables_quick.csv", OptimizeSettings{});
  return model;
}

TEST(Optimize, QuickOptimumIsFeasibleAndNoGridDesignIsSmaller) {
  const OptimizeModel& m = QuickModel();
  const optim::Problem p = m.MakeProblem();
  ASSERT_EQ(p.n(), 2u);
  ASSERT_EQ(p.m(), 16u);                 // 8 azimuth sectors x 2 halves
  EXPECT_DOUBLE_EQ(m.margin_m(), 3e-3);  // the case's safety_margin
  optim::SolverOptions so;
  so.tol = 1e-8;
  so.constraint_tol = 1e-6;
  const optim::Result r = optim::Solve(p, so);
  ASSERT_TRUE(optim::Converged(r.status)) << r.message;
  std::printf("envelope points: %zu (%d candidate vertices)\n",
              m.Simulate(r.x)->points.points.size(), m.Simulate(r.x)->points.candidate_vertices);
  ASSERT_TRUE(r.feasible);
  const double base_size = m.SizeOf(m.base_shell());
  EXPECT_LT(r.f, base_size);
  std::printf(
      "quick optimum: a = %.3f mm, b = %.3f mm, volume %.4f L (household shell %.4f L), "
      "%d iterations, %d evaluations\n",
      r.x[0], r.x[1], r.f, base_size, r.n_iterations, r.n_evaluations);
  // Both semi-axes are limited by the gap: at least one x and one y sector
  // constraint active, and no variable at a bound.
  EXPECT_FALSE(r.active.empty());
  for (const auto& a : r.active) EXPECT_FALSE(a.is_variable_bound) << a.sentence;

  // Brute-force grids: 2 mm steps over the whole bounds and 0.1 mm steps
  // within +-0.5 mm of the optimum. No feasible grid design is smaller than
  // the optimum, and the smallest feasible fine-grid design is within one
  // fine step of it.
  auto grid = [&](double a0, double a1, double b0, double b1, double step, int* feasible) {
    double best = 1e9;
    for (double a = a0; a <= a1 + 1e-9; a += step)
      for (double b = b0; b <= b1 + 1e-9; b += step) {
        const optim::Evaluation e = p.evaluate()({a, b});
        EXPECT_TRUE(e.ok) << e.message;
        if (!e.ok || p.Violation(e.g) > 0) continue;
        ++*feasible;
        EXPECT_GE(e.f, r.f * (1 - 1e-9)) << "grid design a = " << a << ", b = " << b << " mm";
        best = std::min(best, e.f);
      }
    return best;
  };
  int coarse_feasible = 0, fine_feasible = 0;
  grid(75, 100, 65, 90, 2.0, &coarse_feasible);
  const double step = 0.1;
  const double fine_best =
      grid(std::max(75.0, r.x[0] - 0.5), std::min(100.0, r.x[0] + 0.5),
           std::max(65.0, r.x[1] - 0.5), std::min(90.0, r.x[1] + 0.5), step, &fine_feasible);
  EXPECT_GT(coarse_feasible, 10);
  EXPECT_GT(fine_feasible, 10);
  const double dv_step = (m.SizeOf(m.ShellAt({r.x[0] + step, r.x[1] + step})) - r.f);
  EXPECT_LE(fine_best - r.f, dv_step);
  // Only one simulation: shell-only variables never re-simulate.
  EXPECT_EQ(m.simulations(), 1);

  // The smooth gap at the optimum against the exact mesh gap (ComputeGap
  // on the generated optimal shell, every pose of the event).
  const auto sim = m.Simulate(r.x, /*with_poses=*/true);
  ASSERT_TRUE(sim->ok);
  geometry::GapOptions go;
  go.shell_side = false;
  const geometry::GapResult exact = geometry::ComputeGap(
      m.meshes().pump, geometry::GenerateShell(m.ShellAt(r.x)), sim->poses, go);
  std::printf("optimum: exact mesh gap %.4f mm (margin 3 mm)\n", exact.min_gap_m * 1e3);
  EXPECT_NEAR(exact.min_gap_m, 3e-3, 0.15e-3);
}

TEST(Optimize, FailedEvaluationIsAResultNotACrash) {
  const fs::path dir = TempDir("fail");
  {
    std::ofstream v(dir / "vars.csv");
    v << "name,key,low,high,unit\na,shell.a,75,100,mm\nk_axial,spring_law.axial.k,-5,8,N/mm\n";
  }
  const OptimizeModel m(kCase, "", dir / "vars.csv", OptimizeSettings{});
  const optim::Problem p = m.MakeProblem();
  const optim::Evaluation bad = p.evaluate()({90.0, -2.0});
  EXPECT_FALSE(bad.ok);
  EXPECT_FALSE(bad.message.empty());
  std::printf("failed evaluation message: %s\n", bad.message.c_str());
  const optim::Evaluation good = p.evaluate()({90.0, 5.0});
  EXPECT_TRUE(good.ok) << good.message;
  // Starting the solver at the failing design: a status, no exception.
  optim::Problem q = p;
  q.SetInitial({90.0, -2.0});
  optim::SolverOptions so;
  so.max_iterations = 5;
  const optim::Result r = optim::Solve(q, so);
  EXPECT_EQ(r.status, optim::Status::kEvaluationFailed) << r.message;
  EXPECT_GE(r.n_failed_evaluations, 1);
  fs::remove_all(dir);
}

// The finite-difference batch through the sweeps' runner (-j): one shell and
// one suspension variable (its two points are new simulations), the same
// gradient bit for bit on 1 and 2 threads.
TEST(Optimize, FiniteDifferencesAreIdenticalOnOneAndTwoThreads) {
  const fs::path dir = TempDir("threads");
  {
    std::ofstream v(dir / "vars.csv");
    v << "name,key,low,high,unit\na,shell.a,75,100,mm\nk_axial,spring_law.axial.k,3.5,8,N/mm\n";
  }
  std::vector<double> grad[2], jac[2];
  for (int t = 0; t < 2; ++t) {
    OptimizeSettings st;
    st.threads = static_cast<std::size_t>(t + 1);
    const OptimizeModel m(kCase, "", dir / "vars.csv", st);
    const optim::Problem p = m.MakeProblem();
    optim::Evaluator ev(p);
    std::string msg;
    ASSERT_TRUE(ev.Gradient({90.0, 5.0}, grad[t], jac[t], &msg)) << msg;
    EXPECT_EQ(ev.entries().size(), 4u);  // central differences, 2 variables
  }
  EXPECT_EQ(grad[0], grad[1]);
  EXPECT_EQ(jac[0], jac[1]);
  EXPECT_GT(grad[0][0], 0.0);  // a larger semi-axis: a larger shell
  fs::remove_all(dir);
}

// End to end: exit code 0, the files, consistent numbers; then an interrupted
// run (iteration limit) resumed from its checkpoint gives the same optimum.
TEST(Optimize, CliEndToEndAndResume) {
  const fs::path dir = TempDir("cli");
  const std::string common = (kCase).string() + " --variables " +
                             (kCase / "variables_quick.csv").string() + " --margin 3mm -q";
  ASSERT_EQ(RunCli("optimize " + common + " -o " + (dir / "full").string()), 0);
  for (const char* f :
       {"optimum.json", "case_optimum.toml", "shell_optimum.off", "shell_optimum.ply",
        "shell_optimum.toml", "shell_gap.vtk", "history.csv", "report.html"})
    EXPECT_TRUE(fs::exists(dir / "full" / f)) << f;
  const auto j = ReadJson(dir / "full" / "optimum.json");
  EXPECT_TRUE(j["feasible"].get<bool>());
  EXPECT_DOUBLE_EQ(j["objective"]["value"].get<double>(),
                   j["optimum"]["size"]["value"].get<double>());
  EXPECT_LT(j["optimum"]["size"]["value"].get<double>(),
            j["base_design"]["size"]["value"].get<double>());
  for (const auto& c : j["constraints"])
    EXPECT_GE(c["value"].get<double>(), 3.0 - 1e-3) << c["name"];
  EXPECT_NEAR(j["exact_gap"]["min_gap_mm"].get<double>(), 3.0, 0.15);
  EXPECT_FALSE(j["active"].empty());
  // The optimised case runs: its shell mesh is the optimum's.
  EXPECT_EQ(RunCli("simulate " + (dir / "full" / "case_optimum.toml").string() +
                   " --no-report -q -o " + (dir / "sim").string()),
            0);

  // Interrupted after 3 iterations, then resumed.
  const std::string part = "optimize " + common + " -o " + (dir / "part").string();
  EXPECT_EQ(RunCli(part + " --max-iterations 3 --no-report"),
            3);  // not converged: exit code 3, best design kept
  ASSERT_TRUE(fs::exists(dir / "part" / "checkpoint.json"));
  ASSERT_EQ(RunCli(part + " --resume --no-report"), 0);
  const auto k = ReadJson(dir / "part" / "optimum.json");
  EXPECT_GT(k["counts"]["replayed"].get<int>(), 0);
  ASSERT_EQ(k["optimum"]["variables"].size(), 2u);
  for (int i = 0; i < 2; ++i)
    EXPECT_EQ(k["optimum"]["variables"][i]["value"].get<double>(),
              j["optimum"]["variables"][i]["value"].get<double>());
  EXPECT_EQ(k["objective"]["value"].get<double>(), j["objective"]["value"].get<double>());

  // Killed with SIGKILL when its checkpoint holds 15, then 35 evaluations
  // (progress points, independent of the machine's speed), resumed each time:
  // the same optimum, bit for bit; no file is ever left half-written.
  const fs::path kdir = dir / "killed";
  const std::string kcmd = std::string(SPRUNG_CLI) + " optimize " + common + " --no-report -o " +
                           kdir.string();
  int landed = 0;
  for (int k_eval : {15, 35}) {
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      const std::string c = "exec " + kcmd + (k_eval == 15 ? "" : " --resume") + " > /dev/null 2>&1";
      execl("/bin/sh", "sh", "-c", c.c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
    bool killed = false, finished = false;
    for (int waited_ms = 0; waited_ms < 300000 && !killed && !finished; waited_ms += 5) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
      int status = 0;
      if (waitpid(pid, &status, WNOHANG) == pid) finished = true;
      else if (fs::exists(kdir / "checkpoint.json") &&
               ReadJson(kdir / "checkpoint.json")["evaluations"].size() >= static_cast<std::size_t>(k_eval)) {
        kill(pid, SIGKILL);
        waitpid(pid, &status, 0);
        killed = WIFSIGNALED(status);
      }
    }
    if (killed) ++landed;
    EXPECT_NO_THROW(ReadJson(kdir / "checkpoint.json")) << "torn checkpoint";
    if (fs::exists(kdir / "optimum.json")) {
      EXPECT_NO_THROW(ReadJson(kdir / "optimum.json")) << "torn optimum.json";
    }
  }
  EXPECT_EQ(landed, 2) << "the kills did not land before the run finished";
  ASSERT_EQ(RunCli("optimize " + common + " --no-report --resume -o " + kdir.string()), 0);
  const auto r = ReadJson(kdir / "optimum.json");
  EXPECT_GT(r["counts"]["replayed"].get<int>(), 15);
  for (int i = 0; i < 2; ++i)
    EXPECT_EQ(r["optimum"]["variables"][i]["value"].get<double>(),
              j["optimum"]["variables"][i]["value"].get<double>());
  EXPECT_EQ(r["objective"]["value"].get<double>(), j["objective"]["value"].get<double>());
  fs::remove_all(dir);
}

// `sprung pareto`: the non-dominated set of a results table with a known
// answer (min a, max b; failed rows never on the front).
TEST(Optimize, ParetoOfAResultsTable) {
  const fs::path dir = TempDir("pareto");
  {
    std::ofstream t(dir / "results.csv");
    t << "run_id,a_mm,b_N,status,message\n"
      << "0,1,1,ok,\n"                // front
      << "1,2,3,ok,\n"                // front
      << "2,2,2,ok,\n"                // dominated by 1
      << "3,0.5,0,ok,\n"              // front (smallest a)
      << "4,0.1,9,failed,diverged\n"  // would dominate all, but failed
      << "5,3,3,ok,\n";               // dominated by 1
  }
  ASSERT_EQ(RunCli("pareto " + (dir / "results.csv").string() +
                   " --objectives a_mm:min,b_N:max -q -o " + (dir / "out").string()),
            0);
  std::ifstream in(dir / "out" / "pareto_front.csv");
  std::string line, ids;
  std::getline(in, line);
  while (std::getline(in, line)) ids += line.substr(0, line.find(',')) + " ";
  EXPECT_EQ(ids, "0 1 3 ");
  EXPECT_TRUE(fs::exists(dir / "out" / "pareto_front.xlsx"));
  EXPECT_TRUE(fs::exists(dir / "out" / "report.html"));
  EXPECT_EQ(
      RunCli("pareto " + (dir / "results.csv").string() + " --objectives nope:min -q 2>/dev/null"),
      2);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace sprung::study
