#include "sprung/optim/evaluator.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <exception>
#include <sstream>

#include "sprung/errors.h"

namespace sprung::optim {
namespace {

constexpr std::size_t kMaxFailureMessages = 20;

std::string PointText(const std::vector<double>& x) {
  std::ostringstream s;
  s.precision(8);
  s << "(";
  for (std::size_t i = 0; i < x.size(); ++i) s << (i ? ", " : "") << x[i];
  s << ")";
  return s.str();
}

}  // namespace

Evaluator::Evaluator(const Problem& problem, double feasibility_tolerance)
    : problem_(problem), feasibility_tolerance_(feasibility_tolerance) {}

Evaluator::Key Evaluator::MakeKey(const std::vector<double>& x) {
  Key key(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) std::memcpy(&key[i], &x[i], sizeof(double));
  return key;
}

Evaluation Evaluator::CallModel(const std::vector<double>& x) const {
  Evaluation e;
  try {
    e = problem_.evaluate()(x);
  } catch (const std::exception& ex) {
    e = Evaluation{};
    e.ok = false;
    e.message = std::string("exception: ") + ex.what();
  } catch (...) {
    e = Evaluation{};
    e.ok = false;
    e.message = "unknown exception from the evaluation callback";
  }
  if (!e.ok) {
    if (e.message.empty()) e.message = "the model reported a failed evaluation without a message";
    return e;
  }
  if (e.g.size() != problem_.m()) {
    e.ok = false;
    e.message = "the evaluation returned " + std::to_string(e.g.size()) +
                " constraint values; the problem declares " + std::to_string(problem_.m());
    return e;
  }
  if (!std::isfinite(e.f)) {
    e.ok = false;
    e.message = "the objective '" + problem_.objective_name() + "' is not finite";
    return e;
  }
  for (std::size_t j = 0; j < e.g.size(); ++j) {
    if (std::isnan(e.g[j])) {
      e.ok = false;
      e.message = "constraint '" + problem_.constraints()[j].name + "' is NaN";
      return e;
    }
  }
  return e;
}

void Evaluator::Record(const std::vector<double>& x, const Evaluation& e, bool replayed) {
  index_[MakeKey(x)] = entries_.size();
  entries_.push_back({x, e});
  if (replayed) ++n_replayed_;
  if (!e.ok) {
    ++n_failed_;
    ++consecutive_failures_;
    if (failure_messages_.size() < kMaxFailureMessages) {
      failure_messages_.push_back("evaluation " + std::to_string(entries_.size()) +
                                  " at x = " + PointText(x) + " failed: " + e.message);
    }
    return;
  }
  consecutive_failures_ = 0;
  if (problem_.Violation(e.g) <= feasibility_tolerance_) {
    if (best_index_ < 0 || e.f < entries_[best_index_].evaluation.f) {
      best_index_ = static_cast<long>(entries_.size() - 1);
    }
  }
}

int Evaluator::Lookup(const std::vector<double>& x, const Key& key) {
  auto it = index_.find(key);
  if (it != index_.end()) return static_cast<int>(it->second);
  auto pre = preload_.find(key);
  if (pre != preload_.end()) {
    Evaluation e = pre->second.evaluation;
    preload_.erase(pre);
    Record(x, e, /*replayed=*/true);
    return static_cast<int>(entries_.size() - 1);
  }
  return -1;
}

void Evaluator::NotifyNew() {
  if (on_new_) on_new_();
}

Evaluation Evaluator::Evaluate(const std::vector<double>& x) {
  SPRUNG_ASSERT(x.size() == problem_.n());
  const Key key = MakeKey(x);
  const int idx = Lookup(x, key);
  if (idx >= 0) return entries_[idx].evaluation;
  Evaluation e = CallModel(x);
  ++n_model_calls_;
  Record(x, e, /*replayed=*/false);
  NotifyNew();
  return e;
}

bool Evaluator::Cached(const std::vector<double>& x, Evaluation* out) {
  const int idx = Lookup(x, MakeKey(x));
  if (idx < 0) return false;
  if (out) *out = entries_[idx].evaluation;
  return true;
}

bool Evaluator::Gradient(const std::vector<double>& x, std::vector<double>& grad_f,
                         std::vector<double>& jac_g, std::string* message) {
  const std::size_t n = problem_.n();
  const std::size_t m = problem_.m();
  SPRUNG_ASSERT(x.size() == n);
  grad_f.assign(n, 0.0);
  jac_g.assign(m * n, 0.0);

  if (problem_.has_gradient()) {
    const Key key = MakeKey(x);
    auto it = gradient_index_.find(key);
    const CachedGradient* cg = nullptr;
    if (it != gradient_index_.end()) {
      cg = &gradient_entries_[it->second];
    } else {
      auto pre = gradient_preload_.find(key);
      CachedGradient entry;
      bool fresh = false;
      if (pre != gradient_preload_.end()) {
        entry = pre->second;
        gradient_preload_.erase(pre);
      } else {
        fresh = true;
        entry.x = x;
        entry.grad_f.assign(n, 0.0);
        entry.jac_g.assign(m * n, 0.0);
        try {
          entry.ok = problem_.gradient()(x, entry.grad_f, entry.jac_g);
          if (!entry.ok) entry.message = "the gradient callback returned false";
        } catch (const std::exception& ex) {
          entry.ok = false;
          entry.message = std::string("exception in the gradient callback: ") + ex.what();
        } catch (...) {
          entry.ok = false;
          entry.message = "unknown exception in the gradient callback";
        }
        ++n_gradient_calls_;
        if (entry.ok && (entry.grad_f.size() != n || entry.jac_g.size() != m * n)) {
          entry.ok = false;
          entry.message = "the gradient callback resized its outputs (expected " +
                          std::to_string(n) + " and " + std::to_string(m * n) + " values)";
        }
        if (entry.ok) {
          for (double v : entry.grad_f) entry.ok = entry.ok && std::isfinite(v);
          for (double v : entry.jac_g) entry.ok = entry.ok && std::isfinite(v);
          if (!entry.ok) entry.message = "the gradient callback returned a non-finite value";
        }
      }
      gradient_index_[key] = gradient_entries_.size();
      gradient_entries_.push_back(std::move(entry));
      cg = &gradient_entries_.back();
      if (!cg->ok) {
        ++n_failed_;
        if (failure_messages_.size() < kMaxFailureMessages) {
          failure_messages_.push_back("gradient at x = " + PointText(x) +
                                      " failed: " + cg->message);
        }
      }
      if (fresh) NotifyNew();
      cg = &gradient_entries_[gradient_index_[key]];
    }
    if (!cg->ok) {
      if (message) *message = cg->message;
      return false;
    }
    grad_f = cg->grad_f;
    jac_g = cg->jac_g;
    return true;
  }

  // Finite differences. Build the list of points in a fixed order.
  const FiniteDifferenceOptions& fd = problem_.finite_difference();
  const auto& vars = problem_.variables();
  struct Stencil {
    int plus = -1;   // index into points, -1: centre
    int minus = -1;  // index into points, -1: centre
    double denom = 0.0;
  };
  std::vector<Stencil> stencil(n);
  std::vector<std::vector<double>> points;
  bool need_centre = false;
  for (std::size_t i = 0; i < n; ++i) {
    const double lo = vars[i].lower;
    const double up = vars[i].upper;
    if (lo == up) continue;  // fixed variable: zero derivative
    double h = std::max(fd.relative_step * std::max(std::abs(x[i]), vars[i].scale), fd.min_step);
    const double room_up = up - x[i];
    const double room_down = x[i] - lo;
    bool central = fd.scheme == FiniteDifferenceOptions::Scheme::kCentral;
    bool forward = true;
    if (central && (room_up < h || room_down < h)) central = false;
    if (!central) {
      if (room_up >= h) {
        forward = true;
      } else if (room_down >= h) {
        forward = false;
      } else {
        // Interval narrower than the step: use the wider side, inward.
        forward = room_up >= room_down;
        h = 0.5 * std::max(room_up, room_down);
      }
    }
    std::vector<double> xp = x;
    std::vector<double> xm = x;
    if (central) {
      xp[i] = x[i] + h;
      xm[i] = x[i] - h;
      stencil[i].plus = static_cast<int>(points.size());
      points.push_back(xp);
      stencil[i].minus = static_cast<int>(points.size());
      points.push_back(xm);
      stencil[i].denom = xp[i] - xm[i];
    } else if (forward) {
      xp[i] = std::min(x[i] + h, up);
      stencil[i].plus = static_cast<int>(points.size());
      points.push_back(xp);
      stencil[i].denom = xp[i] - x[i];
      need_centre = true;
    } else {
      xm[i] = std::max(x[i] - h, lo);
      stencil[i].minus = static_cast<int>(points.size());
      points.push_back(xm);
      stencil[i].denom = x[i] - xm[i];
      need_centre = true;
    }
  }

  Evaluation centre;
  if (need_centre) {
    centre = Evaluate(x);
    if (!centre.ok) {
      if (message) *message = "finite differences: the evaluation at x failed: " + centre.message;
      return false;
    }
  }

  // Look up cached points in order; compute the others in parallel, record in order.
  std::vector<Evaluation> values(points.size());
  std::vector<std::size_t> todo;
  for (std::size_t k = 0; k < points.size(); ++k) {
    const Key key = MakeKey(points[k]);
    const int idx = Lookup(points[k], key);
    if (idx >= 0) {
      values[k] = entries_[idx].evaluation;
    } else {
      bool duplicate = false;
      for (std::size_t t : todo) duplicate = duplicate || points[t] == points[k];
      if (!duplicate) todo.push_back(k);
    }
  }
  if (!todo.empty()) {
    std::vector<Evaluation> computed(todo.size());
    const auto body = [&](std::size_t t) { computed[t] = CallModel(points[todo[t]]); };
    if (fd.parallel && todo.size() > 1 && fd.runner) {
      fd.runner(todo.size(), body);
    } else if (fd.parallel && todo.size() > 1) {
      tbb::parallel_for(std::size_t{0}, todo.size(), body);
    } else {
      for (std::size_t t = 0; t < todo.size(); ++t) computed[t] = CallModel(points[todo[t]]);
    }
    for (std::size_t t = 0; t < todo.size(); ++t) {
      ++n_model_calls_;
      Record(points[todo[t]], computed[t], /*replayed=*/false);
    }
    for (std::size_t k = 0; k < points.size(); ++k) {
      values[k] = entries_[index_.at(MakeKey(points[k]))].evaluation;
    }
    NotifyNew();
  }

  for (std::size_t k = 0; k < points.size(); ++k) {
    if (!values[k].ok) {
      if (message) {
        *message = "finite differences: evaluation at x = " + PointText(points[k]) +
                   " failed: " + values[k].message;
      }
      return false;
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    const Stencil& s = stencil[i];
    if (s.denom == 0.0) continue;
    const Evaluation& ep = s.plus >= 0 ? values[s.plus] : centre;
    const Evaluation& em = s.minus >= 0 ? values[s.minus] : centre;
    grad_f[i] = (ep.f - em.f) / s.denom;
    for (std::size_t j = 0; j < m; ++j) jac_g[j * n + i] = (ep.g[j] - em.g[j]) / s.denom;
  }
  return true;
}

void Evaluator::Preload(std::vector<CachedEvaluation> evaluations,
                        std::vector<CachedGradient> gradients) {
  for (auto& e : evaluations) {
    if (e.x.size() != problem_.n()) continue;
    Key key = MakeKey(e.x);
    preload_.emplace(std::move(key), std::move(e));
  }
  for (auto& gr : gradients) {
    if (gr.x.size() != problem_.n()) continue;
    Key key = MakeKey(gr.x);
    gradient_preload_.emplace(std::move(key), std::move(gr));
  }
}

const CachedEvaluation& Evaluator::best_feasible() const {
  SPRUNG_ASSERT(best_index_ >= 0);
  return entries_[static_cast<std::size_t>(best_index_)];
}

}  // namespace sprung::optim
