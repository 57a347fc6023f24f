#include "sprung/doe/samplers.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <string>

#include "sprung/random.h"
#include "sprung/errors.h"

namespace sprung::doe {

namespace {
constexpr double kBelowOne = 1.0 - 0x1.0p-53;  // largest double < 1
}

// ---------------------------------------------------------------------------
// Latin hypercube

void LhsOptions::Validate() const {
  if (runs == 0) throw InputError("Latin hypercube: runs must be >= 1");
  if (dims == 0) throw InputError("Latin hypercube: dims must be >= 1");
  if (restarts == 0) throw InputError("Latin hypercube: restarts must be >= 1");
  if (!(p > 0)) throw InputError("Latin hypercube: p must be > 0");
  if (criterion == Criterion::kMaximin && runs > max_runs_maximin) {
    throw InputError("Latin hypercube: maximin optimisation is limited to " +
                     std::to_string(max_runs_maximin) + " runs (O(n^2) memory), got " +
                     std::to_string(runs) + "; use criterion kRandom or a Sobol' design");
  }
}

std::uint64_t MinSquaredDistance(const std::vector<std::vector<std::size_t>>& levels) {
  assert(levels.size() >= 2);
  std::uint64_t best = std::numeric_limits<std::uint64_t>::max();
  for (std::size_t i = 0; i < levels.size(); ++i) {
    for (std::size_t j = i + 1; j < levels.size(); ++j) {
      std::uint64_t d2 = 0;
      for (std::size_t c = 0; c < levels[i].size(); ++c) {
        const std::int64_t diff =
            static_cast<std::int64_t>(levels[i][c]) - static_cast<std::int64_t>(levels[j][c]);
        d2 += static_cast<std::uint64_t>(diff * diff);
      }
      best = std::min(best, d2);
    }
  }
  return best;
}

namespace {

constexpr std::size_t kCriticalMaxRuns = 200;

// One simulated-annealing chain on phi_p. cols[c][i] = level of run i.
struct MaximinChain {
  std::size_t n, d;
  double half_p;
  std::vector<std::vector<std::size_t>> cols;
  std::vector<double> d2;  // n x n squared distances
  double s = 0;            // sum_{i<j} d2^-p/2

  double Term(double x) const {
    if (half_p == 2.5) return 1.0 / (x * x * std::sqrt(x));  // default p = 5, fast path
    return std::pow(x, -half_p);
  }

  void Init() {
    d2.assign(n * n, 0.0);
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t j = i + 1; j < n; ++j) {
        double acc = 0;
        for (std::size_t c = 0; c < d; ++c) {
          const double diff = static_cast<double>(cols[c][i]) - static_cast<double>(cols[c][j]);
          acc += diff * diff;
        }
        d2[i * n + j] = d2[j * n + i] = acc;
      }
    }
    Recompute();
  }
  // Closest pair (critical points), tracked for n <= kCriticalMaxRuns.
  std::size_t ci = 0, cj = 1;
  void FindClosest() {
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t j = i + 1; j < n; ++j) {
        if (d2[i * n + j] < best) {
          best = d2[i * n + j];
          ci = i;
          cj = j;
        }
      }
    }
  }
  // After a swap of rows i1, i2: only their distances changed.
  void UpdateClosest(std::size_t i1, std::size_t i2) {
    if (ci == i1 || ci == i2 || cj == i1 || cj == i2) {
      FindClosest();
      return;
    }
    double best = d2[ci * n + cj];
    for (std::size_t r : {i1, i2}) {
      for (std::size_t k = 0; k < n; ++k) {
        if (k != r && d2[r * n + k] < best) {
          best = d2[r * n + k];
          ci = std::min(r, k);
          cj = std::max(r, k);
        }
      }
    }
  }
  void Recompute() {
    s = 0;
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t j = i + 1; j < n; ++j) s += Term(d2[i * n + j]);
    }
  }
  // Change of s if levels of rows i1, i2 in column c are swapped.
  double Delta(std::size_t c, std::size_t i1, std::size_t i2) const {
    const double a1 = static_cast<double>(cols[c][i1]), a2 = static_cast<double>(cols[c][i2]);
    double delta = 0;
    for (std::size_t k = 0; k < n; ++k) {
      if (k == i1 || k == i2) continue;
      const double ak = static_cast<double>(cols[c][k]);
      const double old1 = d2[i1 * n + k], old2 = d2[i2 * n + k];
      const double new1 = old1 - (a1 - ak) * (a1 - ak) + (a2 - ak) * (a2 - ak);
      const double new2 = old2 - (a2 - ak) * (a2 - ak) + (a1 - ak) * (a1 - ak);
      delta += Term(new1) + Term(new2) - Term(old1) - Term(old2);
    }
    return delta;
  }
  void Swap(std::size_t c, std::size_t i1, std::size_t i2) {
    const double a1 = static_cast<double>(cols[c][i1]), a2 = static_cast<double>(cols[c][i2]);
    for (std::size_t k = 0; k < n; ++k) {
      if (k == i1 || k == i2) continue;
      const double ak = static_cast<double>(cols[c][k]);
      const double new1 = d2[i1 * n + k] - (a1 - ak) * (a1 - ak) + (a2 - ak) * (a2 - ak);
      const double new2 = d2[i2 * n + k] - (a2 - ak) * (a2 - ak) + (a1 - ak) * (a1 - ak);
      d2[i1 * n + k] = d2[k * n + i1] = new1;
      d2[i2 * n + k] = d2[k * n + i2] = new2;
    }
    std::swap(cols[c][i1], cols[c][i2]);
  }
};

}  // namespace

