// Small reference problems with known answers, for tests, benchmarks and
// self-checks of an installation (dimensionless).
#pragma once

#include <atomic>
#include <memory>

#include "sprung/optim/problem.h"

namespace sprung::optim {

/// Hock-Schittkowski 71: min x1 x4 (x1 + x2 + x3) + x3 subject to
/// x1 x2 x3 x4 >= 25, x1^2 + x2^2 + x3^2 + x4^2 = 40, 1 <= x <= 5, start
/// (1, 5, 5, 1). Optimum f* = 17.0140173, x* = (1, 4.743, 3.82115, 1.37941).
/// `exact_gradient`: set the analytic GradientFn; otherwise finite
/// differences are used. `calls`, when given, counts model evaluations.
Problem Hs071Problem(bool exact_gradient, std::shared_ptr<std::atomic<int>> calls = nullptr);

/// min x^2 subject to (x - 2)^2 <= eps, x in [-10, 10], start x = 5.
/// Closed form: x* = 2 - sqrt(eps) (for 0 < eps < 4), multiplier
/// lambda* = x* / (2 - x*). Objective "f", constraint "dist2".
Problem EpsilonDemoProblem(double eps, bool exact_gradient);

}  // namespace sprung::optim
