// Thread-parallel sweep runner (TBB).
#include <tbb/global_control.h>
#include <tbb/info.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <memory>

#include "sprung/errors.h"
#include "sweep_internal.h"

namespace sprung::doe {

using namespace internal;

void ParallelFor(std::size_t count, std::size_t threads,
                 const std::function<void(std::size_t)>& body) {
  if (count == 0) return;
  // More threads than cores were asked for explicitly: lift TBB's global
  // worker limit for the duration of the call (else TBB caps and warns).
  std::unique_ptr<tbb::global_control> lift;
  if (threads > static_cast<std::size_t>(tbb::info::default_concurrency())) {
    lift = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                 threads);
  }
  tbb::task_arena arena(threads == 0 ? tbb::task_arena::automatic : static_cast<int>(threads));
  // One task per index (simple partitioner, grain 1), as the sweeps always
  // ran: work stealing spreads the slow items (runs, the optimiser's points
  // that need a new simulation) over the threads. (A fixed set of workers
  // pulling indices in order was tried: the thread that starts them can,
  // while it waits inside a nested parallel_for of its body, steal the
  // other worker's task and run the batch alone; doe_bench optimize-fd gave
  // 51-52 % efficiency on 2 threads against 59-67 % for this in two runs of
  // the loaded machine.)
  if (threads == 1) {
    // One thread: the indices in order on the calling thread, in the arena
    // (nested TBB work inside a body stays on one thread as before), without
    // a task per index (the same order as the one-thread parallel_for, so
    // the same results).
    arena.execute([&] {
      for (std::size_t k = 0; k < count; ++k) body(k);
    });
    return;
  }
  arena.execute([&] {
    tbb::parallel_for(
        tbb::blocked_range<std::size_t>(0, count, 1),
        [&](const tbb::blocked_range<std::size_t>& range) {
          for (std::size_t k = range.begin(); k != range.end(); ++k) body(k);
        },
        tbb::simple_partitioner());
  });
}

RunSummary RunSweep(const ValueDesign& design, const EvaluateFn& evaluate,
                    const RunnerOptions& options) {
  options.Validate();
  CheckDesign(design);
  if (!evaluate) throw InputError("runner: no evaluation callback");
  const std::vector<std::size_t> selected = SelectRuns(design, options);
  RunSummary summary;
  summary.table_path = options.table_path;
  summary.stream_path = StreamPath(options);
  summary.total = selected.size();

  StreamTable table(summary.stream_path, design, selected, options);
  summary.resumed = table.resumed();
  ProgressReporter progress(options, selected.size(), table.resumed(), table.failed());
  const std::vector<std::size_t>& todo = table.todo();

  auto run_one = [&](std::size_t k) {
    const std::size_t p = todo[k];
    // The result into the table's batch, formatted into its row when the
    // batch is written; progress counted under the table's lock.
    table.AppendResult(p, SafeEvaluate(evaluate, design.run_ids[p], design.rows[p]), &progress);
  };
  if (!todo.empty()) ParallelFor(todo.size(), options.threads, run_one);
  summary.evaluated = todo.size();
  table.WriteFinal(options.table_path, &summary.ok, &summary.failed);
  progress.Finish();
  summary.elapsed_s = progress.Elapsed();
  return summary;
}

}  // namespace sprung::doe
