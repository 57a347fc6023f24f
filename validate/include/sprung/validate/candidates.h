// The library of candidate effects for `sprung diagnose`: each one is a case
// section (or a key of an existing section) with one to three parameters,
// bounds, a plausible range and the value that means "off", and it knows how
// to write itself into a case document. Placebos are deliberately
// non-physical controls ([placebo_force], [placebo_drift]).
//
// The library is not written here: every effect declares its fit forms next
// to its physics (sprung/effect_form.h: the engine's elements and case
// sections, and the [sensor] of this module), and BuiltinCandidates turns
// the declarations into candidates for one case. A new effect with a
// declaration is a candidate at once (docs/adding-an-effect.md).
//
// All parameter values are SI. Key names: docs/case-file.md.
#pragma once

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "sprung/case_file.h"
#include "sprung/effect_form.h"

namespace sprung::validate {

/// One parameter of a candidate, SI.
struct CandidateParameter {
  std::string name;             ///< e.g. "c" or "k_translational"
  std::string unit;             ///< unit used to write the case value ("N s/m", "mm", "1")
  double start = 0;             ///< fit start value, SI ("off" where that is inside the bounds)
  double lower = 0, upper = 1;  ///< fit bounds, SI
  double plausible_low = 0, plausible_high = 1;  ///< physically plausible range, SI
  std::string range_source;  ///< where the plausible range comes from (one phrase)
  bool log_scale = false;    ///< fitted on log(value) (EffectParameter::log_scale)
};

struct Candidate {
  std::string name;         ///< e.g. "oil_damping"
  std::string description;  ///< one line
  std::string section;      ///< case section it writes
  bool placebo = false;     ///< non-physical control
  bool refit = false;       ///< the section is already on in the case: its keys are re-fitted
  /// Alternative forms of one effect share a group (motor_pulsation and
  /// motor_pulsation_absolute): once one is accepted the others are not
  /// tried again. "" = its own group.
  std::string group;
  std::vector<CandidateParameter> parameters;
  /// Other start points, SI (EffectForm::start_grid): simulated once each
  /// with the start, the fit refines the best.
  std::vector<std::vector<double>> start_grid;
  /// Writes the candidate with parameter values x (SI, one per parameter) into `file`.
  std::function<void(CaseFile& file, const std::vector<double>& x)> apply;
  /// The TOML lines to add to the case to switch the effect on with values x.
  std::function<std::string(const std::vector<double>& x)> snippet;
  /// Derived quantities for the report (e.g. amplitude and phase from the
  /// Cartesian pair), name -> text with unit. May be empty.
  std::function<std::vector<std::pair<std::string, std::string>>(const std::vector<double>& x)>
      derived;
  /// Extra plausibility test on the vector (e.g. |(a cos, a sin)| <= a_max);
  /// returns "" if plausible, else why not. May be empty.
  std::function<std::string(const std::vector<double>& x)> joint_plausibility;
};

/// Every declaration the library draws on, in order: the registered engine
/// elements (registry order), the case loader's effect sections, [sensor].
std::vector<const EffectDeclaration*> EffectDeclarations();

/// The built-in library for a case, one candidate per declared fit form that
/// the case admits, ordered by EffectForm::order. Today: discharge tube stiffness (translational
/// and rotational), spring lateral stiffness, spring stiffening (exponential
/// axial law), stoppers, bearing friction (viscous + Coulomb), motor
/// double-line-frequency pulsation relative to the curve torque and absolute
/// in N m (one group), motor torque lag, crank unbalance, oil damping of the
/// block (translational and rotational), sensor position error, sensor
/// orientation error, and three placebos. Candidates whose effect is already on in the
/// case are re-fits of its keys (refit = true) or left out; `notes` (may be
/// null) says which and why. `base` must already carry the sensor position
/// the measurement was taken at.
std::vector<Candidate> BuiltinCandidates(const CaseFile& base, std::vector<std::string>* notes);

/// Keeps the candidates named in `names` (in library order); InputError
/// listing the library for an unknown name. Empty `names`: all.
std::vector<Candidate> SelectCandidates(const std::vector<Candidate>& library,
                                        const std::vector<std::string>& names);

/// "" if every value of x lies in its plausible range (and the joint test
/// passes), else a phrase naming the first implausible value.
std::string CheckPlausibility(const Candidate& candidate, const std::vector<double>& x);

/// Formats an SI value in `unit` with its unit ("12.5 N s/m").
std::string FormatInUnit(double value_si, const std::string& unit, int digits = 4);

/// The TOML lines that switch a declared effect on: its section header and
/// every key with an example value.
std::string EffectSnippet(const EffectDeclaration& declaration);

/// The listing of `sprung effects`: per declaration what it models, its keys
/// (unit, default, meaning), its diagnose candidates and the TOML lines to
/// switch it on; with `base` (may be null) also the candidate library for
/// that case (start, fit bounds, physical range and its source, TOML lines).
std::string FormatEffectListing(const CaseFile* base);

}  // namespace sprung::validate
