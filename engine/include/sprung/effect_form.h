// What an effect declares about itself, next to its physics: what it models,
// its case keys with units and defaults, and the fit forms it offers to
// `sprung diagnose` (parameters with units, start, fit bounds, physical range
// and where that range comes from, and how the parameters are written into a
// case). Plain data and function pointers: no diagnosis types here. The
// validate module turns the forms into its candidate library
// (sprung/validate/candidates.h); `sprung effects` prints the declarations.
//
// Every registered element (engine/src/elements/registry.cpp) has one
// declaration (SPRUNG_ELEMENT_DECLARATION at the bottom of its file; its
// `models` line is the registry entry's description); effects
// of the case loader's own sections ([crank_unbalance]) are in
// CoreEffectDeclarations(). See docs/adding-an-effect.md.
//
// All numbers are SI.
#pragma once

#include <span>
#include <string>
#include <utility>
#include <vector>

namespace sprung {

class CaseFile;

/// One case key of an effect's section, for the listing and the docs.
struct EffectKey {
  std::string name;           ///< key in the section, e.g. "c_rotational"
  std::string unit;           ///< SI unit of the value ("N m s/rad"); "1" a number; "" text/bool
  std::string default_value;  ///< the factory's default as TOML text; "" = required
  /// TOML value for the lines that switch the effect on ("" = the key is not
  /// in them). Every key with an example must be accepted by the factory.
  std::string example;
  std::string meaning;  ///< one line
};

/// One fitted parameter of a form. Values SI.
struct EffectParameter {
  std::string name;  ///< e.g. "c" or "a_cos"
  std::string unit;  ///< unit the value is written and printed in ("N s/m", "mm", "1")
  double start = 0;  ///< fit start ("off" where that lies inside the bounds)
  double lower = 0, upper = 1;                   ///< fit bounds
  double plausible_low = 0, plausible_high = 1;  ///< physically plausible range
  std::string range_source;  ///< where the range comes from (one phrase)
  /// The fit works on log(value) (lower > 0): for a value whose effect spans
  /// decades (a time constant from 1 us to 0.1 s), where a step of a fixed
  /// share of the range overshoots the small values.
  bool log_scale = false;
};

/// One key assignment of a form, `key = value` in the case document.
struct CaseAssignment {
  CaseAssignment(std::string k, std::string v, bool c = true, std::string remark = "")
      : key(std::move(k)), value(std::move(v)), create(c), comment(std::move(remark)) {}
  std::string key;    ///< dotted key address (sprung/case_key.h), e.g. "oil_damping.c", "stopper[*].clearance"
  std::string value;  ///< TOML value text: "\"15 N s/m\"", "0.12", "{ type = \"linear\", ... }"
  /// false: only change the key where it exists (never create it).
  bool create = true;
  std::string comment;  ///< "" or a remark printed after the line in the TOML snippet
};

/// A Cartesian pair (x0, x1) = (a cos phase, a sin phase): the report shows
/// the amplitude and phase, and the amplitude must stay below `max_amplitude`.
struct PolarPair {
  std::string amplitude_name;  ///< "amplitude", "torque_amplitude", "mass_radius"
  std::string unit;            ///< unit of the amplitude in the report ("1", "N m", "g mm")
  double max_amplitude = 0;    ///< SI; 0 = no joint test
  std::string why_not;         ///< phrase when above, e.g. "amplitude above 0.4 of the curve torque"
};

/// A fit form: how 1-3 parameters of the effect switch it on in a case.
struct EffectForm {
  std::string name;         ///< candidate name ("oil_damping", "motor_pulsation_absolute")
  std::string description;  ///< one line
  std::string section;      ///< case section it writes ("" = the declaration's section)
  /// Alternative forms of one effect share a group: once one is accepted the
  /// others are not tried again. "" = its own group.
  std::string group;
  bool placebo = false;  ///< non-physical control
  /// Position in the diagnose library (ascending; ties keep declaration order).
  int order = 100;
  std::vector<EffectParameter> parameters;  ///< 1-3, SI
  bool polar = false;                       ///< parameters 0 and 1 are a PolarPair
  PolarPair pair;
  bool refit = false;  ///< set by `adapt`: the effect is on and its keys are re-fitted
  /// Other start points (SI, one value per parameter), for a form whose fit
  /// objective is flat or multi-modal at `start` (a time constant far below
  /// the bench's, a stopper clearance not reached, a refit whose run-up
  /// timing makes chi2 ripple): diagnose simulates each once, with the start,
  /// and refines the best (set by `adapt` or the declaration; empty = none).
  std::vector<std::vector<double>> start_grid;

