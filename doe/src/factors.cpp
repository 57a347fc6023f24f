#include "sprung/doe/factors.h"

#include <algorithm>
#include <cassert>
#include <charconv>
#include <cmath>
#include <limits>
#include <map>
#include <set>

#include "sheet_reader.h"
#include "shortest_number.h"
#include "sprung/random.h"
#include "sprung/errors.h"
#include "sprung/units.h"

namespace sprung::doe {

using internal::SheetTable;

std::string_view DistributionName(Distribution d) {
  switch (d) {
    case Distribution::kUniform:
      return "uniform";
    case Distribution::kLogUniform:
      return "loguniform";
    case Distribution::kNormal:
      return "normal";
    case Distribution::kDiscrete:
      return "discrete";
  }
  return "?";
}

void AppendNumber(std::string* out, double value) {
  if (std::isnan(value)) {
    *out += "nan";
  } else if (std::isinf(value)) {
    *out += value > 0 ? "inf" : "-inf";
  } else {
    // std::to_chars's characters, faster (shortest_number.h).
    char buf[64];
    out->append(buf, internal::WriteShortestNumber(buf, value));
  }
}

std::string FormatNumber(double value) {
  std::string s;
  AppendNumber(&s, value);
  return s;
}

bool ParseNumber(std::string_view text, bool allow_decimal_comma, double* out) {
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) text.remove_prefix(1);
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t')) text.remove_suffix(1);
  if (text.empty()) return false;
  std::string s(text);
  if (allow_decimal_comma && s.find(',') != std::string::npos) {
    if (s.find('.') != std::string::npos || std::count(s.begin(), s.end(), ',') > 1) return false;
    std::replace(s.begin(), s.end(), ',', '.');
  }
  const char* b = s.data();
  const char* e = s.data() + s.size();
  if (*b == '+') ++b;
  if (b == e) return false;
  double x = 0;
  const auto res = std::from_chars(b, e, x);
  if (res.ec != std::errc() || res.ptr != e) return false;
  *out = x;
  return true;
}

void Factor::Validate() const {
  const std::string who = "factor '" + name + "' (" + key + ")";
  if (name.empty()) throw InputError("factor with key '" + key + "': the name is empty");
  if (key.empty()) throw InputError(who + ": the case key is empty");
  if (distribution == Distribution::kDiscrete) {
    if (levels.empty()) throw InputError(who + ": a discrete factor needs at least one level");
    for (const auto& l : levels) {
      if (l.empty()) throw InputError(who + ": empty level in the levels list");
    }
    return;
  }
  if (!std::isfinite(low) || !std::isfinite(high)) {
    throw InputError(who + ": low and high must be finite numbers");
  }
  if (low > high) {
    throw InputError(who + ": low = " + FormatNumber(low) +
                     " is greater than high = " + FormatNumber(high) + "; expected low <= high");
  }
  if (distribution == Distribution::kLogUniform && !(low > 0)) {
    throw InputError(who + ": a log-uniform factor needs low > 0, got low = " + FormatNumber(low));
  }
  if (distribution == Distribution::kNormal) {
    if (!std::isfinite(mean)) throw InputError(who + ": normal factor: mean must be a number");
    if (!(sd > 0) || !std::isfinite(sd)) {
      throw InputError(who + ": normal factor: sd must be > 0, got " + FormatNumber(sd));
    }
  }
}

