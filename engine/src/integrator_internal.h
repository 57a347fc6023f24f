// Integrators behind sprung::Integrate() (ode.h) other than the SUNDIALS ones.
#pragma once

#include <cstddef>
#include <vector>

#include "sprung/ode.h"

namespace sprung::detail {

/// Dormand-Prince 5(4) with dense output (Boost.Odeint's runge_kutta_dopri5
/// stepper) under sprung's step-size control. Same contract as Integrate();
/// `stops` are the sorted breakpoints inside (t0, t_end) followed by t_end.
IntegrationResult IntegrateDp5(OdeSystem& system, double t0, std::vector<double>& y,
                               const std::vector<double>& stops, const IntegratorOptions& options,
                               const StepCallback& on_step, const std::vector<double>& output_times,
                               const OutputCallback& on_output);

/// IMEX additive Runge-Kutta ARK5(4)8L[2]SA (integrator_imex.cpp): explicit on
/// the non-stiff components, ESDIRK with a Newton iteration on
/// system.StiffComponents() only. Same contract as IntegrateDp5().
IntegrationResult IntegrateImex(OdeSystem& system, double t0, std::vector<double>& y,
                                const std::vector<double>& stops,
                                const IntegratorOptions& options, const StepCallback& on_step,
                                const std::vector<double>& output_times,
                                const OutputCallback& on_output);

/// Output grid shared by the one-step integrators: the index of the first
/// output time at or after t0, after calling on_output for an output time
/// equal to t0 (with the initial state y0).
inline std::size_t FirstOutput(const std::vector<double>& output_times, double t0,
                               const double* y0, const OutputCallback& on_output) {
  std::size_t next = 0;
  while (next < output_times.size() && output_times[next] < t0) ++next;
  if (on_output && next < output_times.size() && output_times[next] == t0) {
    on_output(t0, y0);
    ++next;
  }
  return next;
}

/// Calls on_output for every output time in (t, t_new] of an accepted step
/// (advancing `next`): the step's end state y1 at t_new itself, else the
/// integrator's dense output, interpolate(to, yout) filling yout.
template <class Interpolate>
void EmitOutputs(const std::vector<double>& output_times, std::size_t& next, double t_new,
                 const double* y1, double* yout, const OutputCallback& on_output,
                 Interpolate&& interpolate) {
  if (!on_output) return;
  while (next < output_times.size() && output_times[next] <= t_new) {
    const double to = output_times[next];
    if (to == t_new) {
      on_output(to, y1);
    } else {
      interpolate(to, yout);
      on_output(to, yout);
    }
    ++next;
  }
}

}  // namespace sprung::detail
