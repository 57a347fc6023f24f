// Key addressing (sprung/case_key.h): resolves a key address against a case
// document and reads or sets its value in any unit of its dimension.
#include "sprung/case_key.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "io/io_internal.h"
#include "sprung/errors.h"
#include "sprung/units.h"

namespace sprung {

namespace {

using Kind = CaseKey::Kind;

// The current value of one concrete element of a key.
struct ElementValue {
  Kind kind = Kind::kNumber;
  std::vector<double> si;  // SI numbers, row-major
  int rank = 0, rows = 1, cols = 1;
  std::string unit;            // as written ("" plain numbers)
  std::string text;            // as Get renders it
  bool toml_array = false;     // a TOML array (else a string or a number)
  // The numbers as written, in `unit` (so that setting one component leaves
  // the others exactly as they were).
  std::vector<std::string> tokens;
};


// The unit text of a quantity string: what follows the closing bracket of a
// list, or the leading number of a scalar. Returns false if the text does not
// start like a quantity (a name, a file path).
bool UnitTextOf(std::string_view text, std::string* unit) {
  const std::string_view t = detail::Trim(text);
  if (t.empty()) return false;
  std::size_t end = 0;
  if (t.front() == '[' || t.front() == '(') {
    end = t.find_last_of("])");
    if (end == std::string_view::npos) return false;
    ++end;
  } else {
    end = detail::ScanNumber(t);
    if (end == 0) return false;
  }
  *unit = std::string(detail::Trim(t.substr(end)));
  return true;
}

// A string or number value read as a quantity in its own unit; false if it is a text.
bool ReadQuantity(std::string_view text, ElementValue* v) {
  std::string unit;
  if (!UnitTextOf(text, &unit)) return false;
  try {
    const Quantity q = ParseQuantity(text, unit);
    v->si = q.si_values;
    v->rank = q.rank;
    v->rows = q.rows;
    v->cols = q.cols;
    v->unit = q.unit_text;
    v->kind = v->unit.empty() ? Kind::kNumber : Kind::kQuantity;
    // "[[a, b], [c, d]] unit" -> a, b, c, d.
    const std::string_view t = detail::Trim(text);
    std::string numbers(t.substr(0, t.size() - unit.size()));
    for (char& c : numbers)
      if (c == '[' || c == ']' || c == '(' || c == ')') c = ' ';
    v->tokens.clear();
    std::size_t start = 0;
    for (;;) {
      const std::size_t comma = numbers.find(',', start);
      v->tokens.emplace_back(detail::Trim(numbers.substr(start, comma - start)));
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
    if (v->tokens.size() != v->si.size()) {  // not reached for a valid quantity
      v->tokens.clear();
      for (double x : v->si) v->tokens.push_back(detail::FormatDouble(unit.empty() ? x : FromSi(x, unit)));
    }
    return true;
  } catch (const InputError&) {
    return false;
  }
}

ElementValue ReadElement(const CaseFile& file, const std::string& path) {
  ElementValue v;
  v.text = file.Get(path);
  switch (file.KindAt(path)) {
    case CaseFile::ValueKind::kBool:
      v.kind = Kind::kBool;
      return v;
    case CaseFile::ValueKind::kNumber:
      if (!ReadQuantity(v.text, &v)) v.kind = Kind::kText;  // not reached: TOML numbers read
      return v;
    case CaseFile::ValueKind::kString:
      if (!ReadQuantity(v.text, &v)) v.kind = Kind::kText;
      return v;
    case CaseFile::ValueKind::kArray: {
      // [0, 0, 1] or ["60 mm", "55 mm", "-85 mm"]: a vector in the unit of
      // its first element.
      v.toml_array = true;
      v.rank = 1;
      v.kind = Kind::kText;
      for (std::size_t i = 0;; ++i) {
        const std::string p = path + "[" + std::to_string(i) + "]";
        if (!file.Exists(p)) break;
        const auto k = file.KindAt(p);
        ElementValue e;
        if ((k != CaseFile::ValueKind::kNumber && k != CaseFile::ValueKind::kString) ||
            !ReadQuantity(file.Get(p), &e) || e.rank != 0) {
          v.kind = Kind::kText;  // an array of arrays or of names: set as a whole text only
          v.si.clear();
          return v;
        }
        if (i == 0) {
          v.unit = e.unit;
          v.kind = e.kind;
        } else if (e.unit.empty() != v.unit.empty()) {
          v.kind = Kind::kText;
          v.si.clear();
          return v;
        }
        v.si.push_back(e.si[0]);
        // An element in another unit than the first: its number in the first's.
        v.tokens.push_back(e.unit == v.unit ? e.tokens[0] : detail::FormatDouble(FromSi(e.si[0], v.unit)));
      }
      v.cols = static_cast<int>(v.si.size());
      if (v.si.empty()) v.kind = Kind::kText;
      return v;
    }
    default:
      v.kind = Kind::kText;
      return v;
  }
}

std::string Join(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& s : items) out += (out.empty() ? "" : ", ") + s;
  return out;
}

// The existing keys nearest to `address` (edit distance, case-insensitive),
// element indices also offered as [*].
std::vector<std::string> NearestKeys(const CaseFile& file, std::string_view address,
                                     std::size_t n) {
  std::vector<std::string> candidates;
  auto add = [&](const std::string& c) {
    if (std::find(candidates.begin(), candidates.end(), c) == candidates.end())
      candidates.push_back(c);
  };
  for (const auto& p : file.ValuePaths()) {
    add(p);
    std::string star;
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (p[i] == '[') {
        const std::size_t e = p.find(']', i);
        star += "[*]";
        i = e;
      } else {
        star += p[i];
      }
    }
    add(star);
  }
  const std::string a = detail::LowerAscii(address);
  std::vector<std::pair<int, std::size_t>> d;
  for (std::size_t i = 0; i < candidates.size(); ++i)
    d.emplace_back(detail::EditDistance(a, detail::LowerAscii(candidates[i])), i);
  std::stable_sort(d.begin(), d.end(), [](auto x, auto y) { return x.first < y.first; });
  std::vector<std::string> out;
  for (std::size_t i = 0; i < d.size() && out.size() < n; ++i)
    out.push_back(candidates[d[i].second]);
  return out;
}

[[noreturn]] void FailMissing(const CaseFile& file, const std::string& address) {
  std::string why;
  try {
    (void)file.Get(address);
  } catch (const InputError& e) {
    // "path 'a.b': no key 'b' in [a] (did you mean 'c'?)": keep what follows the path.
    why = e.what();
    const std::string head = "path ";
    if (why.rfind(head, 0) == 0) {
      const std::size_t colon = why.find("': ");
      if (colon != std::string::npos) why = why.substr(colon + 3);
    }
  }
  std::string msg = file.path().string() + ": key '" + address + "' does not exist in the case";
  // The parser's detail when it says more than "no key" (an index out of
  // range, a malformed address).
  if (!why.empty() && why.rfind("no key", 0) != 0) msg += " (" + why + ")";
  const auto near = NearestKeys(file, address, 3);
  if (!near.empty()) msg += "; nearest existing keys: " + Join(near);
  throw InputError(msg);
}

// Direct children of a table path, from the value paths below it.
std::vector<std::string> ChildKeys(const CaseFile& file, const std::string& table_path) {
  std::vector<std::string> out;
  const std::string prefix = table_path + ".";
  for (const auto& p : file.ValuePaths()) {
    if (p.rfind(prefix, 0) != 0) continue;
    std::string rest = p.substr(prefix.size());
    rest = rest.substr(0, rest.find_first_of(".["));
    if (std::find(out.begin(), out.end(), rest) == out.end()) out.push_back(rest);
  }
  return out;
}

bool IsValuePath(const CaseFile& file, const std::string& path) {
  if (path.empty() || !file.Exists(path)) return false;
  const auto k = file.KindAt(path);
  return k != CaseFile::ValueKind::kTable && k != CaseFile::ValueKind::kTableArray;
}

// `path` with every [*] replaced by the indices of the elements present.
void Expand(const CaseFile& file, const std::string& path, std::vector<std::string>* out) {
  const std::size_t star = path.find("[*]");
  if (star == std::string::npos) {
    out->push_back(path);
    return;
  }
  const std::string prefix = path.substr(0, star), rest = path.substr(star + 3);
  for (std::size_t i = 0;; ++i) {
    const std::string element = prefix + "[" + std::to_string(i) + "]";
    if (!file.Exists(element)) break;
    Expand(file, element + rest, out);
  }
}


// "[a, b, c]" / "[[a, b], [c, d]]" of numbers written out.
std::string ListText(const std::vector<std::string>& v, int rank, int cols) {
  std::string out = "[";
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (rank == 2 && i % static_cast<std::size_t>(cols) == 0) out += (i ? ", [" : "[");
    else if (i) out += ", ";
    out += v[i];
    if (rank == 2 && (i + 1) % static_cast<std::size_t>(cols) == 0) out += "]";
  }
  return out + "]";
}

