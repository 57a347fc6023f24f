// SUNDIALS adapters: CVODES (Adams, BDF) and ARKODE ERKStep (Dormand-Prince).
// No exception crosses the C callbacks: the right-hand side wrapper catches,
// stores and returns -1; Integrate() rethrows nothing and reports a result.
#include <arkode/arkode_erkstep.h>
#include <cvodes/cvodes.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <sstream>

#include "integrator_internal.h"
#include "sprung/errors.h"
#include "sprung/ode.h"

namespace sprung {

void IntegratorOptions::Validate() const {
  if (!(rtol > 0 && rtol < 1e-2))
    throw InputError("integrator rtol = " + std::to_string(rtol) + ": expected 0 < rtol < 1e-2");
  if (!(atol_scale > 0 && atol_scale < 1))
    throw InputError("integrator atol_scale = " + std::to_string(atol_scale) +
                     ": expected 0 < atol_scale < 1");
  if (max_step < 0) throw InputError("integrator max_step must be >= 0 s");
  if (initial_step < 0) throw InputError("integrator initial_step must be >= 0 s");
  if (max_num_steps < 1) throw InputError("integrator max_num_steps must be >= 1");
  if (max_order < 0 || max_order > 12) throw InputError("integrator max_order must be 0..12");
}

IntegratorOptions::Method ParseIntegratorMethod(const std::string& name) {
  if (name == "adams") return IntegratorOptions::Method::kCvodeAdams;
  if (name == "bdf") return IntegratorOptions::Method::kCvodeBdf;
  if (name == "dp5") return IntegratorOptions::Method::kDp5;
  if (name == "arkode") return IntegratorOptions::Method::kArkodeDp5;
  if (name == "imex") return IntegratorOptions::Method::kImex;
  throw InputError("integrator method '" + name +
                   "': expected one of adams, bdf, dp5, arkode, imex");
}

std::string ToString(IntegratorOptions::Method m) {
  switch (m) {
    case IntegratorOptions::Method::kCvodeAdams: return "adams";
    case IntegratorOptions::Method::kCvodeBdf: return "bdf";
    case IntegratorOptions::Method::kArkodeDp5: return "arkode";
    case IntegratorOptions::Method::kDp5: return "dp5";
    case IntegratorOptions::Method::kImex: return "imex";
  }
  return "?";
}

void OdeSystem::StiffRhs(double t, const double* y, double* ydot_stiff, bool /*same_nonstiff*/) {
  std::vector<double> full(Size());
  Rhs(t, y, full.data());
  const std::vector<int> stiff = StiffComponents();
  for (std::size_t i = 0; i < stiff.size(); ++i) ydot_stiff[i] = full[stiff[i]];
}

namespace {

struct CallbackData {
  OdeSystem* system = nullptr;
  std::string error;  // first exception message from the right-hand side
  std::string solver_message;
};

int RhsWrapper(sunrealtype t, N_Vector y, N_Vector ydot, void* user_data) {
  auto* data = static_cast<CallbackData*>(user_data);
  try {
    data->system->Rhs(t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot));
    const int n = data->system->Size();
    const double* d = N_VGetArrayPointer(ydot);
    for (int i = 0; i < n; ++i)
      if (!std::isfinite(d[i])) return 1;  // recoverable: the integrator retries smaller
    return 0;
  } catch (const std::exception& e) {
    if (data->error.empty()) data->error = e.what();
    return -1;
  } catch (...) {
    if (data->error.empty()) data->error = "unknown exception in right-hand side";
    return -1;
  }
}

void ErrHandler(int error_code, const char* module, const char* function, char* msg,
                void* user_data) {
  auto* data = static_cast<CallbackData*>(user_data);
  if (error_code < 0) {
    std::ostringstream os;
    os << module << "::" << function << ": " << msg;
    data->solver_message = os.str();
  }
}

// RAII holder of the SUNDIALS objects.
struct Sundials {
  SUNContext ctx = nullptr;
  N_Vector y = nullptr, atol = nullptr, dky = nullptr;
  SUNMatrix A = nullptr;
  SUNLinearSolver LS = nullptr;
  SUNNonlinearSolver NLS = nullptr;
  void* cvode = nullptr;
  void* erk = nullptr;
  ~Sundials() {
    if (cvode) CVodeFree(&cvode);
    if (erk) ERKStepFree(&erk);
    if (NLS) SUNNonlinSolFree(NLS);
    if (LS) SUNLinSolFree(LS);
    if (A) SUNMatDestroy(A);
    if (dky) N_VDestroy(dky);
    if (atol) N_VDestroy(atol);
    if (y) N_VDestroy(y);
    if (ctx) SUNContext_Free(&ctx);
  }
};

}  // namespace

