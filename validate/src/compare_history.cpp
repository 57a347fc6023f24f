// The model-revision history of `sprung compare` (compare_history.h).
#include "sprung/validate/compare_history.h"

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "sprung/atomic_file.h"
#include "sprung/csv.h"
#include "sprung/errors.h"
#include "sprung/validate/fit.h"

namespace sprung::validate {

namespace {

constexpr const char* kHeader =
    "time_utc,model_revision,measurement,mean_nrmse_range,case_file,label,change\n";

std::map<std::string, std::string> Values(const CaseFile& f) {
  std::map<std::string, std::string> v;
  for (const auto& p : f.ValuePaths()) v[p] = f.Get(p);
  return v;
}

// Top-level table of a value path: "spring[2].point" -> "spring".
std::string Section(const std::string& path) {
  return path.substr(0, path.find_first_of(".["));
}

// Effects named by a diagnose-written file: "hidden-base-with-a+b.toml" -> {a, b}.
std::vector<std::string> NamedEffects(const std::string& file_name) {
  std::vector<std::string> out;
  const std::string stem = std::filesystem::path(file_name).stem().string();
  const auto at = stem.rfind("-with-");
  if (at == std::string::npos) return out;
  std::stringstream ss(stem.substr(at + 6));
  std::string e;
  while (std::getline(ss, e, '+'))
    if (!e.empty()) out.push_back(e);
  return out;
}

std::string Quote(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) {
    if (c == '\n') {
      q += ' ';
      continue;
    }
    if (c == '"') q += '"';
    q += c;
  }
  return q + "\"";
}

std::filesystem::path KeptCase(const std::filesystem::path& dir, const std::string& revision) {
  return dir / "history" / (revision + ".toml");
}

}  // namespace

std::string CaseChange::Label(std::size_t max_keys) const {
  if (empty()) return "no change";
  std::string s;
  if (!effects_added.empty()) {
    s = "added ";
    for (std::size_t i = 0; i < effects_added.size(); ++i)
      s += (i ? ", " : "") + effects_added[i];
  }
  for (std::size_t i = 0; i < keys_changed.size() && i < max_keys; ++i)
    s += (s.empty() ? "" : "; ") + keys_changed[i];
  if (keys_changed.size() > max_keys)
    s += "; and " + std::to_string(keys_changed.size() - max_keys) + " more";
  return s;
}

std::string CaseChange::ShortLabel() const {
  if (!effects_added.empty()) {
    std::string s;
    for (const auto& e : effects_added) s += "+" + e;
    return s;
  }
  if (!keys_changed.empty()) {
    const std::string& k = keys_changed.front();
    return k.substr(0, k.find(':')) +
           (keys_changed.size() > 1 ? " (+" + std::to_string(keys_changed.size() - 1) + ")" : "");
  }
  return "no change";
}

CaseChange DiffCases(const CaseFile& before, const CaseFile& after,
                     const std::string& before_file_name, const std::string& after_file_name) {
  CaseChange c;
  const auto b = Values(before), a = Values(after);
  std::set<std::string> sections_before, sections_new;
  for (const auto& [p, v] : b) sections_before.insert(Section(p));
  for (const auto& [p, v] : a)
    if (!sections_before.count(Section(p))) sections_new.insert(Section(p));
  // The effects diagnose named in the file name; without such a name, the
  // new sections. (An effect's section may differ from its name:
  // motor_torque_lag writes [motor_buildup]; its keys are listed below.)
  const auto named_before = NamedEffects(before_file_name);
  for (const auto& e : NamedEffects(after_file_name))
    if (std::find(named_before.begin(), named_before.end(), e) == named_before.end())
      c.effects_added.push_back(e);
  if (NamedEffects(after_file_name).empty())
    c.effects_added.assign(sections_new.begin(), sections_new.end());
  // Values in document order of `after`, then those removed (order of `before`).
  for (const auto& p : after.ValuePaths()) {
    const auto it = b.find(p);
    const std::string& v = a.at(p);
    if (it == b.end())
      c.keys_changed.push_back(p + ": (none) -> " + v);
    else if (it->second != v)
      c.keys_changed.push_back(p + ": " + it->second + " -> " + v);
  }
  for (const auto& p : before.ValuePaths())
    if (!a.count(p)) c.keys_changed.push_back(p + ": " + b.at(p) + " -> (removed)");
  return c;
}

