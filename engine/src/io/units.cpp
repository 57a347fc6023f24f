// Unit expressions and quantity strings. See sprung/units.h.
//
// Grammar of a unit expression (whitespace is insignificant except that it
// separates juxtaposed factors):
//   expr    := product { '/' product }          left-assoc: kg/m/s = kg/(m s)
//   product := factor { ['*' | '·' | '.'] factor } a product binds tighter than
//                                                '/': "W/m K" = W/(m K),
//                                                "N m s/rad" = (N m s)/rad
//   factor  := ( '(' expr ')' | unit | '1' ) [power]
//   power   := '^' num | '**' num | int written right after the unit ("cm3",
//              "s-1") | superscripts ("m²", "s⁻¹");   int := [+-] digits | '(' [+-] digits ')'
//              num := int, or a half-integer [+-] digits '.5' (also in parentheses):
//              "N/m^1.5" (a Hunt-Crossley stiffness), "Hz^-0.5" (a noise density)
//   unit    := [prefix] name   (prefix only on names that take SI prefixes)
#include "sprung/units.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <string>
#include <string_view>
#include <system_error>
#include <unordered_map>
#include <vector>

#include "io/io_internal.h"
#include "sprung/errors.h"
#include "sprung/constants.h"

namespace sprung {
namespace detail {

std::string_view Trim(std::string_view text) {
  const auto is_space = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; };
  while (!text.empty() && is_space(text.front())) text.remove_prefix(1);
  while (!text.empty() && is_space(text.back())) text.remove_suffix(1);
  return text;
}

std::string QuoteForMessage(std::string_view text, std::size_t max_chars) {
  std::string out = "'";
  std::size_t shown = 0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (shown >= max_chars) {
      out += "...";
      break;
    }
    const auto c = static_cast<unsigned char>(text[i]);
    if (c < 0x20 || c == 0x7f) {
      static constexpr char kHex[] = "0123456789abcdef";
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 15];
    } else {
      out += static_cast<char>(c);
    }
    if ((c & 0xC0) != 0x80) ++shown;  // count code points, not bytes
  }
  out += "'";
  return out;
}

int EditDistance(std::string_view a, std::string_view b) {
  // Optimal string alignment distance with three rolling rows; long inputs
  // are not worth comparing.
  constexpr std::size_t kMax = 64;
  if (a.size() > kMax || b.size() > kMax) return 1000;
  const std::size_t n = a.size(), m = b.size();
  std::array<int, kMax + 1> prev2{}, prev{}, cur{};
  for (std::size_t j = 0; j <= m; ++j) prev[j] = static_cast<int>(j);
  for (std::size_t i = 1; i <= n; ++i) {
    cur[0] = static_cast<int>(i);
    for (std::size_t j = 1; j <= m; ++j) {
      const int cost = a[i - 1] == b[j - 1] ? 0 : 1;
      int v = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) {
        v = std::min(v, prev2[j - 2] + 1);
      }
      cur[j] = v;
    }
    prev2 = prev;
    prev = cur;
  }
  return prev[m];
}

std::string NearestWord(std::string_view word, const std::vector<std::string>& candidates) {
  auto lower = [](std::string_view s) {
    std::string r(s);
    for (char& c : r) {
      if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
    }
    return r;
  };
  const std::string lw = lower(word);
  const int limit = word.size() <= 3 ? 1 : (word.size() <= 6 ? 2 : 3);
  std::string best;
  int best_d = limit + 1;
  for (const auto& c : candidates) {
    if (c == word) continue;
    const int d = lower(c) == lw ? 0 : EditDistance(word, c);
    if (d < best_d) {
      best_d = d;
      best = c;
    }
  }
  return best;
}

std::size_t ScanNumber(std::string_view t) {
  std::size_t i = 0;
  const auto digit = [&](std::size_t k) { return k < t.size() && t[k] >= '0' && t[k] <= '9'; };
  if (i < t.size() && (t[i] == '+' || t[i] == '-')) ++i;
  std::size_t int_digits = 0, frac_digits = 0;
  while (digit(i)) ++i, ++int_digits;
  if (i < t.size() && t[i] == '.') {
    std::size_t j = i + 1;
    while (digit(j)) ++j, ++frac_digits;
    if (int_digits + frac_digits > 0) i = j;
  }
  if (int_digits + frac_digits == 0) return 0;
  if (i < t.size() && (t[i] == 'e' || t[i] == 'E')) {
    std::size_t j = i + 1;
    if (j < t.size() && (t[j] == '+' || t[j] == '-')) ++j;
    if (digit(j)) {
      while (digit(j)) ++j;
      i = j;
    }
  }
  return i;
}

