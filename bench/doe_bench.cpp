// doe_bench: prints figures of sprung_doe (never a timed test).
//   - maximin LHS: time and minimum distance vs the best of 10 random LHS
//   - Sobol' generation rate
//   - Sobol' indices of the Ishigami function against the analytic values
//   - runner throughput with fdatasync per row (1 thread and all threads)
// Usage: doe_bench [output folder, default /tmp/sprung_doe_bench]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "sprung/doe/factors.h"
#include "sprung/doe/runner.h"
#include "sprung/doe/samplers.h"
#include "sprung/doe/sensitivity.h"

using namespace sprung::doe;

namespace {
double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
double Ishigami(const std::vector<double>& u) {
  const double x1 = -M_PI + 2 * M_PI * u[0], x2 = -M_PI + 2 * M_PI * u[1],
               x3 = -M_PI + 2 * M_PI * u[2];
  return std::sin(x1) + 7 * std::sin(x2) * std::sin(x2) + 0.1 * std::pow(x3, 4) * std::sin(x1);
}
}  // namespace

int main(int argc, char** argv) {
  const std::filesystem::path dir = argc > 1 ? argv[1] : "/tmp/sprung_doe_bench";
  for (auto [n, d] :
       {std::pair<std::size_t, std::size_t>{20, 3}, {100, 5}, {200, 10}, {1000, 10}}) {
    LhsOptions o;
    o.runs = n;
    o.dims = d;
    const auto t0 = std::chrono::steady_clock::now();
    const auto levels = LatinHypercubeLevels(o);
    const double t = Seconds(t0);
    o.criterion = LhsOptions::Criterion::kRandom;
    std::uint64_t best = 0;
    for (std::uint64_t s = 1; s <= 10; ++s) {
      o.seed = s;
      best = std::max(best, MinSquaredDistance(LatinHypercubeLevels(o)));
    }
    std::printf(
        "maximin LHS n=%zu d=%zu: %.2f s, min squared distance %llu (best of 10 random %llu)\n", n,
        d, t, static_cast<unsigned long long>(MinSquaredDistance(levels)),
        static_cast<unsigned long long>(best));
  }
  {
    SobolOptions so;
    so.runs = 1 << 20;
    so.dims = 20;
    so.scramble = SobolOptions::Scramble::kLinearMatrixShift;
    const auto t0 = std::chrono::steady_clock::now();
    const auto pts = Sobol(so);
    std::printf("Sobol' 2^20 points x 20 dims (scrambled): %.2f s\n", Seconds(t0));
  }
  {
    SaltelliOptions so;
    so.dims = 3;
    so.base_runs = 1 << 14;
    const auto design = Saltelli(so);
    std::vector<double> y;
    for (const auto& r : design) y.push_back(Ishigami(r));
    const auto r = SobolIndicesFromSaltelli(3, y);
    const double s1[] = {0.3139, 0.4424, 0.0}, st[] = {0.5576, 0.4424, 0.2437};
    for (int i = 0; i < 3; ++i) {
      std::printf(
          "Ishigami N=2^14: S%d = %.4f [%.4f, %.4f] (exact %.4f), ST%d = %.4f [%.4f, %.4f] "
          "(exact %.4f)\n",
          i + 1, r.s1[i], r.s1_low[i], r.s1_high[i], s1[i], i + 1, r.st[i], r.st_low[i],
          r.st_high[i], st[i]);
    }
  }
  {
    Factor a;
    a.name = "a";
    a.key = "x.a";
    a.low = 0;
    a.high = 1;
    SobolOptions so;
    so.runs = 4096;
    so.dims = 1;
    const ValueDesign d = MapDesign({a}, Sobol(so));
    for (std::size_t threads : {std::size_t{1}, std::size_t{0}}) {
      std::filesystem::remove_all(dir);
      RunnerOptions o;
      o.table_path = dir / "bench.csv";
      o.response_names = {"y"};
      o.threads = threads;
      o.progress_to_stderr = false;
      const auto s = RunSweep(
          d,
          [](std::size_t, const std::vector<FactorValue>& v) {
            RunResult r;
            r.responses = {{"y", std::sin(v[0].value)}};
            return r;
          },
          o);
      std::printf(
          "runner, 4096 trivial runs, fdatasync per row, threads=%zu: %.2f s (%.0f rows/s)\n",
          threads, s.elapsed_s, 4096 / s.elapsed_s);
    }
  }
  return 0;
}