std::vector<HistoryRow> ReadCompareHistory(const std::filesystem::path& dir) {
  std::vector<HistoryRow> rows;
  const auto path = dir / "history.csv";
  std::ifstream in(path);
  if (!in) return rows;
  std::string line;
  std::getline(in, line);  // header
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    std::vector<std::string> f;
    try {
      f = SplitCsvLine(line, ',');
    } catch (const std::exception& e) {
      throw InputError(path.string() + ":" + std::to_string(line_no) + ": " + e.what());
    }
    if (f.size() < 4)
      throw InputError(path.string() + ":" + std::to_string(line_no) + ": " +
                       std::to_string(f.size()) +
                       " fields, expected time_utc,model_revision,measurement,mean_nrmse_range"
                       "[,case_file,label,change]");
    HistoryRow r;
    r.time_utc = f[0];
    r.model_revision = f[1];
    r.measurement = f[2];
    r.mean_nrmse = std::atof(f[3].c_str());
    if (f.size() > 4) r.case_file = f[4];
    if (f.size() > 5) r.short_change = f[5];
    if (f.size() > 6) r.change = f[6];
    rows.push_back(std::move(r));
  }
  return rows;
}

std::vector<HistoryRow> HistoryOf(const std::vector<HistoryRow>& rows,
                                  const std::string& measurement) {
  std::vector<HistoryRow> out;
  for (const auto& r : rows)
    if (r.measurement == measurement) out.push_back(r);
  return out;
}

HistoryRow AppendCompareHistory(const std::filesystem::path& dir, const CaseFile& compared_case,
                                const std::string& model_revision, const std::string& measurement,
                                double mean_nrmse, const std::string& time_utc) {
  std::vector<HistoryRow> rows = ReadCompareHistory(dir);
  // The kept copy: data-file paths absolute, so that the same case compared
  // from another folder (diagnose's -with- file) diffs only by its content.
  CaseFile kept = compared_case;
  AbsolutizeDataPaths(kept, compared_case.path());
  HistoryRow row;
  row.time_utc = time_utc;
  row.model_revision = model_revision;
  row.measurement = measurement;
  row.mean_nrmse = mean_nrmse;
  row.case_file = compared_case.path().filename().string();
  const HistoryRow* previous = nullptr;
  for (const auto& r : rows)
    if (r.measurement == measurement) previous = &r;
  if (!previous) {
    row.change = row.short_change = "first revision";
  } else if (previous->model_revision == model_revision) {
    row.change = row.short_change = "no change";
  } else if (!std::filesystem::exists(KeptCase(dir, previous->model_revision))) {
    row.change = row.short_change = "changed (previous case not kept)";
  } else {
    const CaseFile before = CaseFile::Load(KeptCase(dir, previous->model_revision));
    const CaseChange change = DiffCases(before, kept, previous->case_file, row.case_file);
    row.change = change.Label();
    row.short_change = change.ShortLabel();
  }
  WriteFileAtomic(KeptCase(dir, model_revision), kept.ToToml());
  std::ostringstream os;
  os.precision(10);
  os << kHeader;
  rows.push_back(row);
  for (const auto& r : rows)
    os << r.time_utc << "," << r.model_revision << "," << Quote(r.measurement) << ","
       << r.mean_nrmse << "," << Quote(r.case_file) << "," << Quote(r.short_change) << ","
       << Quote(r.change) << "\n";
  WriteFileAtomic(dir / "history.csv", os.str());
  return row;
}

}  // namespace sprung::validate
