// The standard normal distribution: CDF and quantile, shared by the samplers
// (doe) and the confidence intervals (validate). Dimensionless.
#pragma once

namespace sprung {

/// Standard normal CDF Phi(x).
double NormalCdf(double x);
/// Inverse standard normal CDF for p in (0,1) (Acklam's rational approximation
/// refined by one Halley step; relative error below 1e-13). p <= 0 gives
/// -infinity, p >= 1 gives +infinity.
double NormalQuantile(double p);

}  // namespace sprung
