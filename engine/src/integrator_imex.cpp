// IMEX additive Runge-Kutta ARK5(4)8L[2]SA (Kennedy & Carpenter, Appl. Numer.
// Math. 44 (2003) 139): the non-stiff components of the state (the mechanics)
// explicitly, the stiff ones (OdeSystem::StiffComponents(), the gas states of
// the thermo cylinder) by the method's L-stable, stiffly accurate ESDIRK part,
// each implicit stage a Newton iteration on the stiff components only (3x3 for
// one thermo cylinder) with the non-stiff ones frozen. The coefficients are
// ARKODE's (ARKodeButcherTable_LoadERK/LoadDIRK of the same pair ARKStep uses),
// copied once into plain arrays.
//
// Why this driver rather than ARKODE's ARKStep with the same tables: ARKStep's
// implicit stages solve a Newton system of the full state (18x18 here, a dense
// difference-quotient Jacobian of 18 full right-hand sides), although the
// explicit part has no implicit share: the rows of the non-stiff components
// are the identity. Here the Newton matrix is I - h gamma df_s/dy_s of the
// stiff block only, from StiffRhs() (the gas element alone on frozen
// kinematics: a fraction of a right-hand side), and the stage combinations are
// inlined loops over contiguous doubles, as in integrator_dp5.cpp (ARKODE's
// generic N_Vector operations cost as much as the right-hand sides there).
// Boost.Odeint has no IMEX or partitioned-implicit stepper. bench_engine
// prints the comparison on the thermo case (bench/README.md).
//
// Why IMEX at all: with a valve open the cylinder (and plenum) pressure relaxes
// towards the upstream one with a time constant V / (R T dmdot/dp) of tens of
// microseconds, which bounds every explicit step (dp5 runs at its stability
// limit, hence its error-test failures); treated implicitly the step is set by
// the accuracy of the motion and of the pressure curve instead.
//
// Step control: the embedded 4th-order solution's error, RMS norm with
// per-component weights atol_i + rtol |y_i| (as dp5, with the same 1.5 bias on
// the estimate), an elementary controller h_new = h (0.9 / err)^(1/5) bounded
// to [0.2 h, 5 h], no growth right after a failed attempt; a Newton failure
// halves the step. Dense output (output_times) is the cubic Hermite
// interpolant of the step's end values and derivatives.
// arkode_butcher.h uses FILE without including <cstdio>.
#include <cstdio>

#include <arkode/arkode_butcher_dirk.h>
#include <arkode/arkode_butcher_erk.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <exception>
#include <sstream>

#include "integrator_internal.h"
#include "sprung/errors.h"
#include "sprung/hermite.h"

