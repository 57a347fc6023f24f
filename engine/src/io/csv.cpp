// Reading numeric CSV tables. See sprung/csv.h.
#include "sprung/csv.h"

#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <tuple>
#include <set>
#include <sstream>
#include <string>
#include <system_error>

#include "io/io_internal.h"
#include "sprung/errors.h"

namespace sprung {

namespace {

std::string SeparatorName(char c) {
  if (c == '\t') return "tab";
  if (c == 0) return "auto (0)";
  const auto u = static_cast<unsigned char>(c);
  if (u < 0x20 || u >= 0x7f) {
    static constexpr char kHex[] = "0123456789abcdef";
    return std::string("byte 0x") + kHex[u >> 4] + kHex[u & 15];
  }
  return std::string("'") + c + "'";
}

std::string JoinNames(const std::vector<std::string>& names) {
  std::string out;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (i) out += ", ";
    if (i == 40) {
      out += "... (" + std::to_string(names.size()) + " columns)";
      break;
    }
    out += names[i];
  }
  return out.empty() ? std::string("(none)") : out;
}

std::string Where(const std::filesystem::path& path, std::size_t line) {
  std::string s = path.string();
  if (line > 0) {
    s += ':';
    s += std::to_string(line);
  }
  s += ": ";
  return s;
}

bool IsMissingMarker(std::string_view cell) {
  if (cell.empty()) return true;
  if (cell.size() != 3) return false;
  const auto lo = [](char c) { return c >= 'A' && c <= 'Z' ? char(c - 'A' + 'a') : c; };
  return lo(cell[0]) == 'n' && lo(cell[1]) == 'a' && lo(cell[2]) == 'n';
}

// Counts `sep` outside double quotes.
std::size_t CountOutsideQuotes(std::string_view line, char sep) {
  std::size_t n = 0;
  bool quoted = false;
  for (char c : line) {
    if (c == '"')
      quoted = !quoted;
    else if (c == sep && !quoted)
      ++n;
  }
  return n;
}

}  // namespace

void CsvReadOptions::Validate() const {
  if (separator != 0 && separator != ',' && separator != ';' && separator != '\t') {
    throw InputError("CsvReadOptions.separator must be ',', ';', tab or 0 (detect), got " +
                     SeparatorName(separator));
  }
  if (comment != 0) {
    const bool bad = comment == '"' || comment == ',' || comment == ';' || comment == '\t' ||
                     comment == ' ' || comment == '.' || comment == '-' || comment == '+' ||
                     (comment >= '0' && comment <= '9') || comment == '\r' || comment == '\n';
    if (bad) {
      throw InputError("CsvReadOptions.comment cannot be " + SeparatorName(comment) +
                       " (it would clash with separators, quotes or numbers); use '#' or 0 "
                       "for none");
    }
  }
  std::set<std::string> seen;
  for (const auto& name : required_columns) {
    if (detail::Trim(name).empty()) {
      throw InputError("CsvReadOptions.required_columns contains an empty name");
    }
    if (!seen.insert(name).second) {
      throw InputError("CsvReadOptions.required_columns lists '" + name + "' twice");
    }
  }
}

int CsvTable::Find(std::string_view name) const {
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (columns[i] == name) return static_cast<int>(i);
  }
  return -1;
}

const std::vector<double>& CsvTable::Column(std::string_view name) const {
  const int i = Find(name);
  if (i < 0) {
    std::string msg = Where(path, 0) + "no column '" + std::string(name) + "'";
    const std::string near = detail::NearestWord(name, columns);
    if (!near.empty()) msg += " (did you mean '" + near + "'?)";
    throw InputError(msg + "; the file has: " + JoinNames(columns));
  }
  return data[static_cast<std::size_t>(i)];
}

