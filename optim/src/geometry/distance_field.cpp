// Conservative sampled distance field (distance_field.h).
#include "sprung/geometry/distance_field.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <new>
#include <type_traits>

#include "sprung/errors.h"

#include "populated_alloc.h"
#include "record_bytes.h"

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
  return ready_[brick].load(std::memory_order_acquire);  // (a restored brick is not in nodes_)
}

void FieldBlockFree::operator()(std::atomic<float>* p) const {
  // std::atomic<float> is trivially destructible: the block is only freed.
  static_assert(std::is_trivially_destructible_v<std::atomic<float>>);
  internal::PopulatedAllocator<std::atomic<float>>().deallocate(p, count);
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

namespace {

// The smallest s = interpolation - curvature (CellBound's squared bound
// before its square root) over a box's 8 corners, k = i + 2 j + 4 l in the
// lanes of two 4-double vectors (GCC vector extensions; the AVX2 clone and
// the SSE2 baseline, no FMA in either, as gap.cpp's DirectPointsOfPoses):
// corner k's node values are cells[k & split], its fractions t[i][0],
// t[j][1], t[l][2]; per lane the same operations in the same order as
// CellBound, so each lane is CellBound's s bit for bit (issue 15, session
// 12: the 8 corners one after the other cost ~140 instructions each, most
// of it per-corner bookkeeping, not arithmetic).
__attribute__((target_clones("avx2", "default"))) double FieldCornerMinS(const float (*cells)[8], int split,
                                                                         const double (*t)[3], double hh) {
  typedef double V4 __attribute__((vector_size(32)));
  double lowest = std::numeric_limits<double>::infinity();
  for (int l = 0; l < 2; ++l) {
    const float* c0 = cells[(4 * l + 0) & split];
    const float* c1 = cells[(4 * l + 1) & split];
    const float* c2 = cells[(4 * l + 2) & split];
    const float* c3 = cells[(4 * l + 3) & split];
    V4 node[8];  // node q of each lane's cell
    for (int q = 0; q < 8; ++q) node[q] = V4{c0[q], c1[q], c2[q], c3[q]};
    const V4 t0 = {t[0][0], t[1][0], t[0][0], t[1][0]};
    const V4 t1 = {t[0][1], t[0][1], t[1][1], t[1][1]};
    const double tz = t[l][2];
    const V4 x0 = 1.0 - t0, x1 = t0, y0 = 1.0 - t1, y1 = t1;
    const V4 e00 = x0 * node[0] + x1 * node[1], e10 = x0 * node[2] + x1 * node[3];
    const V4 e01 = x0 * node[4] + x1 * node[5], e11 = x0 * node[6] + x1 * node[7];
    const V4 interp = (1.0 - tz) * (y0 * e00 + y1 * e10) + tz * (y0 * e01 + y1 * e11);
    const V4 curv = hh * (t0 * x0 + t1 * y0 + tz * (1.0 - tz));
    const V4 s = interp - curv;
    lowest = std::min(lowest, std::min(std::min(s[0], s[1]), std::min(s[2], s[3])));
  }
  return lowest;
}

}  // namespace

double LowerDistanceField::MinSquaredAtCorners(const Eigen::Vector3d& o, const Eigen::Vector3d& half,
                                               double need, int first) const {
  // Per axis the two coordinates (s = 0: o - half, 1: o + half), their
  // cells and fractions, as LowerBound computes them for each corner: those
  // of the corner `first` first (a box it fails costs only them), then the
  // others. Outside the grid LowerBound is 0.
  int c[2][3];
  double t[2][3];
  first &= 7;
  const auto coordinate = [&](int a, int s) {
    const double x = o[a] + (s ? half[a] : -half[a]);
    const double u = (x - origin_[a]) * inv_h_;
    if (!(u >= 0.0) || u >= cells_[a]) return false;
    c[s][a] = static_cast<int>(u);
    t[s][a] = u - c[s][a];
    return true;
  };
  const int sf[3] = {first & 1, (first >> 1) & 1, first >> 2};
  for (int a = 0; a < 3; ++a)
    if (!coordinate(a, sf[a])) return 0.0;
  // The corner `first` alone, as LowerBound computes it: a box it fails
  // costs one cell (a caller that expects the box to fail puts the corner
  // nearest the surface first).
  float n[8][8];
  {
    const int cell[3] = {c[sf[0]][0], c[sf[1]][1], c[sf[2]][2]};
    LoadCell(cell, n[0]);
    const double tk[3] = {t[sf[0]][0], t[sf[1]][1], t[sf[2]][2]};
    const double f = CellBound(n[0], tk);
    if (!(f * f >= need)) return f * f;
  }
  int split = 0;  // bit a: the two coordinates on axis a in different cells
  for (int a = 0; a < 3; ++a) {
    if (!coordinate(a, 1 - sf[a])) return 0.0;
    if (c[0][a] != c[1][a]) split |= 1 << a;
  }
  // Corner k (bits: x, y, z at +half) lies in the cell of corner k & split
  // (its low corner among the box's).
  const auto load = [&](int m) {
    const int cell[3] = {c[m & 1][0], c[(m >> 1) & 1][1], c[m >> 2][2]};
    LoadCell(cell, n[m]);
  };
  const int m_first = first & split;
  if (m_first != 0) std::memcpy(n[m_first], n[0], sizeof n[0]);
  // Then every corner at once: the other cells (the submasks of split),
  // the smallest s over the 8 corners (FieldCornerMinS, each lane
  // CellBound's s), and CellBound's square root of it: the value is
  // increasing in s where it is >= 0 (a correctly rounded square root, a
  // product by a positive constant, a difference, a square), so it is the
  // smallest of the 8 corners' LowerBound squared, bit for bit; below
  // s = 1e-20 (f < 0 possible, not monotone) the corners one by one.
  for (int m = split;; m = (m - 1) & split) {
    if (m != m_first) load(m);
    if (m == 0) break;
  }
  const double s_min = FieldCornerMinS(n, split, t, h_ * h_);
  if (s_min >= 1e-20) {
    const double f = std::sqrt(s_min) * (1.0 - 1e-9) - 1e-12;
    return f * f;
  }
  double fmin2 = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 8; ++k) {
    const double tk[3] = {t[k & 1][0], t[(k >> 1) & 1][1], t[k >> 2][2]};
    const double f = CellBound(n[k & split], tk);
    fmin2 = std::min(fmin2, f * f);
  }
  return fmin2;
}


