// Crash-safe streaming of result rows to a CSV file for long runs (sweeps,
// design of experiments, optimisation histories) that can be resumed.
#pragma once

#include <cstddef>
#include <filesystem>
#include <mutex>
#include <string>
#include <vector>

#include "sprung/report/table.h"

namespace sprung::report {

/// Content of a results CSV after recovery: the header and the complete rows,
/// as text (convert with std::stod or read with sprung::ReadCsv).
struct RecoveredCsv {
  std::vector<std::string> columns;            ///< header names (empty if the file was empty)
  std::vector<std::vector<std::string>> rows;  ///< complete data rows, fields unquoted
  std::size_t bytes_removed = 0;               ///< size of the partial last line cut off
};

/// Options of CsvStreamWriter.
struct CsvStreamOptions {
  /// fdatasync() after every row: a crash or power loss loses at most the row
  /// being written. Costs about a millisecond per row on a disk; switch off
  /// only for tests or throw-away output.
  bool sync_each_row = true;
  void Validate() const {}
};

/// Appends rows to a CSV file, one complete line per write() call followed by
/// fdatasync(), so that a killed process leaves at most a partial last line
/// (which RecoverCsv and the next CsvStreamWriter on the file remove).
///
/// Opening: if the file does not exist or is empty, it is created (with its
/// parent folders) and the header written. If it exists, it is recovered
/// (partial last line truncated), its header must equal `columns` exactly
/// (InputError otherwise, listing both), and new rows are appended after the
/// existing ones, which are available from existing_rows() for resuming.
///
/// Append() is thread-safe. Several processes may append to the same file on a
/// local file system (O_APPEND) but should not open it concurrently for the
/// first time. Not copyable or movable (hold it in a std::unique_ptr).
class CsvStreamWriter {
 public:
  /// @param path the CSV file
  /// @param columns header names with unit suffixes, non-empty, no duplicates
  /// Throws InputError if columns are empty or duplicated, the header of an
  /// existing file differs, or the file cannot be opened.
  CsvStreamWriter(const std::filesystem::path& path, std::vector<std::string> columns,
                  const CsvStreamOptions& options = {});
  ~CsvStreamWriter();
  CsvStreamWriter(const CsvStreamWriter&) = delete;
  CsvStreamWriter& operator=(const CsvStreamWriter&) = delete;

  /// Writes one row (doubles in shortest round-trip form, NaN as "nan") as a
  /// single line, then flushes it to disk (see CsvStreamOptions).
  /// Throws InputError if the row has the wrong number of cells or the write
  /// fails (disk full...); the file then still ends with a complete line or a
  /// partial one that recovery removes.
  void Append(const std::vector<Cell>& row);
  /// Convenience: a row of numbers.
  void AppendNumbers(const std::vector<double>& row);

  /// Rows that were already in the file when it was opened (recovered).
  const std::vector<std::vector<std::string>>& existing_rows() const { return existing_rows_; }
  /// Rows appended through this writer.
  std::size_t rows_appended() const;
  const std::vector<std::string>& columns() const { return columns_; }
  const std::filesystem::path& path() const { return path_; }

  /// Reads a results CSV, truncates a trailing partial line (bytes after the
  /// last line end that is not inside a quoted field) in place, and returns the
  /// header and complete rows. A UTF-8 BOM and CRLF line ends are accepted.
  /// Throws InputError if the file does not exist or cannot be read or
  /// truncated, or a complete row has a different number of fields than the
  /// header (names the line).
  static RecoveredCsv RecoverCsv(const std::filesystem::path& path);

 private:
  void WriteAll(const std::string& text);

  std::filesystem::path path_;
  std::vector<std::string> columns_;
  CsvStreamOptions options_;
  std::vector<std::vector<std::string>> existing_rows_;
  int fd_ = -1;
  mutable std::mutex mutex_;
  std::size_t rows_appended_ = 0;
};

/// Same as CsvStreamWriter::RecoverCsv.
inline RecoveredCsv RecoverCsv(const std::filesystem::path& path) {
  return CsvStreamWriter::RecoverCsv(path);
}

}  // namespace sprung::report
