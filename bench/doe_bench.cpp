// doe_bench: prints figures of sprung_doe (never a timed test).
//   - maximin LHS: time and minimum distance vs the best of 10 random LHS
//   - Sobol' generation rate
//   - Sobol' indices of the Ishigami function against the analytic values
//   - runner throughput with fdatasync per row (1 thread and all threads)
//   - the household case (no gap; with "gap" the gap responses too, as the
//     shipped study computes them): a random LHS over cases/household-r600a/
//     factors.csv, runs/s on 1 and 2 threads, parallel efficiency, and the
//     sweep overhead per run = time per run in the runner (1 thread) minus the
//     bare Simulate() time of the same runs (measured inside each run)
// Usage: doe_bench [output folder, default /tmp/sprung_doe_bench]
//                  [household runs, default 2000; 0 = skip]
//                  [skip-micro | default-only | goal-only | goal-split | build-only | runner-only |
//                   gap | gap-ratio | gap-runs | gap-setup | optimize-fd] [goal passes, default 7 (gap-ratio: passes, default 3);
//                   0 = none]
//   skip-micro: no micro benchmarks; default-only: also only the default
//   runner options (no fdatasync-per-row pass); goal-only: only the goal's
//   figure (GoalOverhead, one thread: also the callgrind measure of the
//   runner's instructions per run); goal-split: the GOAL's sweep timed part
//   by part (GoalSplit: where its overhead goes); build-only: only the split of
//   the model building (10 passes over the design, for a profiler);
//   runner-only: only the runner on canned results (10x the runs); gap: as
//   default-only, each run also computing its gap responses (pump side,
//   CaseStudy::RunModel), the "simulation" being Simulate() plus the gap;
//   gap-ratio: the same sweep with the gap responses and with --no-gap
//   (1 thread, best of the warm passes: the 4th argument passes, default 3,
//   i.e. two warm passes with the gap), setup included and not, and the ratio;
//   gap-runs: the runs of gap-ratio's sweep one by one, each split into its
//   simulation, recorded poses, ComputeGap (queries, field nodes sampled), responses;
//   gap-setup: the warm setup of the gap (meshes read, checked, context from
//   its disk cache) split by phase, user / system CPU and page faults, the
//   second argument = repetitions;
//   optimize-fd: the optimiser's finite-difference gradients (the second
//   argument = number of gradients) on 1 and 2 threads, parallel efficiency.
//   Without the gap, the household sweep ends with the goal's figure of
//   issue 16 (GoalOverhead: the sweep against the bare simulations, no
//   clock read per run), in that many passes.
#include <sys/resource.h>
#include <time.h>
#if defined(__x86_64__) || defined(__i386__)
#include <x86intrin.h>
#endif

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <iterator>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <thread>

#include <tbb/enumerable_thread_specific.h>

#include "sprung/optim/evaluator.h"
#include "sprung/study/optimize_problem.h"
#include "sprung/study/gap_eval.h"
#include "sprung/study/study.h"
#include "sprung/study/sweep_design.h"

#include "sprung/geometry/gap.h"

#include "sprung/case_loader.h"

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

double CpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

using sprung::study::ToKeyValues;

double ThreadCpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

// Minor page faults of the process so far (a first touch of a fresh page:
// about 10 us each on the virtual machines this runs on).
long MinorFaults() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return ru.ru_minflt;
}

// The split of CaseStudy::BuildWith over `design`'s runs (1 thread), CPU
// time (the wall time of each part scaled by the pass's CPU / wall ratio, so
// that time slices lost to other processes do not count), the fastest of
// `repeat` passes, ms per run: the full rebuild (CaseFile copy, key
// assignments resolving each key, BuildModel) and the study's plan (copy,
// key assignments with the keys resolved once into a working copy reused from
// run to run, ModelTemplate::Replay of the elements the factors feed), as
// CaseStudy::BuildWith(plan, values) does.
void BuildSplit(const sprung::study::CaseStudy& study, const ValueDesign& design, int repeat) {
  const sprung::study::BuildPlan plan = study.PlanBuild(design.keys);
  const sprung::study::BuildPlan typed = study.PlanBuild(design.keys, design.units);
  if (typed.patch) {
    // Best CPU (or wall, if smaller) ms per run over `repeat` passes of the
    // design through `patch` (values -> model or nullptr).
    const auto time_patch = [&](const auto& patch) {
      double best = 1e30;
      std::vector<double> numbers(design.keys.size());
      for (int pass = 0; pass < repeat; ++pass) {
        const double c0 = ThreadCpuSeconds();
        const auto p0 = std::chrono::steady_clock::now();
        std::size_t built = 0;
        for (const auto& values : design.rows) {
          for (std::size_t i = 0; i < values.size(); ++i) numbers[i] = values[i].value;
          built += patch(std::span<const double>{numbers.data(), values.size()}) != nullptr;
        }
        const double wall = Seconds(p0), cpu = ThreadCpuSeconds() - c0;
        if (built != design.size()) std::printf("  typed patch refused %zu runs\n", design.size() - built);
        best = std::min(best, 1e3 * std::min(wall, cpu) / static_cast<double>(design.size()));
      }
      return best;
    };
    // The typed patch (CaseStudy::PatchWith): no document, no factory.
    const double best = time_patch([&](std::span<const double> v) { return study.PatchWith(typed, v); });
    std::printf("  model building per run (1 thread, CPU, best of %d passes over the design), typed patch "
                "(%zu element parameters): %.4f ms\n",
                repeat, typed.patch->parameters.size(), best);
    // The same into one thread's run model (CaseStudy::PatchInto, as
    // study::SweepEvaluator since session 11): the copies written in place.
    sprung::PatchedModel run;
    const double best_into =
        time_patch([&](std::span<const double> v) { return study.PatchInto(typed, v, run); });
    std::printf("  the same into a thread's run model (CaseStudy::PatchInto, reused run after run): "
                "%.4f ms\n",
                best_into);
  }
  for (const bool planned : {false, true}) {
    double best[4] = {1e30, 1e30, 1e30, 1e30};
    for (int pass = 0; pass < repeat; ++pass) {
      double copy_s = 0, apply_s = 0, build_s = 0;
      const double c0 = ThreadCpuSeconds();
      const auto p0 = std::chrono::steady_clock::now();
      sprung::CaseFile reused = study.base();  // the plan's pooled working copy
      for (const auto& values : design.rows) {
        const auto t0 = std::chrono::steady_clock::now();
        std::optional<sprung::CaseFile> fresh;
        if (!planned) fresh.emplace(study.base());
        sprung::CaseFile& copy = planned ? reused : *fresh;
        const auto t1 = std::chrono::steady_clock::now();
        const auto kv = ToKeyValues(design, values);
        if (planned) {
          for (std::size_t i = 0; i < kv.size(); ++i)
            sprung::SetCaseKey(copy, plan.keys[i], kv[i].value, kv[i].unit);
        } else {
          for (const auto& v : kv) sprung::study::ApplyKeyValue(copy, v);
        }
        const auto t2 = std::chrono::steady_clock::now();
        std::shared_ptr<const sprung::Model> model;
        if (planned && !plan.rebuild_all) {
          // As CaseStudy::BuildWith: the factories replayed, else rebuilt from the document.
          model = study.model_template().Replay(copy, plan.elements, plan.reads);
          if (!model) model = study.model_template().Rebuild(copy, plan.elements);
        } else {
          model = sprung::BuildModel(copy);
        }
        const auto t3 = std::chrono::steady_clock::now();
        copy_s += std::chrono::duration<double>(t1 - t0).count();
        apply_s += std::chrono::duration<double>(t2 - t1).count();
        build_s += std::chrono::duration<double>(t3 - t2).count();
      }
      const double wall = Seconds(p0), cpu = ThreadCpuSeconds() - c0;
      const double k = 1e3 / static_cast<double>(design.size()) * std::min(1.0, cpu / wall);
      const double parts[4] = {k * copy_s, k * apply_s, k * build_s, k * (copy_s + apply_s + build_s)};
      if (parts[3] < best[3]) std::copy(parts, parts + 4, best);
    }
    if (!planned)
      std::printf("  model building per run (1 thread, CPU, best of %d passes over the design), full rebuild: "
                  "CaseFile copy %.4f ms, key assignments %.4f ms, BuildModel %.4f ms, total %.4f ms\n",
                  repeat, best[0], best[1], best[2], best[3]);
    else
      std::printf("    with the study's plan (%s): CaseFile copy %.4f ms (a pooled copy reused), key "
                  "assignments (resolved once) %.4f ms, %s %.4f ms, total %.4f ms\n",
                  plan.rebuild_all ? "full rebuild" : (std::to_string(plan.elements.size()) +
                                                       " elements rebuilt").c_str(),
                  best[0], best[1], plan.rebuild_all ? "BuildModel" : "ModelTemplate::Replay", best[2],
                  best[3]);
  }
}