// "<key> is <what the key is>: <what>"; `name` defaults to the address.
[[noreturn]] void FailForm(const CaseKey& k, const std::string& what, const std::string& name = "") {
  throw InputError(k.file + ": " + (name.empty() ? k.address : name) + " is " + k.Describe() +
                   ": " + what);
}

std::string FirstComponent(const CaseKey& k) { return k.path + "[0]"; }

}  // namespace

void CheckCaseKeyUnit(const CaseKey& k, std::string_view unit) {
  if (k.kind == Kind::kText || k.kind == Kind::kBool)
    FailForm(k, "give a text level, not a number");
  if (unit.empty()) {
    if (k.kind == Kind::kQuantity)
      FailForm(k, "give the value with a unit (e.g. a sheet's unit column, or '" +
                      std::string("1 ") + k.unit + "')");
    return;
  }
  try {
    (void)ParseQuantity("1 " + std::string(unit), k.kind == Kind::kQuantity ? k.unit : "1");
  } catch (const InputError& e) {
    FailForm(k, "unit '" + std::string(unit) + "' does not fit (" + e.what() + ")");
  }
}

namespace {

// Writes numbers (as text, in `unit`; "" plain numbers) into one element of
// the shape of `cur`.
void WriteElement(CaseFile& file, const std::string& path, const ElementValue& cur,
                  const std::vector<std::string>& numbers, const std::string& unit) {
  const std::string list = ListText(numbers, cur.rank, cur.cols);
  if (cur.toml_array && unit.empty()) {
    file.Set(path, list);
  } else {
    file.SetString(path, unit.empty() ? list : list + " " + unit);
  }
}

}  // namespace

