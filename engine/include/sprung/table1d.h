// Piecewise-linear 1D tables (force-deflection laws, motor curves, pressure maps).
#pragma once

#include <string>
#include <vector>

namespace sprung {

class Table1D {
 public:
  enum class Extrapolation { kLinear, kClamp, kPeriodic };

  Table1D() = default;
  /// x strictly increasing (checked: throws InputError naming `what` and the
  /// first offending index), same length as y, at least 2 points, all finite.
  /// kPeriodic: the period is x.back() - x.front(); y.front() and y.back()
  /// must match to 1e-6 of max|y| (the last point is the same as the first,
  /// one period on), else InputError.
  /// Units are the caller's (SI by convention); `what` names the table in
  /// messages, e.g. "spring_law.axial.table (force against deflection)".
  Table1D(std::vector<double> x, std::vector<double> y, Extrapolation extrapolation,
          const std::string& what);

  /// Interpolated value (linear; beyond the ends per the extrapolation mode:
  /// kLinear continues the end segments, kClamp holds the end values,
  /// kPeriodic wraps x into [x.front(), x.back())). O(log n). NaN in, NaN out.
  /// Precondition: !empty() (an empty table returns NaN).
  double operator()(double x) const;
  /// Slope dy/dx of the segment containing x (the right-hand segment at a
  /// knot, the last segment at x.back()); 0 outside the range for kClamp.
  double Slope(double x) const;
  /// Integral of y from x.front() to x (for potential energy of a force law),
  /// exact for the piecewise-linear function including its extrapolation
  /// (negative for x < x.front()); units of y times units of x. For kPeriodic
  /// whole periods are added.
  double Integral(double x) const;

  const std::vector<double>& x() const { return x_; }
  const std::vector<double>& y() const { return y_; }
  bool empty() const { return x_.empty(); }

 private:
  std::size_t Segment(double x) const;  // index i with x_[i] <= x < x_[i+1]
  double Wrap(double x) const;
  std::vector<double> x_, y_;
  std::vector<double> cumulative_;  // integral of y from x_.front() to x_[i]
  Extrapolation extrapolation_ = Extrapolation::kLinear;
};

}  // namespace sprung
