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
  ready_ = std::make_unique<std::atomic<std::atomic<float>*>[]>(static_cast<std::size_t>(total));
  for (long long b = 0; b < total; ++b) ready_[b].store(nullptr, std::memory_order_relaxed);
  nodes_.resize(static_cast<std::size_t>(total));
}

long long LowerDistanceField::memory_bytes() const {
  return bricks_used_.load() * kNodes * kNodes * kNodes * static_cast<long long>(sizeof(float)) +
         static_cast<long long>(nodes_.size() * (sizeof(std::once_flag) + sizeof(nodes_[0]) +
                                                 sizeof(std::atomic<std::atomic<float>*>)));
}

std::atomic<float>* LowerDistanceField::Brick(int brick) const {
  // Allocates the brick once (a lookup of an existing brick does not get
  // here: LowerBound reads ready_ first).
  std::call_once(once_[brick], [&] {
    auto v = std::make_unique<std::atomic<float>[]>(kNodes * kNodes * kNodes);
    for (int i = 0; i < kNodes * kNodes * kNodes; ++i) v[i].store(-1.0f, std::memory_order_relaxed);
    nodes_[brick] = std::move(v);
    bricks_used_.fetch_add(1, std::memory_order_relaxed);
    ready_[brick].store(nodes_[brick].get(), std::memory_order_release);
  });
  return nodes_[brick].get();
}

void LowerDistanceField::ComputeNodes(std::atomic<float>* cell, const int* c, float* n) const {
  constexpr int sj = kNodes, sk = kNodes * kNodes;
  for (int k = 0; k < 8; ++k) {
    if (n[k] >= 0.0f) continue;
    const int i = k & 1, j = (k >> 1) & 1, l = k >> 2;
    // One exact query (the previous node's face, per thread, as the hint;
    // the value does not depend on it).
    thread_local int hint = -1;
    const Eigen::Vector3d q = origin_ + h_ * Eigen::Vector3d(c[0] + i, c[1] + j, c[2] + l);
    const ClosestPoint cp = dist_->UnsignedWithinHint(q, cap_, hint);
    if (cp.face >= 0) hint = cp.face;
    queries_.fetch_add(1, std::memory_order_relaxed);
    const double d = std::min(cp.distance, cap_);
    const double d2 = d * d;
    // Round down to float: the stored value must not exceed d^2.
    float v = static_cast<float>(d2);
    if (static_cast<double>(v) > d2) v = std::nextafter(v, 0.0f);
    cell[l * sk + j * sj + i].store(v, std::memory_order_relaxed);
    n[k] = v;
  }
}

double LowerDistanceField::LowerBound(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d u = (p - origin_) * inv_h_;
  int c[3];
  double t[3];
  for (int a = 0; a < 3; ++a) {
    // u >= 0: truncation is the floor (outside the grid, or NaN: 0).
    if (!(u[a] >= 0.0) || u[a] >= cells_[a]) return 0.0;
    c[a] = static_cast<int>(u[a]);
    t[a] = u[a] - c[a];
  }
  static_assert(kCells == 8, "brick coordinates below are shifts by 3");
  const int bi = c[0] >> 3, bj = c[1] >> 3, bk = c[2] >> 3;
  const int brick_id = (bk * bricks_[1] + bj) * bricks_[0] + bi;
  // The brick exists (after its first use): one acquire load.
  std::atomic<float>* brick = ready_[brick_id].load(std::memory_order_acquire);
  if (brick == nullptr) brick = Brick(brick_id);
  constexpr int sj = kNodes, sk = kNodes * kNodes;
  const int li = c[0] & 7, lj = c[1] & 7, lk = c[2] & 7;
  std::atomic<float>* cell = brick + lk * sk + lj * sj + li;
  // The cell's corners k = i + 2 j + 4 l at offsets i + j sj + l sk
  // (written out: a loop here was not unrolled).
  const auto load = [cell](int offset) { return cell[offset].load(std::memory_order_relaxed); };
  float n[8] = {load(0),  load(1),      load(sj),      load(sj + 1),
                load(sk), load(sk + 1), load(sk + sj), load(sk + sj + 1)};
  // < 0: a node not computed yet.
  const float lowest = std::min(std::min(std::min(n[0], n[1]), std::min(n[2], n[3])),
                                std::min(std::min(n[4], n[5]), std::min(n[6], n[7])));
  if (lowest < 0.0f) ComputeNodes(cell, c, n);  // first use of some of the cell's nodes
  const double x0 = 1.0 - t[0], x1 = t[0], y0 = 1.0 - t[1], y1 = t[1];
  const double e00 = x0 * n[0] + x1 * n[1], e10 = x0 * n[2] + x1 * n[3];
  const double e01 = x0 * n[4] + x1 * n[5], e11 = x0 * n[6] + x1 * n[7];
  const double interp = (1.0 - t[2]) * (y0 * e00 + y1 * e10) + t[2] * (y0 * e01 + y1 * e11);
  const double curv = h_ * h_ * (t[0] * x0 + t[1] * y0 + t[2] * (1.0 - t[2]));
  const double s = interp - curv;
  if (!(s > 0.0)) return 0.0;
  // Margin for the rounding of the interpolation (relative 1e-9, far above
  // double rounding, far below any tolerance).
  return std::sqrt(s) * (1.0 - 1e-9) - 1e-12;
}

}  // namespace sprung::geometry
