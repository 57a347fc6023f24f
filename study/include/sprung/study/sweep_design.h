// The design of `sprung sweep` over a case: a factor sheet whose keys are
// checked against the case (each key resolved in a form of sprung/case_key.h,
// its unit checked, the model built at both ends of its range and at every
// level) and sampled (doe/design.h), or an explicit design sheet; and the
// evaluation of one design point as a study run (CaseStudy::Run) for the
// doe runner.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "sprung/doe/design.h"
#include "sprung/doe/factors.h"
#include "sprung/doe/runner.h"
#include "sprung/study/study.h"

namespace sprung::study {

/// Sheet reading options for `study`: units parsed (sprung/units.h), every
/// factor checked as above (InputError naming the key otherwise). `sheet`:
/// the XLSX worksheet ("" = the first).
doe::SheetOptions SweepSheetOptions(const CaseStudy& study, const std::string& sheet = "");

struct SweepDesign {
  std::vector<doe::Factor> factors;  ///< empty for a design sheet
  doe::UnitDesign unit_design;       ///< empty for a design sheet
  doe::ValueDesign design;
};

/// Exactly one of `factor_sheet` (sampled with `sampling`) and `design_sheet`
/// must be given (InputError otherwise).
SweepDesign MakeSweepDesign(const CaseStudy& study, const std::filesystem::path& factor_sheet,
                            const std::filesystem::path& design_sheet, const std::string& sheet,
                            const doe::DesignOptions& sampling);

/// The build plan of `design`'s factors: CaseStudy::PlanBuild with the
/// design's units (a key without a unit: the case's).
BuildPlan PlanDesign(const CaseStudy& study, const doe::ValueDesign& design);

/// The model of one design point (`values`, in the design's units): by the
/// plan's typed patch when every value is a number (BuildPlan::patch), else
/// through the case document (CaseStudy::BuildWith); the same model either
/// way. Throws InputError for a combination the case refuses.
std::shared_ptr<const Model> BuildRunModel(const CaseStudy& study, const BuildPlan& plan,
                                           const doe::ValueDesign& design,
                                           const std::vector<doe::FactorValue>& values);

/// A thread's run model for BuildRunModel, kept for its next run: the
/// typed patch's (CaseStudy::PatchInto: the patched elements' copies
/// written in place, no allocation after the thread's first run), else the
/// run's model built through the document. The slot owns both; one run at a
/// time uses it (the model BuildRunModel returns is valid until the slot's
/// next BuildRunModel).
struct RunModelSlot {
  PatchedModel patched;
  std::shared_ptr<const Model> built;
};

/// BuildRunModel into `slot` (the same model).
const Model& BuildRunModel(const CaseStudy& study, const BuildPlan& plan,
                           const doe::ValueDesign& design,
                           const std::vector<doe::FactorValue>& values, RunModelSlot& slot);

/// One design point as a study run: status "ok" or "failed" (an invalid
/// combination of values is a failed run with NaN responses, not an error).
/// The responses come as RunResult::values, in the order of
/// study.response_names(). A run of numbers whose keys feed only elements
/// that take a typed patch (BuildPlan::patch) gets its model by the patch,
/// else through the case document (CaseStudy::BuildWith); the same model.
/// Each worker thread keeps its run model (RunModelSlot) for its next run.
/// Keeps references to `study` and `design`.
doe::EvaluateFn SweepEvaluator(const CaseStudy& study, const doe::ValueDesign& design);

}  // namespace sprung::study
