#include "sheet_reader.h"

#include <fstream>
#include <sstream>

#include "sprung/doe/factors.h"
#include "sprung/csv.h"
#include "sprung/errors.h"
#include "delimited_line.h"

namespace sprung::doe::internal {

namespace {

char DetectSeparator(std::string_view header) {
  std::size_t n_comma = 0, n_semi = 0, n_tab = 0;
  bool quoted = false;
  for (char c : header) {
    if (c == '"') quoted = !quoted;
    if (quoted) continue;
    if (c == ',') ++n_comma;
    if (c == ';') ++n_semi;
    if (c == '\t') ++n_tab;
  }
  if (n_semi > 0 && n_semi >= n_tab) return ';';
  if (n_tab > 0) return '\t';
  return ',';
}

}  // namespace

std::string ColumnLetters(std::size_t col) {
  std::string s;
  std::size_t n = col + 1;
  while (n > 0) {
    const std::size_t r = (n - 1) % 26;
    s.insert(s.begin(), static_cast<char>('A' + r));
    n = (n - 1) / 26;
  }
  return s;
}

bool ColumnFromReference(std::string_view ref, std::size_t* col) {
  std::size_t n = 0, i = 0;
  for (; i < ref.size(); ++i) {
    char c = ref[i];
    if (c >= 'a' && c <= 'z') c = static_cast<char>(c - 'a' + 'A');
    if (c < 'A' || c > 'Z') break;
    n = n * 26 + static_cast<std::size_t>(c - 'A' + 1);
  }
  if (i == 0) return false;
  *col = n - 1;
  return true;
}

std::string SheetTable::Source() const {
  if (sheet.empty()) return path.string();
  return path.string() + " [" + sheet + "]";
}

std::string SheetTable::RowPlace(std::size_t row) const {
  const std::size_t r = row < row_number.size() ? row_number[row] : 0;
  if (sheet.empty()) return path.string() + ":" + std::to_string(r);
  return Source() + " row " + std::to_string(r);
}

std::string SheetTable::Place(std::size_t row, std::size_t col, std::string_view col_name) const {
  const std::size_t r = row < row_number.size() ? row_number[row] : 0;
  if (sheet.empty()) {
    return path.string() + ":" + std::to_string(r) + ": column '" + std::string(col_name) + "' (" +
           ColumnLetters(col) + ")";
  }
  return Source() + " cell " + ColumnLetters(col) + std::to_string(r) + " (column '" +
         std::string(col_name) + "')";
}

const std::string& SheetTable::Text(std::size_t row, std::size_t col) const {
  static const std::string kEmpty;
  if (row >= rows.size() || col >= rows[row].size()) return kEmpty;
  return rows[row][col].text;
}

bool SheetTable::Number(std::size_t row, std::size_t col, double* out) const {
  if (row >= rows.size() || col >= rows[row].size()) return false;
  const SheetCell& c = rows[row][col];
  if (c.numeric) {
    *out = c.number;
    return true;
  }
  if (c.text.empty()) return false;
  return ParseNumber(c.text, decimal_comma || !sheet.empty(), out);
}

SheetTable ParseCsvSheet(std::string_view text, const std::filesystem::path& path) {
  SheetTable t;
  t.path = path;
  if (text.size() >= 3 && static_cast<unsigned char>(text[0]) == 0xEF &&
      static_cast<unsigned char>(text[1]) == 0xBB && static_cast<unsigned char>(text[2]) == 0xBF) {
    text.remove_prefix(3);
  }
  char sep = 0;
  std::size_t pos = 0, line_no = 0;
  while (pos <= text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(pos, end - pos);
    ++line_no;
    pos = end + 1;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    const std::string trimmed = TrimBlanks(line);
    if (trimmed.empty() || trimmed[0] == '#') {
      if (end == text.size()) break;
      continue;
    }
    if (sep == 0) {
      sep = DetectSeparator(line);
      t.decimal_comma = (sep != ',');
    }
    std::vector<std::string> fields;
    try {
      fields = SplitCsvLine(line, sep, /*trim_unquoted=*/true);
    } catch (const InputError& e) {
      throw InputError(path.string() + ":" + std::to_string(line_no) + ": " + e.what());
    }
    bool all_empty = true;
    for (const auto& f : fields) all_empty = all_empty && f.empty();
    if (!all_empty) {
      std::vector<SheetCell> row;
      row.reserve(fields.size());
      for (auto& f : fields) row.push_back(SheetCell{std::move(f), false, 0.0});
      t.rows.push_back(std::move(row));
      t.row_number.push_back(line_no);
    }
    if (end == text.size()) break;
  }
  if (t.rows.empty()) throw InputError(path.string() + ": the sheet is empty (no header row)");
  return t;
}

SheetTable ReadSheet(const std::filesystem::path& path, const std::string& sheet) {
  std::string ext = path.extension().string();
  for (auto& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext == ".xlsx" || ext == ".xlsm") return ReadXlsxSheet(path, sheet);
  if (ext == ".xls" || ext == ".ods") {
    throw InputError(path.string() + ": '" + ext +
                     "' files are not supported; save the sheet as .xlsx or .csv");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string() + ": cannot open the file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ParseCsvSheet(ss.str(), path);
}

}  // namespace sprung::doe::internal
