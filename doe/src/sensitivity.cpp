#include "sprung/doe/sensitivity.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>

#include "sprung/random.h"
#include "sprung/errors.h"

namespace sprung::doe {

namespace {

// Rows with finite responses and finite x; returns (X, y) as Eigen objects.
void Usable(const std::vector<std::vector<double>>& x, const std::vector<double>& y,
            const char* what, Eigen::MatrixXd* xm, Eigen::VectorXd* ym) {
  if (x.size() != y.size()) {
    throw InputError(std::string(what) + ": " + std::to_string(x.size()) + " design rows but " +
                     std::to_string(y.size()) + " responses");
  }
  const std::size_t d = x.empty() ? 0 : x[0].size();
  std::vector<std::size_t> keep;
  for (std::size_t r = 0; r < x.size(); ++r) {
    if (x[r].size() != d) {
      throw InputError(std::string(what) + ": design row " + std::to_string(r) + " has " +
                       std::to_string(x[r].size()) + " columns, expected " + std::to_string(d));
    }
    bool ok = std::isfinite(y[r]);
    for (double v : x[r]) ok = ok && std::isfinite(v);
    if (ok) keep.push_back(r);
  }
  if (d == 0 || keep.size() < d + 2) {
    throw InputError(std::string(what) + ": " + std::to_string(keep.size()) + " usable runs for " +
                     std::to_string(d) + " factors; need at least " + std::to_string(d + 2));
  }
  xm->resize(static_cast<Eigen::Index>(keep.size()), static_cast<Eigen::Index>(d));
  ym->resize(static_cast<Eigen::Index>(keep.size()));
  for (std::size_t i = 0; i < keep.size(); ++i) {
    for (std::size_t j = 0; j < d; ++j) (*xm)(i, j) = x[keep[i]][j];
    (*ym)(i) = y[keep[i]];
  }
}

double StdDev(const Eigen::VectorXd& v) {
  const double m = v.mean();
  return std::sqrt((v.array() - m).square().sum() / static_cast<double>(v.size() - 1));
}

Eigen::VectorXd Ranks(const Eigen::VectorXd& v) {
  const Eigen::Index n = v.size();
  std::vector<Eigen::Index> idx(static_cast<std::size_t>(n));
  std::iota(idx.begin(), idx.end(), 0);
  std::stable_sort(idx.begin(), idx.end(), [&](auto a, auto b) { return v(a) < v(b); });
  Eigen::VectorXd r(n);
  for (Eigen::Index i = 0; i < n;) {
    Eigen::Index j = i;
    while (j + 1 < n && v(idx[j + 1]) == v(idx[i])) ++j;
    const double avg = 0.5 * static_cast<double>(i + j) + 1.0;
    for (Eigen::Index k = i; k <= j; ++k) r(idx[k]) = avg;
    i = j + 1;
  }
  return r;
}

Eigen::VectorXd Residual(const Eigen::MatrixXd& z, const Eigen::VectorXd& t) {
  const Eigen::VectorXd b = z.colPivHouseholderQr().solve(t);
  return t - z * b;
}

}  // namespace

RegressionResult StandardizedRegression(const std::vector<std::vector<double>>& x,
                                        const std::vector<double>& y) {
  Eigen::MatrixXd xm;
  Eigen::VectorXd ym;
  Usable(x, y, "standardised regression", &xm, &ym);
  const Eigen::Index n = xm.rows(), d = xm.cols();
  RegressionResult res;
  res.runs_used = static_cast<std::size_t>(n);
  res.src.assign(static_cast<std::size_t>(d), std::nan(""));
  const double sy = StdDev(ym);
  std::vector<Eigen::Index> cols;
  for (Eigen::Index j = 0; j < d; ++j) {
    if (StdDev(xm.col(j)) > 0) cols.push_back(j);
  }
  Eigen::MatrixXd z(n, static_cast<Eigen::Index>(cols.size()) + 1);
  z.col(0).setOnes();
  for (std::size_t k = 0; k < cols.size(); ++k)
    z.col(static_cast<Eigen::Index>(k) + 1) = xm.col(cols[k]);
  const Eigen::VectorXd b = z.colPivHouseholderQr().solve(ym);
  const Eigen::VectorXd r = ym - z * b;
  const double ss_tot = (ym.array() - ym.mean()).square().sum();
  res.r2 = ss_tot > 0 ? 1.0 - r.squaredNorm() / ss_tot : std::nan("");
  for (std::size_t k = 0; k < cols.size(); ++k) {
    res.src[static_cast<std::size_t>(cols[k])] =
        sy > 0 ? b(static_cast<Eigen::Index>(k) + 1) * StdDev(xm.col(cols[k])) / sy : 0.0;
  }
  return res;
}

std::vector<double> PartialRankCorrelation(const std::vector<std::vector<double>>& x,
                                           const std::vector<double>& y) {
  Eigen::MatrixXd xm;
  Eigen::VectorXd ym;
  Usable(x, y, "partial rank correlation", &xm, &ym);
  const Eigen::Index n = xm.rows(), d = xm.cols();
  Eigen::MatrixXd rx(n, d);
  for (Eigen::Index j = 0; j < d; ++j) rx.col(j) = Ranks(xm.col(j));
  const Eigen::VectorXd ry = Ranks(ym);
  std::vector<double> out(static_cast<std::size_t>(d), std::nan(""));
  std::vector<bool> varies(static_cast<std::size_t>(d));
  for (Eigen::Index j = 0; j < d; ++j) varies[j] = StdDev(rx.col(j)) > 0;
  for (Eigen::Index j = 0; j < d; ++j) {
    if (!varies[j]) continue;
    std::vector<Eigen::Index> others;
    for (Eigen::Index k = 0; k < d; ++k) {
      if (k != j && varies[k]) others.push_back(k);
    }
    Eigen::MatrixXd z(n, static_cast<Eigen::Index>(others.size()) + 1);
    z.col(0).setOnes();
    for (std::size_t k = 0; k < others.size(); ++k)
      z.col(static_cast<Eigen::Index>(k) + 1) = rx.col(others[k]);
    const Eigen::VectorXd ex = Residual(z, rx.col(j));
    const Eigen::VectorXd ey = Residual(z, ry);
    // A variable fully explained by the others (residual at round-off level)
    // has no partial correlation left: reported as 0.
    const double tol_x = 1e-10 * (rx.col(j).array() - rx.col(j).mean()).matrix().norm();
    const double tol_y = 1e-10 * (ry.array() - ry.mean()).matrix().norm();
    const double den = std::sqrt(ex.squaredNorm() * ey.squaredNorm());
    out[static_cast<std::size_t>(j)] =
        (ex.norm() <= tol_x || ey.norm() <= tol_y || !(den > 0)) ? 0.0 : ex.dot(ey) / den;
  }
  return out;
}

void SobolIndexOptions::Validate() const {
  if (!(confidence > 0 && confidence < 1)) {
    throw InputError("Sobol' indices: confidence must be in (0, 1), got " +
                     std::to_string(confidence));
  }
}

namespace {

struct SaltelliBlocks {
  std::size_t n = 0, d = 0;
  std::vector<double> fa, fb;            // n
  std::vector<std::vector<double>> fab;  // d x n
};

void Estimate(const SaltelliBlocks& b, const std::vector<std::size_t>* idx, std::vector<double>* s1,
              std::vector<double>* st, double* var) {
  const std::size_t n = idx ? idx->size() : b.n;
  auto at = [&](std::size_t k) { return idx ? (*idx)[k] : k; };
  double mean = 0;
  for (std::size_t k = 0; k < n; ++k) mean += b.fa[at(k)] + b.fb[at(k)];
  mean /= static_cast<double>(2 * n);
  double v = 0;
  for (std::size_t k = 0; k < n; ++k) {
    v += (b.fa[at(k)] - mean) * (b.fa[at(k)] - mean) + (b.fb[at(k)] - mean) * (b.fb[at(k)] - mean);
  }
  v /= static_cast<double>(2 * n);
  *var = v;
  s1->assign(b.d, 0.0);
  st->assign(b.d, 0.0);
  for (std::size_t i = 0; i < b.d; ++i) {
    double a1 = 0, at2 = 0;
    for (std::size_t k = 0; k < n; ++k) {
      const std::size_t r = at(k);
      a1 += b.fb[r] * (b.fab[i][r] - b.fa[r]);
      at2 += (b.fa[r] - b.fab[i][r]) * (b.fa[r] - b.fab[i][r]);
    }
    (*s1)[i] = v > 0 ? a1 / static_cast<double>(n) / v : std::nan("");
    (*st)[i] = v > 0 ? at2 / static_cast<double>(2 * n) / v : std::nan("");
  }
}

double Quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

}  // namespace

SobolIndices SobolIndicesFromSaltelli(std::size_t dims, const std::vector<double>& y,
                                      const SobolIndexOptions& options) {
  options.Validate();
  if (dims == 0 || y.size() % (dims + 2) != 0 || y.empty()) {
    throw InputError("Sobol' indices: " + std::to_string(y.size()) +
                     " responses is not a multiple of d + 2 = " + std::to_string(dims + 2) +
                     " (Saltelli design: N (d + 2) runs)");
  }
  const std::size_t n_all = y.size() / (dims + 2);
  SaltelliBlocks b;
  b.d = dims;
  b.fab.resize(dims);
  for (std::size_t k = 0; k < n_all; ++k) {
    bool ok = std::isfinite(y[k]) && std::isfinite(y[n_all + k]);
    for (std::size_t i = 0; i < dims; ++i) ok = ok && std::isfinite(y[(2 + i) * n_all + k]);
    if (!ok) continue;
    b.fa.push_back(y[k]);
    b.fb.push_back(y[n_all + k]);
    for (std::size_t i = 0; i < dims; ++i) b.fab[i].push_back(y[(2 + i) * n_all + k]);
  }
  b.n = b.fa.size();
  if (b.n < 2) {
    throw InputError("Sobol' indices: " + std::to_string(b.n) +
                     " complete base rows (need >= 2); too many failed runs");
  }
  SobolIndices res;
  res.base_runs_used = b.n;
  Estimate(b, nullptr, &res.s1, &res.st, &res.variance);
  res.s1_low = res.s1_high = res.s1;
  res.st_low = res.st_high = res.st;
  if (options.bootstrap > 0) {
    Rng rng(Mix64(options.seed ^ 0xb0075ULL));
    std::vector<std::vector<double>> s1s(dims), sts(dims);
    std::vector<std::size_t> idx(b.n);
    std::vector<double> s1, st;
    double v;
    for (std::size_t rep = 0; rep < options.bootstrap; ++rep) {
      for (auto& k : idx) k = static_cast<std::size_t>(rng.Below(b.n));
      Estimate(b, &idx, &s1, &st, &v);
      for (std::size_t i = 0; i < dims; ++i) {
        s1s[i].push_back(s1[i]);
        sts[i].push_back(st[i]);
      }
    }
    const double lo = 0.5 * (1 - options.confidence), hi = 0.5 * (1 + options.confidence);
    for (std::size_t i = 0; i < dims; ++i) {
      res.s1_low[i] = Quantile(s1s[i], lo);
      res.s1_high[i] = Quantile(s1s[i], hi);
      res.st_low[i] = Quantile(sts[i], lo);
      res.st_high[i] = Quantile(sts[i], hi);
    }
  }
  return res;
}

MorrisResult MorrisIndices(const std::vector<std::vector<double>>& design,
                           const std::vector<double>& y, std::size_t dims) {
  if (dims == 0 || design.size() != y.size() || design.size() % (dims + 1) != 0 || design.empty()) {
    throw InputError("Morris indices: need r (d + 1) design rows and as many responses; got " +
                     std::to_string(design.size()) + " rows, " + std::to_string(y.size()) +
                     " responses, d = " + std::to_string(dims));
  }
  std::vector<std::vector<double>> ee(dims);
  const std::size_t r = design.size() / (dims + 1);
  for (std::size_t t = 0; t < r; ++t) {
    for (std::size_t k = 0; k < dims; ++k) {
      const std::size_t a = t * (dims + 1) + k, b = a + 1;
      if (design[a].size() != dims || design[b].size() != dims) {
        throw InputError("Morris indices: design row " + std::to_string(b) + " does not have " +
                         std::to_string(dims) + " columns");
      }
      std::size_t moved = dims, count = 0;
      for (std::size_t j = 0; j < dims; ++j) {
        if (design[b][j] != design[a][j]) {
          moved = j;
          ++count;
        }
      }
      if (count != 1) {
        throw InputError("Morris indices: rows " + std::to_string(a) + " and " + std::to_string(b) +
                         " differ in " + std::to_string(count) +
                         " factors; expected exactly one (not a Morris design?)");
      }
      if (!std::isfinite(y[a]) || !std::isfinite(y[b])) continue;
      ee[moved].push_back((y[b] - y[a]) / (design[b][moved] - design[a][moved]));
    }
  }
  MorrisResult res;
  for (std::size_t j = 0; j < dims; ++j) {
    const auto& e = ee[j];
    const double n = static_cast<double>(e.size());
    double mu = 0, mus = 0;
    for (double v : e) {
      mu += v;
      mus += std::abs(v);
    }
    mu = e.empty() ? std::nan("") : mu / n;
    mus = e.empty() ? std::nan("") : mus / n;
    double s = 0;
    for (double v : e) s += (v - mu) * (v - mu);
    res.mu.push_back(mu);
    res.mu_star.push_back(mus);
    res.sigma.push_back(e.size() > 1 ? std::sqrt(s / (n - 1)) : 0.0);
    res.effects.push_back(e.size());
  }
  return res;
}

}  // namespace sprung::doe
