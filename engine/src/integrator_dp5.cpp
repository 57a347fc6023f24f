// Dormand-Prince 5(4) with dense output: Boost.Odeint's runge_kutta_dopri5
// stepper (tableau, FSAL stage, embedded error, Hairer's 4th-order continuous
// extension) on plain std::vector<double> states, driven by the step-size
// control of Hairer's DOPRI5 (Hairer, Norsett, Wanner, Solving ODE I, II.4
// and the dopri5.f code): RMS error norm with per-component absolute
// tolerances, PI (Lund-stabilised) step-size controller, the initial-step
// heuristic, restarts at the breakpoints (never stepping across one), and
// output times interpolated from the accepted steps.
//
// Why our own controller around Odeint's stepper rather than Odeint's
// controlled_runge_kutta / dense_output_runge_kutta: those take one scalar
// absolute tolerance and the max norm, and the dense-output driver cannot stop
// at a breakpoint (the motor switch-off would be stepped across). The stepper
// itself, where the numerics are, is the library's.
//
// Why not ARKODE's ERKStep (kArkodeDp5): with a 15-component state every
// N_Vector operation is a generic call with its own loop and fused-operation
// bookkeeping; ARKODE spent about as much time in vector operations as in the
// right-hand sides (bench/README.md). Here the stage combinations are inlined
// loops over contiguous doubles.
#include <algorithm>
#include <array>
#include <boost/numeric/odeint/stepper/runge_kutta_dopri5.hpp>
#include <cmath>
#include <exception>
#include <limits>
#include <sstream>
#include <type_traits>
#include <utility>

#include "integrator_internal.h"
#include "sprung/errors.h"

