#include "elements/element_util.h"

#include "sprung/errors.h"
#include "sprung/units.h"

#include <string_view>
#include <utility>

namespace sprung::detail {

namespace {
std::string ListColumns(const CsvTable& t) {
  std::string s;
  for (const auto& c : t.columns) s += (s.empty() ? "" : ", ") + c;
  return s;
}
}  // namespace

bool HasColumnBase(const CsvTable& table, const std::string& base) {
  for (const auto& c : table.columns)
    if (c.rfind(base + "_", 0) == 0) return true;
  return false;
}

std::vector<double> ColumnInSi(const CsvTable& table, const std::string& base,
                               const std::string& si_unit, std::string* found_name) {
  for (std::size_t i = 0; i < table.columns.size(); ++i) {
    const std::string& c = table.columns[i];
    if (c.rfind(base + "_", 0) != 0) continue;
    // Spellings of units in column names that differ from unit syntax. (The
    // unit is built once, not assigned a literal after the substr: GCC 12
    // warns falsely, -Wrestrict, on that assignment, bug 105329.)
    static constexpr std::pair<std::string_view, std::string_view> kSpellings[] = {
        {"Nm", "N m"}, {"pa", "Pa"}, {"rad_s", "rad/s"}, {"percent", "%"}};
    std::string_view suffix = std::string_view(c).substr(base.size() + 1);
    for (const auto& [spelt, unit_syntax] : kSpellings) {
      if (suffix == spelt) {
        suffix = unit_syntax;
        break;
      }
    }
    const std::string unit(suffix);
    Unit u;
    try {
      u = ParseUnit(unit);
    } catch (const InputError& e) {
      throw InputError(table.path.string() + ": column '" + c + "': unknown unit suffix '" +
                       unit + "' (" + e.what() + ")");
    }
    const Unit expected = ParseUnit(si_unit);
    if (!(u.dim == expected.dim)) {
      throw InputError(table.path.string() + ": column '" + c + "': unit '" + unit +
                       "' is not a " + FormatDimension(expected.dim) + " unit (expected e.g. " +
                       base + "_" + si_unit + ")");
    }
    std::vector<double> out = table.data[i];
    for (double& v : out) v = u.factor * v + u.offset;
    if (found_name) *found_name = c;
    return out;
  }
  throw InputError(table.path.string() + ": no column '" + base + "_<unit>' (e.g. '" + base +
                   "_" + si_unit + "'); the file has: " + ListColumns(table));
}

Eigen::Vector3d UnitAxis(const CaseNode& node, const std::string& key,
                         const Eigen::Vector3d& default_axis) {
  const Eigen::Vector3d a = node.Has(key) ? node.Vector3(key, "1") : default_axis;
  const double n = a.norm();
  if (!(n > 1e-9)) node.Fail(key, "an axis of non-zero length");
  return a / n;
}

}  // namespace sprung::detail
