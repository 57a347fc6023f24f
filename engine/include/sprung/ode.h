// The integrator's view of a model: an ODE dy/dt = f(t, y) and nothing else.
// The integrators (dp5 on Boost.Odeint's stepper; SUNDIALS CVODES Adams/BDF,
// ARKODE Dormand-Prince) know no physics, as Chrono's ChIntegrable.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace sprung {

/// An ODE system of fixed size.
class OdeSystem {
 public:
  virtual ~OdeSystem() = default;
  virtual int Size() const = 0;
  /// dy/dt at (t, y). May throw; the adapter catches, stops, and reports.
  virtual void Rhs(double t, const double* y, double* ydot) = 0;
  /// Typical magnitude of each component (> 0): absolute tolerance of
  /// component i is options.atol_scale * scale[i].
  virtual void TypicalScale(double* scale) const = 0;
  /// Soft breakpoints in the state (corners of f in a state component, such
  /// as a pressure map's corners in the crank angle): the step from (t, y),
  /// with f = dy/dt there, that ends on the next corner the solution is
  /// predicted to reach within h (s), or h itself when it reaches none. The
  /// dp5 integrator takes min(h, LimitStep(...)) so that no step straddles a
  /// corner. `corner` (not null): set to a small non-negative number naming
  /// the corner the returned step ends on (the same for the same corner each
  /// time it comes back, e.g. each revolution), or -1 when it ends on none;
  /// dp5 remembers the step that the solution took just after each corner
  /// and starts there with no more than that the next time. Optional; the
  /// default has none. Units of h: s.
  virtual double LimitStep(double t, const double* y, const double* f, double h,
                           int* corner) const {
    (void)t;
    (void)y;
    (void)f;
    *corner = -1;
    return h;
  }
  /// Components whose own dynamics is stiff (e.g. the gas states of a cylinder
  /// behind an open valve), sorted: the IMEX integrator (Method::kImex) treats
  /// their derivatives implicitly and the others explicitly. The derivatives of
  /// the other components must not be stiff in them. Default: none.
  virtual std::vector<int> StiffComponents() const { return {}; }
  /// Derivatives of the stiff components only (in the order of
  /// StiffComponents()) at (t, y). `same_nonstiff`: t and the non-stiff
  /// components of y are those of the previous call, so what depends on them
  /// only may be reused. Default: one full Rhs.
  virtual void StiffRhs(double t, const double* y, double* ydot_stiff, bool same_nonstiff);
};

struct IntegratorOptions {
  enum class Method {
    kCvodeAdams,  ///< CVODES variable-order Adams-Moulton, fixed-point iteration (non-stiff)
    kCvodeBdf,    ///< CVODES BDF with Newton and dense linear solver (stiff)
    kArkodeDp5,   ///< ARKODE ERKStep Dormand-Prince 5(4) (non-stiff, explicit), "arkode"
    kDp5,         ///< Dormand-Prince 5(4), Boost.Odeint stepper on plain arrays, "dp5"
    kImex,        ///< IMEX ARK5(4)8L[2]SA: explicit on the mechanics, ESDIRK on
                  ///< OdeSystem::StiffComponents() (the thermo gas states), "imex"
  };
  /// Default: Dormand-Prince 5(4) (Boost.Odeint's stepper and dense output,
  /// sprung's step control, see integrator.cpp). The start/stop problem is not
  /// stiff; on the household case DP5 needs ~40 % fewer instructions than
  /// CVODES Adams at the same accuracy (bench/README.md), and rtol = 1e-6 meets
  /// the convergence criterion of model.md section 8.6 (peaks change < 0.1 % at
  /// 1e-7). kArkodeDp5 is the same method through ARKODE's generic vectors
  /// (same accuracy, about 2x the integrator cost).
  Method method = Method::kDp5;
  double rtol = 1e-6;        ///< relative tolerance
  double atol_scale = 1e-6;  ///< absolute tolerance factor on OdeSystem::TypicalScale
  double max_step = 0.0;     ///< s, 0 = no limit
  double initial_step = 0.0; ///< s, 0 = integrator's choice
  long max_num_steps = 2000000;  ///< over the whole run
  int max_order = 0;             ///< 0 = method default (Adams 12, BDF 5)
  void Validate() const;
};

/// Parses "adams", "bdf", "dp5", "arkode", "imex" (throws InputError otherwise).
IntegratorOptions::Method ParseIntegratorMethod(const std::string& name);
std::string ToString(IntegratorOptions::Method m);

struct IntegrationStats {
  long steps = 0;
  long rhs_evals = 0;        ///< by the integrator (incl. fixed-point/Newton iterations)
  long error_test_fails = 0;
  long nonlinear_fails = 0;
  long restarts = 0;         ///< restarts at discontinuities
  long stiff_rhs_evals = 0;  ///< OdeSystem::StiffRhs calls (imex: Newton and its Jacobian)
};

struct IntegrationResult {
  bool ok = false;
  std::string message;       ///< empty when ok
  double t_reached = 0.0;
  IntegrationStats stats;
};

/// Called after every accepted internal step with (t, y). Return false to stop.
using StepCallback = std::function<bool(double t, const double* y)>;
/// Called at each requested output time with the interpolated state (no extra
/// right-hand side evaluation).
using OutputCallback = std::function<void(double t, const double* y)>;

/// Integrates from t0 to t_end. `y` holds y(t0) on entry and y(t_reached) on
/// return. The integrator restarts at each time in `breakpoints` (where f is
/// discontinuous in t) without stepping across it. `output_times` (sorted,
/// within [t0, t_end]) receive interpolated states through `on_output`.
IntegrationResult Integrate(OdeSystem& system, double t0, double t_end, std::vector<double>& y,
                            const std::vector<double>& breakpoints,
                            const IntegratorOptions& options, const StepCallback& on_step,
                            const std::vector<double>& output_times = {},
                            const OutputCallback& on_output = {});

}  // namespace sprung
