// Results tables: row formatting, streaming file recovery, shards, merging.
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>
#include <ctime>

#include "sprung/atomic_file.h"
#include "sprung/csv.h"
#include "sprung/errors.h"
#include "sweep_internal.h"

namespace sprung::doe {

using namespace internal;

std::string ColumnName(std::string_view name, std::string_view unit) {
  std::string s(name);
  std::string u;
  for (char c : unit) {
    if (c == '/')
      u += "_per_";
    else if (c == ' ' || c == '*' || c == '.')
      u += '_';
    else if (c == '^')
      continue;
    else
      u += c;
  }
  if (!u.empty()) s += "_" + u;
  return s;
}

std::vector<std::string> TableHeader(const ValueDesign& design,
                                     const std::vector<std::string>& response_names) {
  std::vector<std::string> h{"run_id"};
  for (std::size_t i = 0; i < design.names.size(); ++i) {
    h.push_back(ColumnName(design.names[i], i < design.units.size() ? design.units[i] : ""));
  }
  for (const auto& r : response_names) h.push_back(r);
  h.push_back("status");
  h.push_back("message");
  return h;
}

void RunnerOptions::Validate() const {
  if (table_path.empty()) throw InputError("runner: table_path is empty");
  if (!(sync_interval_s >= 0.0) || !std::isfinite(sync_interval_s)) {
    throw InputError("runner: sync_interval_s = " + std::to_string(sync_interval_s) +
                     " s; expected a finite number >= 0");
  }
  if (!(write_interval_s >= 0.0) || !std::isfinite(write_interval_s)) {
    throw InputError("runner: write_interval_s = " + std::to_string(write_interval_s) +
                     " s; expected a finite number >= 0");
  }
  if (response_names.empty()) {
    throw InputError("runner: response_names is empty; list the responses the callback returns");
  }
  std::set<std::string> seen;
  for (const auto& r : response_names) {
    if (r.empty() || r.find_first_of(",\"\r\n") != std::string::npos) {
      throw InputError("runner: bad response name '" + r +
                       "'; expected a non-empty name without ',', '\"' or newline");
    }
    if (r == "run_id" || r == "status" || r == "message") {
      throw InputError("runner: response name '" + r + "' is reserved");
    }
    if (!seen.insert(r).second) throw InputError("runner: duplicate response name '" + r + "'");
  }
  if (!(progress_interval_s >= 0)) throw InputError("runner: progress_interval_s must be >= 0");
  if (mpi_chunk == 0) throw InputError("runner: mpi_chunk must be >= 1");
  if (!stream_path.empty() &&
      std::filesystem::absolute(stream_path) == std::filesystem::absolute(table_path)) {
    throw InputError("runner: stream_path and table_path must differ ('" + table_path.string() +
                     "')");
  }
}

Shard ParseShard(std::string_view text) {
  const auto slash = text.find('/');
  Shard s;
  auto bad = [&] {
    return InputError("--shard '" + std::string(text) +
                      "': expected i/N with 0 <= i < N, e.g. 0/4 .. 3/4");
  };
  if (slash == std::string_view::npos) throw bad();
  double i = 0, n = 0;
  if (!ParseNumber(text.substr(0, slash), false, &i) ||
      !ParseNumber(text.substr(slash + 1), false, &n) || i != std::floor(i) || n != std::floor(n) ||
      i < 0 || n < 1 || i >= n || n > 1e9) {
    throw bad();
  }
  s.index = static_cast<std::size_t>(i);
  s.count = static_cast<std::size_t>(n);
  return s;
}

std::vector<std::size_t> ShardRunIds(const std::vector<std::size_t>& run_ids, Shard shard,
                                     ShardMode mode) {
  if (shard.count == 0 || shard.index >= shard.count) {
    throw InputError("shard " + std::to_string(shard.index) + "/" + std::to_string(shard.count) +
                     ": expected 0 <= i < N");
  }
  std::vector<std::size_t> out;
  const std::size_t n = run_ids.size();
  if (mode == ShardMode::kStrided) {
    for (std::size_t p = shard.index; p < n; p += shard.count) out.push_back(run_ids[p]);
  } else {
    const std::size_t b = shard.index * n / shard.count, e = (shard.index + 1) * n / shard.count;
    for (std::size_t p = b; p < e; ++p) out.push_back(run_ids[p]);
  }
  return out;
}

namespace internal {

std::string CsvField(std::string_view s) {
  if (s.find_first_of(",\"") == std::string_view::npos) return std::string(s);
  std::string q = "\"";
  for (char c : s) {
    if (c == '"') q += '"';
    q += c;
  }
  q += '"';
  return q;
}

std::string JoinLine(const std::vector<std::string>& fields) {
  std::string line;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    if (i) line += ',';
    line += CsvField(fields[i]);
  }
  return line;
}

std::vector<std::string> SplitTableLine(std::string_view line, const std::string& place) {
  try {
    return SplitCsvLine(line, ',');
  } catch (const InputError& e) {
    throw InputError(place + ": corrupt row (" + e.what() +
                     "); the file was edited by hand? remove the line or the file");
  }
}

namespace {
std::string OneLine(std::string s) {
  for (auto& c : s) {
    if (c == '\n' || c == '\r' || c == '\t') c = ' ';
  }
  return s;
}
}  // namespace

bool FormatRow(std::string* out, std::size_t run_id, const std::vector<FactorValue>& values,
               const RunResult& result, const std::vector<std::string>& response_names) {
  std::string_view status = result.status;
  std::string message_buf;  // only for a bad result
  std::string_view message = result.message;
  bool ok = status == "ok";
  if (!ok && status != "failed") {
    message_buf = "callback returned unknown status '" + result.status + "' (expected ok or failed)" +
                  (result.message.empty() ? "" : ": " + result.message);
    message = message_buf;
    status = "failed";
  }
  // The responses by name (checked) or by position alone (RunResult::values).
  const bool by_name = !result.responses.empty() || result.values.empty();
  if (ok) {
    const std::size_t given = by_name ? result.responses.size() : result.values.size();
    if (given != response_names.size()) {
      ok = false;
      message_buf = "callback returned " + std::to_string(given) + " responses, expected " +
                    std::to_string(response_names.size());
      message = message_buf;
    } else if (by_name) {
      for (std::size_t i = 0; i < response_names.size(); ++i) {
        if (result.responses[i].first != response_names[i]) {
          ok = false;
          message_buf = "callback returned response '" + result.responses[i].first +
                        "' at position " + std::to_string(i) + ", expected '" + response_names[i] +
                        "'";
          message = message_buf;
          break;
        }
      }
    }
    if (!ok) status = "failed";
  }
  // JoinLine of {run id, values, responses, status, message}, appended in
  // place (a row per run, ~100 fields: no vector of field strings, no
  // string per number). Numbers as FormatNumber writes them (AppendNumber:
  // shortest round trip, std::to_chars), straight into the row.
  std::string& line = *out;
  line.clear();
  std::size_t size = 24 + message.size() + status.size() + 25 * response_names.size();
  for (const auto& v : values) size += v.text.size() + 1;
  line.reserve(size);
  char buf[32];
  line.append(buf, std::to_chars(buf, buf + sizeof(buf), run_id).ptr);
  const auto field = [&line](std::string_view s) {
    line += ',';
    if (s.find_first_of(",\"") == std::string_view::npos) {
      line += s;
    } else {
      line += CsvField(s);
    }
  };
  for (const auto& v : values) field(v.text);
  for (std::size_t i = 0; i < response_names.size(); ++i) {
    line += ',';
    if (!ok) continue;
    AppendNumber(&line, by_name ? result.responses[i].second : result.values[i]);
  }
  field(status);
  if (message.find_first_of("\n\r\t") == std::string_view::npos) {
    field(message);
  } else {
    field(OneLine(std::string(message)));
  }
  return !ok;
}

RunResult SafeEvaluate(const EvaluateFn& evaluate, std::size_t run_id,
                       const std::vector<FactorValue>& values) {
  try {
    return evaluate(run_id, values);
  } catch (const std::exception& e) {
    RunResult r;
    r.status = "failed";
    r.message = e.what();
    if (r.message.empty()) r.message = "exception without message";
    return r;
  } catch (...) {
    RunResult r;
    r.status = "failed";
    r.message = "unknown exception";
    return r;
  }
}

TableText ReadTableText(const std::filesystem::path& path) {
  TableText t;
  std::ifstream in(path, std::ios::binary);
  if (!in) return t;
  t.exists = true;
  std::ostringstream ss;
  ss << in.rdbuf();
  const std::string s = ss.str();
  std::size_t pos = 0;
  while (pos < s.size()) {
    const std::size_t nl = s.find('\n', pos);
    if (nl == std::string::npos) {
      t.partial_dropped = true;
      break;
    }
    std::string line = s.substr(pos, nl - pos);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    t.lines.push_back(std::move(line));
    pos = nl + 1;
  }
  return t;
}

void CheckHeader(const std::vector<std::string>& got, const std::vector<std::string>& expected,
                 const std::filesystem::path& file) {
  const std::size_t n = std::min(got.size(), expected.size());
  for (std::size_t i = 0; i < n; ++i) {
    if (got[i] != expected[i]) {
      throw InputError(file.string() + ": header column " + std::to_string(i + 1) + " is '" +
                       got[i] + "' but this sweep writes '" + expected[i] +
                       "'; the table belongs to another sweep (use another results file)");
    }
  }
  if (got.size() != expected.size()) {
    throw InputError(file.string() + ": the header has " + std::to_string(got.size()) +
                     " columns but this sweep writes " + std::to_string(expected.size()) +
                     (got.size() > expected.size() ? " (extra column '" + got[n] + "')"
                                                   : " (missing column '" + expected[n] + "')"));
  }
}

bool RowFailed(const std::vector<std::string>& fields) {
  return fields.size() < 2 || fields[fields.size() - 2] != "ok";
}

namespace {
bool ParseRunId(const std::string& s, std::size_t* id) {
  if (s.empty() || s.size() > 18) return false;
  std::size_t v = 0;
  for (char c : s) {
    if (c < '0' || c > '9') return false;
    v = v * 10 + static_cast<std::size_t>(c - '0');
  }
  *id = v;
  return true;
}
}  // namespace

std::filesystem::path StreamPath(const RunnerOptions& o) {
  if (!o.stream_path.empty()) return o.stream_path;
  std::filesystem::path p = o.table_path;
  const std::string ext = p.extension().string();
  p.replace_filename(p.stem().string() + ".partial" + (ext.empty() ? ".csv" : ext));
  return p;
}

void CheckDesign(const ValueDesign& d) {
  if (d.rows.empty()) throw InputError("runner: the design has no runs");
  if (d.run_ids.size() != d.rows.size()) {
    throw InputError("runner: the design has " + std::to_string(d.rows.size()) + " rows but " +
                     std::to_string(d.run_ids.size()) + " run ids");
  }
  std::set<std::size_t> ids;
  for (std::size_t i = 0; i < d.rows.size(); ++i) {
    if (d.rows[i].size() != d.names.size()) {
      throw InputError("runner: design row " + std::to_string(i) + " has " +
                       std::to_string(d.rows[i].size()) + " values for " +
                       std::to_string(d.names.size()) + " factors");
    }
    if (!ids.insert(d.run_ids[i]).second) {
      throw InputError("runner: duplicate run id " + std::to_string(d.run_ids[i]));
    }
  }
}

std::vector<std::size_t> SelectRuns(const ValueDesign& d, const RunnerOptions& o) {
  std::vector<std::size_t> pos;
  if (o.run_ids.empty()) {
    pos.resize(d.rows.size());
    for (std::size_t i = 0; i < pos.size(); ++i) pos[i] = i;
    return pos;
  }
  std::map<std::size_t, std::size_t> where;
  for (std::size_t i = 0; i < d.run_ids.size(); ++i) where[d.run_ids[i]] = i;
  std::set<std::size_t> seen;
  for (std::size_t id : o.run_ids) {
    auto it = where.find(id);
    if (it == where.end()) {
      throw InputError("runner: run id " + std::to_string(id) + " is not in the design");
    }
    if (seen.insert(id).second) pos.push_back(it->second);
  }
  std::sort(pos.begin(), pos.end());
  return pos;
}

StreamTable::StreamTable(const std::filesystem::path& path, const ValueDesign& design,
                         const std::vector<std::size_t>& selected, const RunnerOptions& options)
    : path_(path),
      sync_(options.sync),
      sync_interval_s_(options.sync_interval_s),
      write_interval_s_(options.write_interval_s),
      last_sync_(CoarseSeconds()),
      last_write_(last_sync_),
      design_(design),
      response_names_(options.response_names) {
  const std::vector<std::string> header = TableHeader(design, options.response_names);
  header_line_ = JoinLine(header);
  std::map<std::size_t, std::size_t> pos_of;  // run id -> position, selected only
  for (std::size_t p : selected) pos_of[design.run_ids[p]] = p;

  TableText text = ReadTableText(path);
  bool rewrite = !text.exists || text.lines.empty() || text.partial_dropped;
  std::set<std::size_t> kept_ids;
  std::string kept;  // the kept rows, each with its newline
  if (!text.lines.empty()) {
    CheckHeader(SplitTableLine(text.lines[0], path.string() + ":1"), header, path);
    if (text.lines[0] != header_line_) rewrite = true;  // same fields, other bytes
    for (std::size_t l = 1; l < text.lines.size(); ++l) {
      const std::string& line = text.lines[l];
      const std::string place = path.string() + ":" + std::to_string(l + 1);
      if (line.empty()) {
        rewrite = true;
        continue;
      }
      const std::vector<std::string> f = SplitTableLine(line, place);
      std::size_t id = 0;
      if (f.size() != header.size() || !ParseRunId(f[0], &id)) {
        throw InputError(place + ": corrupt row (" + std::to_string(f.size()) + " fields, " +
                         std::to_string(header.size()) +
                         " expected); the file was edited by hand? remove the line or the file");
      }
      auto it = pos_of.find(id);
      if (it == pos_of.end()) {
        throw InputError(place + ": run_id " + std::to_string(id) +
                         " is not part of this sweep (another design or shard?); use another "
                         "results file");
      }
      const auto& values = design.rows[it->second];
      for (std::size_t c = 0; c < values.size(); ++c) {
        if (f[1 + c] != values[c].text) {
          throw InputError(place + ": run " + std::to_string(id) + " column '" + header[1 + c] +
                           "' is " + f[1 + c] + " in the file but " + values[c].text +
                           " in the design; the design changed (use another results file)");
        }
      }
      if (!kept_ids.insert(id).second) {  // duplicate: keep the first
        rewrite = true;
        continue;
      }
      const bool failed = RowFailed(f);
      if (failed && options.retry_failed) {
        kept_ids.erase(id);
        rewrite = true;
        continue;
      }
      failed_ += failed ? 1 : 0;
      rows_.push_back({id, header_line_.size() + 1 + kept.size(), line.size()});
      kept += line;
      kept += '\n';
    }
  }
  file_size_ = header_line_.size() + 1 + kept.size();
  // The rows' offsets hold for the file as it is only if it is exactly the
  // header and the kept lines (no '\r' dropped, nothing else): else rewritten.
  std::error_code size_error;
  if (!rewrite && std::filesystem::file_size(path, size_error) != file_size_) rewrite = true;
  if (rewrite) WriteFileAtomic(path, header_line_ + "\n" + kept);
  fd_ = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (fd_ < 0) {
    throw InputError(path.string() + ": cannot open for appending: " + std::strerror(errno));
  }
  for (std::size_t p : selected) {
    if (kept_ids.count(design.run_ids[p]) == 0) todo_.push_back(p);
  }
  rows_.reserve(rows_.size() + todo_.size());
  pending_results_.reserve(64);
}

StreamTable::~StreamTable() {
  if (fd_ >= 0) {
    // The reporter may be gone (RunSweep's, destroyed first when a sweep
    // fails): the rows still pending are written, not counted.
    pending_progress_ = nullptr;
    try {
      WritePending();
    } catch (const InputError&) {
      // best effort (no throw here; the sweep is failing already)
    }
    if (sync_ && unsynced_ > 0) ::fdatasync(fd_);  // best effort
    ::close(fd_);
  }
}

void StreamTable::FormatPending(double now_s) {
  formatted_failed_.clear();
  for (PendingResult& pr : pending_results_) {
    const std::size_t id = design_.run_ids[pr.position];
    const bool failed = FormatRow(&row_, id, design_.rows[pr.position], pr.result, response_names_);
    rows_.push_back({id, file_size_ + pending_.size(), row_.size()});
    pending_ += row_;
    pending_ += '\n';
    failed_ += failed ? 1 : 0;
    formatted_failed_.push_back(failed);
  }
  pending_results_.clear();
  // The progress (a caller's callback, which may throw) once the rows are in pending_.
  if (pending_progress_)
    for (const bool failed : formatted_failed_) pending_progress_->RunDone(failed, now_s);
}

void StreamTable::WritePending() {
  if (!pending_results_.empty()) FormatPending(CoarseSeconds());
  std::size_t off = 0;
  while (off < pending_.size()) {
    const ssize_t n = ::write(fd_, pending_.data() + off, pending_.size() - off);
    if (n < 0) {
      if (errno == EINTR) continue;
      pending_.erase(0, off);
      file_size_ += off;
      throw InputError(path_.string() + ": write failed: " + std::strerror(errno));
    }
    off += static_cast<std::size_t>(n);
  }
  file_size_ += off;
  pending_.clear();  // the capacity stays: the next batch fills the same pages
  last_write_ = CoarseSeconds();
}

void StreamTable::Sync() {
  std::size_t pending;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    WritePending();
    pending = unsynced_;
    unsynced_ = 0;
    last_sync_ = CoarseSeconds();
  }
  if (sync_ && pending > 0 && ::fdatasync(fd_) != 0) {
    throw InputError(path_.string() + ": fdatasync failed: " + std::strerror(errno));
  }
}

