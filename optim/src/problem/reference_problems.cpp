#include "sprung/optim/reference_problems.h"

namespace sprung::optim {

Problem Hs071Problem(bool exact_gradient, std::shared_ptr<std::atomic<int>> calls) {
  Problem p("hs071");
  const double start[4] = {1.0, 5.0, 5.0, 1.0};
  const char* names[4] = {"x1", "x2", "x3", "x4"};
  for (int i = 0; i < 4; ++i) p.AddVariable({names[i], "", 1.0, 5.0, start[i], 1.0});
  p.AddConstraint({"product", "", 25.0, kInf});
  p.AddConstraint({"sum_of_squares", "", 40.0, 40.0});
  p.SetObjective("f", "");
  p.SetEvaluate([calls](const std::vector<double>& x) {
    if (calls) ++*calls;
    Evaluation e;
    e.f = x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2];
    e.g = {x[0] * x[1] * x[2] * x[3], x[0] * x[0] + x[1] * x[1] + x[2] * x[2] + x[3] * x[3]};
    return e;
  });
  if (exact_gradient) {
    p.SetGradient(
        [](const std::vector<double>& x, std::vector<double>& gf, std::vector<double>& jac) {
          gf[0] = x[3] * (2.0 * x[0] + x[1] + x[2]);
          gf[1] = x[0] * x[3];
          gf[2] = x[0] * x[3] + 1.0;
          gf[3] = x[0] * (x[0] + x[1] + x[2]);
          jac[0] = x[1] * x[2] * x[3];
          jac[1] = x[0] * x[2] * x[3];
          jac[2] = x[0] * x[1] * x[3];
          jac[3] = x[0] * x[1] * x[2];
          for (int i = 0; i < 4; ++i) jac[4 + i] = 2.0 * x[i];
          return true;
        });
  }
  return p;
}

Problem EpsilonDemoProblem(double eps, bool exact_gradient) {
  Problem p("epsilon_demo");
  p.AddVariable({"x", "", -10.0, 10.0, 5.0, 1.0});
  p.AddConstraint({"dist2", "", -kInf, eps});
  p.SetObjective("f", "");
  p.SetEvaluate([](const std::vector<double>& x) {
    Evaluation e;
    e.f = x[0] * x[0];
    e.g = {(x[0] - 2.0) * (x[0] - 2.0)};
    return e;
  });
  if (exact_gradient) {
    p.SetGradient(
        [](const std::vector<double>& x, std::vector<double>& gf, std::vector<double>& jac) {
          gf[0] = 2.0 * x[0];
          jac[0] = 2.0 * (x[0] - 2.0);
          return true;
        });
  }
  return p;
}

}  // namespace sprung::optim