// The runner's options of the household sweeps here: the table in `dir`,
// the study's responses, no progress lines.
RunnerOptions HouseholdRunnerOptions(const std::filesystem::path& dir,
                                     const sprung::study::CaseStudy& study, std::size_t threads) {
  std::filesystem::remove_all(dir);
  RunnerOptions o;
  o.table_path = dir / "household.csv";
  o.response_names = study.response_names();
  o.threads = threads;
  o.progress_to_stderr = false;
  return o;
}

// The runner alone (`runner-only`; warm, no simulation between rows): a
// callback that returns the base run's 87 response values, as the sweep's
// rows carry them (RunResult::values), over a design 10x as long; CPU per row, with the default
// durability (one write() per row, fdatasync every 1 s) and without fdatasync.
void RunnerAlone(const std::filesystem::path& dir, const sprung::study::CaseStudy& study,
                 const std::vector<Factor>& factors, const LhsOptions& lo, std::size_t runs) {
  const RunResult canned{"ok", "", {}, study.ResponseNumbers(study.baseline())};
  LhsOptions lo10 = lo;
  lo10.runs = 10 * runs;
  const ValueDesign long_design = MapDesign(factors, LatinHypercube(lo10));
  for (const bool sync : {true, false}) {
    RunnerOptions o = HouseholdRunnerOptions(dir, study, 1);
    o.sync = sync;
    const double c0 = CpuSeconds();
    const RunSummary s = RunSweep(
        long_design, [&](std::size_t, const std::vector<FactorValue>&) { return canned; }, o);
    const double cpu = CpuSeconds() - c0;
    std::printf("  runner alone (canned results, %zu rows, 1 thread, %s): %.4f ms CPU per row (%.4f ms wall)\n",
                long_design.size(), sync ? "default: write() per row, fdatasync every 1 s" : "sync off",
                1e3 * cpu / static_cast<double>(long_design.size()),
                1e3 * s.elapsed_s / static_cast<double>(long_design.size()));
  }
}

// The LHS of the household sweeps (HouseholdSweep, gap-ratio, gap-runs):
// random, seed 1, `runs` runs over `dims` factors.
LhsOptions HouseholdLhs(std::size_t dims, std::size_t runs) {
  LhsOptions lo;
  lo.runs = runs;
  lo.dims = dims;
  lo.seed = 1;
  lo.criterion = LhsOptions::Criterion::kRandom;
  return lo;
}

// The goal's figure of issue 16 (the runner's overhead per run at most 1 %
// of the bare simulation), with no clock read per run: the sweep exactly as
// `sprung sweep --no-gap` runs it (study::SweepEvaluator into RunSweep, 1
// thread, default runner options, its setup and final table included), and
// interleaved with it, every kChunk runs, the bare Simulate() calls of the
// next kChunk runs' models (built beforehand, outside the timing, as the
// evaluator builds them; the same SimulationOptions as the evaluator's,
// CaseStudy::sweep_options(); each result freed as the loop goes), timed by
// two reads of the process's CPU clock per chunk. The sweep's CPU time is
// the whole RunSweep call's minus those bare chunks, so that the host's
// speed drifting over seconds does not tilt one side (the two alternate
// every ~0.1 s). overhead per run = (sweep - bare) / runs of a pass;
// `passes` passes, median and range.
void GoalOverhead(const std::filesystem::path& dir, const sprung::study::CaseStudy& study,
                  const ValueDesign& design, int passes) {
  constexpr std::size_t kChunk = 20;
  const EvaluateFn sweep = sprung::study::SweepEvaluator(study, design);
  const sprung::study::BuildPlan plan = sprung::study::PlanDesign(study, design);
  std::vector<std::shared_ptr<const sprung::Model>> models;
  for (const auto& values : design.rows)
    models.push_back(sprung::study::BuildRunModel(study, plan, design, values));
  const sprung::SimulationOptions& sim = study.sweep_options();
  const double n = static_cast<double>(design.size());
  std::vector<double> overhead_ms, percent;
  double bare_min = 1e30, bare_max = 0.0;
  std::size_t ok = 0, bare_failed = 0;
  // System (kernel) CPU time of a pass (getrusage: the sweep's write(),
  // fdatasync, the final table's copy and fsync, page faults; the bare
  // simulations make no system calls but the two clock reads a chunk).
  const auto usage = [] {
    rusage u;
    getrusage(RUSAGE_SELF, &u);
    return u;
  };
  const auto system_s = [](const rusage& u) {
    return static_cast<double>(u.ru_stime.tv_sec) + 1e-6 * static_cast<double>(u.ru_stime.tv_usec);
  };
  for (int k = 0; k < passes; ++k) {
    double bare_s = 0.0;
    std::size_t calls = 0, next = 0;
    const EvaluateFn interleaved = [&](std::size_t id, const std::vector<FactorValue>& values) {
      if (calls++ % kChunk == 0) {
        const double c0 = CpuSeconds();
        for (const std::size_t end = std::min(next + kChunk, models.size()); next < end; ++next)
          bare_failed += sprung::Simulate(*models[next], sim).ok ? 0 : 1;
        bare_s += CpuSeconds() - c0;
      }
      return sweep(id, values);
    };
    const RunnerOptions o = HouseholdRunnerOptions(dir, study, 1);
    const rusage u0 = usage();
    const double c0 = CpuSeconds();
    ok = RunSweep(design, interleaved, o).ok;
    const double sweep_s = CpuSeconds() - c0 - bare_s;
    const rusage u1 = usage();
    const double sys_s = system_s(u1) - system_s(u0);
    overhead_ms.push_back(1e3 * (sweep_s - bare_s) / n);
    percent.push_back(100.0 * (sweep_s - bare_s) / bare_s);
    bare_min = std::min(bare_min, 1e3 * bare_s / n);
    bare_max = std::max(bare_max, 1e3 * bare_s / n);
    std::printf("    pass %d: sweep %.4f ms CPU per run, bare Simulate() %.4f ms, overhead %.4f ms = %.2f %% "
                "(the pass, sweep and bare: system time %.4f ms per run, %ld page faults, %ld waits, "
                "%ld preemptions)\n",
                k + 1, 1e3 * sweep_s / n, 1e3 * bare_s / n, overhead_ms.back(), percent.back(),
                1e3 * sys_s / n, u1.ru_minflt - u0.ru_minflt + u1.ru_majflt - u0.ru_majflt,
                u1.ru_nvcsw - u0.ru_nvcsw, u1.ru_nivcsw - u0.ru_nivcsw);
    std::fflush(stdout);
  }
  const auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const std::size_t m = v.size() / 2;
    return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
  };
  // The mean of the passes without the lowest and the highest (with 3 or
  // more passes): a second robust figure next to the median.
  const auto trimmed_mean = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const std::size_t cut = v.size() >= 3 ? 1 : 0;
    double sum = 0.0;
    for (std::size_t i = cut; i + cut < v.size(); ++i) sum += v[i];
    return sum / static_cast<double>(v.size() - 2 * cut);
  };
  std::printf("  GOAL (issue 16: runner overhead <= 1 %% of the bare simulation): %zu-run sweep through "
              "study::SweepEvaluator and RunSweep (1 thread, default options, %zu ok) against the bare "
              "Simulate() of the same models (%zu failed), interleaved every %zu runs, no clock read per run, "
              "%d passes: overhead per run %.4f ms CPU = %.2f %% of the bare simulation (%.3f-%.3f ms) "
              "(median; range %.4f to %.4f ms = %.2f to %.2f %%; mean without the lowest and highest pass "
              "%.2f %%)\n",
              design.size(), ok, bare_failed, kChunk, passes, median(overhead_ms), median(percent), bare_min,
              bare_max, *std::min_element(overhead_ms.begin(), overhead_ms.end()),
              *std::max_element(overhead_ms.begin(), overhead_ms.end()),
              *std::min_element(percent.begin(), percent.end()),
              *std::max_element(percent.begin(), percent.end()), trimmed_mean(percent));
  std::fflush(stdout);
}

