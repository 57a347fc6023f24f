// The model-revision history of `sprung compare`: one row per compare run in
// `<dir>/history.csv`, each revision's compared case kept beside it
// (`<dir>/history/<revision>.toml`, data-file paths absolute), and each row
// labelled by what changed from the previous revision compared with the same
// measurement file: the effects added (sections new in the case, and the
// `-with-<effects>` part of the file name that diagnose writes) and the keys
// changed, with old -> new values.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "sprung/case_file.h"

namespace sprung::validate {

/// What changed from one case document to the next.
struct CaseChange {
  std::vector<std::string> effects_added;  ///< effect names, in order
  /// One line per value: "oil_damping.c: (none) -> 20.5 N s/m",
  /// "motor.torque_scale: 1 -> 1.05", "stopper.gap: 2 mm -> (removed)".
  std::vector<std::string> keys_changed;
  bool empty() const { return effects_added.empty() && keys_changed.empty(); }
  /// "added oil_damping; oil_damping.c: (none) -> 20.5 N s/m" ("no change"
  /// if empty); at most `max_keys` key lines, then "and N more".
  std::string Label(std::size_t max_keys = 4) const;
  /// The effects added ("+oil_damping"), else the first key changed, else "no change".
  std::string ShortLabel() const;
};

/// Diffs two case documents value by value (CaseFile::ValuePaths; values as
/// CaseFile::Get renders them). Effects added: those named in the stem of
/// `after_file_name` after "-with-" (joined by '+', as diagnose writes it)
/// that `before_file_name` did not name; if the file names none, the
/// sections present only in `after`.
CaseChange DiffCases(const CaseFile& before, const CaseFile& after,
                     const std::string& before_file_name = "",
                     const std::string& after_file_name = "");

struct HistoryRow {
  std::string time_utc;        ///< ISO 8601, e.g. 2026-12-17T18:05:00Z
  std::string model_revision;  ///< CaseRevision of the compared case
  std::string measurement;     ///< file name of the measurement
  double mean_nrmse = 0;       ///< mean NRMSE by the measured range (-)
  std::string case_file;       ///< file name of the compared case
  std::string change;          ///< CaseChange::Label against the previous revision
  std::string short_change;    ///< CaseChange::ShortLabel (column `label`)
};

/// Reads `<dir>/history.csv` (rows of any measurement; an older history
/// without the case and change columns reads with them empty). Missing file:
/// no rows. Throws InputError naming the file and line for a malformed row.
std::vector<HistoryRow> ReadCompareHistory(const std::filesystem::path& dir);

/// Appends the row of one compare run to `<dir>/history.csv` (atomic
/// rewrite) and keeps the compared case as `<dir>/history/<revision>.toml`.
/// `compared_case` is the case as compared (its path names the case file);
/// its change is diffed against the kept case of the last row with the same
/// measurement ("first revision" if there is none, "no change" for the same
/// revision). Returns the row written.
HistoryRow AppendCompareHistory(const std::filesystem::path& dir, const CaseFile& compared_case,
                                const std::string& model_revision, const std::string& measurement,
                                double mean_nrmse, const std::string& time_utc);

/// The rows of `rows` against `measurement`, in order.
std::vector<HistoryRow> HistoryOf(const std::vector<HistoryRow>& rows,
                                  const std::string& measurement);

}  // namespace sprung::validate
