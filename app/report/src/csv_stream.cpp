#include "sprung/report/csv_stream.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <fstream>
#include <set>
#include <sstream>
#include <system_error>

#include "sprung/atomic_file.h"
#include "sprung/errors.h"

namespace sprung::report {

namespace {

std::string ErrnoText(int err) { return std::error_code(err, std::generic_category()).message(); }

std::string JoinNames(const std::vector<std::string>& names) {
  std::string s;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (i) s += ",";
    s += names[i];
  }
  return s;
}

// Splits complete CSV records (each ending with '\n' outside quotes) into
// fields. `text` holds only complete records. Calls `on_record(fields, line)`.
template <typename F>
void ParseRecords(std::string_view text, F&& on_record) {
  std::vector<std::string> fields;
  std::string field;
  bool in_quotes = false;
  bool record_has_content = false;
  int line = 1;
  int record_line = 1;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char ch = text[i];
    if (in_quotes) {
      if (ch == '"') {
        if (i + 1 < text.size() && text[i + 1] == '"') {
          field += '"';
          ++i;
        } else {
          in_quotes = false;
        }
      } else {
        if (ch == '\n') ++line;
        field += ch;
      }
      continue;
    }
    if (ch == '"') {
      in_quotes = true;
      record_has_content = true;
    } else if (ch == ',') {
      fields.push_back(std::move(field));
      field.clear();
      record_has_content = true;
    } else if (ch == '\n') {
      if (!field.empty() && field.back() == '\r') field.pop_back();
      if (record_has_content || !field.empty()) {
        fields.push_back(std::move(field));
        on_record(fields, record_line);
      }
      fields.clear();
      field.clear();
      record_has_content = false;
      ++line;
      record_line = line;
    } else {
      field += ch;
    }
  }
}

}  // namespace

RecoveredCsv CsvStreamWriter::RecoverCsv(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    throw InputError("cannot recover '" + path.string() + "': file does not exist");
  }
  std::string text;
  {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw InputError("cannot read '" + path.string() + "'");
    std::ostringstream ss;
    ss << in.rdbuf();
    text = std::move(ss).str();
  }
  // End of the last complete record: a '\n' outside quotes.
  std::size_t complete_end = 0;
  bool in_quotes = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '"') {
      in_quotes = !in_quotes;  // "" inside quotes toggles twice: no net change
    } else if (text[i] == '\n' && !in_quotes) {
      complete_end = i + 1;
    }
  }
  RecoveredCsv out;
  if (complete_end < text.size()) {
    out.bytes_removed = text.size() - complete_end;
    if (::truncate(path.c_str(), static_cast<off_t>(complete_end)) != 0) {
      throw InputError("cannot truncate the partial last line of '" + path.string() +
                       "': " + ErrnoText(errno));
    }
    const int fd = ::open(path.c_str(), O_WRONLY | O_CLOEXEC);
    if (fd >= 0) {
      ::fdatasync(fd);
      ::close(fd);
    }
    text.resize(complete_end);
  }
  std::string_view body = text;
  if (body.substr(0, 3) == "\xEF\xBB\xBF") body.remove_prefix(3);
  bool have_header = false;
  ParseRecords(body, [&](std::vector<std::string>& fields, int line) {
    if (!have_header) {
      out.columns = std::move(fields);
      have_header = true;
      return;
    }
    if (fields.size() != out.columns.size()) {
      throw InputError(path.string() + ":" + std::to_string(line) + ": row has " +
                       std::to_string(fields.size()) + " fields, expected " +
                       std::to_string(out.columns.size()) + " as in the header");
    }
    out.rows.push_back(std::move(fields));
  });
  return out;
}

CsvStreamWriter::CsvStreamWriter(const std::filesystem::path& path,
                                 std::vector<std::string> columns, const CsvStreamOptions& options)
    : path_(path), columns_(std::move(columns)), options_(options) {
  options_.Validate();
  if (columns_.empty()) {
    throw InputError("results file '" + path_.string() + "': no columns given");
  }
  std::set<std::string> seen;
  for (const auto& c : columns_) {
    if (c.empty()) throw InputError("results file '" + path_.string() + "': empty column name");
    if (!seen.insert(c).second) {
      throw InputError("results file '" + path_.string() + "': duplicate column '" + c + "'");
    }
  }
  std::error_code ec;
  bool fresh = true;
  if (std::filesystem::exists(path_, ec) && std::filesystem::file_size(path_, ec) > 0) {
    RecoveredCsv rec = RecoverCsv(path_);
    if (!rec.columns.empty()) {
      fresh = false;
      if (rec.columns != columns_) {
        throw InputError("results file '" + path_.string() + "' has columns [" +
                         JoinNames(rec.columns) + "] but this run writes [" + JoinNames(columns_) +
                         "]; use another output file or remove the old one");
      }
      existing_rows_ = std::move(rec.rows);
    }
  }
  CreateParentFolders(path_);
  fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    throw InputError("cannot open results file '" + path_.string() + "': " + ErrnoText(errno));
  }
  if (fresh) {
    try {
      WriteAll(FormatCsvHeader(columns_));
    } catch (...) {
      ::close(fd_);
      fd_ = -1;
      throw;
    }
    if (path_.has_parent_path()) {
      const int dfd = ::open(path_.parent_path().c_str(), O_RDONLY | O_CLOEXEC);
      if (dfd >= 0) {
        ::fsync(dfd);
        ::close(dfd);
      }
    }
  }
}

CsvStreamWriter::~CsvStreamWriter() {
  if (fd_ >= 0) ::close(fd_);
}

void CsvStreamWriter::WriteAll(const std::string& text) {
  // One write() call normally writes the whole line; loop only on short writes.
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd_, text.data() + done, text.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw InputError("cannot write to results file '" + path_.string() +
                       "': " + ErrnoText(errno));
    }
    done += static_cast<std::size_t>(n);
  }
  if (options_.sync_each_row && ::fdatasync(fd_) != 0) {
    throw InputError("cannot flush results file '" + path_.string() +
                     "' to disk: " + ErrnoText(errno));
  }
}

void CsvStreamWriter::Append(const std::vector<Cell>& row) {
  if (row.size() != columns_.size()) {
    throw InputError("results file '" + path_.string() + "': row has " +
                     std::to_string(row.size()) + " cells, expected " +
                     std::to_string(columns_.size()) + " (" + JoinNames(columns_) + ")");
  }
  const std::string line = FormatCsvLine(row);
  std::lock_guard<std::mutex> lock(mutex_);
  WriteAll(line);
  ++rows_appended_;
}

void CsvStreamWriter::AppendNumbers(const std::vector<double>& row) {
  Append(std::vector<Cell>(row.begin(), row.end()));
}

std::size_t CsvStreamWriter::rows_appended() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return rows_appended_;
}

}  // namespace sprung::report
