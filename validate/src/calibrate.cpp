#include "sprung/validate/calibrate.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "sprung/errors.h"

namespace sprung::validate {

namespace {

double SumSquares(const std::vector<double>& r) {
  double s = 0;
  for (double v : r) s += v * v;
  return std::isfinite(s) ? s : std::numeric_limits<double>::infinity();
}

}  // namespace

void LeastSquaresOptions::Validate() const {
  if (max_evaluations < 3) throw InputError("least squares: max_evaluations must be >= 3");
  if (max_iterations < 1) throw InputError("least squares: max_iterations must be >= 1");
  if (!(fd_step > 0 && fd_step < 0.5))
    throw InputError("least squares: fd_step must be in (0, 0.5) of the parameter range");
  if (!(x_tolerance > 0)) throw InputError("least squares: x_tolerance must be > 0");
  if (!(chi2_rtol >= 0)) throw InputError("least squares: chi2_rtol must be >= 0");
  if (!(lambda_initial > 0)) throw InputError("least squares: lambda_initial must be > 0");
  if (!(n_eff_ratio > 0 && n_eff_ratio <= 1))
    throw InputError("least squares: n_eff_ratio must be in (0, 1]");
  if (!(confidence > 0 && confidence < 1))
    throw InputError("least squares: confidence must be in (0, 1)");
}

double StudentTQuantile(double q, double dof) {
  const double z = NormalQuantile(q);
  if (!(dof > 0)) return std::numeric_limits<double>::quiet_NaN();
  const double z2 = z * z, z3 = z2 * z, z5 = z3 * z2, z7 = z5 * z2;
  const double v = dof;
  return z + (z3 + z) / (4 * v) + (5 * z5 + 16 * z3 + 3 * z) / (96 * v * v) +
         (3 * z7 + 19 * z5 + 17 * z3 - 15 * z) / (384 * v * v * v);
}

void FillFitStatistics(const Eigen::MatrixXd& jacobian, const LeastSquaresOptions& options,
                       LeastSquaresResult* res) {
  const Eigen::Index p = jacobian.cols();
  const double n = static_cast<double>(res->n);
  const double n_eff = res->n_eff;
  const double dof = std::max(1.0, n - static_cast<double>(p) / options.n_eff_ratio);
  res->residual_variance = res->chi2 / dof;
  const Eigen::MatrixXd h = jacobian.transpose() * jacobian;
  // The rank is judged on h scaled to a unit diagonal (Jacobi scaling), not
  // on h itself: the parameters' SI scales differ by many orders of
  // magnitude (a clearance in m beside a contact stiffness of ~1e6 N/m^1.5),
  // so h's eigenvalues differ by as much for well-determined parameters, and
  // a cut relative to h's largest eigenvalue dropped the direction of the
  // parameter with the large SI value: its variance came out as zero
  // instead of large ("stiffness = 2.2e6 +- 1.5e-16 N/m^1.5", session 11's
  // blind run). In the scaled matrix a small eigenvalue means a combination
  // of parameters the data do not determine (a correlation of nearly +-1, or
  // a column without information), whatever the units.
  Eigen::VectorXd scale(p);
  for (Eigen::Index i = 0; i < p; ++i)
    scale[i] = h(i, i) > 0 && std::isfinite(h(i, i)) ? 1.0 / std::sqrt(h(i, i)) : 1.0;
  const Eigen::MatrixXd hs = scale.asDiagonal() * h * scale.asDiagonal();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(hs);
  const Eigen::VectorXd ev = es.eigenvalues();
  const Eigen::MatrixXd& vec = es.eigenvectors();
  const double emax = ev.size() ? std::max(ev.maxCoeff(), 0.0) : 0.0;
  // Condition number 1e10 of the scaled matrix: the parameters' standard
  // errors would be ~1e5 times those of independent parameters.
  constexpr double kRankTolerance = 1e-10;
  Eigen::VectorXd inv(ev.size());
  std::vector<char> undetermined(static_cast<std::size_t>(p), 0);
  for (Eigen::Index k = 0; k < ev.size(); ++k) {
    const bool informative = ev[k] > kRankTolerance * emax && ev[k] > 0;
    inv[k] = informative ? 1.0 / ev[k] : 0.0;
    if (!informative)
      for (Eigen::Index i = 0; i < p; ++i)
        if (std::abs(vec(i, k)) > 1e-6) undetermined[static_cast<std::size_t>(i)] = 1;
  }
  for (Eigen::Index i = 0; i < p; ++i)
    if (!(h(i, i) > 0 && std::isfinite(h(i, i)))) undetermined[static_cast<std::size_t>(i)] = 1;
  const Eigen::MatrixXd hinv =
      scale.asDiagonal() * (vec * inv.asDiagonal() * vec.transpose()) * scale.asDiagonal();
  res->covariance = res->residual_variance * (n / std::max(1.0, n_eff)) * hinv;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < p; ++i) {
    if (!undetermined[static_cast<std::size_t>(i)]) continue;
    // A parameter in a direction without information has an unbounded
    // error, and no correlation with the others can be stated.
    res->covariance.row(i).setZero();
    res->covariance.col(i).setZero();
    res->covariance(i, i) = kInf;
  }
  res->standard_error.assign(static_cast<std::size_t>(p), 0.0);
  res->ci_low.assign(static_cast<std::size_t>(p), 0.0);
  res->ci_high.assign(static_cast<std::size_t>(p), 0.0);
  const double t = StudentTQuantile(0.5 + options.confidence / 2, std::max(1.0, n_eff - p));
  res->correlation = Eigen::MatrixXd::Identity(p, p);
  for (Eigen::Index i = 0; i < p; ++i) {
    const double se = undetermined[static_cast<std::size_t>(i)]
                          ? kInf
                          : std::sqrt(std::max(0.0, res->covariance(i, i)));
    res->standard_error[i] = se;
    res->ci_low[i] = res->x[i] - t * se;
    res->ci_high[i] = res->x[i] + t * se;
  }
  for (Eigen::Index i = 0; i < p; ++i)
    for (Eigen::Index j = 0; j < p; ++j) {
      const double d = std::sqrt(res->covariance(i, i) * res->covariance(j, j));
      res->correlation(i, j) = i == j ? 1.0 : (d > 0 && std::isfinite(d) ? res->covariance(i, j) / d : 0.0);
    }
}

