#include "sprung/report/table.h"

#include <fcntl.h>
#include <unistd.h>
#include <xlsxwriter.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <set>

#include "sprung/atomic_file.h"
#include "sprung/errors.h"

namespace sprung::report {

void Table::Validate() const {
  for (std::size_t c = 0; c < columns.size(); ++c) {
    if (columns[c].empty()) {
      throw InputError("table: column " + std::to_string(c + 1) + " has an empty name");
    }
  }
  for (std::size_t r = 0; r < rows.size(); ++r) {
    if (rows[r].size() != columns.size()) {
      throw InputError("table: row " + std::to_string(r + 1) + " has " +
                       std::to_string(rows[r].size()) + " cells, expected " +
                       std::to_string(columns.size()) + " (one per column)");
    }
  }
}

Table TableFromColumns(const std::vector<std::string>& names,
                       const std::vector<std::vector<double>>& columns) {
  if (names.size() != columns.size()) {
    throw InputError("TableFromColumns: " + std::to_string(names.size()) + " names but " +
                     std::to_string(columns.size()) + " columns");
  }
  Table t;
  t.columns = names;
  const std::size_t n = columns.empty() ? 0 : columns[0].size();
  for (std::size_t c = 0; c < columns.size(); ++c) {
    if (columns[c].size() != n) {
      throw InputError("TableFromColumns: column '" + names[c] + "' has " +
                       std::to_string(columns[c].size()) + " values, expected " +
                       std::to_string(n) + " like column '" + names[0] + "'");
    }
  }
  t.rows.assign(n, std::vector<Cell>(columns.size()));
  for (std::size_t r = 0; r < n; ++r) {
    for (std::size_t c = 0; c < columns.size(); ++c) t.rows[r][c] = columns[c][r];
  }
  return t;
}

std::string FormatDoubleRoundTrip(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  char buf[64];
  auto res = std::to_chars(buf, buf + sizeof(buf), value);
  SPRUNG_ASSERT(res.ec == std::errc());
  return std::string(buf, res.ptr);
}

std::string CellToCsvText(const Cell& cell) {
  switch (cell.index()) {
    case 1:
      return FormatDoubleRoundTrip(std::get<double>(cell));
    case 2:
      return std::to_string(std::get<long long>(cell));
    case 3:
      return std::get<std::string>(cell);
    default:
      return {};
  }
}

std::string CellToDisplayText(const Cell& cell, int significant_digits) {
  SPRUNG_ASSERT(significant_digits >= 1 && significant_digits <= 17);
  if (const double* d = std::get_if<double>(&cell)) {
    if (std::isnan(*d)) return "NaN";
    if (std::isinf(*d)) return *d > 0 ? "inf" : "-inf";
    char buf[64];
    std::snprintf(buf, sizeof(buf), "%.*g", significant_digits, *d);
    return buf;
  }
  return CellToCsvText(cell);
}

std::string QuoteCsvField(const std::string& field, char separator) {
  bool need = !field.empty() && (field.front() == ' ' || field.back() == ' ' ||
                                 field.front() == '\t' || field.back() == '\t');
  for (char ch : field) {
    if (ch == separator || ch == '"' || ch == '\n' || ch == '\r') {
      need = true;
      break;
    }
  }
  if (!need) return field;
  std::string out;
  out.reserve(field.size() + 2);
  out += '"';
  for (char ch : field) {
    if (ch == '"') out += '"';
    out += ch;
  }
  out += '"';
  return out;
}

std::string FormatCsvLine(const std::vector<Cell>& cells) {
  std::string line;
  for (std::size_t i = 0; i < cells.size(); ++i) {
    if (i) line += ',';
    if (const auto* s = std::get_if<std::string>(&cells[i])) {
      line += QuoteCsvField(*s);
    } else {
      line += CellToCsvText(cells[i]);
    }
  }
  line += '\n';
  return line;
}

std::string FormatCsvHeader(const std::vector<std::string>& names) {
  std::string line;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (i) line += ',';
    line += QuoteCsvField(names[i]);
  }
  line += '\n';
  return line;
}