std::string LowerDistanceField::Serialize() const {
  std::string out;
  for (int a = 0; a < 3; ++a) internal::AppendRecordValue(&out, origin_[a]);
  internal::AppendRecordValue(&out, h_);
  internal::AppendRecordValue(&out, cap_);
  for (int a = 0; a < 3; ++a) internal::AppendRecordValue(&out, static_cast<std::int32_t>(cells_[a]));
  const std::int64_t total = static_cast<std::int64_t>(nodes_.size());
  std::vector<std::int32_t> used;
  for (std::int64_t b = 0; b < total; ++b)
    if (ready_[b].load(std::memory_order_acquire) != nullptr) used.push_back(static_cast<std::int32_t>(b));
  internal::AppendRecordValue(&out, static_cast<std::int64_t>(used.size()));
  constexpr int n3 = kNodes * kNodes * kNodes;
  out.reserve(out.size() + used.size() * (sizeof(std::int32_t) + n3 * sizeof(float)));
  for (const std::int32_t b : used) {
    internal::AppendRecordValue(&out, b);
    const std::atomic<float>* v = ready_[b].load(std::memory_order_acquire);
    for (int i = 0; i < n3; ++i) internal::AppendRecordValue(&out, v[i].load(std::memory_order_relaxed));
  }
  return out;
}