void StreamTable::Append(std::size_t run_id, std::string_view line, bool failed,
                         ProgressReporter* progress) {
  bool due = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!pending_results_.empty()) FormatPending(CoarseSeconds());  // the rows before it first
    rows_.push_back({run_id, file_size_ + pending_.size(), line.size()});
    pending_ += line;
    pending_ += '\n';
    failed_ += failed ? 1 : 0;
    if (progress) progress->RunDone(failed, CoarseSeconds());
    due = Commit();
  }
  // Outside the lock: the write() above already made the rows visible to a
  // resumed sweep after a process kill; the interval fdatasync bounds what a
  // power loss can take.
  if (due && ::fdatasync(fd_) != 0) {
    throw InputError(path_.string() + ": fdatasync failed: " + std::strerror(errno));
  }
}

void StreamTable::AppendResult(std::size_t position, RunResult&& result, ProgressReporter* progress) {
  bool due = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    pending_results_.push_back({position, std::move(result)});
    pending_progress_ = progress;
    due = Commit();
  }
  // As Append.
  if (due && ::fdatasync(fd_) != 0) {
    throw InputError(path_.string() + ": fdatasync failed: " + std::strerror(errno));
  }
}

bool StreamTable::Commit() {
  ++appended_;
  ++unsynced_;
  // One clock read per row, a coarse one (no system call).
  const double now = CoarseSeconds();
  const bool due = sync_ && now - last_sync_ >= sync_interval_s_;
  if (due || now - last_write_ >= write_interval_s_) WritePending();
  if (due) {
    unsynced_ = 0;
    last_sync_ = now;
  }
  return due;
}