FactorValue MapUnit(const Factor& f, double u) {
  assert(u >= 0.0 && u <= 1.0);
  u = std::clamp(u, 0.0, 1.0);
  FactorValue v;
  switch (f.distribution) {
    case Distribution::kUniform:
      v.value = (u >= 1.0) ? f.high : f.low + u * (f.high - f.low);
      break;
    case Distribution::kLogUniform:
      v.value =
          (u >= 1.0)
              ? f.high
              : (u <= 0.0 ? f.low
                          : std::exp(std::log(f.low) + u * (std::log(f.high) - std::log(f.low))));
      break;
    case Distribution::kNormal: {
      if (f.low == f.high) {
        v.value = f.low;
        break;
      }
      // Work on the side of the mean where the CDF is far from 1 (precision).
      const double a = (f.low - f.mean) / f.sd, b = (f.high - f.mean) / f.sd;
      double x;
      if (a > 0) {  // whole interval above the mean: mirror
        const double pa = NormalCdf(-b), pb = NormalCdf(-a);
        x = -NormalQuantile(pb - u * (pb - pa));
      } else {
        const double pa = NormalCdf(a), pb = NormalCdf(b);
        x = NormalQuantile(pa + u * (pb - pa));
      }
      v.value = std::clamp(f.mean + f.sd * x, f.low, f.high);
      break;
    }
    case Distribution::kDiscrete: {
      const std::size_t n = f.levels.size();
      std::size_t i = static_cast<std::size_t>(std::floor(u * static_cast<double>(n)));
      if (i >= n) i = n - 1;
      const std::string& level = f.levels[i];
      double x = 0;
      if (ParseNumber(level, false, &x)) {
        v.value = x;
      } else {
        v.value = std::numeric_limits<double>::quiet_NaN();
        v.text = level;
        return v;
      }
      break;
    }
  }
  v.text = FormatNumber(v.value);
  return v;
}

ValueDesign MapDesign(const std::vector<Factor>& factors,
                      const std::vector<std::vector<double>>& unit_design) {
  ValueDesign d;
  for (const auto& f : factors) {
    d.names.push_back(f.name);
    d.keys.push_back(f.key);
    d.units.push_back(f.unit);
  }
  d.rows.reserve(unit_design.size());
  for (std::size_t r = 0; r < unit_design.size(); ++r) {
    if (unit_design[r].size() != factors.size()) {
      throw InputError("design row " + std::to_string(r) + " has " +
                       std::to_string(unit_design[r].size()) + " coordinates, expected " +
                       std::to_string(factors.size()) + " (one per factor)");
    }
    std::vector<FactorValue> row;
    row.reserve(factors.size());
    for (std::size_t c = 0; c < factors.size(); ++c) {
      row.push_back(MapUnit(factors[c], unit_design[r][c]));
    }
    d.rows.push_back(std::move(row));
    d.run_ids.push_back(r);
  }
  return d;
}

namespace {

std::string Lower(std::string_view s) {
  std::string r(s);
  for (auto& c : r) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return r;
}

bool ParseDistribution(const std::string& text, Distribution* d) {
  std::string t = Lower(text);
  t.erase(
      std::remove_if(t.begin(), t.end(), [](char c) { return c == '-' || c == '_' || c == ' '; }),
      t.end());
  if (t.empty() || t == "uniform")
    *d = Distribution::kUniform;
  else if (t == "loguniform" || t == "log")
    *d = Distribution::kLogUniform;
  else if (t == "normal" || t == "gaussian" || t == "truncatednormal")
    *d = Distribution::kNormal;
  else if (t == "discrete" || t == "levels")
    *d = Distribution::kDiscrete;
  else
    return false;
  return true;
}

std::vector<std::string> SplitLevels(const std::string& s) {
  std::vector<std::string> out;
  std::size_t pos = 0;
  while (true) {
    const std::size_t bar = s.find('|', pos);
    std::string item = s.substr(pos, bar == std::string::npos ? std::string::npos : bar - pos);
    std::size_t b = 0, e = item.size();
    while (b < e && item[b] == ' ') ++b;
    while (e > b && item[e - 1] == ' ') --e;
    out.push_back(item.substr(b, e - b));
    if (bar == std::string::npos) break;
    pos = bar + 1;
  }
  return out;
}

const char* const kFactorColumns[] = {"name", "key",    "distribution", "low", "high",
                                      "unit", "levels", "mean",         "sd"};
const char* const kIgnoredColumns[] = {"comment", "comments", "description", "notes", "note"};

std::string RethrowMessage(const std::exception& e) { return e.what(); }

// The unit check in effect: the caller's, ParseUnit, or none.
std::function<void(std::string_view)> UnitCheck(const SheetOptions& o) {
  if (!o.check_units) return nullptr;
  if (o.validate_unit) return o.validate_unit;
  return [](std::string_view u) { (void)ParseUnit(u); };
}

}  // namespace