std::vector<std::string> SplitCsvLine(std::string_view line, char separator, bool trim_unquoted) {
  const auto blank = [separator](char c) { return (c == ' ' || c == '\t') && c != separator; };
  std::vector<std::string> cells;
  std::string cell;
  std::size_t i = 0;
  const std::size_t n = line.size();
  for (;;) {
    cell.clear();
    // Leading blanks before an opening quote are dropped.
    std::size_t j = i;
    while (j < n && blank(line[j])) ++j;
    if (j < n && line[j] == '"') {
      std::size_t k = j + 1;
      bool closed = false;
      while (k < n) {
        if (line[k] == '"') {
          if (k + 1 < n && line[k + 1] == '"') {
            cell += '"';
            k += 2;
            continue;
          }
          closed = true;
          ++k;
          break;
        }
        cell += line[k++];
      }
      if (!closed) {
        throw InputError("unterminated quote in cell " + std::to_string(cells.size() + 1));
      }
      // Only blanks may follow the closing quote before the separator.
      while (k < n && blank(line[k])) ++k;
      if (k < n && line[k] != separator) {
        throw InputError("unexpected text after the closing quote in cell " +
                         std::to_string(cells.size() + 1));
      }
      cells.push_back(cell);
      if (k >= n) break;
      i = k + 1;  // past the separator
    } else {
      std::size_t k = i;
      while (k < n && line[k] != separator) ++k;
      std::size_t b = i, e = k;
      if (trim_unquoted) {
        while (b < e && blank(line[b])) ++b;
        while (e > b && blank(line[e - 1])) --e;
      }
      cells.emplace_back(line.substr(b, e - b));
      if (k >= n) break;
      i = k + 1;
    }
  }
  return cells;
}

