// Reading numeric CSV tables (motor curves, pressure maps, measurements, factor
// sheets) with messages that name the file, line and column.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace sprung {

struct CsvReadOptions {
  /// ',' ';' '\t' or 0 to detect from the header line.
  char separator = 0;
  /// Accept "1,5" as 1.5 when the separator is ';' or '\t' (auto when 0 above).
  bool allow_decimal_comma = true;
  /// Lines starting with this are comments; "# key: value" lines are collected.
  char comment = '#';
  /// Accept empty cells and "nan" (stored as NaN); otherwise they are errors.
  bool allow_missing = false;
  /// Required column names (error lists what the file has).
  std::vector<std::string> required_columns;
  void Validate() const;
};

/// A numeric table read from CSV. Columns are stored column-major.
struct CsvTable {
  std::filesystem::path path;
  std::vector<std::string> columns;              ///< header names, trimmed
  std::vector<std::vector<double>> data;         ///< data[col][row]
  std::vector<int> line_of_row;                  ///< 1-based source line of each row
  std::map<std::string, std::string> header;     ///< "# key: value" (or "# key = value") comment lines
  std::size_t rows() const { return data.empty() ? 0 : data[0].size(); }
  /// Index of a column or -1.
  int Find(std::string_view name) const;
  /// Column by name; throws InputError naming the file and listing the columns.
  const std::vector<double>& Column(std::string_view name) const;
};

/// Reads a CSV file: UTF-8 with or without BOM, CRLF or LF, a header line of
/// names, then numbers. Throws InputError "<file>:<line>: column '<name>':
/// '<cell>' is not a number" and the like. An empty file, a file with no data
/// rows, duplicate column names and ragged rows are errors.
/// Details: the separator is detected as the most frequent of tab, ';', ','
/// on the header line (outside quotes); line ends LF, CRLF or lone CR; blank
/// lines and lines of separators only are skipped; trailing empty columns (a
/// trailing separator left by a spreadsheet) are dropped; with a decimal
/// comma a cell may not contain both '.' and ','; a first line of numbers
/// only, UTF-16 text and NUL bytes are refused; for a repeated "# key:" the
/// last value wins. Linear in the text size; never reads past the text.
CsvTable ReadCsv(const std::filesystem::path& path, const CsvReadOptions& options = {});
/// Same, from text (virtual_path names it in messages).
CsvTable ParseCsv(std::string_view text, const std::filesystem::path& virtual_path,
                  const CsvReadOptions& options = {});

/// Splits one CSV line (handles double quotes): the one splitter of every
/// reader (bench files, compare history, factor sheets, results tables).
/// Unquoted cells are returned as written, or without their leading and
/// trailing blanks (space, tab) with `trim_unquoted`; quoted cells are
/// unquoted ("" -> ") with blanks around the quotes dropped and blanks inside
/// kept. Throws InputError (without file context: the caller adds it) for an
/// unterminated quote or text after a closing quote. An empty line gives one
/// empty cell. The caller strips the line's end ('\n', a CRLF file's '\r').
std::vector<std::string> SplitCsvLine(std::string_view line, char separator,
                                      bool trim_unquoted = false);

}  // namespace sprung
