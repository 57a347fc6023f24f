// Refrigerant data for the thermo mode. See refrigerant.h and docs/thermo.md.
#include "elements/refrigerant.h"

#include "io/io_internal.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <sstream>

namespace sprung::refrigerant {
namespace {

const std::vector<Fluid>& Table() {
  // Vapour-pressure ancillaries (form ln(p/pc) = Tc/T sum n_i theta^t_i) as
  // distributed with the reference equations of state in REFPROP/pychemqt:
  //  R600a: Buecker & Wagner, J. Phys. Chem. Ref. Data 35 (2006) 929
  //         (Tc = 407.81 K, pc = 3.629 MPa);
  //  R290:  Lemmon, McLinden & Wagner, J. Chem. Eng. Data 54 (2009) 3141
  //         (Tc = 369.89 K, pc = 4.2512 MPa);
  //  R134a: Tillner-Roth & Baehr, J. Phys. Chem. Ref. Data 23 (1994) 657
  //         (ancillary with Tc = 374.21 K, pc = 4.05928 MPa).
  // gamma: ideal-gas cp0 at 300 K: R600a 96.7 J/(mol K), R290 73.9 J/(mol K)
  // (NIST Chemistry WebBook, gas-phase Cp), R134a 85.3 J/(mol K)
  // (McLinden et al., ASHRAE Trans. 95(2) 1989: cp0 = 19.4006 + 0.258531 T
  //  - 1.29665e-4 T^2 J/(mol K)); gamma = cp0 / (cp0 - 8.3145).
  static const std::vector<Fluid> fluids = {
      {"R600a", "r-600a,isobutane,iso-butane", 58.1222e-3, 96.7 / (96.7 - 8.3145), 407.81,
       3.629e6, {-6.85093103, 1.36543198, -1.32542691, -2.56190994}, {1.0, 1.5, 2.5, 4.5}, 200.0,
       "Buecker & Wagner (2006) ancillary; gamma from cp0(300 K) = 96.7 J/(mol K)"},
      {"R290", "r-290,propane", 44.09562e-3, 73.9 / (73.9 - 8.3145), 369.89, 4.2512e6,
       {-6.7722, 1.6938, -1.3341, -3.1876, 0.94937}, {1.0, 1.5, 2.2, 4.8, 6.2}, 180.0,
       "Lemmon, McLinden & Wagner (2009) ancillary; gamma from cp0(300 K) = 73.9 J/(mol K)"},
      {"R134a", "r-134a,hfc-134a,tetrafluoroethane", 102.032e-3, 85.29 / (85.29 - 8.3145), 374.21,
       4.05928e6, {-7.7513, 2.9263, -2.6622, -3.9711}, {1.0, 1.5, 1.9, 4.25}, 200.0,
       "Tillner-Roth & Baehr (1994) ancillary; gamma from McLinden et al. (1989) cp0(300 K)"},
  };
  return fluids;
}


}  // namespace

double Fluid::SaturationPressure(double T) const {
  const double theta = 1.0 - T / t_crit;
  double sum = 0.0;
  for (std::size_t i = 0; i < n.size(); ++i) sum += n[i] * std::pow(theta, t[i]);
  return p_crit * std::exp(t_crit / T * sum);
}

double Fluid::SaturationTemperature(double p) const {
  // ln p is monotonic in T on [t_min, t_crit): bisection then a few secants.
  double lo = t_min * 0.8, hi = t_crit * (1.0 - 1e-9);
  const double lp = std::log(p);
  for (int i = 0; i < 200 && hi - lo > 1e-10; ++i) {
    const double mid = 0.5 * (lo + hi);
    if (std::log(SaturationPressure(mid)) < lp) lo = mid;
    else hi = mid;
  }
  return 0.5 * (lo + hi);
}

const Fluid* Find(std::string_view name) {
  const std::string key = detail::LowerAscii(name);
  for (const auto& f : Table()) {
    if (detail::LowerAscii(f.name) == key) return &f;
    std::stringstream ss(f.aliases);
    std::string a;
    while (std::getline(ss, a, ','))
      if (a == key) return &f;
  }
  return nullptr;
}

std::vector<std::string> Names() {
  std::vector<std::string> r;
  for (const auto& f : Table()) r.push_back(f.name);
  return r;
}

}  // namespace sprung::refrigerant