bool ParseStrictNumber(std::string_view text, double* value, std::string* why) {
  if (text.empty()) {
    if (why) *why = "empty";
    return false;
  }
  const std::size_t n = ScanNumber(text);
  if (n == 0 || n != text.size()) {
    if (why) {
      std::string lower;
      for (char c : text) lower += static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
      const std::string_view l = Trim(lower);
      const std::string_view body = (!l.empty() && (l[0] == '+' || l[0] == '-')) ? l.substr(1) : l;
      if (body == "nan" || body == "inf" || body == "infinity") {
        *why = "not a finite number";
      } else if (n > 0 && n < text.size() && text[n] == ',') {
        *why = "not a number (use a decimal point, not a comma)";
      } else {
        *why = "not a number";
      }
    }
    return false;
  }
  std::string_view body = text;
  bool negative = false;
  if (body[0] == '+' || body[0] == '-') {
    negative = body[0] == '-';
    body.remove_prefix(1);
  }
  double v = 0.0;
  const auto [ptr, ec] =
      std::from_chars(body.data(), body.data() + body.size(), v, std::chars_format::general);
  if (ec == std::errc::result_out_of_range) {
    // Decide between underflow (-> 0) and overflow (-> error) from the
    // decimal magnitude of the lexeme.
    long mag = 0;
    std::size_t i = 0;
    long int_digits = 0;
    while (i < body.size() && body[i] == '0') ++i;
    while (i < body.size() && body[i] >= '0' && body[i] <= '9') ++i, ++int_digits;
    if (int_digits > 0) {
      mag = int_digits - 1;
    } else {
      if (i < body.size() && body[i] == '.') ++i;
      long zeros = 0;
      while (i < body.size() && body[i] == '0') ++i, ++zeros;
      mag = -(zeros + 1);
    }
    const auto epos = body.find_first_of("eE");
    if (epos != std::string_view::npos) {
      std::string_view e = body.substr(epos + 1);
      bool eneg = false;
      if (!e.empty() && (e[0] == '+' || e[0] == '-')) {
        eneg = e[0] == '-';
        e.remove_prefix(1);
      }
      long ev = 0;
      for (char c : e) {
        ev = std::min<long>(ev * 10 + (c - '0'), 100000000L);
      }
      mag += eneg ? -ev : ev;
    }
    if (mag > 0) {
      if (why) *why = "out of range (too large for a double)";
      return false;
    }
    v = 0.0;
  } else if (ec != std::errc() || ptr != body.data() + body.size()) {
    if (why) *why = "not a number";
    return false;
  }
  *value = negative ? -v : v;
  return true;
}

std::string LowerAscii(std::string_view s) {
  std::string r(s);
  for (char& c : r)
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  return r;
}

std::string FormatDouble(double value) {
  std::array<char, 64> buf{};
  const auto [ptr, ec] = std::to_chars(buf.data(), buf.data() + buf.size(), value);
  if (ec != std::errc()) return "?";
  return std::string(buf.data(), ptr);
}