std::vector<Factor> ReadFactorSheet(const std::filesystem::path& path,
                                    const SheetOptions& options) {
  options.Validate();
  const SheetTable t = internal::ReadSheet(path, options.sheet);
  // Header.
  std::map<std::string, std::size_t> col;
  std::string present;
  for (std::size_t c = 0; c < t.rows[0].size(); ++c) {
    const std::string h = Lower(t.rows[0][c].text);
    if (h.empty()) continue;
    present += (present.empty() ? "" : ", ") + h;
    bool known = false;
    for (const char* k : kFactorColumns) known = known || h == k;
    bool ignored = false;
    for (const char* k : kIgnoredColumns) ignored = ignored || h == k;
    if (!known && !ignored) {
      throw InputError(t.Place(0, c, t.rows[0][c].text) + ": unknown column '" + t.rows[0][c].text +
                       "'; expected name, key, distribution, low, high, unit, levels, mean, sd "
                       "(or comment)");
    }
    if (ignored) continue;
    if (col.count(h) != 0) {
      throw InputError(t.Place(0, c, h) + ": duplicate column '" + h + "' (also column " +
                       internal::ColumnLetters(col[h]) + ")");
    }
    col[h] = c;
  }
  auto need = [&](const std::string& name, std::size_t row, const std::string& why) {
    if (col.count(name) == 0) {
      throw InputError(t.RowPlace(row) + ": missing column '" + name + "' (needed by " + why +
                       "); the header has: " + present);
    }
    return col[name];
  };
  if (t.rows.size() < 2) throw InputError(t.Source() + ": no factor rows below the header");
  need("name", 0, "every factor");
  need("key", 0, "every factor");
  const auto unit_check = UnitCheck(options);

  std::vector<Factor> factors;
  std::map<std::string, std::size_t> seen_name, seen_key;
  for (std::size_t r = 1; r < t.rows.size(); ++r) {
    Factor f;
    const std::size_t cn = col["name"], ck = col["key"];
    f.name = t.Text(r, cn);
    f.key = t.Text(r, ck);
    if (f.name.empty()) throw InputError(t.Place(r, cn, "name") + ": empty factor name");
    if (f.key.empty()) throw InputError(t.Place(r, ck, "key") + ": empty case key");
    if (col.count("distribution") != 0) {
      const std::size_t cd = col["distribution"];
      if (!ParseDistribution(t.Text(r, cd), &f.distribution)) {
        throw InputError(t.Place(r, cd, "distribution") + ": unknown distribution '" +
                         t.Text(r, cd) + "'; expected uniform, loguniform, normal or discrete");
      }
    }
    const std::string who =
        std::string(DistributionName(f.distribution)) + " factor '" + f.name + "'";
    auto number = [&](const std::string& name, double* out) {
      const std::size_t c = need(name, r, who);
      if (!t.Number(r, c, out) || !std::isfinite(*out)) {
        throw InputError(t.Place(r, c, name) + ": '" + t.Text(r, c) + "' is not a number (" + who +
                         " needs " + name + ")");
      }
    };
    if (f.distribution == Distribution::kDiscrete) {
      const std::size_t cl = need("levels", r, who);
      if (t.Text(r, cl).empty()) {
        throw InputError(t.Place(r, cl, "levels") +
                         ": empty levels; expected a '|'-separated list such as 1|2|3 or A|B");
      }
      f.levels = SplitLevels(t.Text(r, cl));
      for (const auto& l : f.levels) {
        if (l.empty()) {
          throw InputError(t.Place(r, cl, "levels") + ": empty level in '" + t.Text(r, cl) + "'");
        }
      }
    } else {
      number("low", &f.low);
      number("high", &f.high);
      if (f.low > f.high) {
        throw InputError(t.Place(r, col["low"], "low") + ": low = " + t.Text(r, col["low"]) +
                         " is greater than high = " + t.Text(r, col["high"]) + " for factor '" +
                         f.name + "'; expected low <= high");
      }
      if (f.distribution == Distribution::kLogUniform && !(f.low > 0)) {
        throw InputError(t.Place(r, col["low"], "low") + ": low = " + t.Text(r, col["low"]) +
                         " for log-uniform factor '" + f.name + "'; expected low > 0");
      }
      if (f.distribution == Distribution::kNormal) {
        number("mean", &f.mean);
        number("sd", &f.sd);
        if (!(f.sd > 0)) {
          throw InputError(t.Place(r, col["sd"], "sd") + ": sd = " + t.Text(r, col["sd"]) +
                           " for normal factor '" + f.name + "'; expected sd > 0");
        }
      }
    }
    if (col.count("unit") != 0) {
      const std::size_t cu = col["unit"];
      f.unit = t.Text(r, cu);
      if (!f.unit.empty() && unit_check) {
        try {
          unit_check(f.unit);
        } catch (const std::exception& e) {
          throw InputError(t.Place(r, cu, "unit") + ": unknown unit '" + f.unit +
                           "': " + RethrowMessage(e));
        }
      }
    }
    if (seen_name.count(f.name) != 0) {
      throw InputError(t.Place(r, cn, "name") + ": duplicate factor '" + f.name +
                       "' (first defined at " + t.RowPlace(seen_name[f.name]) + ")");
    }
    if (seen_key.count(f.key) != 0) {
      throw InputError(t.Place(r, ck, "key") + ": duplicate case key '" + f.key +
                       "' (first used at " + t.RowPlace(seen_key[f.key]) + ")");
    }
    seen_name[f.name] = r;
    seen_key[f.key] = r;
    try {
      f.Validate();
    } catch (const std::exception& e) {
      throw InputError(t.RowPlace(r) + ": " + RethrowMessage(e));
    }
    if (options.validate_factor) {
      try {
        options.validate_factor(f);
      } catch (const std::exception& e) {
        throw InputError(t.Place(r, ck, "key") + ": factor '" + f.name + "': " + RethrowMessage(e));
      }
    }
    factors.push_back(std::move(f));
  }
  return factors;
}