namespace sprung::detail {

namespace {

constexpr int kArkStages = 8;

// The ARK5(4)8L[2]SA pair: explicit and implicit coefficient matrices, shared
// nodes c, weights b and embedded weights d.
struct ArkPair {
  double ae[kArkStages][kArkStages] = {};
  double ai[kArkStages][kArkStages] = {};
  double b[kArkStages] = {}, d[kArkStages] = {}, c[kArkStages] = {};
};

ArkPair LoadArk548Pair() {
  ArkPair p;
  ARKodeButcherTable e = ARKodeButcherTable_LoadERK(ARKODE_ARK548L2SA_ERK_8_4_5);
  ARKodeButcherTable i = ARKodeButcherTable_LoadDIRK(ARKODE_ARK548L2SA_DIRK_8_4_5);
  SPRUNG_ASSERT(e != nullptr && i != nullptr);
  SPRUNG_ASSERT(e->stages == kArkStages && i->stages == kArkStages);
  for (int r = 0; r < kArkStages; ++r) {
    for (int k = 0; k < kArkStages; ++k) {
      p.ae[r][k] = e->A[r][k];
      p.ai[r][k] = i->A[r][k];
    }
    p.b[r] = e->b[r];
    p.d[r] = e->d[r];
    p.c[r] = e->c[r];
    // An additive pair shares its nodes and weights.
    SPRUNG_ASSERT(std::abs(e->b[r] - i->b[r]) < 1e-15 && std::abs(e->c[r] - i->c[r]) < 1e-15 &&
                  std::abs(e->d[r] - i->d[r]) < 1e-15);
  }
  ARKodeButcherTable_Free(e);
  ARKodeButcherTable_Free(i);
  return p;
}

const ArkPair& Ark548() {
  static const ArkPair pair = LoadArk548Pair();
  return pair;
}

constexpr double kImexSafety = 0.9;
constexpr double kImexMinShrink = 0.2;
constexpr double kImexMaxGrow = 5.0;
constexpr double kImexErrorBias = 1.5;  // as integrator_dp5.cpp's kErrorBias
constexpr int kImexMaxNewton = 8;
constexpr double kImexNewtonTol = 0.1;  // fraction of the error-test tolerance (1)
constexpr int kImexMaxStiff = 16;
// Newton renews its Jacobian at the current iterate when the contraction rate
// is above this (thermo case, rtol 1e-6: 0.2 / 0.4 / 0.7 gave 131 / 117 / 115
// thousand StiffRhs calls at the same ~2950 steps).
constexpr double kImexRenewRate = 0.4;
using StiffMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kImexMaxStiff, kImexMaxStiff>;

}  // namespace

IntegrationResult IntegrateImex(OdeSystem& system, double t0, std::vector<double>& y,
                                const std::vector<double>& stops,
                                const IntegratorOptions& options, const StepCallback& on_step,
                                const std::vector<double>& output_times,
                                const OutputCallback& on_output) {
  const ArkPair& ark = Ark548();
  const int n = system.Size();
  IntegrationResult result;
  result.t_reached = t0;
  std::vector<double> atol(n, 1.0);
  system.TypicalScale(atol.data());
  for (double& a : atol) a *= options.atol_scale;
  const double rtol = options.rtol;
  const double h_max = options.max_step > 0 ? options.max_step : stops.back() - t0;

  // Stiff components and a mask of them.
  const std::vector<int> stiff = system.StiffComponents();
  const int ns = static_cast<int>(stiff.size());
  std::vector<char> is_stiff(n, 0);
  for (int k : stiff) {
    SPRUNG_ASSERT(k >= 0 && k < n && !is_stiff[k]);
    is_stiff[k] = 1;
  }

  long rhs_evals = 0, stiff_evals = 0;
  double t_left = 0.0;  // largest time of the current segment (see integrator_dp5.cpp)
  const auto rhs = [&](const double* x, double* dxdt, double t) {
    ++rhs_evals;
    system.Rhs(t < t_left ? t : t_left, x, dxdt);
  };

  std::vector<double> y0 = y, f0(n), y1(n), f1(n), err(n), z(n), yout(n);
  std::array<std::vector<double>, kArkStages> K;
  std::array<const double*, kArkStages> Kp;  // K[j].data()
  for (int j = 0; j < kArkStages; ++j) {
    K[j].resize(n);
    Kp[j] = K[j].data();
  }
  // Newton on the stiff block: fixed-capacity Eigen objects, no allocation
  // in the steps.
  if (ns > kImexMaxStiff) {
    result.message = "imex: more than " + std::to_string(kImexMaxStiff) + " stiff components";
    return result;
  }
  std::vector<double> as(ns), g(ns), gk(ns);
  StiffMatrix J(ns, ns), W(ns, ns), Winv(ns, ns);
  Eigen::PartialPivLU<StiffMatrix> lu(ns);
  std::vector<double> rv(ns);
  int jacobian_stage = -1;          // stage of this step at which J was evaluated

  std::size_t next_out = FirstOutput(output_times, t0, y0.data(), on_output);
  auto finish = [&](bool ok, double t, std::string message) {
    result.ok = ok;
    result.t_reached = t;
    result.message = std::move(message);
    result.stats.rhs_evals = rhs_evals;
    result.stats.stiff_rhs_evals = stiff_evals;
    y = y0;
    return result;
  };
  const auto weight = [&](int i, double a, double b) {
    return atol[i] + rtol * std::max(std::abs(a), std::abs(b));
  };

  // Difference-quotient Jacobian J = df_s/dy_s of the stiff block at (t_s, z)
  // (t_s already clipped to the segment), W = I - hg J factorised; also
  // leaves f_s(t_s, z) in g. `same`: the kinematics of z are already those of
  // the last StiffRhs call.
  int stage = 0;
  const auto jacobian = [&](double ts, double hg, bool same) {
    ++stiff_evals;
    system.StiffRhs(ts, z.data(), g.data(), same);
    for (int c = 0; c < ns; ++c) {
      const int k = stiff[c];
      const double zk = z[k];
      const double dk = 1.5e-8 * std::max(std::abs(zk), atol[k] / options.atol_scale);
      z[k] = zk + dk;
      ++stiff_evals;
      system.StiffRhs(ts, z.data(), gk.data(), true);
      z[k] = zk;
      for (int rr = 0; rr < ns; ++rr) J(rr, c) = (gk[rr] - g[rr]) / dk;
    }
    W = StiffMatrix::Identity(ns, ns) - hg * J;
    // The inverse once per Jacobian: the Newton iterations are then small
    // matrix-vector products (Eigen's triangular solves on dynamic sizes
    // cost more); closed form for one gas element's three states.
    if (ns == 3) {
      const Eigen::Matrix3d W3 = W.topLeftCorner<3, 3>();
      Winv = W3.inverse();
    } else {
      lu.compute(W);
      Winv = lu.inverse();
    }
    jacobian_stage = stage;
  };
  // Solves a stage's stiff components zs = as + hg f_s(t_i, z) with the
  // non-stiff part of z fixed; z holds the predictor on entry and the
  // solution on return. Newton with the step's W while it contracts fast
  // (rate < kImexRenewRate), renewed at the current iterate when it does not (the
  // nozzle's square-root law near a closing valve bends the flow within an
  // iteration). Converged when the weighted RMS update (or, from the second
  // iteration, the remaining error estimated from the contraction rate) is
  // below 0.1 of the error-test tolerance. False when it does not converge.
  const auto newton = [&](double ts, double hg, bool evaluated) {
    if (!evaluated) {
      ++stiff_evals;
      system.StiffRhs(ts, z.data(), g.data(), false);
    }
    double prev = 0.0;
    for (int it = 0; it < kImexMaxNewton; ++it) {
      for (int c = 0; c < ns; ++c) rv[c] = as[c] + hg * g[c] - z[stiff[c]];
      double sq = 0.0;
      for (int c = 0; c < ns; ++c) {
        double d = 0.0;
        for (int j = 0; j < ns; ++j) d += Winv(c, j) * rv[j];
        const int k = stiff[c];
        z[k] += d;
        const double e = d / (atol[k] + rtol * std::abs(z[k]));
        sq += e * e;
      }
      const double norm = std::sqrt(sq / ns);
      if (!std::isfinite(norm)) return false;
      const double rate = it > 0 ? norm / prev : 0.0;
      if (norm <= kImexNewtonTol ||
          (it > 0 && rate < 1.0 && norm * rate / (1.0 - rate) <= kImexNewtonTol))
        return true;
      if (it > 0 && rate > 0.9) return false;  // diverging
      prev = norm;
      if (it > 0 && rate > kImexRenewRate) {
        jacobian(ts, hg, true);
      } else {
        ++stiff_evals;
        system.StiffRhs(ts, z.data(), g.data(), true);
      }
    }
    return false;
  };

  double t = t0;
  double h = options.initial_step > 0 ? options.initial_step : 1e-6;
  bool failed_last = false;  // the last attempt failed (Newton or error test)
  try {
    for (std::size_t seg = 0; seg < stops.size(); ++seg) {
      const double t_stop = stops[seg];
      if (t >= t_stop) continue;
      if (seg > 0) ++result.stats.restarts;
      t_left = seg + 1 < stops.size() ? std::nextafter(t_stop, t) : t_stop;
      rhs(y0.data(), f0.data(), t);
      h = std::min(h, h_max);
      while (t < t_stop) {
        const bool last = t + h >= t_stop - 1e-12 * std::abs(t_stop);
        const double h_try = last ? t_stop - t : h;
        if (!(h_try > 1e-14 * std::max(1.0, std::abs(t)))) {
          std::ostringstream os;
          os << "integration failed at t = " << t << " s: step size " << h_try
             << " s too small (imex)";
          return finish(false, t, os.str());
        }
        // Stages: K[0] = f(y0); stage i from the explicit (non-stiff) and
        // implicit (stiff) combinations of the earlier stages.
        std::copy(f0.begin(), f0.end(), K[0].begin());
        bool converged = true;
        jacobian_stage = -1;
        for (int i = 1; i < kArkStages && converged; ++i) {
          // z = y0 + h sum_j a_ij K_j: the explicit coefficients on the
          // non-stiff components, the implicit ones (below the diagonal) on
          // the stiff ones.
          double ha[kArkStages], hi[kArkStages];
          for (int j = 0; j < i; ++j) {
            ha[j] = h_try * ark.ae[i][j];
            hi[j] = h_try * ark.ai[i][j];
          }
          for (int k = 0; k < n; ++k) {
            const double* a = is_stiff[k] ? hi : ha;
            double s = y0[k];
            for (int j = 0; j < i; ++j) s += a[j] * Kp[j][k];
            z[k] = s;
          }
          const double t_i = t + ark.c[i] * h_try;
          const double hg = h_try * ark.ai[i][i];
          if (ns > 0) {
            const double ts = t_i < t_left ? t_i : t_left;
            // Predictor: the known part plus the previous stage's rate (better
            // than the previous stage's values: 3215 steps against 12 954).
            for (int c = 0; c < ns; ++c) {
              const int k = stiff[c];
              as[c] = z[k];
              z[k] = as[c] + hg * K[i - 1][k];
            }
            // The step's Jacobian at its first implicit stage; a stale one
            // (from an earlier stage) that fails to converge is renewed once.
            stage = i;
            bool evaluated = false;
            if (i == 1) {
              jacobian(ts, hg, false);
              evaluated = true;
            }
            converged = newton(ts, hg, evaluated);
            if (!converged && jacobian_stage != i) {
              for (int c = 0; c < ns; ++c) z[stiff[c]] = as[c] + hg * K[i - 1][stiff[c]];
              jacobian(ts, hg, false);
              converged = newton(ts, hg, true);
            }
            if (!converged) break;
          }
          rhs(z.data(), K[i].data(), t_i);
          // Stiff derivatives from the stage equation itself, (z - as) / hg,
          // rather than f(z): the Newton residual is then not amplified by
          // the stiff eigenvalues, and y1 equals the last stage there
          // (stiffly accurate).
          for (int c = 0; c < ns; ++c) K[i][stiff[c]] = (z[stiff[c]] - as[c]) / hg;
        }
        if (!converged) {
          ++result.stats.nonlinear_fails;
          h = 0.5 * h_try;
          failed_last = true;
          continue;
        }
        double es = 0.0;
        for (int k = 0; k < n; ++k) {
          double sb = 0.0, se = 0.0;
          for (int j = 0; j < kArkStages; ++j) {
            sb += ark.b[j] * K[j][k];
            se += (ark.b[j] - ark.d[j]) * K[j][k];
          }
          y1[k] = y0[k] + h_try * sb;
          err[k] = h_try * se;
        }
        // The embedded method is not L-stable: on the stiff components its
        // estimate carries the fast mode's deviation from its quasi-steady
        // value undamped, which would hold the step at h lambda ~ 1. Filtered
        // by W^-1 = (I - h gamma J)^-1 as in RADAU5 (Hairer & Wanner, Solving
        // ODE II, IV.8): unchanged where h lambda is small, damped by
        // 1 / (h gamma lambda) where it is large.
        if (ns > 0) {
          for (int c = 0; c < ns; ++c) rv[c] = err[stiff[c]];
          for (int c = 0; c < ns; ++c) {
            double d = 0.0;
            for (int j = 0; j < ns; ++j) d += Winv(c, j) * rv[j];
            err[stiff[c]] = d;
          }
        }
        for (int k = 0; k < n; ++k) {
          const double e = err[k] / weight(k, y0[k], y1[k]);
          es += e * e;
        }
        const double e = kImexErrorBias * std::sqrt(es / n);
        if (!std::isfinite(e) || e > 1.0) {
          ++result.stats.error_test_fails;
          h = std::isfinite(e) ? h_try * std::max(kImexMinShrink, kImexSafety * std::pow(e, -0.2))
                               : 0.25 * h_try;
          failed_last = true;
          continue;
        }
        double h_new =
            std::min(h_max, h_try * std::min(kImexMaxGrow,
                                              kImexSafety * std::pow(std::max(e, 1e-10), -0.2)));
        // No growth right after a failed attempt (as dp5 after a rejection):
        // thermo case, rtol 1e-6: 1642 -> 918 Newton failures, 652 -> 463
        // error-test failures, 116 -> 98 thousand StiffRhs calls.
        if (failed_last) h_new = std::min(h_new, h_try);
        failed_last = false;
        const double t_new = last ? t_stop : t + h_try;
        ++result.stats.steps;
        if (result.stats.steps > options.max_num_steps) {
          std::ostringstream os;
          os << "integration failed at t = " << t << " s: more than " << options.max_num_steps
             << " steps (imex)";
          return finish(false, t, os.str());
        }
        // f at the new point: the next step's first stage and the end rate of
        // the dense output.
        rhs(y1.data(), f1.data(), t_new);
        EmitOutputs(output_times, next_out, t_new, y1.data(), yout.data(), on_output,
                    [&](double to, double* out) {
                      for (int k = 0; k < n; ++k)
                        out[k] = HermiteValue(t, t_new, y0[k], y1[k], f0[k], f1[k], to);
                    });
        y0.swap(y1);
        f0.swap(f1);
        t = t_new;
        if (!last) h = h_new;
        if (on_step && !on_step(t, y0.data())) return finish(true, t, "stopped by observer");
      }
    }
  } catch (const std::exception& ex) {
    std::ostringstream os;
    os << "integration failed at t = " << t << " s: " << ex.what();
    return finish(false, t, os.str());
  }
  return finish(true, t, "");
}

}  // namespace sprung::detail
