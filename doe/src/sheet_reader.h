// Internal: a table of text cells read from a CSV file or an XLSX worksheet,
// with enough location information to name the place of a bad cell.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace sprung::doe::internal {

struct SheetCell {
  std::string text;      ///< trimmed text (for XLSX numbers: the stored value)
  bool numeric = false;  ///< XLSX numeric cell
  double number = 0.0;   ///< value of an XLSX numeric cell
};

struct SheetTable {
  std::filesystem::path path;
  std::string sheet;                         ///< XLSX worksheet name, empty for CSV
  bool decimal_comma = false;                ///< CSV with ';' or tab: "1,5" means 1.5
  std::vector<std::vector<SheetCell>> rows;  ///< non-empty rows, header first
  std::vector<std::size_t> row_number;       ///< 1-based line (CSV) / row (XLSX)

  /// "f.csv:4: column 'low' (C)" or "f.xlsx [Sheet1] cell C4 (column 'low')".
  std::string Place(std::size_t row, std::size_t col, std::string_view col_name) const;
  /// "f.csv:4" or "f.xlsx [Sheet1] row 4".
  std::string RowPlace(std::size_t row) const;
  /// "f.csv" or "f.xlsx [Sheet1]".
  std::string Source() const;
  /// Cell text or "" past the end of a short row.
  const std::string& Text(std::size_t row, std::size_t col) const;
  /// Numeric value of a cell; false if empty or not a number.
  bool Number(std::size_t row, std::size_t col, double* out) const;
};

/// "A", "B", ..., "Z", "AA"... for a 0-based column.
std::string ColumnLetters(std::size_t col);
/// 0-based column of the letters at the start of a cell reference ("C12" -> 2);
/// returns false if there are no letters.
bool ColumnFromReference(std::string_view ref, std::size_t* col);

/// Parses CSV text: BOM, CRLF, '#' comment lines and blank lines skipped,
/// separator ',' ';' or tab detected on the header line, double quotes.
SheetTable ParseCsvSheet(std::string_view text, const std::filesystem::path& path);
/// Reads an XLSX worksheet (first sheet if `sheet` is empty) with libzip and
/// pugixml: shared strings, inline strings, numbers, booleans.
SheetTable ReadXlsxSheet(const std::filesystem::path& path, const std::string& sheet);
/// Dispatches on the extension (.xlsx -> XLSX, anything else -> CSV).
SheetTable ReadSheet(const std::filesystem::path& path, const std::string& sheet);

}  // namespace sprung::doe::internal
