// Driver for the SIGKILL resume test (test_kill_resume.cpp): solves HS071
// with a checkpoint and a deliberately slow model (so a kill lands in the
// middle of the run), then writes the result atomically.
//
// usage: optim_kill_driver CHECKPOINT RESULT ipopt|nlopt DELAY_US
// RESULT holds x, f, lambda and the evaluation counts, printed with 17
// significant digits (bit-exact round trip).
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <sstream>
#include <string>

#include "sprung/atomic_file.h"
#include "sprung/optim/reference_problems.h"
#include "sprung/optim/solver.h"

int main(int argc, char** argv) {
  using namespace sprung::optim;
  if (argc != 5) {
    std::fprintf(stderr, "usage: %s CHECKPOINT RESULT ipopt|nlopt DELAY_US\n", argv[0]);
    return 2;
  }
  try {
    const std::string solver = argv[3];
    const long delay_us = std::atol(argv[4]);
    Problem p = Hs071Problem(false);
    EvaluateFn inner = p.evaluate();
    p.SetEvaluate([inner, delay_us](const std::vector<double>& x) {
      ::usleep(static_cast<useconds_t>(delay_us));
      return inner(x);
    });
    SolverOptions o;
    o.tol = 1e-10;
    if (solver == "nlopt") {
      o.solver = SolverOptions::Solver::kNlopt;
      o.algorithm = "LD_SLSQP";
    }
    o.checkpoint_path = argv[1];
    const Result r = Solve(p, o);
    std::ostringstream out;
    out.precision(17);
    out << "status " << StatusName(r.status) << "\nf " << r.f << "\nx";
    for (double v : r.x) out << ' ' << v;
    out << "\nlambda";
    for (double v : r.lambda) out << ' ' << v;
    out << "\niterations " << r.n_iterations << "\nevaluations " << r.n_evaluations << '\n';
    sprung::WriteFileAtomic(argv[2], out.str());
    return Converged(r.status) ? 0 : 3;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 4;
  }
}