CsvTable ParseCsv(std::string_view text, const std::filesystem::path& virtual_path,
                  const CsvReadOptions& options) {
  options.Validate();
  CsvTable table;
  table.path = virtual_path;

  if (text.size() >= 2 && ((static_cast<unsigned char>(text[0]) == 0xFF &&
                            static_cast<unsigned char>(text[1]) == 0xFE) ||
                           (static_cast<unsigned char>(text[0]) == 0xFE &&
                            static_cast<unsigned char>(text[1]) == 0xFF))) {
    throw InputError(Where(virtual_path, 0) +
                     "the file is UTF-16 text; save it as CSV (UTF-8 or plain text)");
  }
  if (text.size() >= 3 && text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);

  char sep = options.separator;
  bool decimal_comma = false;
  std::size_t ncols = 0;
  bool have_header = false;
  std::size_t header_line = 0;
  std::size_t line_no = 0;
  std::size_t pos = 0;
  std::vector<std::string_view> views;  // cells of the current line
  std::vector<std::string> quoted;      // storage for unquoted cells
  std::string scratch;                  // a cell with its decimal comma replaced

  while (pos < text.size()) {
    // Next line: ends at \n, \r\n or a lone \r.
    std::size_t end = pos;
    while (end < text.size() && text[end] != '\n' && text[end] != '\r') ++end;
    std::string_view line = text.substr(pos, end - pos);
    if (end >= text.size()) {
      pos = end;
    } else if (text[end] == '\r' && end + 1 < text.size() && text[end + 1] == '\n') {
      pos = end + 2;
    } else {
      pos = end + 1;
    }
    ++line_no;
    if (line_no > static_cast<std::size_t>(std::numeric_limits<int>::max())) {
      throw InputError(Where(virtual_path, 0) + "too many lines");
    }
    if (line.find('\0') != std::string_view::npos) {
      throw InputError(Where(virtual_path, line_no) +
                       "NUL byte: this is not a text file (expected UTF-8 CSV)");
    }
    const std::string_view trimmed = detail::Trim(line);
    if (trimmed.empty()) continue;
    if (options.comment != 0 && trimmed.front() == options.comment) {
      std::string_view body = detail::Trim(trimmed.substr(1));
      // "# key: value" or "# key = value", whichever separator comes first.
      const std::size_t colon = body.find_first_of(":=");
      if (colon != std::string_view::npos) {
        const std::string_view key = detail::Trim(body.substr(0, colon));
        if (!key.empty()) {
          table.header[std::string(key)] = std::string(detail::Trim(body.substr(colon + 1)));
        }
      }
      continue;
    }

    if (!have_header) {
      if (sep == 0) {
        // Detect: the most frequent of tab, ';', ',' outside quotes.
        std::size_t best = 0;
        sep = ',';
        for (char cand : {'\t', ';', ','}) {
          const std::size_t c = CountOutsideQuotes(line, cand);
          if (c > best) {
            best = c;
            sep = cand;
          }
        }
      }
      decimal_comma = options.allow_decimal_comma && sep != ',';
      std::vector<std::string> names;
      try {
        names = SplitCsvLine(line, sep);
      } catch (const InputError& e) {
        throw InputError(Where(virtual_path, line_no) + "header: " + e.what());
      }
      for (auto& n : names) n = std::string(detail::Trim(n));
      while (!names.empty() && names.back().empty()) names.pop_back();
      if (names.empty()) {
        throw InputError(Where(virtual_path, line_no) +
                         "the header line has no column names (expected e.g. "
                         "'time_s,pressure_pa')");
      }
      std::size_t numeric = 0;
      for (std::size_t c = 0; c < names.size(); ++c) {
        if (names[c].empty()) {
          throw InputError(Where(virtual_path, line_no) + "column " + std::to_string(c + 1) +
                           " of the header has no name");
        }
        for (std::size_t d = 0; d < c; ++d) {
          if (names[d] == names[c]) {
            throw InputError(Where(virtual_path, line_no) + "duplicate column name '" + names[c] +
                             "' (columns " + std::to_string(d + 1) + " and " +
                             std::to_string(c + 1) + ")");
          }
        }
        double v;
        std::string cell = names[c];
        if (decimal_comma && cell.find(',') != std::string::npos) cell[cell.find(',')] = '.';
        if (detail::ParseStrictNumber(cell, &v, nullptr)) ++numeric;
      }
      if (numeric == names.size()) {
        throw InputError(Where(virtual_path, line_no) +
                         "the first line looks like numbers; expected a header line of column "
                         "names (e.g. 'time_s,pressure_pa')");
      }
      table.columns = std::move(names);
      ncols = table.columns.size();
      table.data.assign(ncols, {});
      {
        // Reserve for the remaining lines (an upper bound on the rows) so that
        // big files do not reallocate column by column.
        const std::string_view rest = text.substr(pos);
        const std::size_t lines =
            static_cast<std::size_t>(std::count(rest.begin(), rest.end(), '\n')) + 1;
        for (auto& col : table.data) col.reserve(lines);
        table.line_of_row.reserve(lines);
      }
      have_header = true;
      header_line = line_no;
      for (const auto& req : options.required_columns) {
        if (table.Find(req) < 0) {
          std::string msg = Where(virtual_path, line_no) + "missing column '" + req + "'";
          const std::string near = detail::NearestWord(req, table.columns);
          if (!near.empty()) msg += " (did you mean '" + near + "'?)";
          throw InputError(msg + "; the file has: " + JoinNames(table.columns) + " (separator " +
                           SeparatorName(sep) + ")");
        }
      }
      continue;
    }

    // Fast path without quotes: views into the text, no allocation per cell.
    views.clear();
    if (line.find('"') == std::string_view::npos) {
      std::size_t start = 0;
      for (;;) {
        const std::size_t k = line.find(sep, start);
        if (k == std::string_view::npos) {
          views.push_back(line.substr(start));
          break;
        }
        views.push_back(line.substr(start, k - start));
        start = k + 1;
      }
    } else {
      try {
        quoted = SplitCsvLine(line, sep);
      } catch (const InputError& e) {
        throw InputError(Where(virtual_path, line_no) + e.what());
      }
      for (const auto& q : quoted) views.emplace_back(q);
    }
    bool blank = true;
    for (const auto& v : views) blank = blank && detail::Trim(v).empty();
    if (blank) continue;  // e.g. ",,," left by a spreadsheet
    std::size_t count = views.size();
    while (count > ncols && detail::Trim(views[count - 1]).empty()) --count;
    if (count != ncols) {
      std::string msg = Where(virtual_path, line_no) + std::to_string(count) +
                        (count == 1 ? " cell" : " cells") + ", expected " + std::to_string(ncols) +
                        " as in the header (line " + std::to_string(header_line) + ": " +
                        JoinNames(table.columns) + "; separator " + SeparatorName(sep) + ")";
      if (count == 1 && detail::Trim(views[0]).find_first_of(" \t;,") != std::string_view::npos) {
        msg += "; is this line separated differently from the header?";
      }
      throw InputError(msg);
    }
    for (std::size_t c = 0; c < ncols; ++c) {
      std::string_view cell = detail::Trim(views[c]);
      double v = 0.0;
      if (IsMissingMarker(cell)) {
        if (!options.allow_missing) {
          throw InputError(
              Where(virtual_path, line_no) + "column '" + table.columns[c] +
              "': " + (cell.empty() ? std::string("empty cell") : "'" + std::string(cell) + "'") +
              ", a number is required");
        }
        v = std::numeric_limits<double>::quiet_NaN();
      } else {
        std::string why;
        bool ok = true;
        const std::size_t comma = cell.find(',');
        if (decimal_comma && comma != std::string_view::npos) {
          if (cell.find('.') != std::string_view::npos) {
            ok = false;
            why = "not a number (both '.' and ',' in it)";
          } else {
            scratch.assign(cell);
            scratch[comma] = '.';
            cell = scratch;
          }
        }
        if (ok) ok = detail::ParseStrictNumber(cell, &v, &why);
        if (!ok) {
          const std::string_view raw = detail::Trim(views[c]);
          std::string msg = Where(virtual_path, line_no) + "column '" + table.columns[c] +
                            "': " + detail::QuoteForMessage(raw, 40) + " is " + why;
          if (why.find("comma") != std::string::npos && sep == ',') {
            msg += " (the separator is ','; write decimals with a point or use ';' as separator)";
          } else if (raw.find(' ') != std::string_view::npos ||
                     (sep != '\t' && raw.find('\t') != std::string_view::npos)) {
            msg += " (values must be separated by " + SeparatorName(sep) + ")";
          }
          throw InputError(msg);
        }
      }
      table.data[c].push_back(v);
    }
    table.line_of_row.push_back(static_cast<int>(line_no));
  }

  if (!have_header) {
    throw InputError(Where(virtual_path, 0) +
                     "empty file: expected a header line of column names, then numbers");
  }
  if (table.line_of_row.empty()) {
    throw InputError(Where(virtual_path, header_line) + "no data rows after the header line (" +
                     JoinNames(table.columns) + ")");
  }
  return table;
}