// The time-stamp counter (x86: rdtsc, ~25 cycles, no system call; else
// the steady clock), for GoalSplit's per-run spans.
std::uint64_t GoalSplitTicks() {
#if defined(__x86_64__) || defined(__i386__)
  return __rdtsc();
#else
  return static_cast<std::uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count());
#endif
}

// Where the GOAL line's overhead goes (`goal-split`): the GOAL's interleaved
// sweep (1 thread, default runner options, bare chunks of the same models
// every kChunk runs), but with its own copy of study::SweepEvaluator
// (BuildRunModel + RunValues, the same calls) timed part by part with the
// time-stamp counter (GoalSplitTicks: no system call; a thread-CPU clock
// read is one, 1-15 us on this VM, cold after a simulation, too coarse per
// run). Time stamps are wall time (a preemption lands in the span it falls
// in), so the figures are medians over the runs: the bare Simulate(), the
// same model's Simulate() inside the sweep and the median of each run's
// difference (is the simulation itself slower inside the runner, its
// caches evicted by the runner's work?), the model's build, the freeing
// of the result and the model, and the runner's own span between two
// evaluations (its median: the per-run part; the spans over 20x the
// median, the batches formatted and written every ~0.1 s and the
// fdatasyncs every ~1 s, counted apart with their wall time, waits
// included).
void GoalSplit(const std::filesystem::path& dir, const sprung::study::CaseStudy& study,
               const ValueDesign& design, int passes) {
  constexpr std::size_t kChunk = 20;
  const sprung::study::BuildPlan plan = sprung::study::PlanDesign(study, design);
  std::vector<std::shared_ptr<const sprung::Model>> models;
  for (const auto& values : design.rows)
    models.push_back(sprung::study::BuildRunModel(study, plan, design, values));
  const sprung::SimulationOptions& sim = study.sweep_options();
  const std::size_t n = design.size();
  const auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const std::size_t m = v.size() / 2;
    return v.empty() ? 0.0 : v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
  };
  for (int k = 0; k < passes; ++k) {
    // Ticks per position in the design: bare Simulate, the sweep's build,
    // its Simulate, freeing result and model; per gap between two
    // evaluations.
    std::vector<double> bare(n, 0.0), build(n, 0.0), simulate(n, 0.0), freeing(n, 0.0), between;
    between.reserve(n);
    std::size_t calls = 0, next = 0, bare_failed = 0;
    std::uint64_t last_return = 0;
    sprung::study::RunModelSlot slot;  // the thread's run model, as study::SweepEvaluator's
    const EvaluateFn evaluate = [&](std::size_t, const std::vector<FactorValue>& values) {
      const std::uint64_t entry = GoalSplitTicks();
      if (last_return != 0) between.push_back(static_cast<double>(entry - last_return));
      if (calls++ % kChunk == 0) {
        for (const std::size_t end = std::min(next + kChunk, models.size()); next < end; ++next) {
          const std::uint64_t t0 = GoalSplitTicks();
          bare_failed += sprung::Simulate(*models[next], sim).ok ? 0 : 1;
          bare[next] = static_cast<double>(GoalSplitTicks() - t0);
        }
      }
      const std::size_t p = calls - 1;  // one thread: the design's order
      RunResult rr;
      std::uint64_t t0, t1, t2;
      {
        t0 = GoalSplitTicks();
        const sprung::Model& model = sprung::study::BuildRunModel(study, plan, design, values, slot);
        t1 = GoalSplitTicks();
        sprung::SimulationResult r = study.RunValues(model);
        t2 = GoalSplitTicks();
        rr.status = r.ok ? "ok" : "failed";
        rr.message = std::move(r.message);
        rr.values = std::move(r.response_values);
      }
      const std::uint64_t t3 = GoalSplitTicks();
      build[p] = static_cast<double>(t1 - t0);
      simulate[p] = static_cast<double>(t2 - t1);
      freeing[p] = static_cast<double>(t3 - t2);
      last_return = GoalSplitTicks();
      return rr;
    };
    const RunnerOptions o = HouseholdRunnerOptions(dir, study, 1);
    const auto w0 = std::chrono::steady_clock::now();
    const std::uint64_t s0 = GoalSplitTicks();
    const RunSummary summary = RunSweep(design, evaluate, o);
    const double us_per_tick = 1e6 * Seconds(w0) / static_cast<double>(GoalSplitTicks() - s0);
    std::vector<double> diff(n);
    for (std::size_t i = 0; i < n; ++i) diff[i] = simulate[i] - bare[i];
    const double between_med = median(between);
    double long_sum = 0.0;
    std::size_t long_spans = 0;
    for (double b : between)
      if (b > 20.0 * between_med) {
        long_sum += b;
        ++long_spans;
      }
    const double bare_med = median(bare);
    std::printf("    split pass %d (%zu ok, %zu bare failed), us per run, medians of wall time: bare "
                "Simulate() %.1f, in the sweep %.1f, the same model's difference %+.2f = %+.3f %%; build "
                "%.2f, freeing %.2f, runner between two runs %.2f; per-run parts together %.2f = %.3f %%; "
                "%zu spans over 20x the median (batches, fdatasyncs): %.2f per run (wall, waits included)\n",
                k + 1, summary.ok, bare_failed, us_per_tick * bare_med, us_per_tick * median(simulate),
                us_per_tick * median(diff), 100.0 * median(diff) / bare_med, us_per_tick * median(build),
                us_per_tick * median(freeing), us_per_tick * between_med,
                us_per_tick * (median(build) + median(freeing) + between_med),
                100.0 * (median(build) + median(freeing) + between_med) / bare_med, long_spans,
                us_per_tick * long_sum / static_cast<double>(n));
    std::fflush(stdout);
  }
}