IntegrationResult Integrate(OdeSystem& system, double t0, double t_end, std::vector<double>& y,
                            const std::vector<double>& breakpoints,
                            const IntegratorOptions& options, const StepCallback& on_step,
                            const std::vector<double>& output_times,
                            const OutputCallback& on_output) {
  options.Validate();
  const int n = system.Size();
  SPRUNG_ASSERT(static_cast<int>(y.size()) == n);
  SPRUNG_ASSERT(t_end > t0);
  // Segments between breakpoints.
  std::vector<double> stops;
  for (double b : breakpoints)
    if (b > t0 && b < t_end) stops.push_back(b);
  std::sort(stops.begin(), stops.end());
  stops.push_back(t_end);
  if (options.method == IntegratorOptions::Method::kDp5)
    return detail::IntegrateDp5(system, t0, y, stops, options, on_step, output_times, on_output);
  if (options.method == IntegratorOptions::Method::kImex)
    return detail::IntegrateImex(system, t0, y, stops, options, on_step, output_times, on_output);

  IntegrationResult result;
  result.t_reached = t0;
  CallbackData data;
  data.system = &system;

  Sundials s;
  if (SUNContext_Create(nullptr, &s.ctx) != 0) {
    result.message = "SUNContext_Create failed";
    return result;
  }
  s.y = N_VNew_Serial(n, s.ctx);
  s.atol = N_VNew_Serial(n, s.ctx);
  s.dky = N_VNew_Serial(n, s.ctx);
  std::copy(y.begin(), y.end(), N_VGetArrayPointer(s.y));
  {
    std::vector<double> scale(n, 1.0);
    system.TypicalScale(scale.data());
    double* a = N_VGetArrayPointer(s.atol);
    for (int i = 0; i < n; ++i) a[i] = options.atol_scale * scale[i];
  }
  const bool use_erk = options.method == IntegratorOptions::Method::kArkodeDp5;

  auto fail = [&](const std::string& what) {
    result.ok = false;
    result.message = what;
    if (!data.error.empty()) result.message += ": " + data.error;
    else if (!data.solver_message.empty()) result.message += ": " + data.solver_message;
    return result;
  };

  if (use_erk) {
    s.erk = ERKStepCreate(RhsWrapper, t0, s.y, s.ctx);
    if (!s.erk) return fail("ERKStepCreate failed");
    ERKStepSetUserData(s.erk, &data);
    ERKStepSetErrHandlerFn(s.erk, ErrHandler, &data);
    ERKStepSetTableNum(s.erk, ARKODE_DORMAND_PRINCE_7_4_5);
    ERKStepSVtolerances(s.erk, options.rtol, s.atol);
    ERKStepSetMaxNumSteps(s.erk, options.max_num_steps);
    if (options.max_step > 0) ERKStepSetMaxStep(s.erk, options.max_step);
    if (options.initial_step > 0) ERKStepSetInitStep(s.erk, options.initial_step);
  } else {
    const bool bdf = options.method == IntegratorOptions::Method::kCvodeBdf;
    s.cvode = CVodeCreate(bdf ? CV_BDF : CV_ADAMS, s.ctx);
    if (!s.cvode) return fail("CVodeCreate failed");
    CVodeSetUserData(s.cvode, &data);
    CVodeSetErrHandlerFn(s.cvode, ErrHandler, &data);
    if (CVodeInit(s.cvode, RhsWrapper, t0, s.y) != CV_SUCCESS) return fail("CVodeInit failed");
    CVodeSVtolerances(s.cvode, options.rtol, s.atol);
    CVodeSetMaxNumSteps(s.cvode, options.max_num_steps);
    if (options.max_step > 0) CVodeSetMaxStep(s.cvode, options.max_step);
    if (options.initial_step > 0) CVodeSetInitStep(s.cvode, options.initial_step);
    if (options.max_order > 0) CVodeSetMaxOrd(s.cvode, options.max_order);
    if (bdf) {
      s.A = SUNDenseMatrix(n, n, s.ctx);
      s.LS = SUNLinSol_Dense(s.y, s.A, s.ctx);
      CVodeSetLinearSolver(s.cvode, s.LS, s.A);
    } else {
      s.NLS = SUNNonlinSol_FixedPoint(s.y, 0, s.ctx);
      CVodeSetNonlinearSolver(s.cvode, s.NLS);
    }
  }

  std::size_t next_out = 0;
  while (next_out < output_times.size() && output_times[next_out] < t0) ++next_out;
  if (on_output && next_out < output_times.size() && output_times[next_out] == t0) {
    on_output(t0, y.data());
    ++next_out;
  }

  double t = t0;
  long steps_before = 0;
  for (std::size_t seg = 0; seg < stops.size(); ++seg) {
    const double t_stop = stops[seg];
    if (seg > 0) {
      // Restart at the discontinuity with the current state.
      ++result.stats.restarts;
      if (use_erk) {
        ERKStepReInit(s.erk, RhsWrapper, t, s.y);
      } else {
        CVodeReInit(s.cvode, t, s.y);
      }
    }
    if (use_erk) ERKStepSetStopTime(s.erk, t_stop);
    else CVodeSetStopTime(s.cvode, t_stop);

    while (t < t_stop) {
      const double t_prev = t;
      int flag;
      if (use_erk) flag = ERKStepEvolve(s.erk, t_stop, s.y, &t, ARK_ONE_STEP);
      else flag = CVode(s.cvode, t_stop, s.y, &t, CV_ONE_STEP);
      if (flag < 0) {
        result.t_reached = t_prev;
        std::copy(N_VGetArrayPointer(s.y), N_VGetArrayPointer(s.y) + n, y.begin());
        std::ostringstream os;
        os << "integration failed at t = " << t_prev << " s (flag " << flag << ")";
        // Collect statistics before returning.
        long ns = 0, nf = 0;
        if (use_erk) {
          ERKStepGetNumSteps(s.erk, &ns);
          ERKStepGetNumRhsEvals(s.erk, &nf);
        } else {
          CVodeGetNumSteps(s.cvode, &ns);
          CVodeGetNumRhsEvals(s.cvode, &nf);
        }
        result.stats.steps = steps_before + ns;
        result.stats.rhs_evals += nf;
        return fail(os.str());
      }
      // Interpolated outputs in (t_prev, t].
      if (on_output) {
        while (next_out < output_times.size() && output_times[next_out] <= t) {
          const double to = output_times[next_out];
          const int f2 = use_erk ? ERKStepGetDky(s.erk, to, 0, s.dky)
                                 : CVodeGetDky(s.cvode, to, 0, s.dky);
          if (f2 == 0) on_output(to, N_VGetArrayPointer(s.dky));
          ++next_out;
        }
      }
      if (on_step && !on_step(t, N_VGetArrayPointer(s.y))) {
        result.t_reached = t;
        std::copy(N_VGetArrayPointer(s.y), N_VGetArrayPointer(s.y) + n, y.begin());
        result.ok = true;
        result.message = "stopped by observer";
        return result;
      }
    }
    // Statistics are per (re)initialisation for ERKStep after ReInit, and
    // cumulative for CVODE; accumulate consistently.
    long ns = 0, nf = 0, netf = 0, nni = 0;
    if (use_erk) {
      ERKStepGetNumSteps(s.erk, &ns);
      ERKStepGetNumRhsEvals(s.erk, &nf);
      ERKStepGetNumErrTestFails(s.erk, &netf);
    } else {
      CVodeGetNumSteps(s.cvode, &ns);
      CVodeGetNumRhsEvals(s.cvode, &nf);
      CVodeGetNumErrTestFails(s.cvode, &netf);
      CVodeGetNumNonlinSolvConvFails(s.cvode, &nni);
    }
    result.stats.steps = steps_before + ns;
    result.stats.rhs_evals += nf;
    result.stats.error_test_fails += netf;
    result.stats.nonlinear_fails += nni;
    steps_before += ns;
    if (!use_erk) {
      // CVodeReInit resets the counters as well.
    }
  }
  std::copy(N_VGetArrayPointer(s.y), N_VGetArrayPointer(s.y) + n, y.begin());
  result.t_reached = t;
  result.ok = true;
  return result;
}

}  // namespace sprung