void WriteCsv(const std::filesystem::path& path, const Table& table) {
  try {
    table.Validate();
  } catch (const InputError& e) {
    throw InputError("cannot write '" + path.string() + "': " + e.what());
  }
  WriteFileAtomic(path, [&](std::ostream& out) {
    const std::string header = FormatCsvHeader(table.columns);
    out.write(header.data(), static_cast<std::streamsize>(header.size()));
    for (const auto& row : table.rows) {
      const std::string line = FormatCsvLine(row);
      out.write(line.data(), static_cast<std::streamsize>(line.size()));
    }
  });
}

std::string SanitizeSheetName(const std::string& name) {
  std::string out;
  for (char ch : name) {
    if (std::string_view("[]:*?/\\").find(ch) != std::string_view::npos) {
      out += '_';
    } else {
      out += ch;
    }
  }
  // Excel forbids a leading or trailing apostrophe.
  if (!out.empty() && out.front() == '\'') out.front() = '_';
  if (!out.empty() && out.back() == '\'') out.back() = '_';
  if (out.size() > 31) {
    out.resize(31);
    // Do not cut a UTF-8 sequence in half.
    while (!out.empty() && (static_cast<unsigned char>(out.back()) & 0xC0) == 0x80) out.pop_back();
    if (!out.empty() && (static_cast<unsigned char>(out.back()) & 0x80)) out.pop_back();
  }
  if (out.empty()) out = "Sheet";
  return out;
}