std::string CaseKey::Describe() const {
  switch (kind) {
    case Kind::kText:
      return "a text";
    case Kind::kBool:
      return "true or false";
    default:
      break;
  }
  if (rank == 0) return kind == Kind::kQuantity ? "a quantity in " + unit : "a number";
  const std::string of = kind == Kind::kQuantity ? unit : std::string("numbers");
  if (rank == 1) return "a vector of " + std::to_string(size) + " " + of;
  return "a matrix of " + std::to_string(size) + " " + of;
}

CaseKey ResolveCaseKey(const CaseFile& file, std::string_view address) {
  CaseKey k;
  k.file = file.path().string();
  k.address = std::string(detail::Trim(address));
  if (k.address.empty()) throw InputError(file.path().string() + ": empty case key");
  const std::string& a = k.address;
  // A component: a trailing [i] / [*] or .x .y .z on a value (not on an
  // array of tables, where [i] names an element).
  std::string base = a;
  bool has_component = false;
  int component = -1;
  std::string component_text;
  if (a.back() == ']') {
    const std::size_t open = a.rfind('[');
    const std::string prefix = open == std::string::npos ? "" : a.substr(0, open);
    if (IsValuePath(file, prefix)) {
      component_text = a.substr(open + 1, a.size() - open - 2);
      if (component_text != "*") {
        if (component_text.empty() || component_text.size() > 6 ||
            !std::all_of(component_text.begin(), component_text.end(),
                         [](char c) { return c >= '0' && c <= '9'; }))
          throw InputError(file.path().string() + ": key '" + a + "': component [" +
                           component_text + "] must be a number >= 0 (or .x .y .z)");
        component = std::stoi(component_text);
      }
      base = prefix;
      has_component = true;
    }
  } else if (a.size() > 2 && a[a.size() - 2] == '.' &&
             (a.back() == 'x' || a.back() == 'y' || a.back() == 'z') && !file.Exists(a)) {
    const std::string prefix = a.substr(0, a.size() - 2);
    if (IsValuePath(file, prefix)) {
      component = a.back() - 'x';
      component_text = a.substr(a.size() - 1);
      base = prefix;
      has_component = true;
    }
  }
  if (!file.Exists(base)) FailMissing(file, a);
  const auto kind = file.KindAt(base);
  if (kind == CaseFile::ValueKind::kTable) {
    throw InputError(file.path().string() + ": key '" + a +
                     "' is a table: name one of its keys (" + Join(ChildKeys(file, base)) + ")");
  }
  if (kind == CaseFile::ValueKind::kTableArray) {
    std::vector<std::string> first;
    Expand(file, base + "[*]", &first);
    const auto children = first.empty() ? std::vector<std::string>{} : ChildKeys(file, first[0]);
    throw InputError(file.path().string() + ": key '" + a + "' is an array of " +
                     std::to_string(first.size()) +
                     " tables: name a key in every element or in one, e.g. " + base + "[*]." +
                     (children.empty() ? std::string("key") : children[0]) + " or " + base +
                     "[0]." + (children.empty() ? std::string("key") : children[0]));
  }
  k.path = base;
  Expand(file, base, &k.elements);
  if (k.elements.empty()) FailMissing(file, a);
  const ElementValue v = ReadElement(file, k.elements[0]);
  k.kind = v.kind;
  k.rank = v.kind == Kind::kText || v.kind == Kind::kBool ? 0 : v.rank;
  k.size = v.si.empty() ? 1 : v.si.size();
  k.unit = v.unit;
  if (has_component) {
    if (k.rank == 0)
      FailForm(k, "it has no components; write " + base + " alone", base);
    if (component >= static_cast<int>(k.size))
      FailForm(k,
               "component " + component_text + " does not exist (0 to " +
                   std::to_string(k.size - 1) + (k.size == 3 ? ", or .x .y .z)" : ")"),
               base);
    k.component = component;
  }
  return k;
}

