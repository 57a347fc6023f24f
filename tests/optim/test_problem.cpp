// Problem definition, evaluation cache, failure capture and finite differences.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <functional>
#include <memory>
#include <stdexcept>

#include "sprung/errors.h"
#include "sprung/optim/evaluator.h"
#include "sprung/optim/problem.h"
#include "sprung/optim/reference_problems.h"

namespace sprung::optim {
namespace {

TEST(Problem, RejectsBadDefinitions) {
  Problem p("bad");
  EXPECT_THROW(p.AddVariable({"", "m", 0, 1, 0.5, 1}), InputError);
  EXPECT_THROW(p.AddVariable({"a", "m", 1, 0, 0.5, 1}), InputError);
  EXPECT_THROW(p.AddVariable({"a", "m", 0, 1, 2.0, 1}), InputError);
  EXPECT_THROW(p.AddVariable({"a", "m", 0, 1, 0.5, 0.0}), InputError);
  p.AddVariable({"a", "m", 0, 1, 0.5, 1});
  EXPECT_THROW(p.AddVariable({"a", "m", 0, 1, 0.5, 1}), InputError);
  EXPECT_THROW(p.AddConstraint({"c", "m", -kInf, kInf}), InputError);
  EXPECT_THROW(p.AddConstraint({"c", "m", 2, 1}), InputError);
  EXPECT_THROW(p.Validate(), InputError);  // no evaluate callback
  try {
    p.Validate();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'bad'"), std::string::npos);
  }
  FiniteDifferenceOptions fd;
  fd.relative_step = 0.0;
  EXPECT_THROW(fd.Validate(), InputError);
}

TEST(Problem, ViolationIsMaxBoundExcess) {
  Problem p("v");
  p.AddVariable({"x", "", 0, 1, 0, 1});
  p.AddConstraint({"a", "", 1.0, kInf});
  p.AddConstraint({"b", "", -kInf, 2.0});
  p.AddConstraint({"c", "", 3.0, 3.0});
  EXPECT_DOUBLE_EQ(p.Violation({1.0, 2.0, 3.0}), 0.0);
  EXPECT_DOUBLE_EQ(p.Violation({0.5, 2.0, 3.0}), 0.5);
  EXPECT_DOUBLE_EQ(p.Violation({1.0, 2.25, 3.0}), 0.25);
  EXPECT_DOUBLE_EQ(p.Violation({1.0, 2.0, 2.0}), 1.0);
  EXPECT_TRUE(std::isinf(p.Violation({std::nan(""), 2.0, 3.0})));
}

TEST(Evaluator, OneModelCallForObjectiveAndConstraints) {
  auto calls = std::make_shared<std::atomic<int>>(0);
  Problem p = Hs071Problem(true, calls);
  Evaluator ev(p);
  const std::vector<double> x = {1.0, 5.0, 5.0, 1.0};
  Evaluation a = ev.Evaluate(x);
  Evaluation b = ev.Evaluate(x);
  EXPECT_EQ(calls->load(), 1);
  EXPECT_EQ(ev.n_model_calls(), 1);
  EXPECT_DOUBLE_EQ(a.f, 16.0);  // 1*1*(11) + 5
  EXPECT_DOUBLE_EQ(b.g[0], 25.0);
  EXPECT_DOUBLE_EQ(b.g[1], 52.0);
}

TEST(Evaluator, ExceptionsAndBadResultsBecomeFailures) {
  Problem p("fail");
  p.AddVariable({"x", "", -1, 1, 0, 1});
  p.AddConstraint({"c", "", -kInf, 0.0});
  p.SetEvaluate([](const std::vector<double>& x) -> Evaluation {
    if (x[0] > 0.5) throw std::runtime_error("mesh inverted at x > 0.5");
    if (x[0] < -0.5) return {1.0, {}, true, ""};  // wrong constraint count
    if (x[0] == 0.25) return {std::nan(""), {0.0}, true, ""};
    return {x[0], {x[0]}, true, ""};
  });
  Evaluator ev(p);
  Evaluation e = ev.Evaluate({0.75});
  EXPECT_FALSE(e.ok);
  EXPECT_NE(e.message.find("mesh inverted at x > 0.5"), std::string::npos);
  e = ev.Evaluate({-0.75});
  EXPECT_FALSE(e.ok);
  EXPECT_NE(e.message.find("declares 1"), std::string::npos) << e.message;
  e = ev.Evaluate({0.25});
  EXPECT_FALSE(e.ok);
  EXPECT_EQ(ev.n_failed(), 3);
  EXPECT_EQ(ev.consecutive_failures(), 3);
  e = ev.Evaluate({0.0});
  EXPECT_TRUE(e.ok);
  EXPECT_EQ(ev.consecutive_failures(), 0);
  ASSERT_EQ(ev.failure_messages().size(), 3u);
  EXPECT_NE(ev.failure_messages()[0].find("evaluation 1"), std::string::npos);
  ASSERT_TRUE(ev.has_best_feasible());
  EXPECT_DOUBLE_EQ(ev.best_feasible().x[0], 0.0);
}

TEST(Evaluator, CentralDifferencesMatchExactGradient) {
  Problem exact = Hs071Problem(true);
  Problem fd = Hs071Problem(false);
  const std::vector<double> x = {1.3, 4.2, 3.7, 1.6};
  Evaluator ee(exact), ef(fd);
  std::vector<double> g1, j1, g2, j2;
  ASSERT_TRUE(ee.Gradient(x, g1, j1));
  ASSERT_TRUE(ef.Gradient(x, g2, j2));
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(g2[i], g1[i], 1e-8 * (1 + std::abs(g1[i]))) << i;
  for (int k = 0; k < 8; ++k) EXPECT_NEAR(j2[k], j1[k], 1e-8 * (1 + std::abs(j1[k]))) << k;
  EXPECT_EQ(ef.n_model_calls(), 8);  // 2 per variable, no centre needed
}

TEST(Evaluator, StepsInwardAtBounds) {
  // At x = (1, 5, 5, 1) every variable sits on a bound: one-sided inward steps.
  Problem exact = Hs071Problem(true);
  Problem fd = Hs071Problem(false);
  FiniteDifferenceOptions o;
  o.scheme = FiniteDifferenceOptions::Scheme::kForward;
  o.relative_step = 1e-7;
  fd.SetFiniteDifference(o);
  const std::vector<double> x = {1.0, 5.0, 5.0, 1.0};
  std::vector<std::vector<double>> seen;
  Problem spy = fd;
  spy.SetEvaluate([&seen, f = fd.evaluate()](const std::vector<double>& y) {
    seen.push_back(y);
    return f(y);
  });
  FiniteDifferenceOptions serial = o;
  serial.parallel = false;  // `seen` is not thread-safe
  spy.SetFiniteDifference(serial);
  Evaluator ee(exact), es(spy);
  std::vector<double> g1, j1, g2, j2;
  ASSERT_TRUE(ee.Gradient(x, g1, j1));
  ASSERT_TRUE(es.Gradient(x, g2, j2));
  for (const auto& y : seen) {
    for (int i = 0; i < 4; ++i) {
      EXPECT_GE(y[i], 1.0);
      EXPECT_LE(y[i], 5.0);
    }
  }
  EXPECT_EQ(seen.size(), 5u);  // centre + 4 one-sided points
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(g2[i], g1[i], 1e-5 * (1 + std::abs(g1[i]))) << i;
  for (int k = 0; k < 8; ++k) EXPECT_NEAR(j2[k], j1[k], 1e-5 * (1 + std::abs(j1[k]))) << k;
}

// Gradients of two set-ups of the same problem at one point: bitwise equal,
// the cache holding the points in the same order.
void ExpectSameDifferences(const Problem& a, const Problem& b) {
  const std::vector<double> x = {1.1, 4.7, 3.8, 1.4};
  Evaluator ea(a), eb(b);
  std::vector<double> g1, j1, g2, j2;
  ASSERT_TRUE(ea.Gradient(x, g1, j1));
  ASSERT_TRUE(eb.Gradient(x, g2, j2));
  EXPECT_EQ(g1, g2);
  EXPECT_EQ(j1, j2);
  ASSERT_EQ(ea.entries().size(), eb.entries().size());
  for (std::size_t k = 0; k < ea.entries().size(); ++k) EXPECT_EQ(ea.entries()[k].x, eb.entries()[k].x);
}

TEST(Evaluator, ParallelDifferencesAreBitwiseEqualToSerial) {
  Problem par = Hs071Problem(false);
  Problem ser = Hs071Problem(false);
  FiniteDifferenceOptions o;
  o.parallel = false;
  ser.SetFiniteDifference(o);
  ExpectSameDifferences(par, ser);
}

// FiniteDifferenceOptions::runner (the study layer passes the sweeps'
// runner): the batch goes through it, with the same gradients as the
// default.
TEST(Evaluator, DifferencesThroughAGivenBatchRunnerAreBitwiseEqual) {
  Problem def = Hs071Problem(false);
  Problem own = Hs071Problem(false);
  std::atomic<int> batches{0};
  std::atomic<std::size_t> points{0};
  FiniteDifferenceOptions o;
  o.runner = [&](std::size_t count, const std::function<void(std::size_t)>& body) {
    ++batches;
    points += count;
    for (std::size_t i = count; i-- > 0;) body(i);  // any order: results go by index
  };
  own.SetFiniteDifference(o);
  ExpectSameDifferences(def, own);
  EXPECT_EQ(batches.load(), 1);
  EXPECT_EQ(points.load(), 8u);  // central differences, 4 variables
}

TEST(Evaluator, FailedGradientPointIsReported) {
  Problem p("fdfail");
  p.AddVariable({"x", "", 0, 2, 1, 1});
  p.SetEvaluate([](const std::vector<double>& x) -> Evaluation {
    if (x[0] > 1.0) throw std::runtime_error("solver blew up");
    return {x[0] * x[0], {}, true, ""};
  });
  Evaluator ev(p);
  std::vector<double> g, j;
  std::string why;
  EXPECT_FALSE(ev.Gradient({1.0}, g, j, &why));
  EXPECT_NE(why.find("solver blew up"), std::string::npos) << why;
}

}  // namespace
}  // namespace sprung::optim
