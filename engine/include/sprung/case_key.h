// Key addressing: one way to name a value of a case, for every front end that
// sets or reads case keys (sweep factor and design sheets, optimize variable
// sheets, calibrate --keys, diagnose --calibrate). See docs/case-file.md,
// "Key addressing".
//
// Forms of an address:
//   motor.torque_scale                    a scalar: a number or a quantity ("5 N/mm")
//   discharge_tube.k_translational        a vector quantity: one value sets every
//                                         component (isotropic), a vector sets all
//   discharge_tube.k_translational[0]     one component (0-based); also .x, .y, .z
//   spring[*].axial.k                     the key in every element of an array of tables
//   spring[2].axial.k                     the key in one element (0-based)
//   motor.curve                           a text (a level of a design: "hot")
// Values come in any unit of the key's dimension ("1.5 N/mm" for a key the
// case writes in N/m); SI inside.
//
// Errors are InputError, one line: a key that does not exist names the
// nearest existing keys; a form that does not fit the key says what the key
// is and how to address it ("discharge_tube.k_translational is a vector of 3
// N/m with different components: give one value for all components or name
// one, discharge_tube.k_translational[0]").
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "sprung/case_file.h"

namespace sprung {

/// A key address resolved against one case document.
struct CaseKey {
  enum class Kind {
    kNumber,    ///< plain number(s): 0.9, [0, 0, 1], "2.5e-3"
    kQuantity,  ///< quantity string(s) with a unit: "5 N/mm", "[60, 55, -85] mm"
    kText,      ///< any other string: a curve name, a file, a choice
    kBool,      ///< true / false
  };
  std::string file;     ///< the case file it was resolved in (for messages)
  std::string address;  ///< as written, trimmed
  /// CaseFile path of the value, without the component ("spring[*].point").
  std::string path;
  /// The concrete values it names: `path` with [*] expanded ("spring[0].point", ...).
  std::vector<std::string> elements;
  int component = -1;  ///< component named by [i] / .x .y .z; -1: the whole value
  Kind kind = Kind::kNumber;
  std::size_t size = 1;  ///< numbers in the value (3 for a 3-vector, 9 for a 3x3 matrix)
  int rank = 0;          ///< 0 scalar, 1 vector, 2 matrix
  std::string unit;      ///< unit the case writes the value in ("N/m"); "" for plain numbers

  /// True for a vector or matrix value addressed as a whole.
  bool whole_vector() const { return rank > 0 && component < 0; }
  /// What the key is, for messages: "a vector of 3 N/m", "a quantity in kg",
  /// "a number", "a text ('kloss')", "true or false".
  std::string Describe() const;
};

/// Resolves `address` in `file`. Throws InputError naming the file: for a
/// malformed address; for a key that does not exist (with the nearest
/// existing keys); for a table ("name one of its keys"); for a component of
/// a scalar or text, or past the end of a vector.
CaseKey ResolveCaseKey(const CaseFile& file, std::string_view address);

/// Checks that values written in `unit` ("" = a plain number) fit the key:
/// a number for a text key, a unit of another dimension, or a dimensional
/// key without a unit throw InputError with the form message.
void CheckCaseKeyUnit(const CaseKey& key, std::string_view unit);

/// The key's current value in `unit` ("" = SI, or the plain number). A vector
/// addressed as a whole gives its common value if all components are equal;
/// with [*] all elements must hold the same value. Throws InputError with the
/// form message otherwise, or if the key is a text, or `unit` does not fit.
double CaseKeyValue(const CaseFile& file, const CaseKey& key, std::string_view unit = "");

/// Sets the key to `value` written in `unit` ("" for a plain number): a
/// scalar; one value for every component of a vector addressed as a whole;
/// one component (the others keep their values and the case's unit); in
/// every element for [*]. Throws InputError (text key, unit of another
/// dimension, a dimensional key without a unit, non-finite value); a failed
/// set changes nothing.
void SetCaseKey(CaseFile& file, const CaseKey& key, double value, std::string_view unit);

/// Sets the key from a text: a text or true/false key takes it as it stands;
/// a numeric key takes a number or a quantity in any unit of its dimension,
/// one value (every component of a vector) or a whole vector of the right
/// size ("[60, 55, -85] mm"). Throws InputError with the form message.
void SetCaseKeyText(CaseFile& file, const CaseKey& key, std::string_view text);

}  // namespace sprung
