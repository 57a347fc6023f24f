// The candidate library, built from the effects' own declarations
// (sprung/effect_form.h): every fit form of every registered element, of the
// case loader's sections and of the [sensor] becomes one Candidate. This file
// holds only the generic part: adapting a form to the case, writing its key
// assignments into a case document through the key addressing of
// sprung/case_key.h, the TOML lines, the amplitude and phase of a Cartesian
// pair, and the listing of `sprung effects`.
#include "sprung/validate/candidates.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <numbers>
#include <sstream>

#include "sprung/case_key.h"
#include "sprung/errors.h"
#include "sprung/units.h"
#include "sprung/constants.h"

#include "format.h"
#include "sensor_effect.h"

namespace sprung::validate {

namespace {

using sprung::kPi;

std::string SectionOf(const std::string& key) { return key.substr(0, key.find_first_of(".[")); }

// Writes one assignment: a quantity that the case already holds goes through
// the key addressing (a vector key addressed as a whole takes one value for
// every component; [*] every element); anything else (a new key, a table, a
// plain number, a text) is set as TOML.
void Assign(CaseFile& f, const CaseAssignment& a) {
  const bool quoted = a.value.size() >= 2 && a.value.front() == '"' && a.value.back() == '"';
  if (quoted && f.Exists(a.key) && a.key.find('[') == std::string::npos &&
      f.KindAt(a.key) == CaseFile::ValueKind::kString) {
    const CaseKey key = ResolveCaseKey(f, a.key);
    if (key.kind == CaseKey::Kind::kQuantity) {
      SetCaseKeyText(f, key, a.value.substr(1, a.value.size() - 2));
      return;
    }
  }
  f.Set(a.key, a.value, a.create);
}

// "[section]" (or "[[section]]") and the assignments as TOML lines.
std::string GeneratedSnippet(const EffectForm& form, const std::string& section, bool array,
                             const CaseFile& base, std::span<const double> x) {
  std::string s = array ? "[[" + section + "]]\n" : "[" + section + "]\n";
  if (base.Exists(section + ".enabled")) s += "enabled = true\n";
  for (const auto& a : form.assign(base, x, /*display=*/true)) {
    // Keys of the section relative to its header (a form writes one section).
    const std::string key =
        SectionOf(a.key) == section ? a.key.substr(section.size() + 1) : a.key;
    s += key + " = " + a.value +
         (a.comment.empty() ? "" : "   " + a.comment) + "\n";
  }
  return s;
}

Candidate MakeCandidate(const EffectDeclaration& d, const EffectForm& form,
                        const std::shared_ptr<const CaseFile>& base) {
  SPRUNG_ASSERT(form.assign != nullptr);
  Candidate c;
  c.name = form.name;
  c.description = form.description;
  c.section = form.section.empty() ? d.section : form.section;
  c.placebo = form.placebo;
  c.refit = form.refit;
  c.group = form.group;
  for (const auto& p : form.parameters)
    c.parameters.push_back(
        {p.name, p.unit, p.start, p.lower, p.upper, p.plausible_low, p.plausible_high,
         p.range_source, p.log_scale});
  c.start_grid = form.start_grid;
  const std::string section = c.section;
  const bool array = form.section.empty() && d.array;
  c.apply = [form, base, section](CaseFile& f, const std::vector<double>& x) {
    if (base->Exists(section + ".enabled")) f.Set(section + ".enabled", "true");
    for (const auto& a : form.assign(*base, x, /*display=*/false)) Assign(f, a);
  };
  c.snippet = [form, base, section, array](const std::vector<double>& x) {
    return form.snippet ? form.snippet(*base, x) : GeneratedSnippet(form, section, array, *base, x);
  };
  if (form.polar) {
    const PolarPair pair = form.pair;
    c.derived = [pair](const std::vector<double>& x) {
      const double a = std::hypot(x[0], x[1]);
      const double ph = std::atan2(x[1], x[0]) * 180 / kPi;
      return std::vector<std::pair<std::string, std::string>>{
          {pair.amplitude_name, FormatInUnit(a, pair.unit)},
          {"phase", internal::Fmt(ph, 4) + " deg"}};
    };
    if (pair.max_amplitude > 0)
      c.joint_plausibility = [pair](const std::vector<double>& x) {
        return std::hypot(x[0], x[1]) > pair.max_amplitude ? pair.why_not : std::string();
      };
  }
  return c;
}

}  // namespace

std::string FormatInUnit(double value_si, const std::string& unit, int digits) {
  return effect_form::Quantity(value_si, unit, digits);
}

std::vector<const EffectDeclaration*> EffectDeclarations() {
  std::vector<const EffectDeclaration*> out = EngineEffectDeclarations();
  out.push_back(&internal::SensorEffectDeclaration());
  return out;
}

std::vector<Candidate> BuiltinCandidates(const CaseFile& base, std::vector<std::string>* notes) {
  const auto shared = std::make_shared<const CaseFile>(base);
  std::vector<std::pair<int, Candidate>> ranked;
  for (const EffectDeclaration* d : EffectDeclarations()) {
    for (EffectForm form : d->forms) {
      const std::string why_not = form.adapt ? form.adapt(base, form) : "";
      if (!why_not.empty()) {
        // Alternative forms of one effect left out for one reason: one note.
        if (notes && std::find(notes->begin(), notes->end(), why_not) == notes->end())
          notes->push_back(why_not);
        continue;
      }
      ranked.emplace_back(form.order, MakeCandidate(*d, form, shared));
    }
  }
  std::stable_sort(ranked.begin(), ranked.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<Candidate> lib;
  for (auto& r : ranked) lib.push_back(std::move(r.second));
  return lib;
}

std::vector<Candidate> SelectCandidates(const std::vector<Candidate>& library,
                                        const std::vector<std::string>& names) {
  if (names.empty()) return library;
  for (const auto& n : names) {
    bool found = false;
    for (const auto& c : library) found = found || c.name == n;
    if (!found) {
      std::string list;
      for (const auto& c : library) list += (list.empty() ? "" : ", ") + c.name;
      throw InputError("diagnose: unknown candidate '" + n +
                       "'; the library for this case has: " + list);
    }
  }
  std::vector<Candidate> out;
  for (const auto& c : library)
    for (const auto& n : names)
      if (c.name == n) out.push_back(c);
  return out;
}

std::string CheckPlausibility(const Candidate& c, const std::vector<double>& x) {
  for (std::size_t i = 0; i < c.parameters.size() && i < x.size(); ++i) {
    const auto& p = c.parameters[i];
    if (x[i] < p.plausible_low || x[i] > p.plausible_high)
      return p.name + " = " + FormatInUnit(x[i], p.unit) + " outside the plausible range [" +
             FormatInUnit(p.plausible_low, p.unit) + ", " + FormatInUnit(p.plausible_high, p.unit) +
             "]";
  }
  if (c.joint_plausibility) return c.joint_plausibility(x);
  return "";
}

std::string EffectSnippet(const EffectDeclaration& d) {
  std::string s = d.array ? "[[" + d.section + "]]\n" : "[" + d.section + "]\n";
  for (const auto& k : d.keys)
    if (!k.example.empty()) s += k.name + " = " + k.example + "\n";
  return s;
}

std::string FormatEffectListing(const CaseFile* base) {
  std::ostringstream os;
  os << "Effects a case can switch on (section: what it models; keys: unit, default):\n";
  for (const EffectDeclaration* d : EffectDeclarations()) {
    os << "\n" << d->section << ": " << d->models << "\n";
    for (const auto& k : d->keys)
      os << "  " << k.name << " (" << (k.unit.empty() ? "text" : k.unit) << ", "
         << (k.default_value.empty() ? "required" : "default " + k.default_value)
         << "): " << k.meaning << "\n";
    std::vector<std::string> forms;
    for (const auto& f : d->forms) forms.push_back(f.name);
    if (!forms.empty()) {
      os << "  fit forms for diagnose:";
      for (const auto& f : forms) os << " " << f;
      os << "\n";
    }
    os << "  to switch it on:\n";
    std::istringstream lines(EffectSnippet(*d));
    for (std::string l; std::getline(lines, l);) os << "    " << l << "\n";
  }
  if (!base) return os.str();
  std::vector<std::string> notes;
  const auto library = BuiltinCandidates(*base, &notes);
  os << "\ndiagnose candidates for " << base->path().string() << ":\n";
  for (const auto& c : library) {
    os << "\n" << c.name << (c.placebo ? " (placebo)" : "")
       << (c.group.empty() ? "" : " [group " + c.group + "]")
       << (c.refit ? " (re-fit of the case's values)" : "") << ": " << c.description
       << "\n  section [" << c.section << "]\n";
    std::vector<double> x;
    for (const auto& p : c.parameters) {
      os << "  " << p.name << " (" << (p.unit.empty() ? "1" : p.unit) << "): start "
         << FormatInUnit(p.start, p.unit) << ", fit " << FormatInUnit(p.lower, p.unit) << " .. "
         << FormatInUnit(p.upper, p.unit) << ", physical " << FormatInUnit(p.plausible_low, p.unit)
         << " .. " << FormatInUnit(p.plausible_high, p.unit)
         << (p.range_source.empty() ? "" : " (" + p.range_source + ")")
         << (p.log_scale ? ", fitted on a log scale" : "") << "\n";
      x.push_back(0.5 * (p.plausible_low + p.plausible_high));
    }
    if (!c.start_grid.empty()) {
      os << "  other starts (one simulation each, the best refined):";
      for (std::size_t k = 0; k < c.start_grid.size(); ++k) {
        os << (k ? "; " : " ");
        for (std::size_t i = 0; i < c.start_grid[k].size() && i < c.parameters.size(); ++i)
          os << (i ? ", " : "") << FormatInUnit(c.start_grid[k][i], c.parameters[i].unit, 4);
      }
      os << "\n";
    }
    if (!c.placebo) {
      os << "  to switch it on (values mid-range):\n";
      std::istringstream lines(c.snippet(x));
      for (std::string l; std::getline(lines, l);) os << "    " << l << "\n";
    }
  }
  for (const auto& n : notes) os << "note: " << n << "\n";
  return os.str();
}

}  // namespace sprung::validate
