// Integrators behind sprung::Integrate() (ode.h) other than the SUNDIALS ones.
#pragma once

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

}  // namespace sprung::detail
