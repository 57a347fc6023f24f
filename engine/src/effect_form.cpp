// Helpers for effect declarations (sprung/effect_form.h).
#include "sprung/effect_form.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "sprung/case_file.h"
#include "sprung/units.h"

namespace sprung::effect_form {

namespace {

std::string Num(double v, int digits) {
  if (std::isnan(v)) return "NaN";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

}  // namespace

std::string Quantity(double si, const std::string& unit, int digits) {
  if (unit.empty() || unit == "1") return Num(si, digits);
  return Num(FromSi(si, unit), digits) + " " + unit;
}

std::string Quoted(const std::string& text) {
  std::string s;
  s.reserve(text.size() + 2);
  s.push_back('"');
  s.append(text);
  s.push_back('"');
  return s;
}

std::string QuotedQuantity(double si, const std::string& unit, int digits) {
  return Quoted(Quantity(si, unit, digits));
}

std::string VectorText(std::span<const double> si, const std::string& unit) {
  std::ostringstream os;
  os.precision(10);
  os << "[";
  for (std::size_t i = 0; i < si.size(); ++i) os << (i ? ", " : "") << FromSi(si[i], unit);
  os << "] " << unit;
  return os.str();
}

std::vector<double> Values(const CaseFile& f, const std::string& key, const std::string& unit) {
  return ParseQuantity(f.Get(key), unit).si_values;
}

bool Enabled(const CaseFile& f, const std::string& section) {
  if (!f.Exists(section)) return false;
  if (!f.Exists(section + ".enabled")) return true;
  return f.Get(section + ".enabled") == "true";
}

void StartFromCase(EffectParameter& p, double v) {
  p.start = v;
  p.upper = std::max(p.upper, 3 * v);
  p.plausible_high = std::max(p.plausible_high, 2 * v);
}

std::vector<double> BlockCg(const CaseFile& f) {
  return f.Exists("block.cg") ? Values(f, "block.cg", "m") : std::vector<double>{0, 0, 0};
}

std::string PlaceboSnippet(const CaseFile&, std::span<const double>) {
  return "(placebo: do not add)\n";
}

}  // namespace sprung::effect_form