std::vector<std::vector<std::size_t>> LatinHypercubeLevels(const LhsOptions& o) {
  o.Validate();
  const std::size_t n = o.runs, d = o.dims;
  auto to_rows = [&](const std::vector<std::vector<std::size_t>>& cols) {
    std::vector<std::vector<std::size_t>> rows(n, std::vector<std::size_t>(d));
    for (std::size_t c = 0; c < d; ++c) {
      for (std::size_t i = 0; i < n; ++i) rows[i][c] = cols[c][i];
    }
    return rows;
  };
  auto random_cols = [&](Rng& rng) {
    std::vector<std::vector<std::size_t>> cols(d);
    for (auto& c : cols) c = rng.Permutation(n);
    return cols;
  };
  if (o.criterion == LhsOptions::Criterion::kRandom || n < 3) {
    Rng rng(Mix64(o.seed));
    return to_rows(random_cols(rng));
  }
  std::size_t iterations = o.iterations;
  if (iterations == 0) {
    iterations = std::max<std::size_t>(20000, std::min<std::size_t>(100 * n * d, 20000000 / n));
  }
  std::vector<std::vector<std::size_t>> best_cols;
  double best_log_s = std::numeric_limits<double>::infinity();
  double best_min = -1;
  for (std::size_t chain = 0; chain < o.restarts; ++chain) {
    Rng rng(Mix64(o.seed ^ (0x1a7e5ULL + 0x9e3779b97f4a7c15ULL * chain)));
    MaximinChain m{n, d, o.p / 2.0, random_cols(rng), {}, 0};
    m.Init();
    const bool critical = n <= kCriticalMaxRuns;
    if (critical) m.FindClosest();
    auto pick = [&](std::size_t* c, std::size_t* i1, std::size_t* i2) {
      *c = static_cast<std::size_t>(rng.Below(d));
      // Half of the moves perturb a point of the closest pair (Morris &
      // Mitchell's critical points), the others are uniform.
      const std::uint64_t coin = rng.Below(4);
      if (critical && coin < 2) {
        *i1 = coin == 0 ? m.ci : m.cj;
      } else {
        *i1 = static_cast<std::size_t>(rng.Below(n));
      }
      *i2 = static_cast<std::size_t>(rng.Below(n - 1));
      if (*i2 >= *i1) ++*i2;
    };
    // Initial temperature: mean |change of ln phi_p| over a few random swaps.
    double t0 = 0;
    const int probes = 50;
    for (int k = 0; k < probes; ++k) {
      std::size_t c, i1, i2;
      pick(&c, &i1, &i2);
      const double ns = m.s + m.Delta(c, i1, i2);
      t0 += std::abs(std::log(std::max(ns, 1e-300)) - std::log(m.s)) / o.p;
    }
    t0 = std::max(t0 / probes, 1e-12);
    const double t_end = t0 * 1e-3;
    const double cool = std::pow(t_end / t0, 1.0 / static_cast<double>(iterations));
    double temp = t0;
    double log_s = std::log(m.s);
    // Best state of the chain: for n <= kCriticalMaxRuns by the exact maximin
    // criterion (largest minimum distance, then smallest phi_p), else by phi_p.
    auto better = [&](double mind2_a, double log_a, double mind2_b, double log_b) {
      if (critical && mind2_a != mind2_b) return mind2_a > mind2_b;
      return log_a < log_b - 1e-12;
    };
    auto current_min = [&] { return critical ? m.d2[m.ci * n + m.cj] : 0.0; };
    double chain_best = log_s, chain_best_min = current_min();
    std::vector<std::vector<std::size_t>> chain_best_cols = m.cols;
    for (std::size_t it = 0; it < iterations; ++it, temp *= cool) {
      std::size_t c, i1, i2;
      pick(&c, &i1, &i2);
      const double ns = m.s + m.Delta(c, i1, i2);
      if (!(ns > 0)) continue;
      const double dj = (std::log(ns) - log_s) / o.p;
      if (dj <= 0 || rng.Uniform() < std::exp(-dj / temp)) {
        m.Swap(c, i1, i2);
        if (critical) m.UpdateClosest(i1, i2);
        m.s = ns;
        if ((it & 1023u) == 0) m.Recompute();  // limit round-off drift
        log_s = std::log(m.s);
        // s is updated incrementally (re-summed every 1024 iterations).
        if (better(current_min(), log_s, chain_best_min, chain_best)) {
          chain_best = log_s;
          chain_best_min = current_min();
          chain_best_cols = m.cols;
        }
      }
    }
    if (better(chain_best_min, chain_best, best_min, best_log_s)) {
      best_min = chain_best_min;
      best_log_s = chain_best;
      best_cols = chain_best_cols;
    }
  }
  return to_rows(best_cols);
}

