// Piecewise-linear 1D tables. See sprung/table1d.h.
#include "sprung/table1d.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "io/io_internal.h"
#include "sprung/errors.h"

namespace sprung {

namespace {
}  // namespace

Table1D::Table1D(std::vector<double> x, std::vector<double> y, Extrapolation extrapolation,
                 const std::string& what)
    : x_(std::move(x)), y_(std::move(y)), extrapolation_(extrapolation) {
  const std::string name = what.empty() ? std::string("table") : what;
  if (x_.size() != y_.size()) {
    throw InputError(name + ": x has " + std::to_string(x_.size()) + " values but y has " +
                     std::to_string(y_.size()) + "; they must have the same length");
  }
  if (x_.size() < 2) {
    throw InputError(name + ": needs at least 2 points, got " + std::to_string(x_.size()));
  }
  for (std::size_t i = 0; i < x_.size(); ++i) {
    if (!std::isfinite(x_[i])) {
      throw InputError(name + ": x[" + std::to_string(i) + "] = " + detail::FormatDouble(x_[i]) +
                       " is not a finite number");
    }
    if (!std::isfinite(y_[i])) {
      throw InputError(name + ": y[" + std::to_string(i) + "] = " + detail::FormatDouble(y_[i]) +
                       " (at x = " + detail::FormatDouble(x_[i]) + ") is not a finite number");
    }
  }
  for (std::size_t i = 1; i < x_.size(); ++i) {
    if (!(x_[i] > x_[i - 1])) {
      throw InputError(name + ": x must be strictly increasing, but x[" + std::to_string(i) +
                       "] = " + detail::FormatDouble(x_[i]) + " <= x[" + std::to_string(i - 1) +
                       "] = " + detail::FormatDouble(x_[i - 1]));
    }
  }
  if (!std::isfinite(x_.back() - x_.front())) {
    throw InputError(name + ": x range from " + detail::FormatDouble(x_.front()) + " to " + detail::FormatDouble(x_.back()) +
                     " is too large");
  }
  if (extrapolation_ == Extrapolation::kPeriodic) {
    double scale = 0.0;
    for (double v : y_) scale = std::max(scale, std::abs(v));
    const double tol = 1e-6 * scale + 1e-300;
    if (std::abs(y_.back() - y_.front()) > tol) {
      throw InputError(name +
                       ": a periodic table must end with its first value one period on, "
                       "but y[0] = " +
                       detail::FormatDouble(y_.front()) + " at x = " + detail::FormatDouble(x_.front()) + " and y[" +
                       std::to_string(y_.size() - 1) + "] = " + detail::FormatDouble(y_.back()) +
                       " at x = " + detail::FormatDouble(x_.back()) + "; append the point (" + detail::FormatDouble(x_.back()) +
                       ", " + detail::FormatDouble(y_.front()) + ") or fix the last value");
    }
  }
  cumulative_.assign(x_.size(), 0.0);
  for (std::size_t i = 1; i < x_.size(); ++i) {
    cumulative_[i] = cumulative_[i - 1] + 0.5 * (y_[i - 1] + y_[i]) * (x_[i] - x_[i - 1]);
  }
}

std::size_t Table1D::Segment(double x) const {
  SPRUNG_ASSERT(x_.size() >= 2);
  // First knot strictly greater than x; the segment starts one before it.
  const auto it = std::upper_bound(x_.begin(), x_.end(), x);
  std::size_t i = it == x_.begin() ? 0 : static_cast<std::size_t>(it - x_.begin()) - 1;
  return std::min(i, x_.size() - 2);
}

double Table1D::Wrap(double x) const {
  const double x0 = x_.front();
  const double period = x_.back() - x0;
  double r = std::fmod(x - x0, period);
  if (r < 0.0) r += period;
  if (!(r < period)) r = 0.0;  // rounding of r + period
  return x0 + r;
}

double Table1D::operator()(double x) const {
  if (x_.size() < 2) return std::numeric_limits<double>::quiet_NaN();
  if (std::isnan(x)) return x;
  switch (extrapolation_) {
    case Extrapolation::kClamp:
      if (x <= x_.front()) return y_.front();
      if (x >= x_.back()) return y_.back();
      break;
    case Extrapolation::kPeriodic:
      x = Wrap(x);
      break;
    case Extrapolation::kLinear:
      break;
  }
  const std::size_t i = Segment(x);
  const double t = (x - x_[i]) / (x_[i + 1] - x_[i]);
  // Exact at both knots of the segment.
  return t == 1.0 ? y_[i + 1] : y_[i] + t * (y_[i + 1] - y_[i]);
}

double Table1D::Slope(double x) const {
  if (x_.size() < 2) return std::numeric_limits<double>::quiet_NaN();
  if (std::isnan(x)) return x;
  if (extrapolation_ == Extrapolation::kClamp && (x < x_.front() || x > x_.back())) return 0.0;
  if (extrapolation_ == Extrapolation::kPeriodic) x = Wrap(x);
  const std::size_t i = Segment(x);
  return (y_[i + 1] - y_[i]) / (x_[i + 1] - x_[i]);
}

double Table1D::Integral(double x) const {
  if (x_.size() < 2) return std::numeric_limits<double>::quiet_NaN();
  if (std::isnan(x)) return x;
  // Integral over segment i's line from x_[i] to x (valid beyond the segment).
  const auto partial = [this](std::size_t i, double xe) {
    const double h = xe - x_[i];
    const double s = (y_[i + 1] - y_[i]) / (x_[i + 1] - x_[i]);
    return h * (y_[i] + 0.5 * s * h);
  };
  switch (extrapolation_) {
    case Extrapolation::kClamp:
      if (x < x_.front()) return y_.front() * (x - x_.front());
      if (x > x_.back()) return cumulative_.back() + y_.back() * (x - x_.back());
      break;
    case Extrapolation::kPeriodic: {
      const double period = x_.back() - x_.front();
      // Whole periods k and remainder r computed together so that they agree.
      double periods = std::floor((x - x_.front()) / period);
      double r = (x - x_.front()) - periods * period;
      if (r < 0.0) {
        r += period;
        periods -= 1.0;
      } else if (r >= period) {
        r -= period;
        periods += 1.0;
      }
      const double xw = std::min(x_.front() + r, x_.back());
      const std::size_t i = Segment(xw);
      return periods * cumulative_.back() + cumulative_[i] + partial(i, xw);
    }
    case Extrapolation::kLinear:
      break;
  }
  const std::size_t i = Segment(x);
  return cumulative_[i] + partial(i, x);
}

}  // namespace sprung