namespace {

using sprung::kPi;

struct NamedUnit {
  std::string_view name;
  double factor;
  Dimension dim;
  bool prefixable;
  bool angle;
  double offset;  // nonzero or `is_offset` for degC/degF
  bool is_offset;
};

constexpr Dimension kLength{1, 0, 0, 0, 0};
constexpr Dimension kMass{0, 1, 0, 0, 0};
constexpr Dimension kTime{0, 0, 1, 0, 0};
constexpr Dimension kFrequency{0, 0, -1, 0, 0};
constexpr Dimension kForce{1, 1, -2, 0, 0};
constexpr Dimension kPressure{-1, 1, -2, 0, 0};
constexpr Dimension kEnergy{2, 1, -2, 0, 0};
constexpr Dimension kPower{2, 1, -3, 0, 0};
constexpr Dimension kCurrent{0, 0, 0, 0, 1};
constexpr Dimension kVoltage{2, 1, -3, 0, -1};
constexpr Dimension kResistance{2, 1, -3, 0, -2};
constexpr Dimension kTemperature{0, 0, 0, 1, 0};
constexpr Dimension kVolume{3, 0, 0, 0, 0};
constexpr Dimension kNone{0, 0, 0, 0, 0};

// clang-format off
constexpr NamedUnit kUnits[] = {
    {"m",    1.0,               kLength,      true,  false, 0.0, false},
    {"g",    1e-3,              kMass,        true,  false, 0.0, false},
    {"t",    1e3,               kMass,        false, false, 0.0, false},
    {"s",    1.0,               kTime,        true,  false, 0.0, false},
    {"min",  60.0,              kTime,        false, false, 0.0, false},
    {"h",    3600.0,            kTime,        false, false, 0.0, false},
    {"Hz",   1.0,               kFrequency,   true,  false, 0.0, false},
    {"rpm",  2.0 * kPi / 60.0,  kFrequency,   false, true,  0.0, false},
    {"N",    1.0,               kForce,       true,  false, 0.0, false},
    {"Pa",   1.0,               kPressure,    true,  false, 0.0, false},
    {"bar",  1e5,               kPressure,    true,  false, 0.0, false},
    {"psi",  6894.757293168361, kPressure,    false, false, 0.0, false},
    {"J",    1.0,               kEnergy,      true,  false, 0.0, false},
    {"W",    1.0,               kPower,       true,  false, 0.0, false},
    {"A",    1.0,               kCurrent,     true,  false, 0.0, false},
    {"V",    1.0,               kVoltage,     true,  false, 0.0, false},
    {"Ohm",  1.0,               kResistance,  true,  false, 0.0, false},
    {"\xCE\xA9", 1.0,           kResistance,  true,  false, 0.0, false},  // Ω
    {"K",    1.0,               kTemperature, true,  false, 0.0, false},
    {"degC", 1.0,               kTemperature, false, false, 273.15, true},
    {"\xC2\xB0" "C", 1.0,       kTemperature, false, false, 273.15, true},  // °C
    {"degF", 5.0 / 9.0,         kTemperature, false, false, 459.67 * 5.0 / 9.0, true},
    {"\xC2\xB0" "F", 5.0 / 9.0, kTemperature, false, false, 459.67 * 5.0 / 9.0, true},
    {"rad",  1.0,               kNone,        true,  true,  0.0, false},
    {"deg",  kPi / 180.0,       kNone,        false, true,  0.0, false},
    {"\xC2\xB0", kPi / 180.0,   kNone,        false, true,  0.0, false},  // °
    {"rev",  2.0 * kPi,         kNone,        false, true,  0.0, false},
    {"L",    1e-3,              kVolume,      true,  false, 0.0, false},
    {"l",    1e-3,              kVolume,      true,  false, 0.0, false},
    {"cc",   1e-6,              kVolume,      false, false, 0.0, false},
    {"%",    0.01,              kNone,        false, false, 0.0, false},
    {"ppm",  1e-6,              kNone,        false, false, 0.0, false},
    {"in",   0.0254,            kLength,      false, false, 0.0, false},
    {"ft",   0.3048,            kLength,      false, false, 0.0, false},
    {"lbf",  4.4482216152605,   kForce,       false, false, 0.0, false},
    {"lb",   0.45359237,        kMass,        false, false, 0.0, false},
};

struct Prefix {
  std::string_view text;
  double factor;
};
constexpr Prefix kPrefixes[] = {
    {"p", 1e-12}, {"n", 1e-9}, {"u", 1e-6}, {"\xC2\xB5", 1e-6}, {"\xCE\xBC", 1e-6},
    {"m", 1e-3},  {"c", 1e-2}, {"d", 1e-1}, {"h", 1e2},         {"k", 1e3},
    {"M", 1e6},   {"G", 1e9},
};
// clang-format on

constexpr std::string_view kKnownList =
    "known units: m g t s min h Hz rpm N Pa bar psi J W A V Ohm K degC degF rad deg rev L l cc "
    "% ppm in ft lbf lb, SI prefixes p n u m c d h k M G on m g s Hz N Pa bar J W A V Ohm K rad "
    "L";

const NamedUnit* FindExact(std::string_view name) {
  for (const auto& u : kUnits) {
    if (u.name == name) return &u;
  }
  return nullptr;
}

// Resolves "mm", "kPa", "µm" ...; returns false if unknown.
bool Resolve(std::string_view token, const NamedUnit** unit, double* prefix) {
  if (const NamedUnit* u = FindExact(token)) {
    *unit = u;
    *prefix = 1.0;
    return true;
  }
  for (const auto& p : kPrefixes) {
    if (token.size() > p.text.size() && token.substr(0, p.text.size()) == p.text) {
      const NamedUnit* u = FindExact(token.substr(p.text.size()));
      if (u && u->prefixable) {
        *unit = u;
        *prefix = p.factor;
        return true;
      }
    }
  }
  return false;
}

const std::vector<std::string>& AllUnitNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const auto& u : kUnits) {
      n.emplace_back(u.name);
      if (u.prefixable) {
        for (const char* p : {"m", "k", "M", "u", "c", "n", "G"})
          n.push_back(p + std::string(u.name));
      }
    }
    return n;
  }();
  return names;
}

