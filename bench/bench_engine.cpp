// Engine benchmark (issue 2): start/stop events per second per core for a case
// (default: the household case, 1.6 s of simulated time), RHS evaluations and
// steps per event, and the cost of one right-hand-side evaluation, for each
// integrator. Prints a table; single-threaded.
//
//   bench_engine [case] [repeats]
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "sprung/case_loader.h"
#include "sprung/dynamics.h"
#include "sprung/simulation.h"

using namespace sprung;
using Clock = std::chrono::steady_clock;

int main(int argc, char** argv) {
  const std::string path =
      argc > 1 && argv[1][0] != 0 ? argv[1] : std::string(SPRUNG_SOURCE_DIR) + "/cases/household-r600a";
  const int repeats = argc > 2 ? std::atoi(argv[2]) : 20;
  const auto model = LoadModel(path);
  std::printf("case %s: %d states, %zu elements, t_end %.2f s\n", model->name().c_str(),
              model->NumStates(), model->elements().size(), model->simulation().t_end);

  // Cost of one right-hand side at a representative running state.
  SimulationOptions probe_opt;
  probe_opt.time_series = false;
  const SimulationResult ref = Simulate(*model, probe_opt);
  DynamicsWorkspace ws(*model);
  std::vector<double> ydot(model->NumStates());
  const int n_rhs = 200000;
  const auto r0 = Clock::now();
  double sink = 0;
  for (int i = 0; i < n_rhs; ++i) {
    ws.Rhs(0.5, ref.final_state.data(), ydot.data());
    sink += ydot[14];
  }
  const double rhs_us = std::chrono::duration<double, std::micro>(Clock::now() - r0).count() / n_rhs;
  std::printf("one right-hand side: %.3f us (%d evaluations; checksum %.3g)\n\n", rhs_us, n_rhs,
              sink);

  std::printf("%-6s %-7s %10s %8s %8s %10s %12s %12s %s\n", "method", "rtol", "events/s",
              "steps", "rhs", "etf", "rhs share", "ms/event", "sensor_start_pp_y_mm");
  for (const auto method : {IntegratorOptions::Method::kArkodeDp5,
                            IntegratorOptions::Method::kCvodeAdams,
                            IntegratorOptions::Method::kCvodeBdf}) {
    for (double rtol : {1e-5, 1e-6, 1e-7}) {
      SimulationOptions opt;
      opt.integrator.method = method;
      opt.integrator.rtol = rtol;
      opt.integrator.atol_scale = rtol;
      SimulationResult r;
      const auto t0 = Clock::now();
      for (int i = 0; i < repeats; ++i) r = Simulate(*model, opt);
      const double s = std::chrono::duration<double>(Clock::now() - t0).count() / repeats;
      const double rhs_share = r.rhs_evals_total * rhs_us * 1e-6 / s;
      std::printf("%-6s %-7.0e %10.1f %8ld %8ld %10ld %11.0f%% %12.2f %.6f\n",
                  ToString(method).c_str(), rtol, 1.0 / s, r.stats.steps, r.rhs_evals_total,
                  r.stats.error_test_fails, 100 * rhs_share, 1e3 * s,
                  r.Get("sensor_start_pp_y_mm"));
    }
  }
  std::printf("\nevents/s is per core (one thread); 'rhs share' is the fraction of the event's "
              "wall time spent in right-hand sides (estimated from the per-call cost).\n");
  return 0;
}