namespace {

// Process-wide cache of parsed CSV files (DoE sweeps rebuild the model of
// every run, and with it the pressure map and curve tables): keyed by the
// path as given, the read options, the file size and its modification time;
// entries are immutable and shared, the caller gets a copy. Errors are never
// cached (a bad file is re-read and reported every time).
struct CsvCacheKey {
  std::string path, options;
  std::uintmax_t size;
  std::int64_t mtime_s, mtime_ns;
  bool operator<(const CsvCacheKey& o) const {
    return std::tie(path, options, size, mtime_s, mtime_ns) <
           std::tie(o.path, o.options, o.size, o.mtime_s, o.mtime_ns);
  }
};

std::string OptionsKey(const CsvReadOptions& o) {
  std::string k{o.separator, o.allow_decimal_comma ? '1' : '0', o.comment, o.allow_missing ? '1' : '0'};
  for (const auto& c : o.required_columns) k += '\x1f' + c;
  return k;
}

std::mutex g_csv_cache_mutex;
std::map<CsvCacheKey, std::shared_ptr<const CsvTable>> g_csv_cache;
constexpr std::size_t kCsvCacheEntries = 64;
constexpr std::uintmax_t kCsvCacheMaxBytes = 16u << 20;

CsvTable ReadCsvUncached(const std::filesystem::path& path, const CsvReadOptions& options) {
  std::error_code ec;
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    const int err = errno;
    throw InputError("cannot open CSV file '" + path.string() + "': " +
                     (std::filesystem::exists(path, ec) ? std::strerror(err) : "no such file"));
  }
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) throw InputError("cannot read CSV file '" + path.string() + "'");
  return ParseCsv(buffer.str(), path, options);
}

}  // namespace

CsvTable ReadCsv(const std::filesystem::path& path, const CsvReadOptions& options) {
  options.Validate();
  // One stat() for the folder check and the cache key (a sweep reads the
  // case's tables once per run).
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) return ReadCsvUncached(path, options);  // names the error
  if (S_ISDIR(st.st_mode)) throw InputError(path.string() + ": is a folder, expected a CSV file");
  const auto size = static_cast<std::uintmax_t>(st.st_size);
  if (!S_ISREG(st.st_mode) || size > kCsvCacheMaxBytes) return ReadCsvUncached(path, options);
  const CsvCacheKey key{path.string(), OptionsKey(options), size,
                        static_cast<std::int64_t>(st.st_mtim.tv_sec),
                        static_cast<std::int64_t>(st.st_mtim.tv_nsec)};
  {
    std::lock_guard<std::mutex> lock(g_csv_cache_mutex);
    auto it = g_csv_cache.find(key);
    if (it != g_csv_cache.end()) return *it->second;
  }
  auto table = std::make_shared<const CsvTable>(ReadCsvUncached(path, options));
  {
    std::lock_guard<std::mutex> lock(g_csv_cache_mutex);
    if (g_csv_cache.size() >= kCsvCacheEntries) g_csv_cache.clear();
    g_csv_cache.emplace(key, table);
  }
  return *table;
}

}  // namespace sprung
