// Binding between case keys and simulations: a study evaluates a case with
// some of its keys set to given values (DoE runs, optimisation iterates,
// calibration). The base CaseFile is read once and shared read-only; each
// evaluation works on its own copy.
#pragma once

#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "sprung/case_file.h"
#include "sprung/case_key.h"
#include "sprung/case_loader.h"
#include "sprung/doe/factors.h"
#include "sprung/study/gap_eval.h"
#include "sprung/simulation.h"

namespace sprung::study {

/// One key assignment: case key path, value in `unit` (or a text level).
struct KeyValue {
  std::string key;
  double value = 0.0;
  std::string unit;   ///< "" = dimensionless number
  std::string text;   ///< non-empty for a string level (e.g. a motor curve name)
};

/// The key assignments of one design run: key i of `design` gets value i of
/// `values` (in the design's unit for key i, or its text level).
std::vector<KeyValue> ToKeyValues(const doe::ValueDesign& design,
                                  const std::vector<doe::FactorValue>& values);

/// Sets one key in a case document, in any form of sprung/case_key.h (a
/// scalar; one value for every component of a vector; one component; every
/// element [*] or one): the value in kv.unit ("" plain number), or the text
/// level. Throws InputError (a key that does not exist, with the nearest
/// keys; a form or unit that does not fit the key).
void ApplyKeyValue(CaseFile& file, const KeyValue& kv);

/// How the models of runs that set the same keys are built
/// (CaseStudy::PlanBuild), found once per design: the keys resolved once, and
/// whether they feed only some force elements (then a run rebuilds those
/// elements from its document and shares the rest of the base model,
/// ModelTemplate) or anything else (parts, settings, which elements exist: a
/// full BuildModel per run). Both give the same model.
struct BuildPlan {
  std::vector<std::string> addresses;  ///< the keys, as given
  std::vector<CaseKey> keys;           ///< resolved in the base case (empty if one is not)
  bool rebuild_all = true;             ///< a full BuildModel per run
  std::vector<std::size_t> elements;   ///< else the elements rebuilt per run (model order)
  /// Per element of `elements`, the reads of its factory that look up one of
  /// the keys' values (ModelTemplate::ReadsOf): a run replays the factory on
  /// the base case's values and asks its own document only these.
  std::vector<std::vector<std::size_t>> reads;
  std::string why;                     ///< why rebuild_all (for reports and tests)
  /// The typed patch of the elements (ModelTemplate::PlanPatch), when
  /// PlanBuild was given the units of the values and every key allows it:
  /// a run with numbers in these units sets its values (in SI) straight into
  /// copies of the elements they feed (CaseStudy::PatchWith): no document,
  /// no factory. nullopt: the run goes through the document (`patch_why`).
  std::optional<ModelPatchPlan> patch;
  std::string patch_why;
  std::vector<std::string> units;  ///< the units the patch takes the values in ("" plain number)
  /// Per value: SI = factor * value + offset (the unit's, as the case's parser converts).
  std::vector<std::pair<double, double>> to_si;
  /// Working copies of the base case for runs with numbers only (every run
  /// sets the same keys, so a copy reused by the next run holds the base
  /// case plus that run's values: no copy of the case per run). Shared by
  /// the copies of the plan, thread-safe; nullptr = a fresh copy per run.
  struct DocumentPool;
  std::shared_ptr<DocumentPool> documents;
};

class CaseStudy {
 public:
  /// Loads the base case (file or folder). `with_gap`: compute the gap
  /// responses when the case has meshes (about 15 ms per run for 20k triangles).
  explicit CaseStudy(const std::filesystem::path& case_path, bool with_gap = true);

  const CaseFile& base() const { return base_; }
  /// The base case's model with the record of what each element read.
  const ModelTemplate& model_template() const { return *template_; }
  const std::string& case_name() const { return case_name_; }
  /// Names of the scalar responses a run returns (from the base run).
  const std::vector<std::string>& response_names() const { return response_names_; }
  /// The base case's own result (simulated once at construction; with
  /// meshes, its gap responses are computed when baseline() is first asked
  /// for: a sweep needs only their names, response_names(), and the study's
  /// setup no longer pays the base event's gap). Thread-safe.
  const SimulationResult& baseline() const;

  /// Builds the model with the assignments applied. Throws InputError.
  /// (BuildWith(PlanBuild(keys of values), values), on a fresh copy of the
  /// case: for many runs with the same keys, plan once.)
  std::shared_ptr<const Model> BuildWith(const std::vector<KeyValue>& values) const;