double CaseKeyValue(const CaseFile& file, const CaseKey& k, std::string_view unit) {
  if (k.kind == Kind::kText || k.kind == Kind::kBool)
    FailForm(k, "it has no numeric value (give text levels)");
  double value = 0;
  std::string first_text;
  for (std::size_t e = 0; e < k.elements.size(); ++e) {
    const ElementValue v = ReadElement(file, k.elements[e]);
    if (v.si.size() != k.size || v.kind != k.kind)
      throw InputError(k.file + ": " + k.address + ": " + k.elements[e] + " = '" + v.text + "' is not " +
                       k.Describe() + " as " + k.elements[0] + "; name one element");
    double x = 0;
    if (k.component >= 0) {
      x = v.si[static_cast<std::size_t>(k.component)];
    } else {
      x = v.si[0];
      if (std::any_of(v.si.begin(), v.si.end(), [&](double y) { return y != x; }))
        throw InputError(k.file + ": " + k.address + " is " + k.Describe() +
                         " with different components ('" +
                         v.text + "'): give one value for all components or name one, " +
                         FirstComponent(k));
    }
    if (e == 0) {
      value = x;
      first_text = v.text;
    } else if (x != value) {
      throw InputError(k.file + ": " + k.address + " differs between the elements (" +
                       k.elements[0] + " = '" +
                       first_text + "', " + k.elements[e] + " = '" + v.text +
                       "'): name one element, e.g. " + k.elements[0]);
    }
  }
  if (unit.empty()) return value;
  CheckCaseKeyUnit(k, unit);
  return FromSi(value, unit);
}