// The household sweep benchmark (issue 5): same evaluation as `sprung sweep`.
// `build_only`: only the model-building split, repeated (for a profiler).
// `default_only`: only the runner with the default options (1 and 2 threads).
void HouseholdSweep(const std::filesystem::path& dir, std::size_t runs, bool with_gap, bool build_only,
                    bool default_only, bool runner_only = false, int goal_passes = 7,
                    bool goal_only = false, bool goal_split = false) {
  namespace fs = std::filesystem;
  const fs::path case_dir = fs::path(SPRUNG_SOURCE_DIR) / "cases/household-r600a";
  const sprung::study::CaseStudy study(case_dir, with_gap);
  const std::vector<Factor> factors = ReadFactorSheet(case_dir / "factors.csv");
  const LhsOptions lo = HouseholdLhs(factors.size(), runs);
  const ValueDesign design = MapDesign(factors, LatinHypercube(lo));
  std::printf("household-r600a LHS, %zu runs, %zu factors, %s:\n", runs, factors.size(),
              with_gap ? "with the gap responses (Simulate() below = Simulate() + gap, CaseStudy::RunModel)"
                       : "no gap");
  if (build_only) {
    BuildSplit(study, design, 10);
    return;
  }
  if (runner_only) {
    RunnerAlone(dir, study, factors, lo, runs);
    return;
  }
  if (goal_only) {
    GoalOverhead(dir, study, design, std::max(goal_passes, 1));
    return;
  }
  if (goal_split) {
    GoalSplit(dir, study, design, std::max(goal_passes, 1));
    return;
  }
  BuildSplit(study, design, 3);

  // The evaluation of `sprung sweep` (CaseStudy::Run without gap = BuildWith
  // + Simulate), with the bare Simulate() time of each run measured inside
  // the same run (thread CPU time and wall time), so that the overhead
  // (runner time per run - bare simulation time of the same runs) is not
  // blurred by the load drifting between two separate passes.
  struct Acc {
    std::mutex m;
    double sim_wall = 0, sim_cpu = 0, build_wall = 0, build_cpu = 0, post_wall = 0, post_cpu = 0;
  };
  auto thread_cpu = [] {
    timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
  };
  // What the instrumentation itself costs per run (four thread-CPU clock
  // reads, a system call on some VMs, and four steady-clock reads), measured
  // warm in a loop: it lands in the runner's share below, and `sprung sweep`
  // does not pay it.
  double clocks_cpu_ms = 0.0;
  {
    const int n = 4000;
    const double t0 = CpuSeconds();
    double sink = 0.0;
    for (int i = 0; i < n; ++i)
      sink += thread_cpu() + static_cast<double>(std::chrono::steady_clock::now().time_since_epoch().count());
    clocks_cpu_ms = 4.0 * 1e3 * (CpuSeconds() - t0) / n;
    if (sink == 0.0) std::printf(" ");
  }
  Acc acc;
  // As study::SweepEvaluator: the factors' plan found once for the design
  // (with the typed patch for the design's units).
  const sprung::study::BuildPlan plan = sprung::study::PlanDesign(study, design);
  std::printf("  run models: %s\n",
              plan.patch ? "typed patch of the elements (BuildPlan::patch)"
                         : ("through the document (" + plan.patch_why + ")").c_str());
  // Each thread's run model, as study::SweepEvaluator keeps it.
  tbb::enumerable_thread_specific<sprung::study::RunModelSlot> slots;
  const EvaluateFn evaluate = [&](std::size_t, const std::vector<FactorValue>& values) {
    RunResult rr;
    std::chrono::steady_clock::time_point w0, w1, w2;
    double c0, c1, c2;
    {
      w0 = std::chrono::steady_clock::now();
      c0 = thread_cpu();
      const sprung::Model& model =
          sprung::study::BuildRunModel(study, plan, design, values, slots.local());
      w1 = std::chrono::steady_clock::now();
      c1 = thread_cpu();
      sprung::SimulationResult r = study.RunValues(model);  // as study::SweepEvaluator
      c2 = thread_cpu();
      w2 = std::chrono::steady_clock::now();
      rr.status = r.ok ? "ok" : "failed";
      rr.message = r.message;
      rr.values = std::move(r.response_values);
    }  // the result and the model are freed here (counted as "post")
    const double c3 = thread_cpu();
    const auto w3 = std::chrono::steady_clock::now();
    {
      std::lock_guard<std::mutex> lock(acc.m);
      acc.build_wall += std::chrono::duration<double>(w1 - w0).count();
      acc.build_cpu += c1 - c0;
      acc.sim_wall += std::chrono::duration<double>(w2 - w1).count();
      acc.sim_cpu += c2 - c1;
      acc.post_wall += std::chrono::duration<double>(w3 - w2).count();
      acc.post_cpu += c3 - c2;
    }
    return rr;
  };
  double rate[3] = {0, 0, 0};
  struct Config {
    std::size_t threads;
    double sync_interval_s;
    const char* what;
  };
  for (const Config& c : {Config{1, 0.0, "fdatasync every row (old default)"},
                          Config{1, 1.0, "fdatasync every 1 s (default)"},
                          Config{2, 1.0, "fdatasync every 1 s (default)"}}) {
    if (default_only && c.sync_interval_s == 0) continue;
    RunnerOptions o = HouseholdRunnerOptions(dir, study, c.threads);
    o.sync_interval_s = c.sync_interval_s;
    acc.sim_wall = acc.sim_cpu = acc.build_wall = acc.build_cpu = acc.post_wall = acc.post_cpu = 0;
    const double c0 = CpuSeconds();
    const RunSummary s = RunSweep(design, evaluate, o);
    const double cpu = CpuSeconds() - c0;
    if (c.sync_interval_s > 0) rate[c.threads] = runs / s.elapsed_s;
    std::printf("  runner, %zu thread(s), %s: %.3f s wall, %.3f s CPU (%.3f ms CPU per run, of which "
                "Simulate() %.3f ms), %.1f runs/s, %zu ok, %zu failed\n",
                c.threads, c.what, s.elapsed_s, cpu, 1e3 * cpu / runs, 1e3 * acc.sim_cpu / runs,
                runs / s.elapsed_s, s.ok, s.failed);
    if (c.threads == 1) {
      const double n = static_cast<double>(runs);
      const double run_wall = 1e3 * s.elapsed_s / n, run_cpu = 1e3 * cpu / n;
      const double sim_wall = 1e3 * acc.sim_wall / n, sim_cpu = 1e3 * acc.sim_cpu / n;
      const double build_wall = 1e3 * acc.build_wall / n, build_cpu = 1e3 * acc.build_cpu / n;
      const double post_wall = 1e3 * acc.post_wall / n, post_cpu = 1e3 * acc.post_cpu / n;
      std::printf("    per run: runner %.3f ms wall / %.3f ms CPU, bare Simulate() %.3f ms wall / %.3f ms "
                  "CPU\n",
                  run_wall, run_cpu, sim_wall, sim_cpu);
      std::printf("    sweep overhead per run: %.3f ms wall = %.2f %% of the simulation, %.3f ms CPU = %.2f %%\n",
                  run_wall - sim_wall, 100.0 * (run_wall - sim_wall) / sim_wall, run_cpu - sim_cpu,
                  100.0 * (run_cpu - sim_cpu) / sim_cpu);
      std::printf("      of which model building (CaseStudy::BuildWith) %.3f ms wall / %.3f ms CPU, "
                  "responses and freeing the result and the model %.3f / %.3f ms, "
                  "runner (scheduling, row formatting and writing, progress, final table) %.3f / %.3f ms\n",
                  build_wall, build_cpu, post_wall, post_cpu,
                  run_wall - sim_wall - build_wall - post_wall, run_cpu - sim_cpu - build_cpu - post_cpu);
      std::printf("      the benchmark's own clock reads (4 thread-CPU + 4 steady-clock per run, warm loop) "
                  "%.4f ms CPU of the runner's share; without them the overhead is %.3f ms CPU = %.2f %%\n",
                  clocks_cpu_ms, run_cpu - sim_cpu - clocks_cpu_ms,
                  100.0 * (run_cpu - sim_cpu - clocks_cpu_ms) / sim_cpu);
    }
  }
  std::printf("  parallel efficiency on 2 threads: %.1f %% (rate(2) / (2 rate(1)))\n",
              100.0 * rate[2] / (2.0 * rate[1]));
  std::fflush(stdout);
  if (!with_gap && goal_passes > 0) GoalOverhead(dir, study, design, goal_passes);
}

