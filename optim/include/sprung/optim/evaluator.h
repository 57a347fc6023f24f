// Evaluator: the one place where the user's callbacks are called during a
// solve. It caches evaluations (f and g at the same x come from ONE call),
// turns exceptions and ok=false into recorded failures, builds finite-
// difference gradients in parallel (deterministically), tracks the best
// feasible design and holds the data a checkpoint stores.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "sprung/optim/problem.h"

namespace sprung::optim {

/// One cached evaluation, in the order it was first computed.
struct CachedEvaluation {
  std::vector<double> x;
  Evaluation evaluation;
};

/// One cached user gradient (only when the problem has a GradientFn).
struct CachedGradient {
  std::vector<double> x;
  bool ok = false;
  std::vector<double> grad_f;  ///< size n
  std::vector<double> jac_g;   ///< row-major m x n
  std::string message;
};

class Evaluator {
 public:
  /// `feasibility_tolerance`: a design is feasible when Problem::Violation is
  /// at most this (constraint units). The problem must outlive the evaluator.
  explicit Evaluator(const Problem& problem, double feasibility_tolerance = 1e-6);

  /// f and g at x (size n) through the cache. Never throws because of the
  /// user callback: exceptions, ok = false, NaN f or a wrong number of
  /// constraint values give an Evaluation with ok = false and a message.
  Evaluation Evaluate(const std::vector<double>& x);

  /// Looks x up in the cache (and the preloaded checkpoint) without calling
  /// the model. Returns false when x has not been evaluated.
  bool Cached(const std::vector<double>& x, Evaluation* out);

  /// Gradient of f (size n) and dense Jacobian of g (row-major m x n) at x:
  /// the user's GradientFn when set, otherwise finite differences (see
  /// FiniteDifferenceOptions) evaluated through the cache, in parallel when
  /// enabled, reduced in a fixed order. Returns false and sets *message when
  /// any needed evaluation failed. Never throws because of user callbacks.
  bool Gradient(const std::vector<double>& x, std::vector<double>& grad_f,
                std::vector<double>& jac_g, std::string* message = nullptr);

  /// Called after every batch of new (not cached) evaluations, e.g. to
  /// write a checkpoint or check a stop request. May throw; the adapters
  /// catch it at the C boundary.
  void SetOnNewEvaluations(std::function<void()> fn) { on_new_ = std::move(fn); }

  /// Preloads evaluations and gradients (from a checkpoint). Later requests
  /// at the same x (bitwise) are answered from these without calling the
  /// model and count as replayed.
  void Preload(std::vector<CachedEvaluation> evaluations, std::vector<CachedGradient> gradients);

  const Problem& problem() const { return problem_; }
  double feasibility_tolerance() const { return feasibility_tolerance_; }

  /// Model calls made in this run (not counting replays or cache hits).
  int n_model_calls() const { return n_model_calls_; }
  /// Requests answered from preloaded (checkpoint) entries.
  int n_replayed() const { return n_replayed_; }
  /// Distinct points evaluated (model calls + replayed entries used).
  int n_evaluations() const { return n_model_calls_ + n_replayed_; }
  int n_gradient_calls() const { return n_gradient_calls_; }
  int n_failed() const { return n_failed_; }
  /// Failed evaluations in a row at the end of the evaluation sequence.
  int consecutive_failures() const { return consecutive_failures_; }
  /// The first few failure messages ("evaluation 12 at x = (...): ...").
  const std::vector<std::string>& failure_messages() const { return failure_messages_; }

  bool has_best_feasible() const { return best_index_ >= 0; }
  /// Best feasible design evaluated so far (requires has_best_feasible()).
  const CachedEvaluation& best_feasible() const;
  /// Entries in the order they were used in this run (the replayed ones too),
  /// as stored in a checkpoint.
  const std::vector<CachedEvaluation>& entries() const { return entries_; }
  const std::vector<CachedGradient>& gradient_entries() const { return gradient_entries_; }

 private:
  using Key = std::vector<std::uint64_t>;
  static Key MakeKey(const std::vector<double>& x);
  Evaluation CallModel(const std::vector<double>& x) const;
  // Looks x up in the run cache, then in the preload; -1 if absent.
  int Lookup(const std::vector<double>& x, const Key& key);
  void Record(const std::vector<double>& x, const Evaluation& e, bool replayed);
  void NotifyNew();

  const Problem& problem_;
  double feasibility_tolerance_;
  std::map<Key, std::size_t> index_;
  std::vector<CachedEvaluation> entries_;
  std::map<Key, CachedEvaluation> preload_;
  std::map<Key, std::size_t> gradient_index_;
  std::vector<CachedGradient> gradient_entries_;
  std::map<Key, CachedGradient> gradient_preload_;
  std::function<void()> on_new_;
  int n_model_calls_ = 0;
  int n_replayed_ = 0;
  int n_gradient_calls_ = 0;
  int n_failed_ = 0;
  int consecutive_failures_ = 0;
  std::vector<std::string> failure_messages_;
  long best_index_ = -1;
};

}  // namespace sprung::optim
