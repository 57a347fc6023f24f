#include "elements/force_law.h"

#include <cmath>
#include <sstream>

#include "elements/element_util.h"
#include "sprung/csv.h"
#include "sprung/errors.h"

namespace sprung::detail {

double ForceLaw::NonlinearForce(double x) const {
  switch (type) {
    case Type::kLinear: return k * x;
    case Type::kExponential: return k0 * std::pow(kB / k0, std::abs(x / xB)) * x;
    case Type::kTable: return table(x);
  }
  return 0.0;
}

double ForceLaw::ExponentialDamping(double x, double constant) const {
  if (d0 > 0 && dB > 0)
    return d0 * std::pow(dB / d0, std::abs(x / xB));
  return constant;
}

double ForceLaw::Energy(double x) const {
  switch (type) {
    case Type::kLinear: return 0.5 * k * x * x;
    case Type::kExponential: {
      const double lam = std::log(kB / k0) / xB;  // k(x) = k0 exp(lam |x|)
      const double ax = std::abs(x);
      if (std::abs(lam * ax) < 1e-8) return 0.5 * k0 * x * x;
      return k0 * (std::exp(lam * ax) * (ax / lam - 1.0 / (lam * lam)) + 1.0 / (lam * lam));
    }
    case Type::kTable: return table.Integral(x) - table.Integral(0.0);
  }
  return 0.0;
}

std::string ForceLaw::Describe() const {
  std::ostringstream os;
  switch (type) {
    case Type::kLinear: os << "linear k = " << k << " N/m"; break;
    case Type::kExponential:
      os << "exponential k0 = " << k0 << " N/m, kB = " << kB << " N/m at xB = " << xB << " m";
      break;
    case Type::kTable: os << "table with " << table.x().size() << " points"; break;
  }
  return os.str();
}

bool SetLinearStiffness(ForceLaw& law, double k) {
  if (law.type != ForceLaw::Type::kLinear || !(k >= kLinearStiffnessMin && k <= kLinearStiffnessMax))
    return false;
  law.k = k;
  return true;
}

ForceLaw ReadForceLaw(const CaseNode& node) {
  ForceLaw law;
  const std::string type = node.Choice("type", {"linear", "exponential", "table"});
  if (type == "linear") {
    law.type = ForceLaw::Type::kLinear;
    law.k = node.ScalarInRange("k", "N/m", kLinearStiffnessMin, kLinearStiffnessMax);
  } else if (type == "exponential") {
    law.type = ForceLaw::Type::kExponential;
    law.k0 = node.ScalarInRange("k0", "N/m", 1e-9, 1e9);
    law.kB = node.ScalarInRange("kB", "N/m", 1e-9, 1e9);
    law.xB = node.ScalarInRange("xB", "m", 1e-9, 1.0);
    if (node.Has("d0") || node.Has("dB")) {
      law.d0 = node.ScalarInRange("d0", "N s/m", 1e-12, 1e6);
      law.dB = node.ScalarInRange("dB", "N s/m", 1e-12, 1e6);
    }
  } else {
    law.type = ForceLaw::Type::kTable;
    const auto path = node.Path("file");
    const CsvTable t = ReadCsv(path);
    std::vector<double> x = ColumnInSi(t, "deflection", "m");
    std::vector<double> f = ColumnInSi(t, "force", "N");
    law.table = Table1D(std::move(x), std::move(f), Table1D::Extrapolation::kLinear,
                        path.string() + " (deflection)");
  }
  node.CheckAllKeysUsed();
  return law;
}

}  // namespace sprung::detail