// Issue 15: the same household sweep (1 thread, default runner options) with
// the gap responses and without (`sprung sweep` and `sprung sweep --no-gap`),
// setup included (CaseStudy: case, meshes and their checks, gap context,
// base run) and without; prints the two costs and their ratio.
void GapRatio(const std::filesystem::path& dir, std::size_t runs, int passes) {
  namespace fs = std::filesystem;
  const fs::path case_dir = fs::path(SPRUNG_SOURCE_DIR) / "cases/household-r600a";
  const std::vector<Factor> factors = ReadFactorSheet(case_dir / "factors.csv");
  const ValueDesign design = MapDesign(factors, LatinHypercube(HouseholdLhs(factors.size(), runs)));
  double total[2] = {0, 0}, sweep[2] = {0, 0}, wall[2] = {0, 0};
  // The disk caches (the parsed meshes of ReadMeshCached, the validated-mesh
  // records of RequireValid and the gap context's products, gap.h) in a
  // folder of this benchmark, empty at the
  // start: pass 0 is a first run of these meshes (cold: the checks run, the
  // context computes its reference gaps and samples its field, and both are
  // recorded), passes 1 .. passes - 1 a repeated sweep (warm: the records are
  // found, the field holds every node this design's runs need). The cold
  // pass is printed on its own; the best of the warm passes enters the
  // figures. The host switches between a fast and a slow state within
  // seconds (session 12: the bare simulation 1.8 or 2.5 ms, in the same
  // process), so with the default 3 passes the two sweeps of a ratio can be
  // timed in different states; more passes make both bests the fast
  // state's.
  // After them: the checks cached but the context not (its folder emptied:
  // what a repeated sweep cost before the context's cache), and a new design
  // on the same meshes (the context cached by another design's sweep).
  const fs::path cache = dir.string() + ".mesh-cache";
  fs::remove_all(cache);
  ::setenv("SPRUNG_CACHE_DIR", cache.c_str(), 1);
  struct Cost {
    double total = 0.0, setup = 0.0, sweep = 0.0, end = 0.0, wall = 0.0;  // s; end: the study's destruction
    std::size_t ok = 0;
    long setup_faults = 0, sweep_faults = 0;  // minor page faults
  };
  const auto run_sweep = [&](bool with_gap, const ValueDesign& d) {
    Cost c;
    const double c0 = CpuSeconds();
    const long pf0 = MinorFaults();
    const auto w0 = std::chrono::steady_clock::now();
    auto study = std::make_unique<const sprung::study::CaseStudy>(case_dir, with_gap);
    const double c1 = CpuSeconds();
    const long pf1 = MinorFaults();
    const EvaluateFn evaluate = [&](std::size_t, const std::vector<FactorValue>& values) {
      RunResult rr;
      const sprung::SimulationResult r = study->Run(ToKeyValues(d, values), study->options());
      rr.status = r.ok ? "ok" : "failed";
      rr.message = r.message;
      rr.responses = study->ResponseValues(r);
      return rr;
    };
    const RunSummary rs = RunSweep(d, evaluate, HouseholdRunnerOptions(dir, *study, 1));
    const double c2 = CpuSeconds();
    c.setup_faults = pf1 - pf0;
    c.sweep_faults = MinorFaults() - pf1;
    study.reset();  // with the gap, the context writes its field's new nodes to the cache
    const double c3 = CpuSeconds();
    c.total = c3 - c0;
    c.setup = c1 - c0;
    c.sweep = c2 - c1;
    c.end = c3 - c2;
    c.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
    c.ok = rs.ok;
    return c;
  };
  double cold_total = 0.0;
  for (int pass = 0; pass < passes; ++pass) {
    for (const bool with_gap : {false, true}) {
      const Cost c = run_sweep(with_gap, design);
      // Best of the passes (the machine is shared); with the gap, the warm
      // passes only (the cold one is printed apart).
      if (with_gap && pass == 0) {
        cold_total = c.total;
        std::printf("  %zu-run household sweep, 1 thread, with the gap responses, first run of the meshes "
                    "(nothing cached: parsed meshes, mesh checks, gap context): %.3f s CPU with setup (setup %.3f s, end "
                    "%.4f s), sweep alone %.3f s = %.2f ms per run\n",
                    runs, c.total, c.setup, c.end, c.sweep, 1e3 * c.sweep / runs);
        continue;
      }
      const bool first = with_gap ? pass == 1 : pass == 0;
      if (first || c.total < total[with_gap]) total[with_gap] = c.total;
      if (first || c.sweep < sweep[with_gap]) sweep[with_gap] = c.sweep;
      if (first || c.wall < wall[with_gap]) wall[with_gap] = c.wall;
      if (pass == passes - 1)
        std::printf("  %zu-run household sweep, 1 thread, %s: %.3f s CPU with setup (%.3f s wall), sweep alone "
                    "%.3f s CPU = %.2f ms per run, %zu ok (this pass: setup %.4f s with %ld page faults, %.0f "
                    "faults per run, end %.4f s)\n",
                    runs, with_gap ? "with the gap responses, repeated (checks and context cached)" : "--no-gap",
                    total[with_gap], wall[with_gap], sweep[with_gap], 1e3 * sweep[with_gap] / runs, c.ok, c.setup,
                    c.setup_faults, static_cast<double>(c.sweep_faults) / static_cast<double>(runs), c.end);
    }
  }
  double ctx_cold_total = 0.0, other_total = 0.0;
  {
    fs::remove_all(cache / "gap-context");
    const Cost c = run_sweep(true, design);
    ctx_cold_total = c.total;
    std::printf("  %zu-run household sweep, 1 thread, with the gap responses, mesh checks (and since session 10 "
                "the parsed meshes) cached, gap context NOT cached (its folder emptied; as a repeated sweep before "
                "session 9): %.3f s CPU with setup "
                "(setup %.3f s), sweep alone %.2f ms per run\n",
                runs, c.total, c.setup, 1e3 * c.sweep / runs);
  }
  {
    // A new design on the same meshes: the context's cache written by the
    // sweep of another LHS (seed 2) of the same factors.
    fs::remove_all(cache / "gap-context");
    LhsOptions lo = HouseholdLhs(factors.size(), runs);
    lo.seed = 2;
    run_sweep(true, MapDesign(factors, LatinHypercube(lo)));
    const Cost c = run_sweep(true, design);
    other_total = c.total;
    std::printf("  %zu-run household sweep, 1 thread, with the gap responses, checks cached, gap context "
                "cached by the sweep of another design (LHS seed 2): %.3f s CPU with setup (setup %.3f s, "
                "end %.4f s), sweep alone %.2f ms per run\n",
                runs, c.total, c.setup, c.end, 1e3 * c.sweep / runs);
  }
  {
    // Where the setup of the gap goes: the case's meshes (read, checked:
    // closed, oriented, self-intersections, pump inside the shell) and the
    // gap context, as CaseStudy builds them (the inside check from the
    // context), and the inside check on its own (mesh.h, own distance
    // structure and CGAL's surface test) for comparison.
    const sprung::CaseFile file = sprung::CaseFile::Load(case_dir / "case.toml");
    const double c0 = CpuSeconds();
    std::shared_ptr<const sprung::geometry::GapContext> ctx;
    const auto meshes = sprung::study::LoadCaseMeshes(file, &ctx);
    const double c1 = CpuSeconds();
    const auto m0 = sprung::geometry::ReadMesh(meshes->pump_path, 1e-3);
    const auto m1 = sprung::geometry::ReadMesh(meshes->shell_path, 1e-3);
    const double c2a = CpuSeconds();
    bool hit0 = false, hit1 = false;
    const auto r0 = sprung::geometry::ReadMeshCached(meshes->pump_path, 1e-3, sprung::geometry::MeshReadCacheDir(), &hit0);
    const auto r1 = sprung::geometry::ReadMeshCached(meshes->shell_path, 1e-3, sprung::geometry::MeshReadCacheDir(), &hit1);
    const double c2 = CpuSeconds();
    sprung::geometry::RequireValid(meshes->pump, "pump", /*allow_component_overlap=*/true);
    sprung::geometry::RequireValid(meshes->shell, "shell");
    const double c2b = CpuSeconds();
    ::setenv("SPRUNG_CACHE_DIR", "off", 1);  // the checks themselves
    sprung::geometry::RequireValid(meshes->pump, "pump", /*allow_component_overlap=*/true);
    sprung::geometry::RequireValid(meshes->shell, "shell");
    ::setenv("SPRUNG_CACHE_DIR", cache.c_str(), 1);
    const double c3 = CpuSeconds();
    const sprung::geometry::GapContext ctx2(meshes->pump, meshes->shell, /*shell_side=*/false);
    const double c4 = CpuSeconds();
    sprung::geometry::RequirePumpInsideShell(ctx2, "pump", "shell");
    const double c5 = CpuSeconds();
    sprung::geometry::RequirePumpInsideShell(meshes->pump, "pump", meshes->shell, "shell");
    const double c6 = CpuSeconds();
    double c7 = 0.0;
    long long restored = 0;
    bool hierarchy = false;
    {
      const double c6b = CpuSeconds();
      const sprung::geometry::GapContext ctx3(meshes->pump, meshes->shell, /*shell_side=*/false,
                                              sprung::geometry::GapCacheDir());
      c7 = CpuSeconds() - c6b;
      restored = ctx3.field_stats().restored;
      hierarchy = ctx3.cache_stats().shell_hierarchy;
    }
    std::printf("  setup of the gap: meshes read, checked, context %.3f s CPU (of which, measured again: "
                "reading %.4f s (%.4f s from the parsed-mesh cache%s), validity checks %.4f s from the cache "
                "(%.3f s without it), gap context %.3f s (%.4f s from its cache: reference gaps, %s and %lld "
                "field nodes read), pump inside the shell from the context %.4f s; inside check on its own "
                "%.3f s)\n",
                c1 - c0, c2a - c1, c2 - c2a, hit0 && hit1 ? "" : ", NOT found", c2b - c2, c3 - c2b, c4 - c3, c7,
                hierarchy ? "the shell's hierarchy" : "hierarchy NOT", restored, c5 - c4, c6 - c5);
    std::fflush(stdout);
    (void)m0;
    (void)m1;
    (void)r0;
    (void)r1;
  }
  std::printf("  gap / no-gap: repeated sweep %.2fx with setup (%.2fx wall), %.2fx sweep alone; first run of "
              "the meshes (nothing cached) %.2fx; checks cached, context not %.2fx; context cached by another "
              "design %.2fx (with setup; target <= 2)\n",
              total[1] / total[0], wall[1] / wall[0], sweep[1] / sweep[0], cold_total / total[0],
              ctx_cold_total / total[0], other_total / total[0]);
  std::fflush(stdout);
}