namespace sprung::detail {

namespace {

// Step-size controller constants of dopri5.f.
constexpr double kSafety = 0.9;
constexpr double kMinShrink = 0.2;  // h_new >= 0.2 h
constexpr double kMaxGrow = 10.0;   // h_new <= 10 h
constexpr double kBeta = 0.04;      // Lund stabilisation
constexpr double kExpo1 = 0.2 - kBeta * 0.75;
// log(1e-4): the error of the last accepted step enters the PI controller as
// at least 1e-4 (dopri5.f's facold).
const double kLogMinFacOld = std::log(1e-4);
// Factor on the error estimate before the test. It was 1.5 (ARKODE's
// default "bias") while steps straddled the pressure map's corners: without
// it the household stop-window peaks moved by 0.104 % at rtol 1e-6. Since
// steps end on the corners (OdeSystem::LimitStep) the household peaks are
// within 0.02 % of rtol 1e-9 without it (model.md 8.6 asks 0.1 %), for 7 %
// fewer right-hand sides (bench/README.md, sixth pass).
constexpr double kErrorBias = 1.0;

// The mechanical state of every case without element states has this size
// (state.h): it gets a fixed-size state, the others std::vector.
constexpr std::size_t kFixedSize = 15;

// A state of n components (n == N for a fixed-size std::array<double, N>).
template <class State>
State MakeDp5State(int n) {
  if constexpr (std::is_same_v<State, std::vector<double>>)
    return State(static_cast<std::size_t>(n));
  else
    return State{};
}

// The integration on states of type State: std::vector<double> (any size) or
// std::array<double, N> (size N). On a fixed-size array Odeint's stepper uses
// its array_algebra, whose loops over the state the compiler unrolls and
// vectorises with the size known; the arithmetic, and so the results, are
// those of the std::vector version bit for bit (bench/README.md, sixth pass).
template <class State>
IntegrationResult IntegrateDp5On(OdeSystem& system, double t0, std::vector<double>& y,
                                 const std::vector<double>& stops,
                                 const IntegratorOptions& options, const StepCallback& on_step,
                                 const std::vector<double>& output_times,
                                 const OutputCallback& on_output) {
  using Stepper = boost::numeric::odeint::runge_kutta_dopri5<State>;
  // The loops below over the components: of a known count on a fixed-size state.
  int n = system.Size();
  if constexpr (!std::is_same_v<State, std::vector<double>>)
    n = static_cast<int>(std::tuple_size_v<State>);
  IntegrationResult result;
  result.t_reached = t0;
  std::vector<double> atol(n, 1.0);
  system.TypicalScale(atol.data());
  for (double& a : atol) a *= options.atol_scale;
  const double rtol = options.rtol;
  const double h_max = options.max_step > 0 ? options.max_step : stops.back() - t0;

  long rhs_evals = 0;
  // Stages of the step that ends a segment sit at t_stop itself (c = 1); the
  // right-hand side there is taken as its limit from the left (the time one
  // ulp before t_stop), so that a force switched off at t_stop (motor t_off,
  // "t >= t_off") does not leak into the segment before it.
  double t_left = 0.0;  // largest time of the current segment
  const auto rhs = [&system, &rhs_evals, &t_left](const State& x, State& dxdt, double t) {
    ++rhs_evals;
    system.Rhs(t < t_left ? t : t_left, x.data(), dxdt.data());
  };

  Stepper stepper;
  State err = MakeDp5State<State>(n), yout = err, ya = err, yb = err, fa = err, fb = err;
  State *y0 = &ya, *y1 = &yb, *f0 = &fa, *f1 = &fb;  // step start and end
  std::copy(y.begin(), y.end(), y0->begin());
  std::size_t next_out = FirstOutput(output_times, t0, y0->data(), on_output);

  auto finish = [&](bool ok, double t, std::string message) {
    result.ok = ok;
    result.t_reached = t;
    result.message = std::move(message);
    result.stats.rhs_evals = rhs_evals;
    std::copy(y0->begin(), y0->end(), y.begin());
    return result;
  };
  // Scaled RMS norm of v with weights 1 / (atol + rtol max(|a|, |b|)).
  const auto norm = [&](const State& v, const State& a, const State& b) {
    double s = 0.0;
    for (int i = 0; i < n; ++i) {
      const double w = atol[i] + rtol * std::max(std::abs(a[i]), std::abs(b[i]));
      const double e = v[i] / w;
      s += e * e;
    }
    return std::sqrt(s / n);
  };

  // The step the controller proposed after the first accepted step past each
  // soft corner (by the corner's number from LimitStep; infinite = not seen).
  // Past a corner the solution's curvature changes (the pressure map's
  // re-expansion after TDC is much stronger than the flat discharge before
  // it), so the proposal carried over the corner was rejected two or three
  // times per revolution; the next revolution starts at the step that the
  // last one ended up taking there (bench/README.md, sixth pass).
  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::vector<double> corner_step;
  int after_corner = -1;  // the corner the current step starts on, -1 none
  double t = t0;
  try {
    for (std::size_t seg = 0; seg < stops.size(); ++seg) {
      const double t_stop = stops[seg];
      if (t >= t_stop) continue;
      if (seg > 0) ++result.stats.restarts;
      t_left = seg + 1 < stops.size() ? std::nextafter(t_stop, t) : t_stop;
      // (Re)start: f at the new segment's left end, then the initial step
      // (dopri5.f hinit) unless the caller gave one.
      rhs(*y0, *f0, t);
      double h = options.initial_step;
      if (!(h > 0)) {
        double dnf = 0.0, dny = 0.0;
        for (int i = 0; i < n; ++i) {
          const double sk = atol[i] + rtol * std::abs((*y0)[i]);
          dnf += ((*f0)[i] / sk) * ((*f0)[i] / sk);
          dny += ((*y0)[i] / sk) * ((*y0)[i] / sk);
        }
        h = (dnf <= 1e-10 || dny <= 1e-10) ? 1e-6 : 0.01 * std::sqrt(dny / dnf);
        h = std::min({h, h_max, t_stop - t});
        for (int i = 0; i < n; ++i) (*y1)[i] = (*y0)[i] + h * (*f0)[i];
        rhs(*y1, *f1, t + h);
        double der2 = 0.0;
        for (int i = 0; i < n; ++i) {
          const double sk = atol[i] + rtol * std::abs((*y0)[i]);
          der2 += (((*f1)[i] - (*f0)[i]) / sk) * (((*f1)[i] - (*f0)[i]) / sk);
        }
        der2 = std::sqrt(der2) / h;
        const double der12 = std::max(der2, std::sqrt(dnf));
        const double h1 =
            der12 <= 1e-15 ? std::max(1e-6, h * 1e-3) : std::pow(0.01 / der12, 0.2);
        h = std::min({100.0 * h, h1, h_max});
      }
      double log_fac_old = kLogMinFacOld;  // log of dopri5.f's facold
      bool rejected_last = false;
      after_corner = -1;
      while (t < t_stop) {
        bool last = t + h >= t_stop - 1e-12 * std::abs(t_stop);
        double h_try = last ? t_stop - t : h;
        // The first step after a corner: no longer than the one the solution
        // took after it the last time (see corner_step).
        if (after_corner >= 0 && corner_step[after_corner] < h_try) {
          h_try = corner_step[after_corner];
          last = false;
        }
        // A soft breakpoint (a corner of f in the state, OdeSystem::LimitStep)
        // ends the step on it.
        int corner = -1;
        const double h_soft = system.LimitStep(t, y0->data(), f0->data(), h_try, &corner);
        const bool clipped = h_soft < h_try;
        if (clipped) {
          h_try = h_soft;
          last = false;
        }
        if (!(h_try > 1e-14 * std::max(1.0, std::abs(t)))) {
          std::ostringstream os;
          os << "integration failed at t = " << t << " s: step size " << h_try
             << " s too small (dp5)";
          return finish(false, t, os.str());
        }
        stepper.do_step(rhs, *y0, *f0, t, *y1, *f1, h_try, err);
        const double e = kErrorBias * norm(err, *y0, *y1);
        if (!std::isfinite(e)) {
          // A non-finite right-hand side inside the step: retry smaller.
          ++result.stats.error_test_fails;
          h = 0.25 * h_try;
          rejected_last = true;
          continue;
        }
        // dopri5.f's fac11 = e^expo1 and fac = fac11 / fac_old^beta, by one
        // log and one exp per step (fac_old kept as its log) instead of two
        // pow calls: about 250 instructions less per step (bench/README.md,
        // seventh pass); the factors agree to a few ulp.
        const double log_e = std::log(std::max(e, 1e-300));
        if (e > 1.0) {
          ++result.stats.error_test_fails;
          h = h_try / std::min(1.0 / kMinShrink, std::exp(kExpo1 * log_e) / kSafety);
          rejected_last = true;
          continue;
        }
        // Accepted.
        double fac = std::exp(kExpo1 * log_e - kBeta * log_fac_old);
        fac = std::max(1.0 / kMaxGrow, std::min(1.0 / kMinShrink, fac / kSafety));
        double h_new = std::min(h_try / fac, h_max);
        if (rejected_last) h_new = std::min(h_new, h_try);
        // A step clipped onto a corner is shorter than the controller asked
        // for: its (small) error does not enter the PI history.
        if (!clipped) log_fac_old = std::max(log_e, kLogMinFacOld);
        rejected_last = false;
        if (after_corner >= 0) {
          corner_step[after_corner] = h_new;
          after_corner = -1;
        }
        if (clipped && corner >= 0) {
          if (static_cast<std::size_t>(corner) >= corner_step.size())
            corner_step.resize(static_cast<std::size_t>(corner) + 1, kInf);
          after_corner = corner;
        }
        const double t_new = last ? t_stop : t + h_try;
        ++result.stats.steps;
        if (result.stats.steps > options.max_num_steps) {
          std::ostringstream os;
          os << "integration failed at t = " << t << " s: more than " << options.max_num_steps
             << " steps (dp5)";
          return finish(false, t, os.str());
        }
        EmitOutputs(output_times, next_out, t_new, y1->data(), yout.data(), on_output,
                    [&](double to, double*) {
                      stepper.calc_state(to, yout, *y0, *f0, t, *y1, *f1, t_new);
                    });
        // The step's end becomes the next step's start: the buffers are
        // exchanged by pointer (a fixed-size state would be copied by swap).
        std::swap(y0, y1);
        std::swap(f0, f1);
        t = t_new;
        // Keep the proposal for the next segment's first step bounded by the
        // controller, not by the clipped last step of this one. A step
        // clipped onto a corner keeps the proposal it was clipped from (the
        // solution beyond the corner is as smooth as before it), unless its
        // own error asks for a smaller one.
        if (clipped)
          h = h_new < h_try ? h_new : std::max(h_new, h);
        else if (!last)
          h = h_new;
        if (on_step && !on_step(t, y0->data())) return finish(true, t, "stopped by observer");
      }
    }
  } catch (const std::exception& ex) {
    std::ostringstream os;
    os << "integration failed at t = " << t << " s: " << ex.what();
    return finish(false, t, os.str());
  }
  return finish(true, t, "");
}

}  // namespace

IntegrationResult IntegrateDp5(OdeSystem& system, double t0, std::vector<double>& y,
                               const std::vector<double>& stops, const IntegratorOptions& options,
                               const StepCallback& on_step, const std::vector<double>& output_times,
                               const OutputCallback& on_output) {
  if (system.Size() == static_cast<int>(kFixedSize))
    return IntegrateDp5On<std::array<double, kFixedSize>>(system, t0, y, stops, options, on_step,
                                                          output_times, on_output);
  return IntegrateDp5On<std::vector<double>>(system, t0, y, stops, options, on_step,
                                             output_times, on_output);
}

}  // namespace sprung::detail
