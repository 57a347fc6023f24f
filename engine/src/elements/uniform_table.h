// O(1) evaluation of a Table1D whose knots are (nearly) uniformly spaced, such
// as a pressure map every 0.5 deg: the segment comes from one multiplication
// instead of a binary search (about 10 unpredictable branches over 721 knots,
// 8 % of a household right-hand side). Same values as Table1D::operator(),
// bit for bit: the same wrap, the same segment (upper_bound semantics, checked
// against the neighbouring knots) and the same interpolation formula. Tables
// that are not uniform fall back to Table1D.
#pragma once

#include <cmath>
#include <vector>

#include "sprung/table1d.h"

namespace sprung::detail {

class UniformTable {
 public:
  enum class Mode { kLinear, kClamp, kPeriodic };  // as the table's Extrapolation
  UniformTable() = default;
  /// `table` must outlive this object (both live in the same element).
  UniformTable(const Table1D& table, Mode mode) : table_(&table), mode_(mode) {
    if (table.empty()) return;
    x_ = table.x().data();
    y_ = table.y().data();
    n_ = static_cast<int>(table.x().size());
    x0_ = x_[0];
    const double h = (x_[n_ - 1] - x0_) / (n_ - 1);
    inv_h_ = 1.0 / h;
    uniform_ = true;
    for (int i = 0; i < n_; ++i)
      if (std::abs(x_[i] - (x0_ + i * h)) > 0.25 * h) uniform_ = false;
  }

  /// Interpolated value (units of the table's y), same as Table1D::operator().
  double operator()(double x) const {
    if (!uniform_ || std::isnan(x)) return (*table_)(x);
    switch (mode_) {
      case Mode::kClamp:
        if (x <= x0_) return y_[0];
        if (x >= x_[n_ - 1]) return y_[n_ - 1];
        break;
      case Mode::kPeriodic: {
        // Table1D::Wrap, without the fmod when x is already within the period
        // (fmod(a, p) == a exactly for 0 <= a < p).
        const double period = x_[n_ - 1] - x0_;
        double r = x - x0_;
        if (!(r >= 0.0 && r < period)) {
          r = std::fmod(r, period);
          if (r < 0.0) r += period;
          if (!(r < period)) r = 0.0;
        }
        x = x0_ + r;
        break;
      }
      case Mode::kLinear: break;
    }
    const double u = (x - x0_) * inv_h_;
    int i = u < 0.0 ? 0 : (u > n_ - 2 ? n_ - 2 : static_cast<int>(u));
    while (i > 0 && x < x_[i]) --i;
    while (i < n_ - 2 && x >= x_[i + 1]) ++i;
    const double t = (x - x_[i]) / (x_[i + 1] - x_[i]);
    return t == 1.0 ? y_[i + 1] : y_[i] + t * (y_[i + 1] - y_[i]);
  }

 private:
  const Table1D* table_ = nullptr;
  Mode mode_ = Mode::kLinear;
  const double* x_ = nullptr;
  const double* y_ = nullptr;
  int n_ = 0;
  double x0_ = 0.0, inv_h_ = 0.0;
  bool uniform_ = false;
};

}  // namespace sprung::detail
