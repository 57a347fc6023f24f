// Engine benchmark (issues 2 and 16): start/stop events per second per core
// for a case (default: the household case, 1.6 s of simulated time), RHS
// evaluations and steps per event, the cost of one right-hand side, the share
// of the event spent in right-hand sides, in the integrator itself and in the
// response recording, and the accuracy of the peak-to-peak responses against
// a tight-tolerance reference, for each integrator. Prints a table;
// single-threaded.
//
//   bench_engine [case] [repeats] [methods] [rtols]
//       methods: comma list, default dp5,arkode,adams,bdf ("imex" for the thermo case);
//                "rhs": only the cost of one right-hand side (one state, repeated)
//       rtols: comma list of rtol = atol_scale values, default 1e-5,1e-6,1e-7
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "sprung/case_loader.h"
#include "sprung/dynamics.h"
#include "sprung/equilibrium.h"
#include "sprung/simulation.h"

using namespace sprung;
using Clock = std::chrono::steady_clock;

namespace {

double Seconds(Clock::time_point a) {
  return std::chrono::duration<double>(Clock::now() - a).count();
}

// Largest |a - b| / (|b| + 1e-9) over the peak-to-peak responses, %.
double MaxPpDeviation(const SimulationResult& a, const SimulationResult& ref) {
  double worst = 0.0;
  for (const auto& r : ref.responses) {
    if (r.name.find("_pp_") == std::string::npos || !std::isfinite(r.value)) continue;
    const double v = a.Get(r.name);
    worst = std::max(worst, std::abs(v - r.value) / (std::abs(r.value) + 1e-9));
  }
  return 100.0 * worst;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string path = argc > 1 && argv[1][0] != 0
                               ? argv[1]
                               : std::string(SPRUNG_SOURCE_DIR) + "/cases/household-r600a";
  const int repeats = argc > 2 ? std::max(1, std::atoi(argv[2])) : 20;
  std::vector<IntegratorOptions::Method> methods;
  const std::string method_list = argc > 3 ? argv[3] : "dp5,arkode,adams,bdf";
  const bool rhs_only = method_list == "rhs";
  if (!rhs_only) {
    std::stringstream ss(method_list);
    for (std::string m; std::getline(ss, m, ',');) methods.push_back(ParseIntegratorMethod(m));
  }
  std::vector<double> rtols = {1e-5, 1e-6, 1e-7};
  if (argc > 4) {
    rtols.clear();
    std::stringstream ss(argv[4]);
    for (std::string v; std::getline(ss, v, ',');) rtols.push_back(std::stod(v));
  }
  const auto model = LoadModel(path);
  std::printf("case %s: %d states, %zu elements, t_end %.2f s\n", model->name().c_str(),
              model->NumStates(), model->elements().size(), model->simulation().t_end);

  // Cost of one right-hand side at a running state: the event integrated to
  // t = 0.5 s (crank at speed, pressure map at full level, motor on).
  DynamicsWorkspace ws(*model);
  ModelOde probe_ode(*model, ws);
  const Equilibrium eq = SolveEquilibrium(*model);
  if (!eq.ok) {
    std::printf("equilibrium failed: %s\n", eq.message.c_str());
    return 1;
  }
  std::vector<double> y_run = eq.y;
  Integrate(probe_ode, 0.0, 0.5, y_run, {}, IntegratorOptions{}, {});
  std::vector<double> ydot(model->NumStates());
  const int n_rhs = 200000;
  const auto r0 = Clock::now();
  double sink = 0;
  for (int i = 0; i < n_rhs; ++i) {
    ws.Rhs(0.5, y_run.data(), ydot.data());
    sink += ydot[14];
  }
  const double rhs_us = Seconds(r0) * 1e6 / n_rhs;
  std::printf("one right-hand side: %.3f us (%d evaluations; checksum %.3g)\n", rhs_us, n_rhs,
              sink);
  if (rhs_only) return 0;  // e.g. for callgrind: instructions per right-hand side

  // The same cost as an event sees it: the states of the event's accepted
  // steps in turn (its mix of motor on and off, ramp, branches of the gas
  // map), each call's input depending on the last call's output (y + 0 f:
  // the same state, but the calls cannot overlap, as the stages of a step
  // cannot). The loop above repeats one state with independent calls.
  {
    std::vector<double> ts;
    std::vector<double> states;
    std::vector<double> y = eq.y;
    DynamicsWorkspace ews(*model);
    ModelOde eode(*model, ews);
    Integrate(eode, 0.0, model->simulation().t_end, y, model->DiscontinuityTimes(),
              IntegratorOptions{}, [&](double t, const double* yy) {
                ts.push_back(t);
                states.insert(states.end(), yy, yy + model->NumStates());
                return true;
              });
    const std::size_t n_states = ts.size(), n = static_cast<std::size_t>(model->NumStates());
    std::vector<double> yy(n), f(n, 0.0);
    const auto c0 = Clock::now();
    double chain_sink = 0;
    for (int i = 0; i < n_rhs; ++i) {
      const std::size_t j = static_cast<std::size_t>(i) % n_states;
      for (std::size_t c = 0; c < n; ++c) yy[c] = states[j * n + c] + 0.0 * f[c];
      ws.Rhs(ts[j], yy.data(), f.data());
      chain_sink += f[14];
    }
    std::printf("one right-hand side over the event's %zu step states, dependent calls: %.3f us "
                "(checksum %.3g)\n",
                n_states, Seconds(c0) * 1e6 / n_rhs, chain_sink);
  }

  // Reference: dp5 at rtol = atol_scale = 1e-9.
  SimulationOptions ref_opt;
  ref_opt.integrator.rtol = 1e-9;
  ref_opt.integrator.atol_scale = 1e-9;
  const SimulationResult ref = Simulate(*model, ref_opt);
  if (!ref.ok) {
    std::printf("reference run failed: %s\n", ref.message.c_str());
    return 1;
  }

  std::printf("reference: dp5 at rtol 1e-9, %ld steps, sensor_start_pp_y_mm %.6f\n\n",
              ref.stats.steps, ref.Get("sensor_start_pp_y_mm"));

  std::printf("%-7s %-6s %9s %9s %7s %7s %6s %6s %7s %7s %9s %s %s\n", "method", "rtol", "events/s",
              "ms/event", "steps", "rhs", "etf", "rhs %", "integ %", "rest %", "pp dev %",
              "sensor_start_pp_y_mm", "stiff_rhs");
  for (const auto method : methods) {
    for (double rtol : rtols) {
      SimulationOptions opt;
      opt.integrator.method = method;
      opt.integrator.rtol = rtol;
      opt.integrator.atol_scale = rtol;
      SimulationResult r;
      const auto t0 = Clock::now();
      for (int i = 0; i < repeats; ++i) r = Simulate(*model, opt);
      const double s = Seconds(t0) / repeats;
      if (!r.ok) {
        std::printf("%-7s %-6.0e failed: %s\n", ToString(method).c_str(), rtol, r.message.c_str());
        continue;
      }
      // The bare integration (no observers) of the same event: what it costs
      // beyond its right-hand sides is the integrator's own overhead.
      DynamicsWorkspace bws(*model);
      ModelOde ode(*model, bws);
      const auto breakpoints = model->DiscontinuityTimes();
      const auto b0 = Clock::now();
      long bare_rhs = 0;
      for (int i = 0; i < repeats; ++i) {
        std::vector<double> y = r.equilibrium.y;
        const IntegrationResult ir = Integrate(ode, 0.0, model->simulation().t_end, y,
                                               breakpoints, opt.integrator, {});
        bare_rhs = ir.stats.rhs_evals;
      }
      const double bare_s = Seconds(b0) / repeats;
      const double rhs_s = r.rhs_evals_total * rhs_us * 1e-6;
      const double integ_s = std::max(0.0, bare_s - bare_rhs * rhs_us * 1e-6);
      std::printf("%-7s %-6.0e %9.1f %9.3f %7ld %7ld %6ld %5.0f%% %6.0f%% %6.0f%% %9.4f %.6f %ld\n",
                  ToString(method).c_str(), rtol, 1.0 / s, 1e3 * s, r.stats.steps,
                  r.rhs_evals_total, r.stats.error_test_fails, 100 * rhs_s / s,
                  100 * integ_s / s, 100 * (s - rhs_s - integ_s) / s, MaxPpDeviation(r, ref),
                  r.Get("sensor_start_pp_y_mm"), r.stats.stiff_rhs_evals);
    }
  }
  std::printf(
      "\nevents/s is per core (one thread). Shares of the event's wall time: 'rhs' in "
      "right-hand sides (count x the per-call cost above), 'integ' the integrator's own work "
      "(bare integration minus its right-hand sides), 'rest' equilibrium, response recording "
      "and result building. 'pp dev' is the largest relative deviation of any peak-to-peak "
      "response from the dp5 rtol 1e-9 reference. 'stiff_rhs': imex's evaluations of the stiff "
      "(gas) states alone for its Newton iterations and Jacobians, inside 'integ'.\n");
  return 0;
}
