// Conservative sampled distance field (distance_field.h).
#include "sprung/geometry/distance_field.h"

#include <algorithm>
#include <cmath>

#include "sprung/errors.h"

namespace sprung::geometry {

LowerDistanceField::LowerDistanceField(const MeshDistance* dist, const Box3& box, double cell_m,
                                       double cap_m)
    : dist_(dist), h_(cell_m), inv_h_(1.0 / cell_m), cap_(cap_m) {
  SPRUNG_ASSERT(dist_ != nullptr && cell_m > 0.0 && cap_m > 0.0);
  origin_ = box.min - Eigen::Vector3d::Constant(h_);
  long long total = 1;
  for (int a = 0; a < 3; ++a) {
    const double extent = std::max(0.0, box.max[a] - box.min[a]) + 2.0 * h_;
    cells_[a] = std::max(1, static_cast<int>(std::ceil(extent * inv_h_)));
    bricks_[a] = (cells_[a] + kCells - 1) / kCells;
    total *= bricks_[a];
  }
  once_ = std::make_unique<std::once_flag[]>(static_cast<std::size_t>(total));
  values_.resize(static_cast<std::size_t>(total));
}

long long LowerDistanceField::memory_bytes() const {
  return stored_.load() * kNodes * kNodes * kNodes * static_cast<long long>(sizeof(float)) +
         static_cast<long long>(values_.size() * (sizeof(std::once_flag) + sizeof(values_[0])));
}

void LowerDistanceField::Sample(int brick, int bi, int bj, int bk) const {
  sampled_.fetch_add(1);
  const Eigen::Vector3d corner =
      origin_ + h_ * Eigen::Vector3d(bi * kCells, bj * kCells, bk * kCells);
  // Uniform brick: its centre is >= cap + half diagonal from the mesh, so
  // every point of it is >= cap (1-Lipschitz).
  const double half_diag = 0.5 * std::sqrt(3.0) * kCells * h_;
  const double far = (cap_ + half_diag) * (1.0 + 1e-9);
  const ClosestPoint c = dist_->UnsignedWithin(corner + Eigen::Vector3d::Constant(0.5 * kCells * h_), far);
  queries_.fetch_add(1);
  if (c.face < 0) return;  // values_[brick] stays null: uniform cap^2
  auto v = std::make_unique<float[]>(kNodes * kNodes * kNodes);
  int hint = c.face;
  for (int k = 0; k < kNodes; ++k)
    for (int j = 0; j < kNodes; ++j)
      for (int i = 0; i < kNodes; ++i) {
        const Eigen::Vector3d p = corner + h_ * Eigen::Vector3d(i, j, k);
        const ClosestPoint q = dist_->UnsignedWithinHint(p, cap_, hint);
        if (q.face >= 0) hint = q.face;
        const double d = std::min(q.distance, cap_);
        const double d2 = d * d;
        // Round down to float: the stored value must not exceed d^2.
        float f = static_cast<float>(d2);
        if (static_cast<double>(f) > d2) f = std::nextafter(f, 0.0f);
        v[(k * kNodes + j) * kNodes + i] = f;
      }
  queries_.fetch_add(kNodes * kNodes * kNodes);
  stored_.fetch_add(1);
  values_[brick] = std::move(v);
}

double LowerDistanceField::LowerBound(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d u = (p - origin_) * inv_h_;
  int c[3];
  double t[3];
  for (int a = 0; a < 3; ++a) {
    const double f = std::floor(u[a]);
    if (!(f >= 0.0) || f >= cells_[a]) return 0.0;  // outside the grid (or NaN)
    c[a] = static_cast<int>(f);
    t[a] = u[a] - f;
  }
  const int bi = c[0] / kCells, bj = c[1] / kCells, bk = c[2] / kCells;
  const int brick = (bk * bricks_[1] + bj) * bricks_[0] + bi;
  std::call_once(once_[brick], [&] { Sample(brick, bi, bj, bk); });
  const float* v = values_[brick].get();
  if (v == nullptr) return cap_ * (1.0 - 1e-9);
  const int li = c[0] - bi * kCells, lj = c[1] - bj * kCells, lk = c[2] - bk * kCells;
  const float* n = v + (lk * kNodes + lj) * kNodes + li;
  constexpr int sj = kNodes, sk = kNodes * kNodes;
  const double x0 = 1.0 - t[0], x1 = t[0];
  const double e00 = x0 * n[0] + x1 * n[1], e10 = x0 * n[sj] + x1 * n[sj + 1];
  const double e01 = x0 * n[sk] + x1 * n[sk + 1], e11 = x0 * n[sk + sj] + x1 * n[sk + sj + 1];
  const double y0 = 1.0 - t[1], y1 = t[1];
  const double interp = (1.0 - t[2]) * (y0 * e00 + y1 * e10) + t[2] * (y0 * e01 + y1 * e11);
  const double curv = h_ * h_ * (t[0] * x0 + t[1] * y0 + t[2] * (1.0 - t[2]));
  const double s = interp - curv;
  if (!(s > 0.0)) return 0.0;
  // Margin for the rounding of the interpolation (relative 1e-9, far above
  // double rounding, far below any tolerance).
  return std::sqrt(s) * (1.0 - 1e-9) - 1e-12;
}

}  // namespace sprung::geometry
