#include "sprung/optim/pareto.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "sprung/errors.h"

namespace sprung::optim {
namespace {

bool HasNan(const std::vector<double>& p) {
  return std::any_of(p.begin(), p.end(), [](double v) { return std::isnan(v); });
}

// a dominates b (both in minimisation form).
bool Dominates(const std::vector<double>& a, const std::vector<double>& b) {
  bool strictly = false;
  for (std::size_t k = 0; k < a.size(); ++k) {
    if (a[k] > b[k]) return false;
    if (a[k] < b[k]) strictly = true;
  }
  return strictly;
}

}  // namespace

std::vector<std::size_t> NonDominated(const std::vector<std::vector<double>>& points,
                                      const std::vector<Sense>& senses) {
  const std::size_t m = senses.size();
  if (m == 0) throw InputError("NonDominated: no objective senses given; expected at least one");
  std::vector<std::vector<double>> p(points.size());
  std::vector<std::size_t> valid;
  for (std::size_t k = 0; k < points.size(); ++k) {
    if (points[k].size() != m) {
      throw InputError("NonDominated: point " + std::to_string(k) + " has " +
                       std::to_string(points[k].size()) + " objective values; expected " +
                       std::to_string(m) + " (one per sense)");
    }
    p[k] = points[k];
    for (std::size_t o = 0; o < m; ++o) {
      if (senses[o] == Sense::kMaximize) p[k][o] = -p[k][o];
    }
    if (!HasNan(p[k])) valid.push_back(k);
  }

  std::vector<std::size_t> front;
  if (m == 1) {
    double best = kInf;
    for (std::size_t k : valid) best = std::min(best, p[k][0]);
    for (std::size_t k : valid) {
      if (p[k][0] == best) front.push_back(k);
    }
    return front;
  }
  if (m == 2) {
    std::vector<std::size_t> order = valid;
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      if (p[a][0] != p[b][0]) return p[a][0] < p[b][0];
      if (p[a][1] != p[b][1]) return p[a][1] < p[b][1];
      return a < b;
    });
    double best_b = kInf;  // best second objective among strictly smaller first objective
    bool any_before = false;
    std::size_t s = 0;
    while (s < order.size()) {
      std::size_t e = s;
      while (e < order.size() && p[order[e]][0] == p[order[s]][0]) ++e;
      const double gmin = p[order[s]][1];
      if (!any_before || gmin < best_b) {
        for (std::size_t t = s; t < e && p[order[t]][1] == gmin; ++t) front.push_back(order[t]);
      }
      if (!any_before || gmin < best_b) best_b = gmin;
      any_before = true;
      s = e;
    }
    std::sort(front.begin(), front.end());
    return front;
  }
  for (std::size_t a : valid) {
    bool dominated = false;
    for (std::size_t b : valid) {
      if (b != a && Dominates(p[b], p[a])) {
        dominated = true;
        break;
      }
    }
    if (!dominated) front.push_back(a);
  }
  return front;
}

void EpsilonSweepOptions::Validate(const Problem& problem) const {
  if (constraint >= problem.m()) {
    throw InputError("epsilon sweep: constraint index " + std::to_string(constraint) +
                     " out of range; problem '" + problem.name() + "' has " +
                     std::to_string(problem.m()) + " constraints");
  }
  if (eps_values.empty()) throw InputError("epsilon sweep: eps_values is empty; give at least one");
  const Constraint& c = problem.constraints()[constraint];
  for (std::size_t k = 0; k < eps_values.size(); ++k) {
    const double eps = eps_values[k];
    if (!std::isfinite(eps)) {
      throw InputError("epsilon sweep: eps_values[" + std::to_string(k) + "] is not finite");
    }
    if ((upper && eps < c.lower) || (!upper && eps > c.upper)) {
      throw InputError("epsilon sweep: eps_values[" + std::to_string(k) +
                       "] = " + std::to_string(eps) + " " + c.unit +
                       " lies beyond the other bound of '" + c.name + "' [" +
                       std::to_string(c.lower) + ", " + std::to_string(c.upper) + "]");
    }
  }
  solver.Validate();
}

EpsilonSweepResult EpsilonConstraintSweep(const Problem& problem,
                                          const EpsilonSweepOptions& options) {
  problem.Validate();
  options.Validate(problem);
  Problem p = problem;
  const Constraint original = problem.constraints()[options.constraint];
  EpsilonSweepResult out;
  for (std::size_t k = 0; k < options.eps_values.size(); ++k) {
    const double eps = options.eps_values[k];
    if (options.upper) {
      p.SetConstraintBounds(options.constraint, original.lower, eps);
    } else {
      p.SetConstraintBounds(options.constraint, eps, original.upper);
    }
    SolverOptions so = options.solver;
    if (!so.checkpoint_path.empty()) {
      const auto& cp = options.solver.checkpoint_path;
      so.checkpoint_path = cp.parent_path() / (cp.stem().string() + ".eps" + std::to_string(k) +
                                               cp.extension().string());
    }
    SweepPoint point;
    point.eps = eps;
    point.result = Solve(p, so);
    const Result& r = point.result;
    point.objectives = {r.f,
                        r.g.size() > options.constraint ? r.g[options.constraint] : std::nan("")};
    if (options.warm_start && r.x.size() == p.n() &&
        std::all_of(r.x.begin(), r.x.end(), [](double v) { return std::isfinite(v); })) {
      p.SetInitial(r.x);
    }
    out.points.push_back(std::move(point));
  }
  std::vector<std::vector<double>> objs;
  std::vector<std::size_t> idx;
  for (std::size_t k = 0; k < out.points.size(); ++k) {
    const Result& r = out.points[k].result;
    if (Converged(r.status) && r.feasible) {
      objs.push_back(out.points[k].objectives);
      idx.push_back(k);
    }
  }
  const std::vector<Sense> senses = {Sense::kMinimize,
                                     options.upper ? Sense::kMinimize : Sense::kMaximize};
  for (std::size_t q : NonDominated(objs, senses)) {
    out.points[idx[q]].on_front = true;
    out.front.push_back(idx[q]);
  }
  return out;
}

}  // namespace sprung::optim