namespace {

// Sets a vector key (one component or all) to `value` in `unit` ("" plain).
void SetVector(CaseFile& file, const CaseKey& k, double value, const std::string& unit) {
  std::vector<std::pair<ElementValue, std::vector<std::string>>> writes;
  for (const auto& path : k.elements) {
    ElementValue v = ReadElement(file, path);
    if (v.si.size() != k.size || v.kind != k.kind)
      throw InputError(k.file + ": " + k.address + ": " + path + " = '" + v.text + "' is not " +
                       k.Describe() +
                       " as " + k.elements[0] + "; name one element");
    std::vector<std::string> numbers = v.tokens;
    if (k.component >= 0) {
      // One component, in the case's unit: the others stay as written.
      const double x = unit == v.unit || unit.empty() ? value : FromSi(ToSi(value, unit), v.unit);
      numbers[static_cast<std::size_t>(k.component)] = detail::FormatDouble(x);
    } else {
      std::fill(numbers.begin(), numbers.end(), detail::FormatDouble(value));
    }
    writes.emplace_back(std::move(v), std::move(numbers));
  }
  for (std::size_t i = 0; i < writes.size(); ++i)
    WriteElement(file, k.elements[i], writes[i].first, writes[i].second,
                 k.component >= 0 ? writes[i].first.unit : unit);
}

}  // namespace

void SetCaseKey(CaseFile& file, const CaseKey& k, double value, std::string_view unit) {
  if (k.kind == Kind::kText || k.kind == Kind::kBool)
    FailForm(k, "give a text level, not the number " + detail::FormatDouble(value));
  if (!std::isfinite(value)) throw InputError(k.file + ": " + k.address + ": value is not finite");
  CheckCaseKeyUnit(k, unit);
  if (k.rank == 0) {
    // A scalar: written as given ("5.5 N/mm", or the plain number).
    if (unit.empty()) file.Set(k.path, detail::FormatDouble(value));
    else file.SetQuantity(k.path, value, unit);
    return;
  }
  SetVector(file, k, value, std::string(detail::Trim(unit)));
}

void SetCaseKeyText(CaseFile& file, const CaseKey& k, std::string_view text) {
  const std::string t(detail::Trim(text));
  if (k.kind == Kind::kText) {
    file.SetString(k.path, t);
    return;
  }
  if (k.kind == Kind::kBool) {
    if (t != "true" && t != "false") FailForm(k, "got '" + t + "'");
    file.Set(k.path, t);
    return;
  }
  double number = 0;
  std::string why;
  if (detail::ParseStrictNumber(t, &number, &why)) {
    SetCaseKey(file, k, number, "");
    return;
  }
  Quantity q;
  try {
    q = ParseQuantity(t, k.kind == Kind::kQuantity ? k.unit : "1");
  } catch (const InputError& e) {
    FailForm(k, "cannot read '" + t + "' (" + e.what() + ")");
  }
  const std::string example = k.path + "[0]";
  if (q.rank == 0) {
    if (k.rank == 0) {
      file.SetString(k.path, t);  // a scalar: as given
    } else {
      // One value for the vector (or its component): the number as written.
      double x = 0;
      const std::string token(t.substr(0, detail::ScanNumber(t)));
      if (!detail::ParseStrictNumber(token, &x, &why)) x = FromSi(q.si_values[0], q.unit_text);
      SetVector(file, k, x, q.unit_text);
    }
    return;
  }
  if (k.rank == 0) FailForm(k, "give one value, not the list '" + t + "'");
  if (k.component >= 0) FailForm(k, "component " + std::to_string(k.component) + " takes one value, not '" + t + "'");
  if (q.si_values.size() != k.size)
    FailForm(k, "'" + t + "' has " + std::to_string(q.si_values.size()) +
                    " values: give one value for all components, " + std::to_string(k.size) +
                    ", or name one, " + example);
  for (const auto& path : k.elements) file.SetString(path, t);
}

}  // namespace sprung
