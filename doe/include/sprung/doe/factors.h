// Factors of a design of experiments, factor sheets (CSV / XLSX) and explicit
// design sheets. See doe/README.md for the sheet formats.
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace sprung::doe {

/// How a factor's unit-cube coordinate u maps to its value.
enum class Distribution {
  kUniform,     ///< low + u (high - low)
  kLogUniform,  ///< exp(ln low + u (ln high - ln low)); needs 0 < low
  kNormal,      ///< normal(mean, sd) truncated to [low, high], by inverse CDF
  kDiscrete,    ///< levels[floor(u n)] (numeric or string levels)
};

/// "uniform", "loguniform", "normal", "discrete".
std::string_view DistributionName(Distribution d);

/// One factor of a study.
struct Factor {
  std::string name;  ///< short name, used for column names (e.g. "k_axial")
  /// Case key path, e.g. "spring_law.axial.k", "spring[*].axial.k",
  /// "motor.torque_scale", "motor.curve". Interpreted by the caller.
  std::string key;
  Distribution distribution = Distribution::kUniform;
  double low = 0.0;                 ///< lower bound, in `unit` (truncation bound for kNormal)
  double high = 0.0;                ///< upper bound, in `unit`
  double mean = 0.0;                ///< kNormal only, in `unit`
  double sd = 0.0;                  ///< kNormal only, in `unit`, > 0
  std::vector<std::string> levels;  ///< kDiscrete only: numbers or names
  /// The unit the values above are written in (e.g. "N/mm"); "" = dimensionless.
  /// Values produced by the design are in this unit too (convert with
  /// sprung::ToSi before use).
  std::string unit;

  /// Checks the fields (low <= high, low > 0 for log-uniform, sd > 0, levels
  /// non-empty...). Throws InputError naming the factor.
  void Validate() const;
};

/// The value of one factor in one run.
struct FactorValue {
  /// Numeric value in the factor's unit; NaN for a string level.
  double value = 0.0;
  /// The value as text: the level name for string levels, otherwise the
  /// shortest round-trip decimal of `value` (as written to tables).
  std::string text;
  /// True if this is a string (non-numeric) discrete level.
  bool is_text() const { return !text.empty() && value != value; }
};

/// Maps a unit-cube coordinate u in [0, 1] to the factor value (inverse CDF).
/// u = 1 maps to high (last level for kDiscrete). Precondition: the factor is
/// valid (Factor::Validate) and 0 <= u <= 1 (asserted; values outside are
/// clamped in release builds).
/// @return the value in `factor.unit`.
FactorValue MapUnit(const Factor& factor, double u);

/// Shortest decimal text that reads back to the same double ("0.1", "1e-05",
/// "nan", "inf"). Used for all tables so that output is byte-reproducible.
std::string FormatNumber(double value);
/// FormatNumber(value) appended to `out` (a results row: no string per number).
void AppendNumber(std::string* out, double value);

/// Parses a number written with a decimal point ("1.5", "-2e-3") or, if
/// `allow_decimal_comma`, with a decimal comma ("1,5"). Leading/trailing
/// blanks allowed. Returns false if the text is not a complete number.
bool ParseNumber(std::string_view text, bool allow_decimal_comma, double* out);

/// A design in factor values: one row per run.
struct ValueDesign {
  std::vector<std::string> names;              ///< factor names (or case keys for sheets)
  std::vector<std::string> keys;               ///< case keys (same as names for design sheets)
  std::vector<std::string> units;              ///< unit of each column ("" dimensionless)
  std::vector<std::size_t> run_ids;            ///< one per row, unique
  std::vector<std::vector<FactorValue>> rows;  ///< rows[run][factor]
  std::size_t size() const { return rows.size(); }
};

/// Maps a unit-cube design (rows of u in [0,1], one column per factor) to
/// factor values, with run ids 0..n-1. Throws InputError if a row does not
/// have one coordinate per factor.
ValueDesign MapDesign(const std::vector<Factor>& factors,
                      const std::vector<std::vector<double>>& unit_design);

/// Options for reading sheets.
struct SheetOptions {
  /// XLSX only: the worksheet to read; empty = the first sheet.
  std::string sheet;
  /// Check every non-empty unit. With no validate_unit callback the unit is
  /// parsed by sprung::ParseUnit (engine/include/sprung/units.h).
  bool check_units = true;
  /// Optional unit check replacing ParseUnit (e.g. to require a dimension).
  /// Throws to refuse.
  std::function<void(std::string_view unit)> validate_unit;
  /// Optional check of each factor against the case model (unknown key,
  /// physical range...). Throws (InputError or any std::exception) to refuse;
  /// the message is rethrown as InputError with the sheet, row and column.
  std::function<void(const Factor&)> validate_factor;
  void Validate() const {}
};

/// Reads a factor sheet: CSV (',' or ';' or tab separated, decimal point or
/// comma, UTF-8 with or without BOM) or XLSX (by extension .xlsx). Columns
/// (case-insensitive, any order): name, key, distribution, low, high, unit,
/// levels ('|' separated), mean, sd; also ignored: comment, description,
/// notes. Throws InputError naming the file, the row and the column for an
/// unknown distribution, low > high, low <= 0 for log-uniform, a missing or
/// unknown column, a unit refused by validate_unit, a duplicate factor name or
/// key, or a refusal by validate_factor.
std::vector<Factor> ReadFactorSheet(const std::filesystem::path& path,
                                    const SheetOptions& options = {});

/// Reads an explicit design sheet (CSV or XLSX): a header row of case keys
/// ("key" or "key [unit]"), an optional "run_id" column (unique non-negative
/// integers; default 0..n-1), an optional second header row of units written
/// as "[N/mm]" (every non-empty cell in brackets), then one row per run with
/// numbers or strings. Throws InputError naming the file, row and column.
ValueDesign ReadDesignSheet(const std::filesystem::path& path, const SheetOptions& options = {});

}  // namespace sprung::doe