void StreamTable::WriteFinal(const std::filesystem::path& path, std::size_t* ok,
                             std::size_t* failed) {
  Sync();
  *ok = rows_.size() - failed_;
  *failed = failed_;
  const auto by_id = [](const RowRef& a, const RowRef& b) { return a.id < b.id; };
  std::error_code size_error;
  if (std::filesystem::file_size(path_, size_error) != file_size_)
    throw InputError(path_.string() + ": changed during the sweep (size " +
                     std::to_string(std::filesystem::file_size(path_, size_error)) + " bytes, " +
                     std::to_string(file_size_) + " written); the final table is not written");
  if (std::is_sorted(rows_.begin(), rows_.end(), by_id)) {
    // In run-id order (one thread, no resume): the final table is the
    // streaming file as it is (header, rows), copied by the kernel (a
    // 1000-run household table: 0.7 ms CPU against 2.3-3.0 ms through the
    // streams' buffers, fdatasync and rename included).
    CopyFileAtomic(path_, path);
    return;
  }
  std::vector<RowRef> sorted = rows_;
  std::stable_sort(sorted.begin(), sorted.end(), by_id);
  const int in = ::open(path_.c_str(), O_RDONLY | O_CLOEXEC);
  if (in < 0) throw InputError(path_.string() + ": cannot read back the streaming table");
  struct Close {
    int fd;
    ~Close() { ::close(fd); }
  } close_in{in};
  WriteFileAtomic(path, [&](std::ostream& out) {
    out << header_line_ << '\n';
    // Each row with its newline, read back from where it was written; rows
    // next to each other in the file in one read (up to 256 KB).
    std::string buffer;
    for (std::size_t k = 0; k < sorted.size();) {
      std::size_t end = k + 1, bytes = sorted[k].size + 1;
      while (end < sorted.size() && sorted[end].offset == sorted[end - 1].offset + sorted[end - 1].size + 1 &&
             bytes + sorted[end].size + 1 <= (256u << 10)) {
        bytes += sorted[end].size + 1;
        ++end;
      }
      buffer.resize(bytes);
      std::size_t got = 0;
      while (got < bytes) {
        const ssize_t n = ::pread(in, buffer.data() + got, bytes - got,
                                  static_cast<off_t>(sorted[k].offset + got));
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) throw InputError(path_.string() + ": cannot read back the streaming table");
        got += static_cast<std::size_t>(n);
      }
      out.write(buffer.data(), static_cast<std::streamsize>(bytes));
      k = end;
    }
  });
}

