// Internal pieces shared by the thread and MPI runners and MergeTables.
#pragma once

#include <chrono>
#include <cstddef>
#include <filesystem>
#include <map>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include "sprung/doe/runner.h"

namespace sprung::doe::internal {

/// Quotes a CSV field if it contains ',', '"' or starts/ends with a blank.
std::string CsvField(std::string_view s);
/// Joins fields with ',' (quoted as needed), no newline.
std::string JoinLine(const std::vector<std::string>& fields);
/// Splits a line written by JoinLine; `place` (file:line) names it in the
/// error for a line that is not CSV.
std::vector<std::string> SplitTableLine(std::string_view line, const std::string& place);

/// Formats one table row (no newline) into `line` (cleared first; a
/// caller's buffer reused from run to run keeps its capacity) and returns
/// whether it is a failure. Checks the result (status, response names and
/// count) and turns a bad result into a failed row with an explaining message.
bool FormatRow(std::string* line, std::size_t run_id, const std::vector<FactorValue>& values,
               const RunResult& result, const std::vector<std::string>& response_names);

/// Calls `evaluate`, catching exceptions into a failed result.
RunResult SafeEvaluate(const EvaluateFn& evaluate, std::size_t run_id,
                       const std::vector<FactorValue>& values);

/// Complete lines of a table file (header first); an unterminated last line
/// is dropped and reported.
struct TableText {
  std::vector<std::string> lines;
  bool partial_dropped = false;
  bool exists = false;
};
TableText ReadTableText(const std::filesystem::path& path);

/// Throws InputError naming the first differing column.
void CheckHeader(const std::vector<std::string>& got, const std::vector<std::string>& expected,
                 const std::filesystem::path& file);

/// True if the status field (second last) of a row is not "ok".
bool RowFailed(const std::vector<std::string>& fields);

class ProgressReporter;

/// Monotonic clock of the runner's intervals (write, fdatasync, progress),
/// s: CLOCK_MONOTONIC_COARSE (a few ms of resolution; read without a system
/// call or a hardware counter, so that the per-row checks cost nothing).
double CoarseSeconds();

/// The streaming table of a sweep: recovered on construction, appended in
/// batches of rows (one write() per write_interval_s), fdatasync'ed at most
/// every sync_interval_s and on destruction / WriteFinal.
class StreamTable {
 public:
  /// Recovers or creates `path` for `design` restricted to `selected`
  /// (positions in the design). Throws InputError (header differs, foreign
  /// run id, design changed...).
  StreamTable(const std::filesystem::path& path, const ValueDesign& design,
              const std::vector<std::size_t>& selected, const RunnerOptions& options);
  ~StreamTable();
  StreamTable(const StreamTable&) = delete;
  StreamTable& operator=(const StreamTable&) = delete;

  /// Positions (in the design) still to run, in design order.
  const std::vector<std::size_t>& todo() const { return todo_; }
  std::size_t resumed() const { return rows_.size() - appended_; }
  std::size_t failed() const { return failed_; }
  /// Appends a finished row (thread-safe; `line` without newline, copied),
  /// and counts it in `progress` (if given) under the same lock.
  void Append(std::size_t run_id, std::string_view line, bool failed,
              ProgressReporter* progress = nullptr);
  /// Appends the result of the run at `position` in the design
  /// (thread-safe; moved in). It is kept as it is and formatted into its
  /// row (FormatRow) when its batch is written, after the rows before it,
  /// and counted in `progress` (if given) then: the formatting code and
  /// its tables (87 shortest round-trip numbers a household row) run warm,
  /// a batch at a time, instead of cold after every simulation.
  void AppendResult(std::size_t position, RunResult&& result, ProgressReporter* progress = nullptr);
  /// Writes the pending rows and fdatasyncs (if sync is on and any are unsynced).
  void Sync();
  /// Writes the sorted final table atomically; returns (ok, failed) counts.
  void WriteFinal(const std::filesystem::path& path, std::size_t* ok, std::size_t* failed);

 private:
  // Writes the pending results (formatted first) and pending_ to the file
  // (under mutex_). Throws InputError.
  void WritePending();
  // Formats the pending results into pending_ (under mutex_).
  void FormatPending(double now_s);
  // Counts a row just appended and writes the batch when due (under
  // mutex_); returns whether an fdatasync is due.
  bool Commit();

  std::filesystem::path path_;
  std::string header_line_;
  bool sync_ = true;
  double sync_interval_s_ = 1.0;
  double write_interval_s_ = 0.1;
  double last_sync_ = 0.0, last_write_ = 0.0;  // CoarseSeconds()
  std::size_t unsynced_ = 0;  // rows appended since the last fdatasync (under mutex_)
  int fd_ = -1;
  std::mutex mutex_;
  // Where each row of the table (recovered and appended) is in the file,
  // for the final table (read back from the file: rows kept in memory
  // would touch fresh pages run after run, and a page fault costs 10+ us
  // on this VM); the rows not yet written in one buffer reused batch after
  // batch.
  struct RowRef {
    std::size_t id, offset, size;  // offset in the file; size without the newline
  };
  std::vector<RowRef> rows_;
  std::string pending_;        // rows since the last write, each with its newline
  // Results appended since the last write, not formatted yet (AppendResult),
  // with the design and options they are formatted with, the reporter they
  // are counted in and the buffer of one row.
  struct PendingResult {
    std::size_t position;
    RunResult result;
  };
  std::vector<PendingResult> pending_results_;
  const ValueDesign& design_;
  const std::vector<std::string>& response_names_;
  ProgressReporter* pending_progress_ = nullptr;
  std::string row_;
  std::vector<bool> formatted_failed_;  // of the rows FormatPending just formatted
  std::size_t file_size_ = 0;  // bytes in the file (without pending_)
  std::vector<std::size_t> todo_;
  std::size_t appended_ = 0;
  std::size_t failed_ = 0;
};

/// Rate-limited progress reports.
class ProgressReporter {
 public:
  ProgressReporter(const RunnerOptions& options, std::size_t total, std::size_t resumed,
                   std::size_t resumed_failed);
  /// A run finished at `now_s` (CoarseSeconds()). Not thread-safe: the
  /// caller serialises (StreamTable::Append calls it under its lock).
  void RunDone(bool failed, double now_s);
  void Finish();
  double Elapsed() const;

 private:
  void Emit(bool final);
  const RunnerOptions& options_;
  Progress p_;
  std::chrono::steady_clock::time_point start_;
  double last_ = 0.0;  // CoarseSeconds() of the last report
};

std::filesystem::path StreamPath(const RunnerOptions& options);
/// Positions of the selected run ids (all if options.run_ids is empty).
std::vector<std::size_t> SelectRuns(const ValueDesign& design, const RunnerOptions& options);
void CheckDesign(const ValueDesign& design);

}  // namespace sprung::doe::internal