// Length of the identifier starting at i (ASCII letters, %, µ, μ, °, Ω).
std::size_t IdentLength(std::string_view t, std::size_t i) {
  const std::size_t start = i;
  while (i < t.size()) {
    const auto c = static_cast<unsigned char>(t[i]);
    if ((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '%' || c == '_') {
      ++i;
    } else if (c == 0xC2 && i + 1 < t.size() &&
               (static_cast<unsigned char>(t[i + 1]) == 0xB5 ||
                static_cast<unsigned char>(t[i + 1]) == 0xB0)) {
      i += 2;  // µ (micro sign) or °
    } else if (c == 0xCE && i + 1 < t.size() &&
               (static_cast<unsigned char>(t[i + 1]) == 0xBC ||
                static_cast<unsigned char>(t[i + 1]) == 0xA9)) {
      i += 2;  // μ (Greek mu) or Ω
    } else {
      break;
    }
  }
  return i - start;
}

// Superscript digit or sign at i: returns its byte length and sets *ch to
// '0'..'9', '-' or '+'; 0 if none.
std::size_t Superscript(std::string_view t, std::size_t i, char* ch) {
  const auto b = [&](std::size_t k) {
    return k < t.size() ? static_cast<unsigned char>(t[k]) : 0u;
  };
  if (b(i) == 0xC2) {
    if (b(i + 1) == 0xB2) return *ch = '2', 2;
    if (b(i + 1) == 0xB3) return *ch = '3', 2;
    if (b(i + 1) == 0xB9) return *ch = '1', 2;
  }
  if (b(i) == 0xE2 && b(i + 1) == 0x81) {
    const unsigned c = b(i + 2);
    if (c == 0xB0) return *ch = '0', 3;
    if (c >= 0xB4 && c <= 0xB9) return *ch = static_cast<char>('4' + (c - 0xB4)), 3;
    if (c == 0xBA) return *ch = '+', 3;
    if (c == 0xBB) return *ch = '-', 3;
  }
  return 0;
}

// Length of the white space character at i (ASCII blanks and line breaks,
// and the no-break / thin spaces that spreadsheets and word processors put
// between a number and its unit); 0 if none.
std::size_t SpaceLength(std::string_view t, std::size_t i) {
  if (i >= t.size()) return 0;
  const char c = t[i];
  if (c == ' ' || c == '\t' || c == '\r' || c == '\n') return 1;
  if (t.substr(i, 2) == "\xC2\xA0") return 2;  // U+00A0 no-break space
  if (t.substr(i, 3) == "\xE2\x80\xAF" || t.substr(i, 3) == "\xE2\x80\x89")
    return 3;  // U+202F, U+2009
  return 0;
}

struct Acc {
  double factor = 1.0;
  long long dim[5] = {0, 0, 0, 0, 0};  // twice the exponents (half powers: "N/m^1.5")
  bool angle = false;
  bool offset_unit = false;
  bool hertz = false;
  double offset = 0.0;
  int factors = 0;  // number of unit factors combined (for degC checks)
};

constexpr long long kMaxExponent = 1000;
constexpr int kMaxDepth = 16;

class UnitParser {
 public:
  explicit UnitParser(std::string_view text) : t_(text) {}

  UnitInfo Run() {
    UnitInfo info;
    SkipSpaces();
    if (i_ >= t_.size()) return info;  // empty: dimensionless
    Acc acc = Expr(0);
    SkipSpaces();
    if (i_ < t_.size()) {
      if (t_[i_] == ')') Fail("unbalanced ')'");
      Fail("unexpected " + QuoteForMessage(t_.substr(i_, 1)) + " at position " +
           std::to_string(i_ + 1));
    }
    if (!std::isfinite(acc.factor) || acc.factor <= 0.0 || !std::isnormal(acc.factor)) {
      Fail("conversion factor out of range");
    }
    info.unit.factor = acc.factor;
    info.unit.offset = acc.offset_unit ? acc.offset : 0.0;
    info.unit.dim = Dimension{0.5 * static_cast<double>(acc.dim[0]), 0.5 * static_cast<double>(acc.dim[1]),
                              0.5 * static_cast<double>(acc.dim[2]), 0.5 * static_cast<double>(acc.dim[3]),
                              0.5 * static_cast<double>(acc.dim[4])};
    info.has_angle = acc.angle;
    info.is_offset = acc.offset_unit;
    info.has_hertz = acc.hertz;
    return info;
  }

 private:
  [[noreturn]] void Fail(const std::string& what) const {
    throw InputError("unit " + QuoteForMessage(t_) + ": " + what);
  }

  void SkipSpaces() {
    while (const std::size_t n = SpaceLength(t_, i_)) i_ += n;
  }

  // Explicit product operator at i_ ("*" but not "**", "·", "⋅", "."): its length.
  std::size_t ProductOp() const {
    if (i_ >= t_.size()) return 0;
    if (t_[i_] == '*' && !(i_ + 1 < t_.size() && t_[i_ + 1] == '*')) return 1;
    if (t_[i_] == '.') return 1;
    if (t_.substr(i_, 2) == "\xC2\xB7") return 2;      // ·
    if (t_.substr(i_, 3) == "\xE2\x8B\x85") return 3;  // ⋅
    return 0;
  }

  bool StartsFactor() const {
    if (i_ >= t_.size()) return false;
    if (t_[i_] == '(' || t_[i_] == '1') return true;
    return IdentLength(t_, i_) > 0;
  }

  Acc Combine(const Acc& a, const Acc& b, int sign) const {
    if ((a.offset_unit && b.factors > 0) || (b.offset_unit && (a.factors > 0 || sign < 0))) {
      Fail(
          "degC/degF are only valid alone (a temperature); use K in compound units "
          "(e.g. 'W/K', 'J/(kg K)')");
    }
    Acc r = a;
    r.factor = sign > 0 ? a.factor * b.factor : a.factor / b.factor;
    for (int k = 0; k < 5; ++k) {
      r.dim[k] = a.dim[k] + sign * b.dim[k];
      if (r.dim[k] > 2 * kMaxExponent || r.dim[k] < -2 * kMaxExponent) Fail("power too large");
    }
    r.angle = a.angle || b.angle;
    r.hertz = a.hertz || b.hertz;
    r.offset_unit = a.offset_unit || b.offset_unit;
    r.offset = a.offset_unit ? a.offset : b.offset;
    r.factors = a.factors + b.factors;
    return r;
  }

  Acc Expr(int depth) {
    if (depth > kMaxDepth) Fail("too many nested parentheses");
    Acc acc = Product(depth);
    for (;;) {
      SkipSpaces();
      if (i_ < t_.size() && t_[i_] == '/') {
        ++i_;
        SkipSpaces();
        if (!StartsFactor()) Fail("'/' must be followed by a unit");
        acc = Combine(acc, Product(depth), -1);
      } else {
        return acc;
      }
    }
  }

  Acc Product(int depth) {
    SkipSpaces();
    if (!StartsFactor()) {
      if (i_ < t_.size() && t_[i_] >= '0' && t_[i_] <= '9') {
        Fail("unexpected number at position " + std::to_string(i_ + 1) +
             " (only '1' may stand for a unit, as in '1/s')");
      }
      if (i_ < t_.size()) {
        Fail("unexpected " + QuoteForMessage(t_.substr(i_, 1)) + " at position " +
             std::to_string(i_ + 1));
      }
      Fail("a unit is missing");
    }
    Acc acc = Factor(depth);
    for (;;) {
      const std::size_t save = i_;
      SkipSpaces();
      if (const std::size_t op = ProductOp()) {
        i_ += op;
        SkipSpaces();
        if (!StartsFactor()) Fail("a product operator must be followed by a unit");
        acc = Combine(acc, Factor(depth), +1);
      } else if (StartsFactor()) {
        acc = Combine(acc, Factor(depth), +1);
      } else {
        i_ = save;
        return acc;
      }
    }
  }

  // Reads an optional power after a factor; returns TWICE the power (2 if
  // none): half-integers ("^1.5") only after '^' or '**'.
  long long Power() {
    // Digits or sign+digit immediately after the unit: "cm3", "s-1".
    auto read_int = [&](bool allow_paren) -> long long {
      bool paren = false;
      if (allow_paren && i_ < t_.size() && t_[i_] == '(') {
        paren = true;
        ++i_;
      }
      bool neg = false;
      if (i_ < t_.size() && (t_[i_] == '-' || t_[i_] == '+')) {
        neg = t_[i_] == '-';
        ++i_;
      }
      if (!(i_ < t_.size() && t_[i_] >= '0' && t_[i_] <= '9')) Fail("a power must be an integer");
      long long v = 0;
      while (i_ < t_.size() && t_[i_] >= '0' && t_[i_] <= '9') {
        v = v * 10 + (t_[i_] - '0');
        if (v > kMaxExponent) Fail("power too large");
        ++i_;
      }
      long long v2 = 2 * v;
      if (allow_paren && i_ + 1 < t_.size() && t_[i_] == '.' && t_[i_ + 1] == '5' &&
          !(i_ + 2 < t_.size() && t_[i_ + 2] >= '0' && t_[i_ + 2] <= '9')) {
        v2 += 1;  // a half-integer power: "m^1.5"
        i_ += 2;
      }
      if (i_ < t_.size() && (t_[i_] == '.' || t_[i_] == '/') && i_ + 1 < t_.size() &&
          t_[i_ + 1] >= '0' && t_[i_ + 1] <= '9') {
        Fail(allow_paren ? "a power must be an integer or a half-integer such as 1.5"
                         : "a power must be an integer");
      }
      if (paren) {
        if (!(i_ < t_.size() && t_[i_] == ')')) Fail("missing ')' after the power");
        ++i_;
      }
      return neg ? -v2 : v2;
    };
    if (i_ < t_.size()) {
      const char c = t_[i_];
      if ((c >= '0' && c <= '9') || ((c == '-' || c == '+') && i_ + 1 < t_.size() &&
                                     t_[i_ + 1] >= '0' && t_[i_ + 1] <= '9')) {
        return read_int(false);
      }
    }
    char ch = 0;
    if (Superscript(t_, i_, &ch)) {
      bool neg = false;
      long long v = 0;
      bool any = false;
      std::size_t len;
      while ((len = Superscript(t_, i_, &ch)) > 0) {
        if (ch == '-' || ch == '+') {
          if (any) Fail("misplaced superscript sign");
          neg = ch == '-';
        } else {
          any = true;
          v = v * 10 + (ch - '0');
          if (v > kMaxExponent) Fail("power too large");
        }
        i_ += len;
      }
      if (!any) Fail("a power must be an integer");
      return neg ? -2 * v : 2 * v;
    }
    const std::size_t save = i_;
    SkipSpaces();
    if (i_ < t_.size() && t_[i_] == '^') {
      ++i_;
      SkipSpaces();
      return read_int(true);
    }
    if (t_.substr(i_, 2) == "**") {
      i_ += 2;
      SkipSpaces();
      return read_int(true);
    }
    i_ = save;
    return 2;
  }

  // a^(p2 / 2); the exponents stay whole or half-integers.
  Acc ApplyPower(Acc a, long long p2) const {
    if (p2 == 2) return a;
    if (a.offset_unit) Fail("degC/degF cannot be raised to a power; use K");
    a.factor = std::pow(a.factor, 0.5 * static_cast<double>(p2));
    for (auto& d : a.dim) {
      d *= p2;  // four times the new exponent
      if (d % 2 != 0) Fail("a half power of a half power is not a unit (exponents are whole or half-integers)");
      d /= 2;
      if (d > 2 * kMaxExponent || d < -2 * kMaxExponent) Fail("power too large");
    }
    return a;
  }

  Acc Factor(int depth) {
    Acc acc;
    if (t_[i_] == '(') {
      ++i_;
      SkipSpaces();
      if (i_ < t_.size() && t_[i_] == ')') Fail("empty parentheses");
      acc = Expr(depth + 1);
      SkipSpaces();
      if (!(i_ < t_.size() && t_[i_] == ')')) Fail("missing ')'");
      ++i_;
    } else if (t_[i_] == '1') {
      ++i_;
      if (i_ < t_.size() && t_[i_] >= '0' && t_[i_] <= '9') {
        Fail("unexpected number (only '1' may stand for a unit, as in '1/s')");
      }
      return acc;  // dimensionless 1, no power
    } else {
      const std::size_t len = IdentLength(t_, i_);
      const std::string_view token = t_.substr(i_, len);
      const NamedUnit* u = nullptr;
      double prefix = 1.0;
      if (!Resolve(token, &u, &prefix)) UnknownToken(token);
      i_ += len;
      acc.factor = prefix * u->factor;
      acc.dim[0] = static_cast<long long>(2 * u->dim.m);
      acc.dim[1] = static_cast<long long>(2 * u->dim.kg);
      acc.dim[2] = static_cast<long long>(2 * u->dim.s);
      acc.dim[3] = static_cast<long long>(2 * u->dim.K);
      acc.dim[4] = static_cast<long long>(2 * u->dim.A);
      acc.angle = u->angle;
      acc.hertz = u->dim == kFrequency && !u->angle;
      acc.offset_unit = u->is_offset;
      acc.offset = u->offset;
      acc.factors = 1;
    }
    return ApplyPower(acc, Power());
  }

  [[noreturn]] void UnknownToken(std::string_view token) const {
    std::string msg = "unknown unit " + QuoteForMessage(token);
    // Wrong case ("Kg", "MM", "HZ") first: units are case-sensitive.
    for (const auto& name : AllUnitNames()) {
      if (name.size() == token.size() &&
          std::equal(name.begin(), name.end(), token.begin(), [](char a, char b) {
            const auto lo = [](char c) { return c >= 'A' && c <= 'Z' ? char(c - 'A' + 'a') : c; };
            return lo(a) == lo(b);
          })) {
        Fail(msg + "; did you mean '" + name + "'? (units are case-sensitive)");
      }
    }
    // A missing space between two units ("Nm", "Nmm", "kgm")?
    for (std::size_t k = 1; k < token.size(); ++k) {
      const NamedUnit* a = nullptr;
      const NamedUnit* b = nullptr;
      double pa = 1, pb = 1;
      if (Resolve(token.substr(0, k), &a, &pa) && Resolve(token.substr(k), &b, &pb)) {
        Fail(msg + "; write '" + std::string(token.substr(0, k)) + " " +
             std::string(token.substr(k)) + "' with a space (or '*') between units");
      }
    }
    if (token == "C" || token == "F") {
      Fail(msg + "; for a temperature write 'degC' or 'degF'");
    }
    if (token == "kgf" || token == "kp") Fail(msg + "; write the force in N (1 kgf = 9.80665 N)");
    const std::string near = NearestWord(token, AllUnitNames());
    if (!near.empty()) Fail(msg + "; did you mean '" + near + "'?");
    Fail(msg + " (" + std::string(kKnownList) + ")");
  }

  std::string_view t_;
  std::size_t i_ = 0;
};

// ----------------------------------------------------------------------------
// Quantity strings.

class QuantityParser {
 public:
  explicit QuantityParser(std::string_view text) : t_(text) {}

  // Parses the numbers; leaves the unit text in *unit_text.
  void Numbers(std::vector<double>* values, int* rows, int* cols, int* rank,
               std::string_view* unit_text) {
    SkipSpaces();
    if (i_ >= t_.size()) Fail("empty value");
    const char c = t_[i_];
    if (c == '[' || c == '(') {
      const char close = c == '[' ? ']' : ')';
      ++i_;
      SkipSpaces();
      if (i_ < t_.size() && (t_[i_] == '[' || t_[i_] == '(')) {
        // Matrix: list of lists.
        *rank = 2;
        int r = 0, ncols = -1;
        for (;;) {
          SkipSpaces();
          if (!(i_ < t_.size() && (t_[i_] == '[' || t_[i_] == '('))) {
            Fail("expected '[' to start row " + std::to_string(r + 1) + " of the matrix");
          }
          const char inner_close = t_[i_] == '[' ? ']' : ')';
          ++i_;
          const int n = List(values, inner_close);
          if (ncols >= 0 && n != ncols) {
            Fail("row " + std::to_string(r + 1) + " has " + std::to_string(n) +
                 " values, row 1 has " + std::to_string(ncols));
          }
          ncols = n;
          ++r;
          SkipSpaces();
          if (i_ < t_.size() && t_[i_] == ',') {
            ++i_;
            SkipSpaces();
            if (i_ < t_.size() && t_[i_] == close) break;  // trailing comma
            continue;
          }
          break;
        }
        SkipSpaces();
        if (!(i_ < t_.size() && t_[i_] == close)) {
          Fail(std::string("missing '") + close + "' at the end of the matrix");
        }
        ++i_;
        *rows = r;
        *cols = ncols;
      } else {
        *rank = 1;
        *rows = 1;
        *cols = List(values, close);
      }
    } else {
      *rank = 0;
      *rows = 1;
      *cols = 1;
      values->push_back(Number());
    }
    *unit_text = Trim(t_.substr(i_));
  }

 private:
  [[noreturn]] void Fail(const std::string& what) const {
    throw InputError("value " + QuoteForMessage(t_) + ": " + what);
  }
  void SkipSpaces() {
    while (const std::size_t n = SpaceLength(t_, i_)) i_ += n;
  }

  double Number() {
    SkipSpaces();
    const std::string_view rest = t_.substr(i_);
    const std::size_t n = ScanNumber(rest);
    if (n == 0) {
      // Name what we see: a word such as nan/inf, or something else.
      std::size_t k = 0;
      while (k < rest.size() && k < 20 && rest[k] != ',' && rest[k] != ' ' && rest[k] != ']' &&
             rest[k] != ')') {
        ++k;
      }
      const std::string_view word = rest.substr(0, k);
      std::string lower;
      for (char ch : word) lower += static_cast<char>(ch >= 'A' && ch <= 'Z' ? ch - 'A' + 'a' : ch);
      const std::string_view body = (!lower.empty() && (lower[0] == '-' || lower[0] == '+'))
                                        ? std::string_view(lower).substr(1)
                                        : std::string_view(lower);
      if (body.substr(0, 3) == "nan" || body.substr(0, 3) == "inf") {
        Fail(QuoteForMessage(word) + " is not a finite number");
      }
      if (rest.empty()) Fail("a number is missing");
      Fail("expected a number at " + QuoteForMessage(rest, 20));
    }
    double v = 0.0;
    std::string why;
    if (!ParseStrictNumber(rest.substr(0, n), &v, &why)) {
      Fail(QuoteForMessage(rest.substr(0, n)) + " is " + why);
    }
    i_ += n;
    if (i_ + 1 < t_.size() && t_[i_] == ',' && t_[i_ + 1] >= '0' && t_[i_ + 1] <= '9' &&
        !in_list_) {
      Fail("use a decimal point, not a comma ('" + std::string(rest.substr(0, n)) + "." +
           std::string(1, t_[i_ + 1]) + "...')");
    }
    return v;
  }

  // Reads "a, b, c" followed by `close`; returns the count.
  int List(std::vector<double>* values, char close) {
    in_list_ = true;
    int n = 0;
    SkipSpaces();
    if (i_ < t_.size() && t_[i_] == close) Fail("empty list");
    for (;;) {
      SkipSpaces();
      if (i_ < t_.size() && (t_[i_] == '[' || t_[i_] == '(')) {
        Fail("lists nest at most two levels ([[..], [..]])");
      }
      values->push_back(Number());
      ++n;
      if (values->size() > 1000000) Fail("too many values");
      SkipSpaces();
      if (i_ < t_.size() && t_[i_] == ',') {
        ++i_;
        SkipSpaces();
        if (i_ < t_.size() && t_[i_] == close) break;  // trailing comma
        continue;
      }
      break;
    }
    SkipSpaces();
    if (!(i_ < t_.size() && t_[i_] == close)) {
      if (i_ < t_.size() && (ScanNumber(t_.substr(i_)) > 0 || t_[i_] == ';')) {
        Fail("separate the values with commas (',')");
      }
      if (i_ < t_.size()) {
        Fail(std::string("expected ',' or '") + close + "' at position " + std::to_string(i_ + 1) +
             ", got " + QuoteForMessage(t_.substr(i_, 1)));
      }
      Fail(std::string("missing '") + close + "' at the end");
    }
    ++i_;
    return n;
  }

  std::string_view t_;
  std::size_t i_ = 0;
  bool in_list_ = false;
};

}  // namespace

