// Checkpoint format, atomic writing and deterministic resume.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>

#include "sprung/errors.h"
#include "sprung/optim/checkpoint.h"
#include "sprung/optim/reference_problems.h"
#include "sprung/optim/solver.h"

namespace sprung::optim {
namespace {

namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  // Unique per test and process, so ctest -j can run the tests side by side.
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  fs::path d = fs::temp_directory_path() /
               ("sprung_optim_" + name + "_" + info->name() + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

TEST(Checkpoint, JsonRoundTripKeepsBitsAndNonFinite) {
  Checkpoint cp;
  cp.problem_name = "p";
  cp.solver = "ipopt";
  cp.variables = {{"x", "", -kInf, 1.0, 0.1, 1.0}};
  cp.constraints = {{"c", "", 0.0, kInf}};
  cp.iteration = 3;
  cp.x = {0.1 + 0.2};
  cp.f = 1.0 / 3.0;
  cp.violation = 0.0;
  cp.n_evaluations = 2;
  cp.evaluations = {{{0.1}, {std::nan(""), {kInf}, false, "diverged"}},
                    {{0.1 + 0.2}, {1.0 / 3.0, {-2.5e-300}, true, ""}}};
  cp.gradients = {{{0.3}, true, {1.5}, {2.5}, ""}};
  cp.history = {{1, 2, 0.5, 1e-3, 0.25}};
  Checkpoint back = CheckpointFromJson(CheckpointToJson(cp), "mem.json");
  EXPECT_EQ(back.x, cp.x);
  EXPECT_EQ(back.f, cp.f);
  EXPECT_TRUE(std::isinf(back.variables[0].lower));
  ASSERT_EQ(back.evaluations.size(), 2u);
  EXPECT_TRUE(std::isnan(back.evaluations[0].evaluation.f));
  EXPECT_TRUE(std::isinf(back.evaluations[0].evaluation.g[0]));
  EXPECT_FALSE(back.evaluations[0].evaluation.ok);
  EXPECT_EQ(back.evaluations[0].evaluation.message, "diverged");
  EXPECT_EQ(back.evaluations[1].evaluation.g[0], -2.5e-300);
  EXPECT_EQ(back.evaluations[1].x[0], 0.1 + 0.2);
  EXPECT_EQ(back.gradients[0].jac_g[0], 2.5);
  EXPECT_EQ(back.history[0].n_evaluations, 2);
}

TEST(Checkpoint, MalformedFileNamesTheKey) {
  try {
    CheckpointFromJson(R"({"format":"sprung.optim.checkpoint","version":1})", "run.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("run.json"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("'problem'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(CheckpointFromJson("{not json", "x.json"), InputError);
}

// Uninterrupted run vs. run stopped after k evaluations then resumed.
void CheckResume(SolverOptions base, bool exact_gradient, int k) {
  const fs::path dir = TempDir(base.solver == SolverOptions::Solver::kIpopt ? "ipopt" : "nlopt");
  auto calls_full = std::make_shared<std::atomic<int>>(0);
  SolverOptions full = base;
  full.checkpoint_path = dir / "full.json";
  Result r0 = Solve(Hs071Problem(exact_gradient, calls_full), full);
  ASSERT_TRUE(Converged(r0.status)) << r0.message;
  ASSERT_GT(calls_full->load(), k + 3);

  auto calls_a = std::make_shared<std::atomic<int>>(0);
  SolverOptions stopped = base;
  stopped.checkpoint_path = dir / "resume.json";
  stopped.should_stop = [k](const Progress& p) { return p.n_evaluations >= k; };
  Result ra = Solve(Hs071Problem(exact_gradient, calls_a), stopped);
  EXPECT_EQ(ra.status, Status::kStoppedByRequest) << ra.message;
  ASSERT_TRUE(fs::exists(stopped.checkpoint_path));
  const Checkpoint cp = ReadCheckpoint(stopped.checkpoint_path);
  EXPECT_EQ(static_cast<int>(cp.evaluations.size()), calls_a->load());
  EXPECT_GE(calls_a->load(), k);
  EXPECT_LT(calls_a->load(), calls_full->load());

  auto calls_b = std::make_shared<std::atomic<int>>(0);
  SolverOptions resumed = base;
  resumed.checkpoint_path = stopped.checkpoint_path;
  Result rb = Solve(Hs071Problem(exact_gradient, calls_b), resumed);
  ASSERT_TRUE(Converged(rb.status)) << rb.message;
  // Same answer, bit for bit, and no evaluation computed twice.
  EXPECT_EQ(rb.x, r0.x);
  EXPECT_EQ(rb.f, r0.f);
  EXPECT_EQ(rb.lambda, r0.lambda);
  EXPECT_EQ(rb.n_iterations, r0.n_iterations);
  EXPECT_EQ(rb.n_evaluations, r0.n_evaluations);
  EXPECT_EQ(rb.n_replayed, calls_a->load());
  EXPECT_EQ(calls_a->load() + calls_b->load(), calls_full->load());
  EXPECT_EQ(rb.n_model_calls, calls_b->load());

  // The final checkpoint of the resumed run equals the uninterrupted one's
  // evaluations, and a third run replays everything.
  auto calls_c = std::make_shared<std::atomic<int>>(0);
  Result rc = Solve(Hs071Problem(exact_gradient, calls_c), resumed);
  EXPECT_EQ(calls_c->load(), 0);
  EXPECT_EQ(rc.x, r0.x);
  fs::remove_all(dir);
}

TEST(Checkpoint, IpoptResumeEqualsUninterruptedRunFiniteDifferences) {
  SolverOptions o;
  o.solver = SolverOptions::Solver::kIpopt;
  o.tol = 1e-10;
  CheckResume(o, false, 23);
}

TEST(Checkpoint, IpoptResumeEqualsUninterruptedRunExactGradients) {
  SolverOptions o;
  o.solver = SolverOptions::Solver::kIpopt;
  o.tol = 1e-10;
  CheckResume(o, true, 5);
}

TEST(Checkpoint, NloptResumeEqualsUninterruptedRun) {
  SolverOptions o;
  o.solver = SolverOptions::Solver::kNlopt;
  o.algorithm = "LD_SLSQP";
  o.tol = 1e-10;
  CheckResume(o, false, 17);
}

TEST(Checkpoint, CheckpointOfAnotherProblemIsRejected) {
  const fs::path dir = TempDir("mismatch");
  SolverOptions o;
  o.checkpoint_path = dir / "run.json";
  Result r = Solve(EpsilonDemoProblem(1.0, true), o);
  ASSERT_TRUE(Converged(r.status));
  try {
    Solve(EpsilonDemoProblem(0.25, true), o);  // other constraint bound
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("dist2"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("delete the file"), std::string::npos) << e.what();
  }
  o.solver = SolverOptions::Solver::kNlopt;
  EXPECT_THROW(Solve(EpsilonDemoProblem(1.0, true), o), InputError);
  o.resume = false;  // start afresh, overwrite
  Result r2 = Solve(EpsilonDemoProblem(1.0, true), o);
  EXPECT_TRUE(Converged(r2.status)) << r2.message;
  EXPECT_EQ(ReadCheckpoint(o.checkpoint_path).solver, "nlopt:LD_SLSQP");
  // No temporary file is left behind.
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    (void)e;
    ++files;
  }
  EXPECT_EQ(files, 1);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace sprung::optim