// Issue 15: where the gap of a sweep run goes. The runs of the 16-run
// household sweep of gap-ratio, one after the other on one thread, each
// split as CaseStudy::RunModel spends it: the simulation without and with
// the recorded poses, the pose conversion, ComputeGap (study mode, from a
// context of the study's meshes whose field the base run sampled) with its
// exact queries and the field nodes it sampled, and the responses.
void GapRuns(std::size_t runs) {
  namespace fs = std::filesystem;
  namespace geo = sprung::geometry;
  const fs::path case_dir = fs::path(SPRUNG_SOURCE_DIR) / "cases/household-r600a";
  const std::vector<Factor> factors = ReadFactorSheet(case_dir / "factors.csv");
  const ValueDesign design = MapDesign(factors, LatinHypercube(HouseholdLhs(factors.size(), runs)));
  const sprung::study::CaseStudy study(case_dir, /*with_gap=*/false);
  const sprung::CaseFile file = sprung::CaseFile::Load(case_dir / "case.toml");
  std::shared_ptr<const geo::GapContext> ctx;
  const auto meshes = sprung::study::LoadCaseMeshes(file, &ctx);
  geo::GapOptions go;
  go.shell_side = false;
  go.tolerance_m = 1e-5;
  go.all_vertices = false;
  go.regions = false;  // as CaseStudy::RunModel
  // The context as a study builds it, with the disk cache of
  // SPRUNG_CACHE_DIR (gap.h; `SPRUNG_CACHE_DIR=off` for a cold context).
  std::printf("  gap context: reference gaps %s, shell hierarchy %s, %lld field nodes read from the cache (%s)\n",
              ctx->cache_stats().pump_reference ? "read from the cache" : "computed",
              ctx->cache_stats().shell_hierarchy ? "read from the cache" : "built", ctx->field_stats().restored,
              geo::GapCacheDir().empty() ? "no cache" : geo::GapCacheDir().c_str());
  double sum[6] = {0, 0, 0, 0, 0, 0};
  long faults = 0;  // minor page faults in ComputeGap, later runs
  std::vector<geo::Pose> base_poses, poses;
  for (std::size_t run = 0; run <= runs; ++run) {  // run 0: the base case (as CaseStudy's base run)
    const auto model = run == 0 ? study.BuildWith({}) : study.BuildWith(ToKeyValues(design, design.rows[run - 1]));
    sprung::SimulationOptions o = study.options();
    const double c0 = ThreadCpuSeconds();
    const sprung::SimulationResult bare = sprung::Simulate(*model, o);
    const double c1 = ThreadCpuSeconds();
    o.record_poses = true;
    const sprung::SimulationResult r = sprung::Simulate(*model, o);
    const double c2 = ThreadCpuSeconds();
    geo::ToGeometryPoses(r.poses, &poses);  // into one vector kept from run to run, as CaseStudy::RunModel
    const double c3 = ThreadCpuSeconds();
    const long long f0 = ctx->field_stats().queries;
    const long pf0 = MinorFaults();
    const geo::GapResult gap = geo::ComputeGap(*ctx, poses, go);
    const double c4 = ThreadCpuSeconds();
    const long pf = MinorFaults() - pf0;
    faults += run > 0 ? pf : 0;
    if (run == 0) base_poses = poses;
    const auto resp = sprung::study::GapResponses(*meshes, gap);
    const double c5 = ThreadCpuSeconds();
    const double t[6] = {c1 - c0, c2 - c1, c3 - c2, c4 - c3, c5 - c4,
                         static_cast<double>(ctx->field_stats().queries - f0)};
    if (run > 0)
      for (int k = 0; k < 6; ++k) sum[k] += t[k];
    std::printf("  run %2zu%s: simulate %.2f ms, with poses %.2f ms, pose conversion %.3f ms, ComputeGap %.2f ms "
                "(%lld queries, of which %.0f field nodes sampled; %ld page faults), responses %.3f ms; %zu poses, min gap %.4f mm%s\n",
                run, run == 0 ? " (base)" : "", 1e3 * t[0], 1e3 * t[1], 1e3 * t[2], 1e3 * t[3],
                gap.distance_queries, t[5], pf, 1e3 * t[4], poses.size(), 1e3 * gap.min_gap_m,
                bare.ok == r.ok ? "" : " (ok differs)");
  }
  {
    // The base run's event again, after the runs: what the first event of
    // a study pays beyond its own work (first use of the context's memory,
    // of the walks' buffers) is the difference.
    const double c0 = ThreadCpuSeconds();
    const geo::GapResult gap = geo::ComputeGap(*ctx, base_poses, go);
    std::printf("  the base run's event again after the runs: ComputeGap %.2f ms, min gap %.4f mm\n",
                1e3 * (ThreadCpuSeconds() - c0), 1e3 * gap.min_gap_m);
  }
  {
    // Why a sweep's event costs more than the same event repeated (bench_gap
    // household-study): the base event 9 times right after a simulation of
    // the base model (the sweep's order: its caches hold the simulation's
    // data), interleaved with 9 times right after itself (back to back, as
    // bench_gap repeats it), and back to back on a context built in memory
    // (no disk cache, as bench_gap builds it: its hierarchy in anonymous
    // memory instead of the record's mapping; its field sampled by one
    // computation of the event first); medians.
    const auto model = study.BuildWith({});
    const sprung::SimulationOptions o = study.options();
    const geo::GapContext built(meshes->pump, meshes->shell, /*shell_side=*/false);
    (void)geo::ComputeGap(built, base_poses, go);
    std::vector<double> after_sim, back_to_back, in_memory;
    for (int k = 0; k < 9; ++k) {
      (void)sprung::Simulate(*model, o);
      double c0 = ThreadCpuSeconds();
      (void)geo::ComputeGap(*ctx, base_poses, go);
      after_sim.push_back(ThreadCpuSeconds() - c0);
      c0 = ThreadCpuSeconds();
      (void)geo::ComputeGap(*ctx, base_poses, go);
      back_to_back.push_back(ThreadCpuSeconds() - c0);
      (void)geo::ComputeGap(built, base_poses, go);
      c0 = ThreadCpuSeconds();
      (void)geo::ComputeGap(built, base_poses, go);
      in_memory.push_back(ThreadCpuSeconds() - c0);
    }
    std::sort(after_sim.begin(), after_sim.end());
    std::sort(back_to_back.begin(), back_to_back.end());
    std::sort(in_memory.begin(), in_memory.end());
    std::printf("  the base run's event, median of 9: right after a simulation %.2f ms, right after itself %.2f ms "
                "(ratio %.2f); on a context built in memory, right after itself %.2f ms\n",
                1e3 * after_sim[4], 1e3 * back_to_back[4], after_sim[4] / back_to_back[4], 1e3 * in_memory[4]);
  }
  const double n = static_cast<double>(std::max<std::size_t>(runs, 1));
  std::printf("  mean of the %zu runs (base run excluded): simulate %.2f ms, with poses %.2f ms, pose conversion "
              "%.3f ms, ComputeGap %.2f ms (%.0f field nodes sampled, %.0f page faults), responses %.3f ms\n",
              runs, 1e3 * sum[0] / n, 1e3 * sum[1] / n, 1e3 * sum[2] / n, 1e3 * sum[3] / n, sum[5] / n,
              faults / n, 1e3 * sum[4] / n);
  std::fflush(stdout);
}