UnitInfo ParseUnitInfo(std::string_view text) {
  // Case files name a few dozen distinct units, each parsed once per getter
  // call (expected unit and the unit written in the value), and a DoE sweep
  // reads the case once per run: remember the successful parses, per thread
  // (no locking; the parse is a pure function of the text). Failures are
  // never cached (each one throws its message again).
  struct Hash {
    using is_transparent = void;
    std::size_t operator()(std::string_view s) const { return std::hash<std::string_view>{}(s); }
  };
  constexpr std::size_t kMaxEntries = 256, kMaxLength = 64;
  thread_local std::unordered_map<std::string, UnitInfo, Hash, std::equal_to<>> cache;
  if (text.size() > kMaxLength) return UnitParser(text).Run();
  if (const auto it = cache.find(text); it != cache.end()) return it->second;
  const UnitInfo info = UnitParser(text).Run();
  if (cache.size() >= kMaxEntries) cache.clear();
  cache.emplace(std::string(text), info);
  return info;
}

}  // namespace detail

Unit ParseUnit(std::string_view text) { return detail::ParseUnitInfo(text).unit; }

std::string FormatDimension(const Dimension& d) {
  std::string out;
  auto add = [&](const char* name, double e) {
    if (e == 0) return;
    if (!out.empty()) out += ' ';
    out += name;
    if (e == 1) return;
    const long long twice = std::llround(2 * e);
    if (twice % 2 == 0) {
      out += '^' + std::to_string(twice / 2);
    } else {  // a half-integer: "m^-0.5", "m^1.5"
      char buf[32];
      std::snprintf(buf, sizeof buf, "^%.1f", 0.5 * static_cast<double>(twice));
      out += buf;
    }
  };
  add("kg", d.kg);
  add("m", d.m);
  add("s", d.s);
  add("K", d.K);
  add("A", d.A);
  return out.empty() ? "1" : out;
}