bool LowerDistanceField::Restore(std::string_view bytes, int verify, std::shared_ptr<void> in_place) {
  if (restored_block_ || restored_in_place_) return false;  // once (its block is what ready_ points into)
  double o[3], h, cap;
  std::int32_t cells[3];
  for (int a = 0; a < 3; ++a)
    if (!internal::TakeRecordValues(&bytes, &o[a])) return false;
  if (!internal::TakeRecordValues(&bytes, &h) || !internal::TakeRecordValues(&bytes, &cap)) return false;
  for (int a = 0; a < 3; ++a)
    if (!internal::TakeRecordValues(&bytes, &cells[a])) return false;
  // The same grid, compared exactly (a field of other parameters has other nodes).
  for (int a = 0; a < 3; ++a)
    if (!(o[a] == origin_[a]) || cells[a] != cells_[a]) return false;
  if (!(h == h_) || !(cap == cap_)) return false;
  std::int64_t count = 0;
  const std::int64_t total = static_cast<std::int64_t>(nodes_.size());
  if (!internal::TakeRecordValues(&bytes, &count) || count < 0 || count > total) return false;
  constexpr int n3 = kNodes * kNodes * kNodes;
  constexpr std::size_t per_brick = sizeof(std::int32_t) + n3 * sizeof(float);
  if (bytes.size() != static_cast<std::size_t>(count) * per_brick) return false;
  // Checked in place (no copy of the values): brick ids, every value, then
  // the spot checks; only then are the bricks filled, in one block of
  // populated memory (populated_alloc.h) instead of a fresh allocation per
  // brick.
  const auto brick_id = [&](std::int64_t k) {
    std::int32_t id = 0;
    std::memcpy(&id, bytes.data() + static_cast<std::size_t>(k) * per_brick, sizeof id);
    return id;
  };
  const auto value = [&](std::int64_t k, int i) {
    float v = 0.0f;
    std::memcpy(&v, bytes.data() + static_cast<std::size_t>(k) * per_brick + sizeof(std::int32_t) + i * sizeof(float),
                sizeof v);
    return v;
  };
  const double cap2 = cap_ * cap_;
  // Every value is -1 (not computed) or in [0, cap^2] (not NaN). Compared
  // in float with the largest float <= cap^2 (for a float v, v <= cap2f
  // exactly when double(v) <= cap^2: the same acceptance as comparing in
  // double), four at a time (issue 15, session 12: the scalar loop was
  // ~2 M of a warm household context's 21 M instructions).
  float cap2f = static_cast<float>(cap2);
  if (static_cast<double>(cap2f) > cap2) cap2f = std::nextafter(cap2f, -std::numeric_limits<float>::infinity());
  std::vector<std::uint32_t> brick_computed(static_cast<std::size_t>(count));  // computed values per brick
  std::size_t computed = 0;
  for (std::int64_t k = 0; k < count; ++k) {
    const std::int32_t id = brick_id(k);
    // Bricks in increasing order, each once, in range.
    if (id < 0 || id >= total || (k > 0 && id <= brick_id(k - 1))) return false;
    const char* values = bytes.data() + static_cast<std::size_t>(k) * per_brick + sizeof(std::int32_t);
    // Four values per step in GCC's vector extensions (comparisons give
    // lane masks of -1 / 0; SSE2, the build's baseline: GCC did not
    // vectorise the scalar loop).
    typedef float F4 __attribute__((vector_size(16)));
    typedef std::int32_t I4 __attribute__((vector_size(16)));
    const F4 minus_one = {-1.0f, -1.0f, -1.0f, -1.0f}, zero = {0.0f, 0.0f, 0.0f, 0.0f},
             top = {cap2f, cap2f, cap2f, cap2f};
    I4 bad4 = {0, 0, 0, 0}, absent4 = {0, 0, 0, 0};
    int i = 0;
    for (; i + 4 <= n3; i += 4) {
      F4 v;
      std::memcpy(&v, values + i * sizeof(float), sizeof v);
      const I4 absent = v == minus_one;
      bad4 |= ~(absent | ((v >= zero) & (v <= top)));  // NaN: every comparison false
      absent4 += absent;                                // -1 per absent value
    }
    bool bad = (bad4[0] | bad4[1] | bad4[2] | bad4[3]) != 0;
    int absent_count = -(absent4[0] + absent4[1] + absent4[2] + absent4[3]);
    for (; i < n3; ++i) {
      float v;
      std::memcpy(&v, values + i * sizeof(float), sizeof v);
      const bool absent = v == -1.0f;
      absent_count += absent ? 1 : 0;
      bad = bad || !(absent || (v >= 0.0f && v <= cap2f));
    }
    if (bad) return false;
    const auto here_computed = static_cast<std::uint32_t>(n3 - absent_count);
    brick_computed[static_cast<std::size_t>(k)] = here_computed;
    computed += here_computed;
  }
  // Spot checks: nodes taken evenly through the computed ones, recomputed
  // as ComputeNodes computes them (the hint changes no distance; 1e-12
  // relative slack for a tie between faces broken otherwise, 1e-6 below for
  // the rounding down to float).
  const std::size_t checks = std::min<std::size_t>(computed, static_cast<std::size_t>(std::max(verify, 0)));
  std::size_t seen = 0, next_check = 0;
  for (std::int64_t k = 0; k < count && next_check < checks; ++k) {
    // A brick whose computed values all come before the next check's is
    // passed whole (the same nodes checked as a scan of every value).
    if (seen + brick_computed[static_cast<std::size_t>(k)] <= (next_check * computed) / checks) {
      seen += brick_computed[static_cast<std::size_t>(k)];
      continue;
    }
    for (int local = 0; local < n3 && next_check < checks; ++local) {
      const float v = value(k, local);
      if (v == -1.0f) continue;
      if (seen++ != (next_check * computed) / checks) continue;
      ++next_check;
      const int id = brick_id(k);
      const int bi = id % bricks_[0], bj = (id / bricks_[0]) % bricks_[1], bk = id / (bricks_[0] * bricks_[1]);
      const int li = local % kNodes, lj = (local / kNodes) % kNodes, lk = local / (kNodes * kNodes);
      const Eigen::Vector3d q =
          origin_ + h_ * Eigen::Vector3d(kCells * bi + li, kCells * bj + lj, kCells * bk + lk);
      const double d = std::min(dist_->UnsignedWithinHint(q, cap_, -1).distance, cap_);
      const double d2 = d * d;
      if (!(v <= d2 * (1.0 + 1e-12)) || !(v >= d2 * (1.0 - 1e-6))) return false;
    }
  }
  if (count == 0) return true;
  // In place: the bricks' values where the record holds them (a float has
  // the representation of a lock-free std::atomic<float>), when aligned.
  static_assert(sizeof(std::atomic<float>) == sizeof(float) && std::atomic<float>::is_always_lock_free);
  char* const first_value = const_cast<char*>(bytes.data()) + sizeof(std::int32_t);
  const bool here = in_place && reinterpret_cast<std::uintptr_t>(first_value) % alignof(std::atomic<float>) == 0 &&
                    per_brick % alignof(std::atomic<float>) == 0;
  const std::size_t nodes = static_cast<std::size_t>(count) * n3;
  if (here) {
    restored_in_place_ = std::move(in_place);
  } else {
    restored_block_ = std::unique_ptr<std::atomic<float>[], FieldBlockFree>(
        internal::PopulatedAllocator<std::atomic<float>>().allocate(nodes), FieldBlockFree{nodes});
  }
  for (std::int64_t k = 0; k < count; ++k) {
    const std::int32_t id = brick_id(k);
    std::atomic<float>* brick;
    if (here) {
      brick = reinterpret_cast<std::atomic<float>*>(first_value + static_cast<std::size_t>(k) * per_brick);
    } else {
      brick = restored_block_.get() + static_cast<std::size_t>(k) * n3;
      for (int i = 0; i < n3; ++i) new (brick + i) std::atomic<float>(value(k, i));
    }
    // A restored brick is published as an allocated one (its call_once
    // never runs: Brick() is only reached for a brick not published).
    std::call_once(once_[id], [&] {
      bricks_used_.fetch_add(1, std::memory_order_relaxed);
      ready_[id].store(brick, std::memory_order_release);
    });
  }
  restored_ += static_cast<long long>(computed);
  return true;
}

}  // namespace sprung::geometry