LeastSquaresResult FitLeastSquares(const std::vector<FitParameter>& params,
                                   const BatchResiduals& residuals,
                                   const LeastSquaresOptions& options) {
  options.Validate();
  if (params.empty()) throw InputError("least squares: no parameters to fit");
  const std::size_t p = params.size();
  for (const auto& q : params) {
    if (!(std::isfinite(q.lower) && std::isfinite(q.upper) && q.lower < q.upper))
      throw InputError("least squares: parameter '" + q.name +
                       "' needs finite bounds lower < upper");
    if (!(q.initial >= q.lower && q.initial <= q.upper))
      throw InputError("least squares: parameter '" + q.name + "' starts outside its bounds");
    if (q.log_scale && !(q.lower > 0))
      throw InputError("least squares: parameter '" + q.name + "' on a log scale needs lower > 0");
  }
  for (const auto& s : options.other_starts)
    if (s.size() != p)
      throw InputError("least squares: a start point has " + std::to_string(s.size()) +
                       " values for " + std::to_string(p) + " parameters");
  // Normalised variables u in [0, 1]: linear in the range, or in log(x).
  auto to_x = [&](const Eigen::VectorXd& u) {
    std::vector<double> x(p);
    for (std::size_t j = 0; j < p; ++j) {
      const double uj = u[static_cast<Eigen::Index>(j)];
      const FitParameter& q = params[j];
      x[j] = q.log_scale ? q.lower * std::exp(uj * std::log(q.upper / q.lower))
                         : q.lower + uj * (q.upper - q.lower);
    }
    return x;
  };
  auto to_u = [&](const std::vector<double>& x) {
    Eigen::VectorXd v(static_cast<Eigen::Index>(p));
    for (std::size_t j = 0; j < p; ++j) {
      const FitParameter& q = params[j];
      const double xj = std::clamp(x[j], q.lower, q.upper);
      v[static_cast<Eigen::Index>(j)] =
          q.log_scale ? std::log(xj / q.lower) / std::log(q.upper / q.lower)
                      : (xj - q.lower) / (q.upper - q.lower);
    }
    return v;
  };
  LeastSquaresResult res;
  std::vector<double> x0(p);
  for (std::size_t j = 0; j < p; ++j) x0[j] = params[j].initial;
  Eigen::VectorXd u = to_u(x0);
  res.x_initial = to_x(u);

  auto eval = [&](const std::vector<Eigen::VectorXd>& us, std::vector<std::vector<double>>* rs,
                  std::vector<char>* oks) {
    std::vector<std::vector<double>> xs;
    for (const auto& v : us) xs.push_back(to_x(v));
    rs->assign(us.size(), {});
    oks->assign(us.size(), 0);
    residuals(xs, rs, oks);
    res.evaluations += static_cast<int>(us.size());
  };

  std::vector<std::vector<double>> rs;
  std::vector<char> oks;
  // The start point first, then the other starts, in one batch (one
  // simulation each); the fit goes on from the lowest chi2.
  std::vector<Eigen::VectorXd> starts = {u};
  for (const auto& s : options.other_starts) starts.push_back(to_u(s));
  eval(starts, &rs, &oks);
  if (!oks[0] || rs[0].empty()) {
    res.status = "failed";
    res.message = "the model cannot be evaluated at the start point";
    res.x = res.x_initial;
    return res;
  }
  std::vector<double> r = rs[0];
  const std::size_t n = r.size();
  res.n = n;
  res.n_eff = std::max(1.0, static_cast<double>(n) * options.n_eff_ratio);
  double chi2 = SumSquares(r);
  res.chi2_initial = chi2;
  std::size_t best_start = 0;
  for (std::size_t k = 1; k < starts.size(); ++k) {
    if (!oks[k] || rs[k].size() != n) continue;
    const double c2 = SumSquares(rs[k]);
    if (c2 < chi2) chi2 = c2, r = rs[k], u = starts[k], best_start = k;
  }
  const double h = options.fd_step;

  auto jacobian_at = [&](const Eigen::VectorXd& uc, const std::vector<double>& rc,
                         Eigen::MatrixXd* jac) {
    std::vector<Eigen::VectorXd> pts;
    std::vector<double> steps;
    for (std::size_t j = 0; j < p; ++j) {
      Eigen::VectorXd v = uc;
      const Eigen::Index jj = static_cast<Eigen::Index>(j);
      const double s = uc[jj] + h <= 1.0 ? h : -h;
      v[jj] += s;
      pts.push_back(v);
      steps.push_back(s);
    }
    std::vector<std::vector<double>> jr;
    std::vector<char> jok;
    eval(pts, &jr, &jok);
    jac->setZero(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(p));
    bool all = true;
    for (std::size_t j = 0; j < p; ++j) {
      if (!jok[j] || jr[j].size() != n) {
        all = false;
        continue;
      }
      for (std::size_t i = 0; i < n; ++i)
        (*jac)(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) =
            (jr[j][i] - rc[i]) / steps[j];
    }
    return all;
  };

  double lambda = options.lambda_initial;
  Eigen::MatrixXd jac;
  Eigen::VectorXd jac_u;  // where `jac` was evaluated
  bool jac_ok = false;
  bool converged = false;
  res.status = "max_iterations";
  const int reserve = static_cast<int>(p);  // final Jacobian for the statistics
  for (int it = 0; it < options.max_iterations && !converged; ++it) {
    if (res.evaluations + static_cast<int>(p) + 1 + reserve > options.max_evaluations) {
      res.status = "max_evaluations";
      break;
    }
    ++res.iterations;
    jac_ok = jacobian_at(u, r, &jac);
    jac_u = u;
    const Eigen::Map<const Eigen::VectorXd> rv(r.data(), static_cast<Eigen::Index>(n));
    const Eigen::VectorXd g = jac.transpose() * rv;
    const Eigen::MatrixXd a = jac.transpose() * jac;
    std::vector<Eigen::Index> informative;
    for (std::size_t j = 0; j < p; ++j)
      if (a(static_cast<Eigen::Index>(j), static_cast<Eigen::Index>(j)) > 0)
        informative.push_back(static_cast<Eigen::Index>(j));
    if (informative.empty()) {
      converged = true;
      res.status = "converged";
      res.message = "no parameter has an effect on the residuals";
      break;
    }
    bool accepted = false;
    while (!accepted) {
      if (res.evaluations + 1 + reserve > options.max_evaluations) {
        res.status = "max_evaluations";
        break;
      }
      // Active set from the step itself: a variable on a bound whose damped
      // Gauss-Newton step points outward is frozen, and the step re-solved
      // for the others (a gradient-sign test alone would freeze variables
      // that a joint move would free, e.g. two nearly collinear parameters).
      std::vector<Eigen::Index> free = informative;
      Eigen::VectorXd df;
      for (int pass = 0; pass <= static_cast<int>(p); ++pass) {
        const Eigen::Index nf = static_cast<Eigen::Index>(free.size());
        Eigen::MatrixXd m(nf, nf);
        Eigen::VectorXd gf(nf);
        double tr = 0;
        for (Eigen::Index a1 = 0; a1 < nf; ++a1) tr += a(free[a1], free[a1]);
        for (Eigen::Index a1 = 0; a1 < nf; ++a1) {
          gf[a1] = g[free[a1]];
          for (Eigen::Index b1 = 0; b1 < nf; ++b1) m(a1, b1) = a(free[a1], free[b1]);
          m(a1, a1) += lambda * a(free[a1], free[a1]) + 1e-15 * tr;
        }
        df = nf ? Eigen::VectorXd(m.ldlt().solve(-gf)) : Eigen::VectorXd();
        std::vector<Eigen::Index> keep;
        for (Eigen::Index k = 0; k < nf; ++k) {
          const double uk = u[free[k]];
          if ((uk <= 0 && df[k] < 0) || (uk >= 1 && df[k] > 0)) continue;
          keep.push_back(free[k]);
        }
        if (keep.size() == free.size()) break;
        free = keep;
      }
      const Eigen::Index nf = static_cast<Eigen::Index>(free.size());
      Eigen::VectorXd un = u;
      for (Eigen::Index k = 0; k < nf; ++k) un[free[k]] = std::clamp(u[free[k]] + df[k], 0.0, 1.0);
      const double step = (un - u).cwiseAbs().maxCoeff();
      if (step < 1e-12) {
        converged = true;
        res.status = "converged";
        break;
      }
      eval({un}, &rs, &oks);
      const double chi2n = oks[0] && rs[0].size() == n ? SumSquares(rs[0]) : HUGE_VAL;
      if (chi2n < chi2) {
        const double drop = (chi2 - chi2n) / std::max(chi2, 1e-300);
        u = un;
        r = rs[0];
        chi2 = chi2n;
        lambda = std::max(lambda / 3, 1e-9);
        accepted = true;
        if (step < options.x_tolerance || drop < options.chi2_rtol) {
          converged = true;
          res.status = "converged";
        }
      } else {
        lambda *= 4;
        if (lambda > 1e8) {
          converged = true;  // no descent from here: a (local) minimum at the noise floor
          res.status = "converged";
          break;
        }
      }
    }
    if (res.status == "max_evaluations") break;
  }
  res.x = to_x(u);
  res.chi2 = chi2;
  res.residuals = r;
  res.at_bound.assign(p, 0);
  for (std::size_t j = 0; j < p; ++j) {
    const Eigen::Index jj = static_cast<Eigen::Index>(j);
    res.at_bound[j] = u[jj] <= 1e-9 || u[jj] >= 1 - 1e-9;
  }
  // Statistics from the Jacobian at the optimum: the last iteration's if it
  // was taken there or within a tenth of the difference step of it (its
  // forward-difference error, O(fd_step), is larger than the change over such
  // a move; p simulations saved per fit), else a new one.
  Eigen::MatrixXd jf;
  if (jac_u.size() == u.size() && (u - jac_u).cwiseAbs().maxCoeff() <= 0.1 * h) {
    jf = jac;
  } else {
    jac_ok = jacobian_at(u, r, &jf);
  }
  Eigen::MatrixXd jsi = jf;  // dr/dx = dr/du / (dx/du)
  for (std::size_t j = 0; j < p; ++j) {
    const FitParameter& q = params[j];
    jsi.col(static_cast<Eigen::Index>(j)) /=
        q.log_scale ? res.x[j] * std::log(q.upper / q.lower) : q.upper - q.lower;
  }
  FillFitStatistics(jsi, options, &res);
  res.ok = converged || res.status == "max_evaluations" || res.status == "max_iterations";
  std::ostringstream os;
  os << res.status << " after " << res.iterations << " iterations, " << res.evaluations
     << " evaluations; chi2 " << res.chi2_initial << " -> " << res.chi2 << " (n = " << n
     << ", n_eff = " << res.n_eff << ")";
  if (starts.size() > 1)
    os << "; started from " << (best_start ? "start " + std::to_string(best_start) : "the given start")
       << " of " << starts.size();
  if (!jac_ok) os << "; some Jacobian columns could not be evaluated (set to 0)";
  if (!res.message.empty()) os << "; " << res.message;
  res.message = os.str();
  return res;
}

}  // namespace sprung::validate
