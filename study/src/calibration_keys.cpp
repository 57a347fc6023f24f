#include "sprung/study/calibration_keys.h"

#include <algorithm>
#include <filesystem>
#include <sstream>

#include "sprung/doe/factors.h"
#include "sprung/errors.h"
#include "sprung/units.h"

namespace sprung::study {

namespace {

// The key resolved in the case, numeric (a text or true/false key has no
// value to fit).
CaseKey Resolve(const CaseFile& base, const std::string& address, const std::string& where) {
  CaseKey k = ResolveCaseKey(base, address);
  if (k.kind == CaseKey::Kind::kText || k.kind == CaseKey::Kind::kBool)
    throw InputError(where + ": " + k.address + " is " + k.Describe() +
                     ": only numeric keys can be calibrated");
  return k;
}

// A bound of --keys key:low:high in SI: a number in the key's unit, or a
// quantity in any unit of its dimension.
bool ParseBound(const std::string& text, const CaseKey& k, double* si) {
  double x = 0;
  if (doe::ParseNumber(text, false, &x)) {
    *si = k.unit.empty() ? x : ToSi(x, k.unit);
    return true;
  }
  try {
    const Quantity q = ParseQuantity(text, k.unit.empty() ? "1" : k.unit);
    if (q.si_values.size() != 1) return false;
    *si = q.si_values[0];
    return true;
  } catch (const InputError&) {
    return false;
  }
}

}  // namespace

std::vector<CalibrationKey> ParseCalibrationKeys(const std::string& spec, const CaseFile& base) {
  std::vector<CalibrationKey> out;
  const std::filesystem::path as_path(spec);
  std::error_code ec;
  if (std::filesystem::is_regular_file(as_path, ec)) {
    doe::SheetOptions so;
    so.validate_factor = [&](const doe::Factor& f) {
      (void)Resolve(base, f.key, "calibration key");
    };
    const auto factors = doe::ReadFactorSheet(as_path, so);
    for (const auto& f : factors) {
      CalibrationKey k;
      k.key = f.key;
      k.address = Resolve(base, f.key, as_path.string());
      const double v = CaseKeyValue(base, k.address);
      if (!f.unit.empty()) (void)CaseKeyValue(base, k.address, f.unit);  // the unit fits the key
      k.unit = f.unit.empty() ? k.address.unit : f.unit;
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
    k.address = Resolve(base, k.key, "--keys");
    k.unit = k.address.unit;
    const double v = CaseKeyValue(base, k.address);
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
      if (c2 == std::string::npos ||
          !ParseBound(item.substr(c1 + 1, c2 - c1 - 1), k.address, &k.lower) ||
          !ParseBound(item.substr(c2 + 1), k.address, &k.upper))
        throw InputError("--keys '" + item + "': expected key:low:high with numbers in " +
                         (k.unit.empty() ? std::string("the key's unit")
                                         : k.unit + " or quantities such as '1 " + k.unit + "'"));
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
    const std::string& u = keys[i].unit;
    SetCaseKey(file, keys[i].address, u.empty() ? x[i] : FromSi(x[i], u), u);
  }
}

CalibrationRun Calibrate(const validate::FitSetup& setup, const std::vector<CalibrationKey>& keys,
                         const validate::LeastSquaresOptions& options) {
  std::vector<validate::FitParameter> params;
  for (const auto& k : keys) params.push_back({k.key, k.unit, k.initial, k.lower, k.upper});
  CalibrationRun run(setup.original);
  run.outcome = validate::FitCase(
      setup, params,
      [&](CaseFile& f, const std::vector<double>& x) { ApplyCalibrationKeys(f, keys, x); },
      options);
  const validate::LeastSquaresResult& r = run.outcome.fit;

  // Before / after on every window.
  CaseFile before = setup.base, after = setup.base;
  ApplyCalibrationKeys(before, keys, r.x_initial);
  ApplyCalibrationKeys(after, keys, r.x);
  run.before = validate::EvaluateResiduals(setup, before, true);
  run.after = validate::EvaluateResiduals(setup, after, true);
  if (!run.before.ok || !run.after.ok)
    throw SolverError("calibrate: the model could not be re-evaluated: " +
                      (run.before.ok ? run.after.message : run.before.message));
  run.metrics_before = validate::WindowMetrics(setup, run.before.model);
  run.metrics_after = validate::WindowMetrics(setup, run.after.model);

  // The calibrated case: the original document with the keys set, data paths absolute.
  ApplyCalibrationKeys(run.calibrated, keys, r.x);
  validate::AbsolutizeDataPaths(run.calibrated, setup.case_path);
  return run;
}

}  // namespace sprung::study