ValueDesign ReadDesignSheet(const std::filesystem::path& path, const SheetOptions& options) {
  options.Validate();
  const SheetTable t = internal::ReadSheet(path, options.sheet);
  ValueDesign d;
  std::vector<std::size_t> value_cols;
  std::size_t run_id_col = static_cast<std::size_t>(-1);
  std::set<std::string> seen;
  for (std::size_t c = 0; c < t.rows[0].size(); ++c) {
    std::string h = t.rows[0][c].text;
    if (h.empty()) continue;
    if (Lower(h) == "run_id") {
      run_id_col = c;
      continue;
    }
    // "key [unit]": a bracket group at the end, after a blank (keys such as
    // "spring[*].axial.k" or "spring[2].k" contain brackets themselves).
    std::string unit;
    if (h.back() == ']') {
      const auto lb = h.rfind('[');
      if (lb != std::string::npos && lb > 0 && (h[lb - 1] == ' ' || h[lb - 1] == '\t')) {
        unit = h.substr(lb + 1, h.size() - lb - 2);
        h = h.substr(0, lb);
        while (!h.empty() && (h.back() == ' ' || h.back() == '\t')) h.pop_back();
        while (!unit.empty() && unit.back() == ' ') unit.pop_back();
        while (!unit.empty() && unit.front() == ' ') unit.erase(unit.begin());
      }
    }
    if (h.empty()) throw InputError(t.Place(0, c, t.rows[0][c].text) + ": empty case key");
    if (!seen.insert(h).second) {
      throw InputError(t.Place(0, c, h) + ": duplicate case key '" + h + "'");
    }
    d.names.push_back(h);
    d.keys.push_back(h);
    d.units.push_back(unit);
    value_cols.push_back(c);
  }
  if (value_cols.empty()) throw InputError(t.Source() + ": no case key columns in the header");
  std::size_t first_data = 1;
  // Optional unit row: every non-empty cell in square brackets.
  if (t.rows.size() > 1) {
    bool any = false, all_bracketed = true;
    for (const auto& cell : t.rows[1]) {
      if (cell.text.empty()) continue;
      any = true;
      all_bracketed = all_bracketed && cell.text.size() >= 2 && cell.text.front() == '[' &&
                      cell.text.back() == ']';
    }
    if (any && all_bracketed) {
      for (std::size_t i = 0; i < value_cols.size(); ++i) {
        std::string u = t.Text(1, value_cols[i]);
        if (u.size() >= 2) u = u.substr(1, u.size() - 2);
        if (!u.empty()) {
          if (!d.units[i].empty() && d.units[i] != u) {
            throw InputError(t.Place(1, value_cols[i], d.names[i]) + ": unit '" + u +
                             "' contradicts the header unit '" + d.units[i] + "'");
          }
          d.units[i] = u;
        }
      }
      first_data = 2;
    }
  }
  if (const auto unit_check = UnitCheck(options)) {
    for (std::size_t i = 0; i < value_cols.size(); ++i) {
      if (d.units[i].empty()) continue;
      try {
        unit_check(d.units[i]);
      } catch (const std::exception& e) {
        throw InputError(t.Place(first_data - 1, value_cols[i], d.names[i]) + ": unknown unit '" +
                         d.units[i] + "': " + e.what());
      }
    }
  }
  if (options.validate_factor) {
    for (std::size_t i = 0; i < value_cols.size(); ++i) {
      Factor f;
      f.name = d.names[i];
      f.key = d.keys[i];
      f.unit = d.units[i];
      f.distribution = Distribution::kDiscrete;
      try {
        options.validate_factor(f);
      } catch (const std::exception& e) {
        throw InputError(t.Place(0, value_cols[i], d.names[i]) + ": " + e.what());
      }
    }
  }
  std::set<std::size_t> ids;
  for (std::size_t r = first_data; r < t.rows.size(); ++r) {
    std::vector<FactorValue> row;
    for (std::size_t i = 0; i < value_cols.size(); ++i) {
      const std::size_t c = value_cols[i];
      FactorValue v;
      double x = 0;
      if (t.Text(r, c).empty()) {
        throw InputError(t.Place(r, c, d.names[i]) + ": empty cell; expected a value");
      }
      if (t.Number(r, c, &x)) {
        if (!std::isfinite(x)) {
          throw InputError(t.Place(r, c, d.names[i]) + ": '" + t.Text(r, c) +
                           "' is not a finite number");
        }
        v.value = x;
        v.text = FormatNumber(x);
      } else {
        v.value = std::numeric_limits<double>::quiet_NaN();
        v.text = t.Text(r, c);
      }
      row.push_back(std::move(v));
    }
    std::size_t id = r - first_data;
    if (run_id_col != static_cast<std::size_t>(-1)) {
      double x = -1;
      if (!t.Number(r, run_id_col, &x) || x < 0 || x != std::floor(x) || x > 1e15) {
        throw InputError(t.Place(r, run_id_col, "run_id") + ": '" + t.Text(r, run_id_col) +
                         "' is not a non-negative integer run id");
      }
      id = static_cast<std::size_t>(x);
    }
    if (!ids.insert(id).second) {
      throw InputError(t.RowPlace(r) + ": duplicate run_id " + std::to_string(id));
    }
    d.run_ids.push_back(id);
    d.rows.push_back(std::move(row));
  }
  if (d.rows.empty()) throw InputError(t.Source() + ": no runs below the header");
  return d;
}

}  // namespace sprung::doe