UnitDesign LatinHypercube(const LhsOptions& o) {
  const auto levels = LatinHypercubeLevels(o);
  Rng jitter(Mix64(o.seed ^ 0x717e5ULL));
  UnitDesign out(o.runs, std::vector<double>(o.dims));
  const double n = static_cast<double>(o.runs);
  for (std::size_t i = 0; i < o.runs; ++i) {
    for (std::size_t c = 0; c < o.dims; ++c) {
      const double u = o.centered ? 0.5 : jitter.Uniform();
      out[i][c] = std::min((static_cast<double>(levels[i][c]) + u) / n, kBelowOne);
      // Guard the stratum against rounding: floor(u n) must be the level.
      if (static_cast<std::size_t>(out[i][c] * n) != levels[i][c]) {
        out[i][c] = (static_cast<double>(levels[i][c]) + 0.5) / n;
      }
    }
  }
  return out;
}

// ---------------------------------------------------------------------------
// Full factorial, central composite

UnitDesign FullFactorial(const std::vector<std::size_t>& levels) {
  if (levels.empty()) throw InputError("full factorial: no factors");
  double total = 1;
  for (std::size_t j = 0; j < levels.size(); ++j) {
    if (levels[j] == 0) {
      throw InputError("full factorial: factor " + std::to_string(j) + " has 0 levels");
    }
    total *= static_cast<double>(levels[j]);
  }
  if (total > 1e8) {
    throw InputError("full factorial: " + std::to_string(static_cast<double>(total)) +
                     " runs is too many (limit 1e8)");
  }
  const std::size_t n = static_cast<std::size_t>(total);
  UnitDesign out(n, std::vector<double>(levels.size()));
  for (std::size_t r = 0; r < n; ++r) {
    std::size_t rest = r;
    for (std::size_t j = 0; j < levels.size(); ++j) {
      const std::size_t l = rest % levels[j];
      rest /= levels[j];
      out[r][j] =
          levels[j] == 1 ? 0.5 : static_cast<double>(l) / static_cast<double>(levels[j] - 1);
    }
  }
  return out;
}

void CcdOptions::Validate() const {
  if (dims == 0 || dims > 20) {
    throw InputError("central composite: dims must be in 1..20, got " + std::to_string(dims));
  }
}

