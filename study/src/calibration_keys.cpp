#include "sprung/study/calibration_keys.h"

#include <algorithm>
#include <filesystem>
#include <sstream>

#include "sprung/doe/factors.h"
#include "sprung/errors.h"
#include "sprung/units.h"

namespace sprung::study {

std::vector<CalibrationKey> ParseCalibrationKeys(const std::string& spec, const CaseFile& base) {
  std::vector<CalibrationKey> out;
  auto current = [&](const std::string& key, std::string* unit) {
    if (!base.Exists(key))
      throw InputError(
          base.path().string() + ": calibration key '" + key +
          "' does not exist in the case (e.g. spring_law.axial.k, motor.torque_scale)");
    const std::string text = base.Get(key);
    Quantity q;
    try {
      q = ParseQuantity(text, "");  // dimensionless?
      *unit = "";
    } catch (const InputError&) {
      // The unit as written in the case.
      const auto sp = text.find_first_of(" \t");
      if (sp == std::string::npos) throw;
      *unit = text.substr(text.find_first_not_of(" \t", sp));
      while (!unit->empty() && unit->front() == ']') unit->erase(0, 1);
      q = ParseQuantity(text, *unit);
    }
    if (q.si_values.size() != 1)
      throw InputError(base.path().string() + ": calibration key '" + key + "' = " + text +
                       ": expected a scalar quantity (vectors cannot be calibrated as one key)");
    return q.si_values[0];
  };
  const std::filesystem::path as_path(spec);
  std::error_code ec;
  if (std::filesystem::is_regular_file(as_path, ec)) {
    const auto factors = doe::ReadFactorSheet(as_path);
    for (const auto& f : factors) {
      CalibrationKey k;
      k.key = f.key;
      std::string case_unit;
      const double v = current(f.key, &case_unit);
      k.unit = f.unit.empty() ? case_unit : f.unit;
      k.lower = f.unit.empty() ? f.low : ToSi(f.low, f.unit);
      k.upper = f.unit.empty() ? f.high : ToSi(f.high, f.unit);
      if (!(k.lower < k.upper))
        throw InputError(as_path.string() + ": factor '" + f.name + "': low must be below high");
      k.initial = std::clamp(v, k.lower, k.upper);
      out.push_back(k);
    }
    return out;
  }
  std::stringstream ss(spec);
  std::string item;
  while (std::getline(ss, item, ',')) {
    item.erase(0, item.find_first_not_of(" \t"));
    item.erase(item.find_last_not_of(" \t") + 1);
    if (item.empty()) continue;
    CalibrationKey k;
    const auto c1 = item.find(':');
    k.key = item.substr(0, c1);
    const double v = current(k.key, &k.unit);
    k.initial = v;
    if (c1 == std::string::npos) {
      if (!(v != 0))
        throw InputError("--keys " + k.key +
                         ": the case value is 0, so default bounds (half to "
                         "twice the value) do not exist; write " +
                         k.key + ":low:high");
      k.lower = std::min(v / 2, 2 * v);
      k.upper = std::max(v / 2, 2 * v);
    } else {
      const auto c2 = item.find(':', c1 + 1);
      double lo, hi;
      if (c2 == std::string::npos ||
          !doe::ParseNumber(item.substr(c1 + 1, c2 - c1 - 1), false, &lo) ||
          !doe::ParseNumber(item.substr(c2 + 1), false, &hi))
        throw InputError("--keys '" + item + "': expected key:low:high with numbers in " +
                         (k.unit.empty() ? std::string("the key's unit") : k.unit));
      k.lower = k.unit.empty() ? lo : ToSi(lo, k.unit);
      k.upper = k.unit.empty() ? hi : ToSi(hi, k.unit);
      if (!(k.lower < k.upper)) throw InputError("--keys '" + item + "': low must be below high");
      k.initial = std::clamp(v, k.lower, k.upper);
    }
    out.push_back(k);
  }
  if (out.empty()) throw InputError("--keys: no key given");
  return out;
}

void ApplyCalibrationKeys(CaseFile& file, const std::vector<CalibrationKey>& keys,
                          const std::vector<double>& x) {
  for (std::size_t i = 0; i < keys.size(); ++i) {
    std::ostringstream os;
    os.precision(17);
    if (keys[i].unit.empty()) {
      os << x[i];
      file.Set(keys[i].key, os.str());
    } else {
      file.SetQuantity(keys[i].key, FromSi(x[i], keys[i].unit), keys[i].unit);
    }
  }
}

}  // namespace sprung::study