double CoarseSeconds() {
  timespec ts;
  ::clock_gettime(CLOCK_MONOTONIC_COARSE, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

ProgressReporter::ProgressReporter(const RunnerOptions& options, std::size_t total,
                                   std::size_t resumed, std::size_t resumed_failed)
    : options_(options) {
  p_.total = total;
  p_.done = resumed;
  p_.resumed = resumed;
  p_.failed = resumed_failed;
  start_ = std::chrono::steady_clock::now();
  last_ = CoarseSeconds();
}

double ProgressReporter::Elapsed() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void ProgressReporter::RunDone(bool failed, double now_s) {
  ++p_.done;
  p_.failed += failed ? 1 : 0;
  if (now_s - last_ >= options_.progress_interval_s) {
    last_ = now_s;
    Emit(false);
  }
}

void ProgressReporter::Finish() { Emit(true); }

void ProgressReporter::Emit(bool final) {
  p_.elapsed_s = Elapsed();
  const std::size_t now_done = p_.done - p_.resumed;
  p_.rate_runs_per_s = p_.elapsed_s > 0 ? static_cast<double>(now_done) / p_.elapsed_s : 0;
  p_.eta_s =
      p_.rate_runs_per_s > 0 ? static_cast<double>(p_.total - p_.done) / p_.rate_runs_per_s : 0;
  if (options_.progress) {
    options_.progress(p_);
  } else if (options_.progress_to_stderr) {
    char buf[256];
    const long eta = std::lround(p_.eta_s);
    std::snprintf(buf, sizeof(buf),
                  "sprung doe: %zu/%zu runs done (%zu failed, %zu resumed), %.3g runs/s, %s "
                  "%ld:%02ld:%02ld\n",
                  p_.done, p_.total, p_.failed, p_.resumed, p_.rate_runs_per_s,
                  final ? "elapsed" : "ETA", final ? std::lround(p_.elapsed_s) / 3600 : eta / 3600,
                  final ? (std::lround(p_.elapsed_s) / 60) % 60 : (eta / 60) % 60,
                  final ? std::lround(p_.elapsed_s) % 60 : eta % 60);
    std::cerr << buf << std::flush;
  }
}

}  // namespace internal

MergeReport MergeTables(const std::vector<std::filesystem::path>& parts,
                        const std::filesystem::path& out,
                        const std::vector<std::size_t>& expected_run_ids) {
  if (parts.empty()) throw InputError("merge: no part files given");
  MergeReport rep;
  std::vector<std::string> header;
  std::string header_line;
  std::filesystem::path header_file;
  std::map<std::size_t, std::pair<std::string, bool>> rows;  // id -> (line, failed)
  std::set<std::size_t> conflicts;
  for (const auto& part : parts) {
    TableText t = ReadTableText(part);
    if (!t.exists) throw InputError(part.string() + ": cannot open the part file");
    if (t.lines.empty()) throw InputError(part.string() + ": no header line");
    rep.partial_lines_dropped += t.partial_dropped ? 1 : 0;
    const std::vector<std::string> h = SplitTableLine(t.lines[0], part.string() + ":1");
    if (header.empty()) {
      header = h;
      header_line = t.lines[0];
      header_file = part;
      if (header.size() < 3 || header[0] != "run_id" || header[header.size() - 2] != "status" ||
          header.back() != "message") {
        throw InputError(part.string() +
                         ": not a sprung results table (expected run_id ... status,message)");
      }
    } else {
      try {
        CheckHeader(h, header, part);
      } catch (const InputError& e) {
        throw InputError(std::string(e.what()) + " (compared with " + header_file.string() + ")");
      }
    }
    for (std::size_t l = 1; l < t.lines.size(); ++l) {
      const std::string& line = t.lines[l];
      if (line.empty()) continue;
      const std::vector<std::string> f =
          SplitTableLine(line, part.string() + ":" + std::to_string(l + 1));
      std::size_t id = 0;
      bool good = f.size() == header.size() && !f[0].empty();
      if (good) {
        for (char c : f[0]) good = good && c >= '0' && c <= '9';
        if (good) id = std::stoull(f[0]);
      }
      if (!good) {
        throw InputError(part.string() + ":" + std::to_string(l + 1) + ": corrupt row");
      }
      const bool failed = RowFailed(f);
      auto it = rows.find(id);
      if (it == rows.end()) {
        rows[id] = {line, failed};
      } else if (it->second.first == line) {
        ++rep.duplicates;
      } else {
        conflicts.insert(id);
        if (it->second.second && !failed) it->second = {line, failed};
      }
    }
  }
  rep.conflicts.assign(conflicts.begin(), conflicts.end());
  for (std::size_t id : expected_run_ids) {
    if (rows.count(id) == 0) rep.missing.push_back(id);
  }
  std::sort(rep.missing.begin(), rep.missing.end());
  rep.rows = rows.size();
  WriteFileAtomic(out, [&](std::ostream& os) {
    os << header_line << '\n';
    for (const auto& [id, row] : rows) os << row.first << '\n';
  });
  return rep;
}

int ResultsTable::Find(std::string_view name) const {
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (columns[i] == name) return static_cast<int>(i);
  }
  return -1;
}

