// Result tables and their output as CSV and XLSX files.
//
// A Table is a header of column names plus rows of cells. Units belong in the
// column names (`time_s`, `gap_min_mm`): that is the caller's job. Reading CSV
// back is done with sprung::ReadCsv (engine/include/sprung/csv.h).
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <variant>
#include <vector>

namespace sprung::report {

/// One table cell: empty, a real number, an integer or text.
using Cell = std::variant<std::monostate, double, long long, std::string>;

/// A rectangular table: every row has columns.size() cells.
struct Table {
  std::vector<std::string> columns;  ///< header names, with unit suffixes
  std::vector<std::vector<Cell>> rows;

  /// Throws InputError if a row has a different number of cells than there
  /// are columns (names the row and both counts) or a column name is empty.
  void Validate() const;
};

/// A table with the name of its worksheet (XLSX) or file stem.
struct NamedTable {
  std::string name;  ///< sheet name; sanitised to Excel rules (31 chars, no []:*?/\)
  Table table;
};

/// Builds a table from numeric columns of equal length.
/// @param names column names (with units), one per column
/// @param columns columns[c][r], all the same length
/// Throws InputError if the counts or lengths differ.
Table TableFromColumns(const std::vector<std::string>& names,
                       const std::vector<std::vector<double>>& columns);

/// Shortest text that reads back to exactly the same double ("0.1", "1e-09",
/// "nan", "inf", "-inf").
std::string FormatDoubleRoundTrip(double value);

/// Text of a cell for CSV: empty for monostate, round-trip text for doubles.
std::string CellToCsvText(const Cell& cell);

/// Text of a cell for people: doubles with `significant_digits` (printf %g),
/// integers and strings as they are, empty for monostate and "NaN" for NaN.
/// Precondition: 1 <= significant_digits <= 17.
std::string CellToDisplayText(const Cell& cell, int significant_digits);

/// Quotes a CSV field if it contains the separator, '"', CR, LF or leading or
/// trailing blanks (quotes inside are doubled); returns it unchanged otherwise.
std::string QuoteCsvField(const std::string& field, char separator = ',');

/// One CSV line (with the final '\n') from cells, separator ','.
std::string FormatCsvLine(const std::vector<Cell>& cells);
/// One CSV header line (with the final '\n') from names.
std::string FormatCsvHeader(const std::vector<std::string>& names);

/// Writes `table` as a CSV file, atomically (tmp + rename; parent folders are
/// created): UTF-8, ',' separator, '\n' line ends, one header line, doubles in
/// shortest round-trip form (reads back bit-identical), NaN as "nan", empty
/// cells empty, fields quoted where needed.
/// Throws InputError if the table is not rectangular or the file cannot be
/// written.
void WriteCsv(const std::filesystem::path& path, const Table& table);

/// Writes the tables as the sheets of one XLSX workbook (via libxlsxwriter),
/// atomically (written to a temporary name in the same folder, then renamed).
/// Each sheet: bold header row, frozen below the header, autofilter over the
/// data, column widths from the content, numbers stored as numbers (16
/// significant digits as libxlsxwriter writes them; Excel itself keeps 15 --
/// use WriteCsv for bit-exact data; NaN and empty cells are left blank, +-inf
/// written as text; integers beyond 2^53 lose precision). Sheet names are sanitised and made unique
/// ("Sheet1" if empty). Throws InputError if a table is not rectangular, exceeds the Excel limits
/// (1048576 rows, 16384 columns), `sheets` is empty or the file cannot be
/// written.
void WriteXlsx(const std::filesystem::path& path, const std::vector<NamedTable>& sheets);

/// Excel-safe version of a sheet name: forbidden characters []:*?/\ become
/// '_', at most 31 characters, "Sheet" if empty.
std::string SanitizeSheetName(const std::string& name);

}  // namespace sprung::report