UnitDesign CentralComposite(const CcdOptions& o) {
  o.Validate();
  const std::size_t d = o.dims;
  const double alpha = o.type == CcdOptions::Type::kFaceCentred
                           ? 1.0
                           : std::pow(std::pow(2.0, static_cast<double>(d)), 0.25);
  const double scale = std::max(1.0, alpha);
  auto to_unit = [&](double coded) { return 0.5 * (coded / scale + 1.0); };
  UnitDesign out;
  const std::size_t corners = std::size_t{1} << d;
  for (std::size_t r = 0; r < corners; ++r) {
    std::vector<double> row(d);
    for (std::size_t j = 0; j < d; ++j) row[j] = to_unit(((r >> j) & 1u) ? 1.0 : -1.0);
    out.push_back(std::move(row));
  }
  for (std::size_t j = 0; j < d; ++j) {
    for (double sign : {-1.0, 1.0}) {
      std::vector<double> row(d, 0.5);
      row[j] = to_unit(sign * alpha);
      out.push_back(std::move(row));
    }
  }
  for (std::size_t k = 0; k < o.center_points; ++k) out.push_back(std::vector<double>(d, 0.5));
  return out;
}

// ---------------------------------------------------------------------------
// Saltelli, Morris

void SaltelliOptions::Validate() const {
  if (dims == 0 || 2 * dims > SobolMaxDims()) {
    throw InputError("Saltelli design: dims must be in 1.." + std::to_string(SobolMaxDims() / 2) +
                     " (2 d Sobol' dimensions), got " + std::to_string(dims));
  }
  if (base_runs < 2) throw InputError("Saltelli design: base_runs N must be >= 2");
}

UnitDesign Saltelli(const SaltelliOptions& o) {
  o.Validate();
  const std::size_t d = o.dims, n = o.base_runs;
  SobolOptions so;
  so.runs = n;
  so.dims = 2 * d;
  so.seed = o.seed;
  so.scramble =
      o.scrambled ? SobolOptions::Scramble::kLinearMatrixShift : SobolOptions::Scramble::kNone;
  so.skip = o.scrambled ? 0 : 1;
  const UnitDesign base = Sobol(so);
  UnitDesign out(n * (d + 2), std::vector<double>(d));
  for (std::size_t k = 0; k < n; ++k) {
    for (std::size_t j = 0; j < d; ++j) {
      out[k][j] = base[k][j];
      out[n + k][j] = base[k][d + j];
    }
    for (std::size_t i = 0; i < d; ++i) {
      auto& row = out[(2 + i) * n + k];
      for (std::size_t j = 0; j < d; ++j) row[j] = base[k][j];
      row[i] = base[k][d + i];
    }
  }
  return out;
}

void MorrisOptions::Validate() const {
  if (dims == 0) throw InputError("Morris: dims must be >= 1");
  if (trajectories == 0) throw InputError("Morris: trajectories must be >= 1");
  if (levels < 2 || levels % 2 != 0) {
    throw InputError("Morris: levels p must be even and >= 2, got " + std::to_string(levels));
  }
}

UnitDesign Morris(const MorrisOptions& o) {
  o.Validate();
  const std::size_t d = o.dims, p = o.levels;
  const std::size_t step = p / 2;  // Delta = step / (p - 1) = p / (2 (p - 1))
  const double grid = 1.0 / static_cast<double>(p - 1);
  Rng rng(Mix64(o.seed ^ 0x30e1cULL));
  UnitDesign out;
  out.reserve(o.trajectories * (d + 1));
  for (std::size_t t = 0; t < o.trajectories; ++t) {
    // Integer grid coordinates: base in 0..p-1-step, sign +-1 per factor.
    std::vector<std::size_t> level(d);
    std::vector<int> sign(d);
    for (std::size_t j = 0; j < d; ++j) {
      const std::size_t base = static_cast<std::size_t>(rng.Below(p - step));
      sign[j] = (rng.Next() >> 63) ? 1 : -1;
      level[j] = sign[j] > 0 ? base : base + step;
    }
    const std::vector<std::size_t> order = rng.Permutation(d);
    auto emit = [&] {
      std::vector<double> row(d);
      for (std::size_t j = 0; j < d; ++j) row[j] = static_cast<double>(level[j]) * grid;
      out.push_back(std::move(row));
    };
    emit();
    for (std::size_t k = 0; k < d; ++k) {
      const std::size_t j = order[k];
      level[j] = sign[j] > 0 ? level[j] + step : level[j] - step;
      emit();
    }
  }
  return out;
}

}  // namespace sprung::doe
