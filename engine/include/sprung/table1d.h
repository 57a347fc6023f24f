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
  /// should match (the last point is the same as the first, one period on).
  Table1D(std::vector<double> x, std::vector<double> y, Extrapolation extrapolation,
          const std::string& what);

  /// Interpolated value (linear; beyond the ends per the extrapolation mode).
  double operator()(double x) const;
  /// Slope dy/dx of the segment containing x.
  double Slope(double x) const;
  /// Integral of y from x.front() to x (for potential energy of a force law).
  double Integral(double x) const;

  const std::vector<double>& x() const { return x_; }
  const std::vector<double>& y() const { return y_; }
  bool empty() const { return x_.empty(); }

 private:
  std::size_t Segment(double x) const;  // index i with x_[i] <= x < x_[i+1]
  double Wrap(double x) const;
  std::vector<double> x_, y_;
  Extrapolation extrapolation_ = Extrapolation::kLinear;
};

}  // namespace sprung
