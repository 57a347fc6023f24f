// The design and the run evaluation of `sprung sweep` (sweep_design.h).
#include "sprung/study/sweep_design.h"

#include <array>
#include <cmath>

#include "sprung/case_key.h"
#include "sprung/errors.h"
#include "sprung/units.h"

namespace sprung::study {

doe::SheetOptions SweepSheetOptions(const CaseStudy& study, const std::string& sheet) {
  doe::SheetOptions so;
  so.sheet = sheet;
  so.validate_unit = [](std::string_view u) { ParseUnit(u); };
  so.validate_factor = [&study](const doe::Factor& f) {
    // The key must exist (in a form of sprung/case_key.h) and take the
    // factor's unit, and both ends of the range must give a valid model.
    const CaseKey key = ResolveCaseKey(study.base(), f.key);
    if (f.distribution != doe::Distribution::kDiscrete || !f.unit.empty())
      CheckCaseKeyUnit(key, f.unit);
    for (double v : {f.low, f.high}) {
      if (f.distribution == doe::Distribution::kDiscrete) break;
      study.BuildWith({KeyValue{f.key, v, f.unit, ""}});
    }
    if (f.distribution == doe::Distribution::kDiscrete)
      for (const auto& level : f.levels) {
        double num;
        KeyValue kv{f.key, 0.0, f.unit, ""};
        if (doe::ParseNumber(level, false, &num)) kv.value = num;
        else kv.text = level;
        study.BuildWith({kv});
      }
  };
  return so;
}

SweepDesign MakeSweepDesign(const CaseStudy& study, const std::filesystem::path& factor_sheet,
                            const std::filesystem::path& design_sheet, const std::string& sheet,
                            const doe::DesignOptions& sampling) {
  if (factor_sheet.empty() == design_sheet.empty())
    throw InputError("sweep: give exactly one of --factors SHEET or --design SHEET");
  const doe::SheetOptions so = SweepSheetOptions(study, sheet);
  SweepDesign d;
  if (!factor_sheet.empty()) {
    d.factors = doe::ReadFactorSheet(factor_sheet, so);
    d.unit_design = doe::MakeUnitDesign(sampling, d.factors.size());
    d.design = doe::MapDesign(d.factors, d.unit_design);
  } else {
    d.design = doe::ReadDesignSheet(design_sheet, so);
  }
  return d;
}

BuildPlan PlanDesign(const CaseStudy& study, const doe::ValueDesign& design) {
  std::vector<std::string> units(design.keys.size());
  for (std::size_t i = 0; i < units.size() && i < design.units.size(); ++i) units[i] = design.units[i];
  return study.PlanBuild(design.keys, units);
}

std::shared_ptr<const Model> BuildRunModel(const CaseStudy& study, const BuildPlan& plan,
                                           const doe::ValueDesign& design,
                                           const std::vector<doe::FactorValue>& values) {
  constexpr std::size_t kMaxPatched = 16;  // factors of a typed patch, on the stack
  if (plan.patch && values.size() <= kMaxPatched) {
    // Numbers straight into the elements they feed (no document).
    std::array<double, kMaxPatched> numbers;
    bool all_numbers = true;
    for (std::size_t i = 0; i < values.size() && all_numbers; ++i) {
      all_numbers = !values[i].is_text();
      numbers[i] = values[i].value;
    }
    if (all_numbers) {
      if (auto model = study.PatchWith(plan, {numbers.data(), values.size()})) return model;
    }
  }
  return study.BuildWith(plan, ToKeyValues(design, values));
}

doe::EvaluateFn SweepEvaluator(const CaseStudy& study, const doe::ValueDesign& design) {
  // Which elements the factors feed, found once for the design, with the
  // typed patch for runs of numbers in the design's units.
  auto plan = std::make_shared<const BuildPlan>(PlanDesign(study, design));
  return [&study, &design, plan](std::size_t, const std::vector<doe::FactorValue>& values) {
    doe::RunResult rr;
    SimulationResult r;
    try {
      const std::shared_ptr<const Model> model = BuildRunModel(study, *plan, design, values);
      r = study.RunValues(*model);
    } catch (const InputError& e) {
      rr.status = "failed";
      rr.message = std::string("invalid combination: ") + e.what();
      rr.values.assign(study.response_names().size(), NAN);
      return rr;
    }
    rr.status = r.ok ? "ok" : "failed";
    rr.message = std::move(r.message);
    // The values alone, in the order of the study's response names (the
    // sweep's column names): no name per response per run.
    rr.values = std::move(r.response_values);
    return rr;
  };
}

}  // namespace sprung::study
