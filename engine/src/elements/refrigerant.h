// Ideal-gas refrigerant data for the thermo cylinder-pressure mode
// (docs/thermo.md). Not a public header.
//
// Each fluid carries its molar mass (gas constant R = 8.314462618 / M), one
// ideal-gas heat-capacity ratio gamma = cp0 / (cp0 - R) at 300 K, and a
// saturation-pressure correlation of the Wagner type
//   ln(p_sat / p_c) = (T_c / T) sum_i n_i (1 - T / T_c)^t_i
// (the vapour-pressure ancillary equations distributed with the reference
// equations of state; sources and accuracy in docs/thermo.md).
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace sprung::refrigerant {

/// Universal gas constant, J/(mol K) (CODATA 2018, exact).
inline constexpr double kUniversalGasConstant = 8.314462618;

struct Fluid {
  std::string name;          ///< "R600a"
  std::string aliases;       ///< other accepted names, comma separated, lower case
  double molar_mass = 0.0;   ///< kg/mol
  double gamma = 0.0;        ///< ideal-gas cp/cv at 300 K, 1
  double t_crit = 0.0;       ///< K
  double p_crit = 0.0;       ///< Pa
  std::vector<double> n, t;  ///< Wagner-type coefficients and exponents
  double t_min = 0.0;        ///< lower end of the correlation's validated range, K
  std::string source;        ///< where the numbers come from

  /// Specific gas constant R = 8.314462618 / M, J/(kg K).
  double GasConstant() const { return kUniversalGasConstant / molar_mass; }
  /// Saturation pressure at temperature T (K), Pa. T must lie in [t_min, t_crit).
  double SaturationPressure(double T) const;
  /// Saturation temperature at pressure p (Pa), K (inverse of SaturationPressure).
  double SaturationTemperature(double p) const;
};

/// Fluid by name ("R600a", "r600a", "isobutane", "R290", "propane", "R134a");
/// nullptr if unknown.
const Fluid* Find(std::string_view name);
/// Names of the known fluids, for error messages.
std::vector<std::string> Names();

}  // namespace sprung::refrigerant