Quantity ParseQuantity(std::string_view text, std::string_view expected_unit) {
  const detail::UnitInfo expected = detail::ParseUnitInfo(expected_unit);
  const std::string_view trimmed = detail::Trim(text);
  Quantity q;
  std::vector<double> raw;
  std::string_view unit_text;
  detail::QuantityParser(trimmed).Numbers(&raw, &q.rows, &q.cols, &q.rank, &unit_text);
  q.unit_text = std::string(unit_text);
  const std::string exp_name(detail::Trim(expected_unit).empty() ? "1"
                                                                 : detail::Trim(expected_unit));
  detail::UnitInfo given;
  try {
    given = detail::ParseUnitInfo(unit_text);
  } catch (const InputError& e) {
    throw InputError("value " + detail::QuoteForMessage(trimmed) + ": " + e.what() +
                     " (expected a quantity in " + exp_name + ")");
  }
  q.unit = given.unit;
  if (unit_text.empty()) {
    // A bare number: only where the expected unit is a plain ratio (factor 1,
    // not an angle), so that "180" is never silently taken as 180 rad.
    const bool plain = expected.unit.dim == Dimension{} && !expected.has_angle &&
                       expected.unit.factor == 1.0 && !expected.is_offset;
    if (!plain) {
      throw InputError("value " + detail::QuoteForMessage(trimmed) +
                       " has no unit; units are required: write e.g. '" + std::string(trimmed) +
                       " " + exp_name + "' (expected a quantity in " + exp_name + ", " +
                       FormatDimension(expected.unit.dim) + ")");
    }
  } else if (!(given.unit.dim == expected.unit.dim)) {
    throw InputError("expected a quantity in " + exp_name + " (" +
                     FormatDimension(expected.unit.dim) + "), got " +
                     detail::QuoteForMessage(trimmed) + " (" + FormatDimension(given.unit.dim) +
                     ")");
  }
  // Hz counts cycles, rad/s and rpm count radians: both are s^-1 in SI, but
  // taking one for the other is off by 2 pi. Refuse the mix.
  const bool given_cycles = given.has_hertz && !given.has_angle;
  const bool given_radians = given.has_angle && !given.has_hertz;
  const bool want_cycles = expected.has_hertz && !expected.has_angle;
  const bool want_radians = expected.has_angle && !expected.has_hertz;
  if ((want_radians && given_cycles) || (want_cycles && given_radians)) {
    throw InputError("value " + detail::QuoteForMessage(trimmed) + ": expected " +
                     (want_radians ? "an angular quantity in " : "a frequency in ") + exp_name +
                     ", got " + (given_cycles ? "cycles per second (Hz)" : "an angular speed") +
                     "; 1 Hz = 2 pi rad/s = 60 rpm, write the value in " + exp_name);
  }
  q.si_values.reserve(raw.size());
  for (double v : raw) {
    const double si = given.unit.factor * v + given.unit.offset;
    if (!std::isfinite(si)) {
      throw InputError("value " + detail::QuoteForMessage(trimmed) +
                       ": out of range after conversion to SI");
    }
    q.si_values.push_back(si);
  }
  return q;
}

double FromSi(double value_si, std::string_view unit) {
  const Unit u = ParseUnit(unit);
  return (value_si - u.offset) / u.factor;
}

double ToSi(double value, std::string_view unit) {
  const Unit u = ParseUnit(unit);
  return u.factor * value + u.offset;
}

}  // namespace sprung