  /// The plan for runs that set `keys` (addresses of sprung/case_key.h), in
  /// this order. Never throws: a key that does not resolve gives a plan that
  /// resolves per run (and fails there, naming the key). With `units` (one
  /// per key, "" = plain number: the units the runs' numbers come in, a
  /// design's units), also the typed patch (BuildPlan::patch) where the keys
  /// allow it.
  BuildPlan PlanBuild(const std::vector<std::string>& keys,
                      const std::vector<std::string>& units = {}) const;
  /// The run's model by the plan's typed patch, `values[i]` (in
  /// plan.units[i]) setting plan.addresses[i]: the same model as
  /// BuildWith(plan, values) without the document. nullptr when the plan has
  /// no patch, or a value is not finite or refused by its element (out of
  /// range): BuildWith then gives the model or the error.
  std::shared_ptr<const Model> PatchWith(const BuildPlan& plan, std::span<const double> values) const;
  /// PatchWith into `run`, a thread's run model reused run after run
  /// (ModelTemplate::PatchInto: no allocation after its first run; the
  /// model is run's, valid until run is patched again). nullptr as PatchWith.
  const Model* PatchInto(const BuildPlan& plan, std::span<const double> values,
                         PatchedModel& run) const;
  /// Builds the model with the assignments applied, `values[i]` setting
  /// `plan.addresses[i]` (asserted): the same model as BuildWith(values).
  /// Throws InputError.
  std::shared_ptr<const Model> BuildWith(const BuildPlan& plan,
                                         const std::vector<KeyValue>& values) const;

  /// Runs one event; never throws for numerical failure (status in the result),
  /// throws InputError for an invalid combination of values.
  SimulationResult Run(const std::vector<KeyValue>& values,
                       const SimulationOptions& options = {}) const;
  /// The event of a model built by BuildWith: Simulate, plus the gap
  /// responses when the case has meshes (Run = RunModel(*BuildWith(values))).
  SimulationResult RunModel(const Model& model, const SimulationOptions& options = {}) const;

  /// The event of a model built by BuildWith or PatchWith for a sweep row:
  /// RunModel with the responses as values alone
  /// (SimulationResult::response_values, in the order of response_names();
  /// empty if the run failed), not named per run when the model has the
  /// base case's response points (SimulationOptions::name_responses = false,
  /// as sweep_options()); otherwise named and taken by name as
  /// ResponseNumbers does (NaN where absent), `responses` then cleared.
  SimulationResult RunValues(const Model& model) const;
  /// The simulation options of RunValues for a model with the base case's
  /// response points: options() with the responses as values alone.
  const SimulationOptions& sweep_options() const { return sweep_options_; }

  /// The case's meshes, if it has a [meshes] table: every run then also
  /// returns the gap responses (gap_min_mm, gap_margin_mm, per part).
  const std::optional<CaseMeshes>& meshes() const { return meshes_; }

  /// The values of response_names() in a run's result, in that order (NaN
  /// for a response the run does not have), as a sweep row wants them.
  std::vector<std::pair<std::string, double>> ResponseValues(const SimulationResult& r) const;
  /// The same values without their names (a sweep row: the names are the
  /// study's response_names()); a result of RunValues: its response_values.
  std::vector<double> ResponseNumbers(const SimulationResult& r) const;

  /// Solver options of the case ([solver] table).
  const SimulationOptions& options() const { return options_; }

 private:
  CaseFile base_;
  /// The base model with the record of what each element read (PlanBuild).
  std::unique_ptr<const ModelTemplate> template_;
  std::string case_name_;
  std::vector<std::string> response_names_;
  /// The base run; with meshes its poses are kept until baseline() adds
  /// the gap responses (once: baseline_gap_).
  mutable SimulationResult baseline_;
  std::unique_ptr<std::once_flag> baseline_gap_ = std::make_unique<std::once_flag>();
  /// Appends the gap responses of r's recorded poses to r (named or as
  /// values, as `options` asks).
  void AddGapResponses(SimulationResult& r, const SimulationOptions& options) const;
  SimulationOptions options_;
  SimulationOptions sweep_options_;  // options_ with name_responses = false
  std::optional<CaseMeshes> meshes_;
  /// Built once from meshes_, shared read-only by every run (they pass only their poses).
  std::shared_ptr<const geometry::GapContext> gap_context_;
};

}  // namespace sprung::study
