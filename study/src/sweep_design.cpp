// The design and the run evaluation of `sprung sweep` (sweep_design.h).
#include "sprung/study/sweep_design.h"

#include <array>
#include <cmath>
#include <optional>

#include <tbb/enumerable_thread_specific.h>

#include "sprung/case_key.h"
#include "sprung/errors.h"
#include "sprung/reused_slot.h"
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

namespace {

constexpr std::size_t kSweepMaxPatched = 16;  // factors of a typed patch, on the stack

// The run's values for the plan's typed patch (every value a number), or false.
bool SweepPatchNumbers(const BuildPlan& plan, const std::vector<doe::FactorValue>& values,
                       std::array<double, kSweepMaxPatched>& numbers) {
  if (!plan.patch || values.size() > kSweepMaxPatched) return false;
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (values[i].is_text()) return false;
    numbers[i] = values[i].value;
  }
  return true;
}

// A worker thread's run model (ReusedSlot: a run started on the same thread
// while one is in use, as a nested task could, takes its own).
using SweepThreadSlot = ReusedSlot<RunModelSlot>;

}  // namespace

std::shared_ptr<const Model> BuildRunModel(const CaseStudy& study, const BuildPlan& plan,
                                           const doe::ValueDesign& design,
                                           const std::vector<doe::FactorValue>& values) {
  // Numbers straight into the elements they feed (no document).
  std::array<double, kSweepMaxPatched> numbers;
  if (SweepPatchNumbers(plan, values, numbers))
    if (auto model = study.PatchWith(plan, {numbers.data(), values.size()})) return model;
  return study.BuildWith(plan, ToKeyValues(design, values));
}

const Model& BuildRunModel(const CaseStudy& study, const BuildPlan& plan,
                           const doe::ValueDesign& design,
                           const std::vector<doe::FactorValue>& values, RunModelSlot& slot) {
  slot.built.reset();
  std::array<double, kSweepMaxPatched> numbers;
  if (SweepPatchNumbers(plan, values, numbers))
    if (const Model* model = study.PatchInto(plan, {numbers.data(), values.size()}, slot.patched))
      return *model;
  slot.built = study.BuildWith(plan, ToKeyValues(design, values));
  return *slot.built;
}

doe::EvaluateFn SweepEvaluator(const CaseStudy& study, const doe::ValueDesign& design) {
  // Which elements the factors feed, found once for the design, with the
  // typed patch for runs of numbers in the design's units.
  auto plan = std::make_shared<const BuildPlan>(PlanDesign(study, design));
  // Each worker thread's run model, reused run after run (the values of a
  // run are written into its own copies; the study's model is shared).
  auto slots = std::make_shared<tbb::enumerable_thread_specific<SweepThreadSlot>>();
  return [&study, &design, plan, slots](std::size_t, const std::vector<doe::FactorValue>& values) {
    doe::RunResult rr;
    SimulationResult r;
    ReusedSlotLease<RunModelSlot> slot(slots->local());
    try {
      r = study.RunValues(BuildRunModel(study, *plan, design, values, *slot));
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