namespace {

constexpr std::size_t kXlsxMaxRows = 1048576;
constexpr std::size_t kXlsxMaxCols = 16384;
constexpr std::size_t kXlsxMaxString = 32767;

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// Number of characters (UTF-8 code points) of a string, for column widths.
std::size_t DisplayLength(const std::string& s) {
  std::size_t n = 0;
  for (unsigned char c : s) n += (c & 0xC0) != 0x80;
  return n;
}

void FsyncFile(const std::filesystem::path& p) {
  const int fd = ::open(p.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

void Check(lxw_error err, const std::filesystem::path& path, const std::string& what) {
  if (err != LXW_NO_ERROR) {
    throw InputError("cannot write '" + path.string() + "': " + what + ": " + lxw_strerror(err));
  }
}

}  // namespace

void WriteXlsx(const std::filesystem::path& path, const std::vector<NamedTable>& sheets) {
  if (sheets.empty()) throw InputError("cannot write '" + path.string() + "': no sheets given");
  for (const auto& s : sheets) {
    try {
      s.table.Validate();
    } catch (const InputError& e) {
      throw InputError("cannot write '" + path.string() + "', sheet '" + s.name + "': " + e.what());
    }
    if (s.table.rows.size() + 1 > kXlsxMaxRows || s.table.columns.size() > kXlsxMaxCols) {
      throw InputError("cannot write '" + path.string() + "', sheet '" + s.name +
                       "': " + std::to_string(s.table.rows.size()) + " rows x " +
                       std::to_string(s.table.columns.size()) +
                       " columns exceed the Excel limits (1048575 data rows, 16384 columns); "
                       "write CSV instead");
    }
  }
  CreateParentFolders(path);
  std::error_code ec;
  static std::atomic<unsigned> counter{0};
  std::filesystem::path tmp = path;
  tmp += ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++);

  lxw_workbook_options options{};
  options.constant_memory = LXW_FALSE;
  options.use_zip64 = LXW_FALSE;
  lxw_workbook* wb = workbook_new_opt(tmp.c_str(), &options);
  if (!wb) throw InputError("cannot write '" + tmp.string() + "': cannot create workbook");
  try {
    lxw_format* bold = workbook_add_format(wb);
    format_set_bold(bold);
    format_set_bottom(bold, LXW_BORDER_THIN);

    std::set<std::string> used;  // case-insensitive, as Excel compares names
    for (std::size_t si = 0; si < sheets.size(); ++si) {
      const Table& t = sheets[si].table;
      std::string base = SanitizeSheetName(
          sheets[si].name.empty() ? "Sheet" + std::to_string(si + 1) : sheets[si].name);
      std::string name = base;
      for (int k = 2; used.count(Lower(name)); ++k) {
        const std::string suffix = " (" + std::to_string(k) + ")";
        name = base.substr(0, 31 - suffix.size()) + suffix;
      }
      used.insert(Lower(name));
      lxw_worksheet* ws = workbook_add_worksheet(wb, name.c_str());
      if (!ws)
        throw InputError("cannot write '" + path.string() + "': bad sheet name '" + name + "'");

      std::vector<std::size_t> width(t.columns.size(), 8);
      for (std::size_t c = 0; c < t.columns.size(); ++c) {
        Check(worksheet_write_string(ws, 0, static_cast<lxw_col_t>(c), t.columns[c].c_str(), bold),
              path, "sheet '" + name + "' header");
        width[c] = std::max(width[c], DisplayLength(t.columns[c]) + 2);
      }
      for (std::size_t r = 0; r < t.rows.size(); ++r) {
        const auto row = static_cast<lxw_row_t>(r + 1);
        for (std::size_t c = 0; c < t.columns.size(); ++c) {
          const auto col = static_cast<lxw_col_t>(c);
          const Cell& cell = t.rows[r][c];
          lxw_error err = LXW_NO_ERROR;
          std::size_t len = 0;
          if (const double* d = std::get_if<double>(&cell)) {
            if (std::isinf(*d)) {
              err = worksheet_write_string(ws, row, col, *d > 0 ? "inf" : "-inf", nullptr);
              len = 4;
            } else if (!std::isnan(*d)) {
              err = worksheet_write_number(ws, row, col, *d, nullptr);
              len = std::min<std::size_t>(CellToDisplayText(cell, 10).size(), 12);
            }
          } else if (const long long* i = std::get_if<long long>(&cell)) {
            err = worksheet_write_number(ws, row, col, static_cast<double>(*i), nullptr);
            len = std::to_string(*i).size();
          } else if (const std::string* s = std::get_if<std::string>(&cell)) {
            if (!s->empty()) {
              if (s->size() > kXlsxMaxString) {
                err = worksheet_write_string(ws, row, col, s->substr(0, kXlsxMaxString).c_str(),
                                             nullptr);
              } else {
                err = worksheet_write_string(ws, row, col, s->c_str(), nullptr);
              }
              len = DisplayLength(*s);
            }
          }
          Check(err, path,
                "sheet '" + name + "' row " + std::to_string(r + 1) + " column '" + t.columns[c] +
                    "'");
          width[c] = std::max(width[c], len + 1);
        }
      }
      for (std::size_t c = 0; c < t.columns.size(); ++c) {
        const double w = static_cast<double>(std::min<std::size_t>(width[c], 60));
        worksheet_set_column(ws, static_cast<lxw_col_t>(c), static_cast<lxw_col_t>(c), w, nullptr);
      }
      worksheet_freeze_panes(ws, 1, 0);
      if (!t.columns.empty()) {
        worksheet_autofilter(ws, 0, 0, static_cast<lxw_row_t>(t.rows.size()),
                             static_cast<lxw_col_t>(t.columns.size() - 1));
      }
    }
  } catch (...) {
    workbook_close(wb);
    std::filesystem::remove(tmp, ec);
    throw;
  }
  const lxw_error err = workbook_close(wb);
  if (err != LXW_NO_ERROR) {
    std::filesystem::remove(tmp, ec);
    throw InputError("cannot write '" + tmp.string() + "': " + lxw_strerror(err));
  }
  FsyncFile(tmp);
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw InputError("cannot rename '" + tmp.string() + "' to '" + path.string() +
                     "': " + ec.message());
  }
}

}  // namespace sprung::report
