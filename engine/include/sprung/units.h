// Physical units: parsing quantity strings such as "6 N/mm" into SI values.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace sprung {

/// Exponents of the SI base dimensions: whole or half-integers (a
/// Hunt-Crossley stiffness N/m^1.5 is kg m^-0.5 s^-2), exact in a double.
/// Angles are dimensionless (rad = 1).
struct Dimension {
  double m = 0;   ///< length
  double kg = 0;  ///< mass
  double s = 0;   ///< time
  double K = 0;   ///< temperature
  double A = 0;   ///< electric current
  bool operator==(const Dimension&) const = default;
};

/// A unit: value_SI = factor * value + offset (offset only for degC/degF).
struct Unit {
  double factor = 1.0;
  double offset = 0.0;
  Dimension dim;
};

/// Parses a unit expression: products and quotients of units with SI prefixes
/// and integer or half-integer powers, e.g. "N/mm", "kg m^2", "kg*m^2",
/// "N m s/rad", "1/s", "bar", "rpm", "deg", "cm3", "g mm", "m/s^2", "degC",
/// "%", "N/mm^1.5", "Hz^-0.5".
/// An empty string or "1" is dimensionless with factor 1.
/// Rules: juxtaposition (space), '*', '·' or '.' multiply and bind tighter than
/// '/'; every '/' divides by the product after it, so "N m s/rad" =
/// (N m s)/rad, "W/m K" = W/(m K), "kg/m/s" = kg/(m s); parentheses group.
/// Powers: "m^2", "s^-1", "s^(-1)", "m**2", "cm3", "s-1", "m²", "s⁻¹"; a
/// half-integer only after '^' or '**' ("m^1.5", "Hz^(-0.5)"), and not of a
/// unit that already has a half power ("(m^1.5)^1.5" is refused).
/// Prefixes p n u µ m c d h k M G on m g s Hz N Pa bar J W A V Ohm K rad L.
/// Other units: t min h rpm psi degC degF deg ° rev cc % ppm in ft lbf lb.
/// Units are case-sensitive. degC/degF only alone (never in a compound unit).
/// Throws InputError naming the unknown token, with a suggestion ("Nmm":
/// write 'N mm'; "Kg": did you mean 'kg'?).
Unit ParseUnit(std::string_view text);

/// "kg m^2 s^-2" style rendering of a dimension ("1" if dimensionless).
std::string FormatDimension(const Dimension& d);

/// A parsed quantity string: numbers (scalar, vector or matrix) and a unit.
/// Accepted forms: "5 N/mm", "-40 mm", "[60, 55, -85] mm", "(60, 55, -85) mm",
/// "[[0.011, 0, 0.0005], [0, 0.013, 0], [0.0005, 0, 0.01]] kg m^2", "2.5e-3",
/// "180 deg". Values are stored row-major in SI after conversion.
struct Quantity {
  std::vector<double> si_values;  ///< converted to SI, row-major
  int rows = 1;                   ///< 1 for scalars and vectors
  int cols = 1;                   ///< number of entries per row
  int rank = 0;                   ///< 0 scalar "5 mm", 1 list "[..] mm", 2 nested "[[..]] mm"
  Unit unit;                      ///< the unit as written
  std::string unit_text;          ///< the unit as written, trimmed
};

/// Parses a quantity string (see Quantity) and checks that its unit has the
/// dimension of `expected_unit` (itself a unit expression, e.g. "N/m").
/// Throws InputError: "expected a quantity in N/m (kg s^-2), got '5 N' (kg m s^-2)".
/// Non-finite numbers (nan, inf) are refused, and so is a decimal comma.
/// A number without a unit is accepted only if `expected_unit` is a plain
/// ratio ("" or "1"), never for angles or "%", so that "180" is not silently
/// 180 rad. Hz (cycles/s) and angular speeds (rad/s, rpm) have the same SI
/// dimension but are not interchangeable: mixing them throws (1 Hz = 2 pi rad/s).
/// Thread-safe, no global state.
Quantity ParseQuantity(std::string_view text, std::string_view expected_unit);

/// Converts an SI value `value_si` to the unit `unit` (e.g. 0.005 m -> 5 for "mm").
double FromSi(double value_si, std::string_view unit);

/// Converts a value in `unit` to SI.
double ToSi(double value, std::string_view unit);

}  // namespace sprung