// Issue 15: where a study's warm setup of the gap goes, `reps` times in one
// process (the first is a fresh process's, the others reuse freed memory):
// the meshes from the parsed-mesh cache, their checks from the validated-mesh
// records, the gap context from its disk cache, the inside check from the
// context, as LoadCaseMeshes does them (SPRUNG_CACHE_DIR as set: run
// gap-runs or gap-ratio first to fill it). Per phase: user and system CPU
// (getrusage: a page fault's cost is system time) and minor page faults.
void GapSetup(std::size_t reps) {
  namespace fs = std::filesystem;
  namespace geo = sprung::geometry;
  const fs::path case_dir = fs::path(SPRUNG_SOURCE_DIR) / "cases/household-r600a";
  const sprung::CaseFile file = sprung::CaseFile::Load(case_dir / "case.toml");
  const auto meshes0 = sprung::study::LoadCaseMeshes(file, nullptr);  // the paths; checks recorded
  struct Usage {
    double user = 0.0, sys = 0.0;
    long faults = 0;
  };
  const auto now = [] {
    rusage ru{};
    getrusage(RUSAGE_SELF, &ru);
    return Usage{ru.ru_utime.tv_sec + 1e-6 * ru.ru_utime.tv_usec, ru.ru_stime.tv_sec + 1e-6 * ru.ru_stime.tv_usec,
                 ru.ru_minflt};
  };
  constexpr int kPhases = 5;
  const char* names[kPhases] = {"read (parsed-mesh cache)", "checks (records)", "gap context (disk cache)",
                                "inside check (context)", "LoadCaseMeshes whole"};
  std::vector<std::array<Usage, kPhases>> all;
  bool hits = true, ctx_cached = true;
  for (std::size_t r = 0; r < std::max<std::size_t>(reps, 1); ++r) {
    std::array<Usage, kPhases> u{};
    const auto diff = [&](const Usage& a, const Usage& b) { return Usage{b.user - a.user, b.sys - a.sys, b.faults - a.faults}; };
    {
      const Usage t0 = now();
      bool h0 = false, h1 = false;
      const geo::TriMesh pump = geo::ReadMeshCached(meshes0->pump_path, 1e-3, geo::MeshReadCacheDir(), &h0);
      const geo::TriMesh shell = geo::ReadMeshCached(meshes0->shell_path, 1e-3, geo::MeshReadCacheDir(), &h1);
      const Usage t1 = now();
      geo::RequireValid(pump, "pump", /*allow_component_overlap=*/true);
      geo::RequireValid(shell, "shell");
      const Usage t2 = now();
      const auto ctx = std::make_shared<const geo::GapContext>(pump, shell, false, geo::GapCacheDir());
      const Usage t3 = now();
      geo::RequirePumpInsideShell(*ctx, "pump", "shell");
      const Usage t4 = now();
      u[0] = diff(t0, t1);
      u[1] = diff(t1, t2);
      u[2] = diff(t2, t3);
      u[3] = diff(t3, t4);
      hits = hits && h0 && h1;
      ctx_cached = ctx_cached && ctx->cache_stats().pump_reference && ctx->cache_stats().shell_hierarchy;
    }
    {
      const Usage t0 = now();
      std::shared_ptr<const geo::GapContext> ctx;
      const auto m = sprung::study::LoadCaseMeshes(file, &ctx);
      u[4] = diff(t0, now());
    }
    all.push_back(u);
  }
  std::printf("  warm setup of the gap (%zu repetitions; meshes %s, context %s): user + system CPU ms, page "
              "faults; first repetition, then the median of the others\n",
              all.size(), hits ? "from their records" : "NOT all from their records",
              ctx_cached ? "from its cache" : "NOT from its cache");
  for (int k = 0; k < kPhases; ++k) {
    std::vector<double> user, sys, faults;
    for (std::size_t r = 1; r < all.size(); ++r) {
      user.push_back(all[r][k].user);
      sys.push_back(all[r][k].sys);
      faults.push_back(static_cast<double>(all[r][k].faults));
    }
    const auto median = [](std::vector<double> v) {
      if (v.empty()) return 0.0;
      std::sort(v.begin(), v.end());
      return v[v.size() / 2];
    };
    std::printf("    %-26s first %6.2f + %5.2f ms, %5ld faults; median %6.2f + %5.2f ms, %5.0f faults\n", names[k],
                1e3 * all[0][k].user, 1e3 * all[0][k].sys, all[0][k].faults, 1e3 * median(user), 1e3 * median(sys),
                median(faults));
  }
  std::fflush(stdout);
}

