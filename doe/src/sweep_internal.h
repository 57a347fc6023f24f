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
/// Splits a line written by JoinLine.
std::vector<std::string> SplitTableLine(std::string_view line);

/// Formats one table row (no newline) and says whether it is a failure.
/// Checks the result (status, response names and count) and turns a bad
/// result into a failed row with an explaining message.
std::string FormatRow(std::size_t run_id, const std::vector<FactorValue>& values,
                      const RunResult& result, const std::vector<std::string>& response_names,
                      bool* failed);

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

/// The streaming table of a sweep: recovered on construction, appended with
/// one write() per row, fdatasync'ed at most every sync_interval_s and on
/// destruction / WriteFinal.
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
  /// Appends a finished row (thread-safe).
  void Append(std::size_t run_id, std::string line, bool failed);
  /// fdatasync of the rows written so far (if sync is on and any are pending).
  void Sync();
  /// Writes the sorted final table atomically; returns (ok, failed) counts.
  void WriteFinal(const std::filesystem::path& path, std::size_t* ok, std::size_t* failed);

 private:
  std::filesystem::path path_;
  std::string header_line_;
  bool sync_ = true;
  double sync_interval_s_ = 1.0;
  std::chrono::steady_clock::time_point last_sync_;
  std::size_t unsynced_ = 0;  // rows written since the last fdatasync (under mutex_)
  int fd_ = -1;
  std::mutex mutex_;
  std::map<std::size_t, std::string> rows_;  // run id -> line
  std::vector<std::size_t> todo_;
  std::size_t appended_ = 0;
  std::size_t failed_ = 0;
};

/// Rate-limited progress reports.
class ProgressReporter {
 public:
  ProgressReporter(const RunnerOptions& options, std::size_t total, std::size_t resumed,
                   std::size_t resumed_failed);
  void RunDone(bool failed);
  void Finish();
  double Elapsed() const;

 private:
  void Emit(bool final);
  const RunnerOptions& options_;
  std::mutex mutex_;
  Progress p_;
  std::chrono::steady_clock::time_point start_, last_;
};

std::filesystem::path StreamPath(const RunnerOptions& options);
/// Positions of the selected run ids (all if options.run_ids is empty).
std::vector<std::size_t> SelectRuns(const ValueDesign& design, const RunnerOptions& options);
void CheckDesign(const ValueDesign& design);

}  // namespace sprung::doe::internal