  /// Derives the form from the loaded case `base` (which carries the sensor
  /// at the measured point): start values and ranges from the case's values
  /// and geometry, `refit`. Returns "" if the form is offered, else why it is
  /// left out. May be null (the declared data stand).
  std::string (*adapt)(const CaseFile& base, EffectForm& form) = nullptr;
  /// The key assignments that put parameter values x (SI) into `base`.
  /// `display`: for the TOML lines shown to a person (4 significant digits,
  /// readable units) rather than for the fit (full precision). Never null.
  std::vector<CaseAssignment> (*assign)(const CaseFile& base, std::span<const double> x,
                                        bool display) = nullptr;
  /// Optional: the TOML lines to add, where they are not `[section]` plus
  /// the assignments (arrays of tables). Null = generated from `assign`.
  std::string (*snippet)(const CaseFile& base, std::span<const double> x) = nullptr;
};

/// What an effect (an element, or a section of the case loader, or a
/// measurement-side effect) declares about itself.
struct EffectDeclaration {
  std::string section;  ///< case section, e.g. "oil_damping"
  bool array = false;   ///< an array of tables ([[spring]])
  std::string models;   ///< what it models, one line (`sprung effects`)
  std::vector<EffectKey> keys;
  std::vector<EffectForm> forms;  ///< fit forms for diagnose (may be empty)
};

/// Effects of the case loader's own sections ([crank_unbalance]).
const std::vector<EffectDeclaration>& CoreEffectDeclarations();

/// Every engine declaration: the registered elements in registry order, then
/// CoreEffectDeclarations().
std::vector<const EffectDeclaration*> EngineEffectDeclarations();

namespace effect_form {
// Helpers for writing declarations (engine/src/effect_form.cpp).

/// "<value in unit> <unit>" with `digits` significant digits; unit "1" or "" -> the number.
std::string Quantity(double si, const std::string& unit, int digits = 10);
/// `text` as a TOML string: "\"text\"" (no escaping: quantities and vectors only).
std::string Quoted(const std::string& text);
/// The quantity as a TOML string: "\"12.5 N s/m\"".
std::string QuotedQuantity(double si, const std::string& unit, int digits = 10);
/// "[a, b, c] unit" (10 digits) of SI values.
std::string VectorText(std::span<const double> si, const std::string& unit);
/// The SI values of a key of `f` read in `unit` (a scalar gives one value).
std::vector<double> Values(const CaseFile& f, const std::string& key, const std::string& unit);
/// True if `section` exists and is not switched off with enabled = false.
bool Enabled(const CaseFile& f, const std::string& section);
/// The fit-start rule for an effect already in the case with value v >= 0:
/// start at v, bounds [0, max(upper, 3 v)], plausible [0, max(plausible_high, 2 v)].
void StartFromCase(EffectParameter& p, double v);
/// The block CG (B, m) of the case; the origin if the case has none.
std::vector<double> BlockCg(const CaseFile& f);
/// The TOML lines of a placebo: "(placebo: do not add)".
std::string PlaceboSnippet(const CaseFile& base, std::span<const double> x);
}  // namespace effect_form

}  // namespace sprung
