// Sweep runner: evaluates a design through a callback, in parallel (TBB) or
// under MPI, streaming one CSV row per finished run so a killed sweep can be
// resumed; writes a final table sorted by run id. See doe/README.md.
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "sprung/doe/factors.h"

namespace sprung::doe {

/// What the evaluation callback returns for one run.
struct RunResult {
  std::string status = "ok";  ///< "ok" or "failed"
  std::string message;        ///< why it failed (or a note); one line
  /// Responses in the fixed order of RunnerOptions::response_names, names
  /// with their unit suffix (e.g. "max_disp_mm"). May be empty if failed.
  std::vector<std::pair<std::string, double>> responses;
  /// The responses by position alone, in the order of
  /// RunnerOptions::response_names (the names are the sweep's, not the
  /// run's: nothing per name per run; study::SweepEvaluator returns these).
  /// Used when `responses` is empty; then one value per name.
  std::vector<double> values;
};

/// Evaluates run `run_id` with the factor values of its design row (values
/// in the units of ValueDesign::units). Called concurrently from several
/// threads: it must be thread-safe and depend only on its arguments (seed
/// any randomness from run_id). May throw: the run is recorded as failed
/// with the exception message and the sweep goes on.
using EvaluateFn =
    std::function<RunResult(std::size_t run_id, const std::vector<FactorValue>& values)>;

/// Progress of a sweep.
struct Progress {
  std::size_t total = 0;       ///< runs in this sweep (or shard)
  std::size_t done = 0;        ///< finished, including those recovered from the file
  std::size_t failed = 0;      ///< of `done`, with status failed
  std::size_t resumed = 0;     ///< recovered from an earlier (interrupted) sweep
  double elapsed_s = 0;        ///< wall time of this session, s
  double rate_runs_per_s = 0;  ///< runs finished per second in this session
  double eta_s = 0;            ///< estimated remaining time, s (0 if unknown)
};

struct RunnerOptions {
  /// Final table, sorted by run id, written atomically at the end.
  std::filesystem::path table_path;
  /// Streaming table (one line per finished run, fdatasync'ed); empty =
  /// "<table stem>.partial<ext>" next to the table. Kept after the sweep: it
  /// is the resume record. If it exists with the same header, finished runs
  /// are skipped.
  std::filesystem::path stream_path;
  /// Names of the responses (with unit suffix), in the order the callback
  /// returns them. Non-empty, unique, no ',' '"' or newline.
  std::vector<std::string> response_names;
  /// Worker threads; 0 = all hardware threads. Results do not depend on it.
  std::size_t threads = 0;
  /// Subset of the design's run ids to evaluate (a shard); empty = all.
  std::vector<std::size_t> run_ids;
  /// Re-run runs recorded as failed in the streaming file.
  bool retry_failed = false;
  /// Durability of the streaming table. Finished rows are written with one
  /// write() per batch (`write_interval_s`), so a killed process (kill -9,
  /// crash) loses only the runs in flight and the rows of the last write
  /// interval. With `sync`, the file is also fdatasync'ed at most every
  /// `sync_interval_s` and at the end, so a power loss or kernel crash loses
  /// at most the rows of the last interval (0 = fdatasync after every row).
  /// `sync = false` only for scratch runs.
  bool sync = true;
  double sync_interval_s = 1.0;  ///< s, >= 0
  /// Rows are written in batches: a finished row is kept in memory and
  /// written, with the rows before it, by one write() when it completes at
  /// least `write_interval_s` after the previous write (and at every
  /// fdatasync and at the end). A killed process then loses the runs in
  /// flight and the rows finished in about the last interval. 0 = one
  /// write() per row as it completes (s, >= 0).
  double write_interval_s = 0.1;
  /// Progress: at most one report per interval (and one at the end).
  double progress_interval_s = 1.0;
  /// If no callback is given, print progress lines to stderr when true.
  bool progress_to_stderr = true;
  /// Optional progress callback (called from worker threads, serialised;
  /// a run is counted when its row is formatted, with its batch: at most
  /// about `write_interval_s` after it finished).
  std::function<void(const Progress&)> progress;
  /// MPI: run ids handed to a worker per request.
  std::size_t mpi_chunk = 4;
  void Validate() const;
};

/// What a sweep did.
struct RunSummary {
  std::size_t total = 0;      ///< runs in this sweep (or shard)
  std::size_t resumed = 0;    ///< recovered from the streaming file
  std::size_t evaluated = 0;  ///< evaluated in this session
  std::size_t ok = 0;         ///< rows with status ok in the final table
  std::size_t failed = 0;     ///< rows with status failed in the final table
  double elapsed_s = 0;       ///< wall time, s
  std::filesystem::path table_path, stream_path;
  bool is_master = true;  ///< false on MPI worker ranks (no table written)
};

/// Column name of a factor value: "name" or "name_<unit>" with '/' written
/// "_per_", blanks and '*' as '_', '^' dropped (e.g. "k_axial_N_per_mm").
std::string ColumnName(std::string_view name, std::string_view unit);

/// Header of the results table: run_id, factor columns (ColumnName), the
/// response names, status, message.
std::vector<std::string> TableHeader(const ValueDesign& design,
                                     const std::vector<std::string>& response_names);

/// The thread pool of the sweeps, for any batch of independent evaluations
/// (a sweep's runs, the optimiser's finite-difference points): calls
/// body(i) for every i in [0, count), at most `threads` at a time (0 = all
/// hardware threads; more than the cores lifts TBB's limit for the call):
/// one TBB task per index in a task arena of that many threads (work
/// stealing spreads the slow items; nested TBB work inside a body stays in
/// the arena; with threads = 1, the indices in order on the calling thread
/// inside a one-thread arena, no task per index), and returns when all are done. Deterministic when each body(i) writes only its own result (the
/// caller reduces in index order): the thread count changes the timing only.
/// An exception from a body propagates after the others stop.
void ParallelFor(std::size_t count, std::size_t threads,
                 const std::function<void(std::size_t)>& body);

/// Runs the sweep with TBB threads. Throws InputError for bad options, a
/// design without rows, a streaming file whose header differs (naming the
/// column) or whose rows disagree with the design, or an I/O failure.
/// Failures of runs are rows with status "failed", never exceptions.
RunSummary RunSweep(const ValueDesign& design, const EvaluateFn& evaluate,
                    const RunnerOptions& options);

/// True if sprung was built with MPI (SPRUNG_HAVE_MPI).
bool MpiAvailable();

/// Runs the sweep under mpirun. Every rank must call it with the same design
/// and options. Rank 0 is a dedicated master: it recovers the streaming file,
/// hands out chunks of run ids (options.mpi_chunk) on request, receives the
/// rows, streams them and writes the final table; ranks 1.. evaluate
/// (serially). With a single rank, behaves like RunSweep. Initialises MPI if
/// needed (finalise with MpiFinalize()). Throws InputError on every rank if
/// the master refuses the streaming file; throws InputError if built
/// without MPI.
RunSummary RunMpi(const ValueDesign& design, const EvaluateFn& evaluate,
                  const RunnerOptions& options);

/// Finalises MPI if RunMpi initialised it (no-op otherwise).
void MpiFinalize();

// ---------------------------------------------------------------------------
// Shards and merging

struct Shard {
  std::size_t index = 0;  ///< 0-based, < count
  std::size_t count = 1;  ///< >= 1
};

/// Parses "i/N" (0 <= i < N), as given to --shard. Throws InputError.
Shard ParseShard(std::string_view text);

enum class ShardMode {
  kStrided,     ///< shard i gets the runs at positions i, i+N, i+2N... (balanced)
  kContiguous,  ///< shard i gets positions [i n/N, (i+1) n/N)
};

/// Run ids of shard `shard` among `run_ids` (positions in the given order).
std::vector<std::size_t> ShardRunIds(const std::vector<std::size_t>& run_ids, Shard shard,
                                     ShardMode mode = ShardMode::kStrided);

/// Result of MergeTables.
struct MergeReport {
  std::size_t rows = 0;        ///< rows written
  std::size_t duplicates = 0;  ///< identical rows seen more than once
  std::vector<std::size_t>
      conflicts;  ///< run ids with differing rows (ok kept over failed, else first)
  std::vector<std::size_t> missing;       ///< expected run ids absent from every part
  std::size_t partial_lines_dropped = 0;  ///< unterminated last lines ignored
};

/// Merges result tables (shard parts or streaming files): checks that all
/// headers are identical (InputError naming the file and the first differing
/// column), de-duplicates run ids, lists run ids of `expected_run_ids` (if
/// non-empty) that are missing, and writes one table sorted by run id to
/// `out` atomically.
MergeReport MergeTables(const std::vector<std::filesystem::path>& parts,
                        const std::filesystem::path& out,
                        const std::vector<std::size_t>& expected_run_ids = {});

// ---------------------------------------------------------------------------
// Reading a results table back (for sensitivity analysis, reports)

/// A results table as written by the runner (final or streaming file).
struct ResultsTable {
  std::filesystem::path path;
  std::vector<std::string> columns;             ///< header
  std::vector<std::size_t> run_ids;             ///< one per row, file order
  std::vector<std::vector<std::string>> cells;  ///< cells[row][column], as written
  /// Index of a column or -1.
  int Find(std::string_view name) const;
  /// A numeric column (factor or response) by name; empty cells, failed
  /// runs' responses and non-numbers are NaN. Throws InputError naming the
  /// file and listing the columns if absent.
  std::vector<double> Numbers(std::string_view name) const;
  /// True for rows whose status is "ok".
  std::vector<bool> Ok() const;
};

/// Reads a results table (an unterminated last line is ignored). Throws
/// InputError if the file cannot be read or is not a sprung results table.
ResultsTable ReadResultsTable(const std::filesystem::path& path);

}  // namespace sprung::doe