std::vector<double> ResultsTable::Numbers(std::string_view name) const {
  const int c = Find(name);
  if (c < 0) {
    std::string list;
    for (const auto& col : columns) list += (list.empty() ? "" : ", ") + col;
    throw InputError(path.string() + ": no column '" + std::string(name) + "'; the table has " +
                     list);
  }
  std::vector<double> out;
  out.reserve(cells.size());
  for (const auto& row : cells) {
    double x = std::nan("");
    if (!ParseNumber(row[static_cast<std::size_t>(c)], false, &x)) x = std::nan("");
    out.push_back(x);
  }
  return out;
}

std::vector<bool> ResultsTable::Ok() const {
  std::vector<bool> ok;
  for (const auto& row : cells) ok.push_back(!RowFailed(row));
  return ok;
}

ResultsTable ReadResultsTable(const std::filesystem::path& path) {
  TableText t = ReadTableText(path);
  if (!t.exists) throw InputError(path.string() + ": cannot open the results table");
  if (t.lines.empty()) throw InputError(path.string() + ": empty results table");
  ResultsTable r;
  r.path = path;
  r.columns = SplitTableLine(t.lines[0], path.string() + ":1");
  if (r.columns.size() < 3 || r.columns[0] != "run_id" ||
      r.columns[r.columns.size() - 2] != "status" || r.columns.back() != "message") {
    throw InputError(path.string() +
                     ": not a sprung results table (expected run_id ... status,message)");
  }
  for (std::size_t l = 1; l < t.lines.size(); ++l) {
    if (t.lines[l].empty()) continue;
    std::vector<std::string> f =
        SplitTableLine(t.lines[l], path.string() + ":" + std::to_string(l + 1));
    double id = -1;
    if (f.size() != r.columns.size() || !ParseNumber(f[0], false, &id) || id < 0) {
      throw InputError(path.string() + ":" + std::to_string(l + 1) + ": corrupt row");
    }
    r.run_ids.push_back(static_cast<std::size_t>(id));
    r.cells.push_back(std::move(f));
  }
  return r;
}

}  // namespace sprung::doe