// The optimiser's finite-difference batches through the sweeps' runner
// (doe::ParallelFor, `sprung optimize -j`): central-difference gradients of
// the `sprung optimize` problem (cases/household-r600a-optim, 6 variables:
// 4 shell, 2 suspension, i.e. 12 points, 4 of them new simulations) at
// `points` designs, on 1 and 2 threads, each on a fresh OptimizeModel (its
// simulation cache empty); wall time (the efficiency is about wall time),
// best of `repeat`; checks that both thread counts give the same gradients.
void OptimizeFd(int points, int repeat) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(SPRUNG_SOURCE_DIR) / "cases" / "household-r600a-optim";
  // [1], [2]: the runner on 1 and 2 threads; [0]: the Evaluator's own TBB
  // parallel_for over the batch (the path before the runner; all cores).
  double best[3] = {1e30, 1e30, 1e30}, busy[3] = {0, 0, 0};  // busy: process CPU / wall
  std::vector<double> ref_grad;
  bool same = true;
  const int tbb_cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  int sims = 0;
  for (int rep = 0; rep < repeat; ++rep) {
    for (const std::size_t threads : {std::size_t{1}, std::size_t{2}, std::size_t{0}}) {
      sprung::study::OptimizeSettings st;
      st.threads = threads;
      const sprung::study::OptimizeModel model(dir / "case.toml", {}, dir / "variables.csv", st);
      sprung::optim::Problem problem = model.MakeProblem();
      if (threads == 0) {
        sprung::optim::FiniteDifferenceOptions fd = problem.finite_difference();
        fd.runner = nullptr;
        problem.SetFiniteDifference(fd);
      }
      sprung::optim::Evaluator ev(problem);
      std::vector<double> x = problem.InitialPoint(), gf, jg, all;
      const double c0 = CpuSeconds();
      const auto w0 = std::chrono::steady_clock::now();
      for (int k = 0; k < points; ++k) {
        // Designs along a line inside the box (variable units).
        for (std::size_t i = 0; i < x.size(); ++i) {
          const auto& v = problem.variables()[i];
          x[i] = v.lower + (0.35 + 0.1 * k) * (v.upper - v.lower);
        }
        std::string msg;
        if (!ev.Gradient(x, gf, jg, &msg)) std::printf("  gradient failed: %s\n", msg.c_str());
        all.insert(all.end(), gf.begin(), gf.end());
        all.insert(all.end(), jg.begin(), jg.end());
      }
      const double w = Seconds(w0);
      if (w < best[threads]) {
        best[threads] = w;
        busy[threads] = (CpuSeconds() - c0) / w;
      }
      if (ref_grad.empty()) ref_grad = all;
      same = same && all == ref_grad;
      sims = model.simulations();
    }
  }
  std::printf("  optimiser finite differences (household-r600a-optim, 6 variables, central, %d gradients "
              "= %d points, %d simulations): 1 thread %.3f s, 2 threads %.3f s wall (best of %d): "
              "speed-up %.2fx, parallel efficiency on 2 threads %.0f %% (the Evaluator's own TBB "
              "parallel_for, all %d cores: %.3f s, %.0f %%); gradients identical: %s\n"
              "    CPU / wall (threads busy on average; the machine's load caps it): 1 thread %.2f, "
              "2 threads %.2f, TBB %.2f\n",
              points, 12 * points, sims, best[1], best[2], repeat, best[1] / best[2],
              100.0 * best[1] / (2.0 * best[2]), tbb_cores, best[0],
              100.0 * best[1] / (tbb_cores * best[0]), same ? "yes" : "NO", busy[1], busy[2], busy[0]);
  std::fflush(stdout);
}

int main(int argc, char** argv) {
  const std::filesystem::path dir = argc > 1 ? argv[1] : "/tmp/sprung_doe_bench";
  const std::size_t household_runs = argc > 2 ? std::strtoul(argv[2], nullptr, 10) : 2000;
  const std::string mode = argc > 3 ? argv[3] : "";
  const bool micro = mode.empty();
  {
    // A misspelt mode ran the default sweep without saying so.
    static const char* const kModes[] = {"skip-micro", "default-only", "goal-only", "goal-split",
                                         "build-only", "runner-only", "gap", "gap-ratio",
                                         "gap-runs", "gap-setup", "optimize-fd"};
    if (!micro && std::none_of(std::begin(kModes), std::end(kModes), [&](const char* k) { return mode == k; })) {
      std::fprintf(stderr, "doe_bench: unknown mode '%s'; one of:", mode.c_str());
      for (const char* k : kModes) std::fprintf(stderr, " %s", k);
      std::fprintf(stderr, " (or none)\n");
      return 2;
    }
  }
  if (mode == "optimize-fd") {
    OptimizeFd(static_cast<int>(std::max<std::size_t>(household_runs, 1)), 3);
    return 0;
  }
  if (mode == "gap-ratio") {
    GapRatio(dir, household_runs, argc > 4 ? std::max(3, std::atoi(argv[4])) : 3);
    return 0;
  }
  if (mode == "gap-runs") {
    GapRuns(household_runs);
    return 0;
  }
  if (mode == "gap-setup") {
    GapSetup(household_runs);
    return 0;
  }
  if (household_runs > 0)
    HouseholdSweep(dir, household_runs, mode == "gap", mode == "build-only",
                   mode == "default-only" || mode == "gap", mode == "runner-only",
                   argc > 4 ? std::atoi(argv[4]) : 7, mode == "goal-only", mode == "goal-split");
  if (!micro) return 0;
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
