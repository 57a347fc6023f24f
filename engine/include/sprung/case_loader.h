// Building a Model from a case file (TOML with explicit units). The case-file
// reference is docs/case-file.md.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "sprung/case_file.h"
#include "sprung/model.h"
#include "sprung/ode.h"

namespace sprung {

/// Solver settings a case may carry in its [solver] table.
struct CaseSolverSettings {
  IntegratorOptions integrator;
};

/// Builds the immutable model of a parsed case. Throws InputError naming the
/// file, key, line, value and what was expected, for any bad input (unknown or
/// missing keys, wrong units, negative masses, non-positive-definite inertia,
/// zero-length axes, non-monotonic tables, a rod shorter than the crank radius).
std::shared_ptr<const Model> BuildModel(const CaseFile& file,
                                        CaseSolverSettings* solver = nullptr);

struct ModelBuildRecord;
struct CaseKey;

/// A typed patch of the force elements (ModelTemplate::PlanPatch, Patch): for
/// runs that set some keys to numbers, which elements take which value.
struct ModelPatchPlan {
  struct Parameter {
    std::size_t element = 0;  ///< index in the template's model().elements()
    std::string key;          ///< relative to the element's table: "axial.k", "torque_scale"
    std::size_t value = 0;    ///< the run's value (position in Patch's values_si) it takes
  };
  /// Grouped by element, in model order.
  std::vector<Parameter> parameters;
};

class ModelTemplate;

/// A run's model of a typed patch kept for the next run (ModelTemplate::
/// PatchInto): its own copies of the patched elements, the other elements
/// shared with the template's model. Who owns what: the template's model is
/// never written; this object owns its model and the copies, and PatchInto
/// overwrites the copies' parameters in place, so one PatchedModel serves one
/// thread, one run at a time (never shared while it is patched, never
/// patched while its model is simulated). The model PatchInto returns is
/// valid until the next PatchInto on this object or its destruction. This
/// is the one Model whose elements change after it is built (model.h): between
/// the runs of its thread, never during one.
class PatchedModel {
 public:
  PatchedModel();
  ~PatchedModel();
  PatchedModel(const PatchedModel&) = delete;
  PatchedModel& operator=(const PatchedModel&) = delete;

 private:
  friend class ModelTemplate;
  // The template's model the copies are of (held: no other model can take
  // its address while the copies are kept).
  std::shared_ptr<const Model> base_;
  std::vector<std::size_t> elements_;        // the copies' indices in the model, in plan order
  std::vector<std::shared_ptr<ForceElement>> copies_;  // one per elements_ entry
  std::shared_ptr<const Model> model_;       // null until a whole patch succeeded
};

/// A case's model built once, with a record of which values of the case
/// each part of the build read, so that models of documents differing from
/// it in a few values can be derived by rebuilding only the force elements
/// that read those values (a DoE run, study/study.h). One code path: the
/// rebuilt elements come from their own factories reading the changed
/// document, exactly as BuildModel builds them; the rest is shared (the
/// elements, immutable) or copied (parts, settings) from the base model.
class ModelTemplate {
 public:
  /// Builds the model of `file` (a copy is kept) recording its reads.
  /// Throws InputError as BuildModel.
  explicit ModelTemplate(const CaseFile& file);
  ~ModelTemplate();
  ModelTemplate(const ModelTemplate&) = delete;
  ModelTemplate& operator=(const ModelTemplate&) = delete;

  /// The model of the document it was built from.
  const std::shared_ptr<const Model>& model() const { return model_; }
  /// Indices (in model().elements()) of the elements whose factory read a
  /// value at one of `paths` (CaseFile paths, [*] allowed, components not:
  /// "spring_law.axial.k", "spring[*].point"). nullopt when something else
  /// of the build read one (block, crank, [simulation], the motor's t_on,
  /// an element's `enabled`...): only BuildModel then gives the model, with
  /// `why` saying so. Throws InputError for a path that does not exist.
  std::optional<std::vector<std::size_t>> ElementsReading(const std::vector<std::string>& paths,
                                                          std::string* why = nullptr) const;
  /// The model of `file`, a document that differs from the template's only
  /// in values that ElementsReading found read by `elements` alone: those
  /// elements are rebuilt by their factories from `file`, the others shared
  /// with model(). Equal to BuildModel(file) (same elements, same numbers).
  /// Throws InputError as the factories do (an out-of-range value; a check
  /// across elements can also refuse: then use BuildModel).
  std::shared_ptr<const Model> Rebuild(const CaseFile& file,
                                       const std::vector<std::size_t>& elements) const;

  /// The reads (CaseReadTape positions) of each of `elements`' factories
  /// that look up a value at one of `paths` (as for ElementsReading): what
  /// Replay asks of a run's document. Throws InputError for a path that does
  /// not exist.
  std::vector<std::vector<std::size_t>> ReadsOf(const std::vector<std::size_t>& elements,
                                                const std::vector<std::string>& paths) const;
  /// Rebuild without going through the document: each of `elements` is
  /// built by its factory replayed on the values it read when the template
  /// was built (CaseReadTape), only its reads `reads[k]` (ReadsOf) asked
  /// again of `file`, the run's document (the template's document with
  /// those values changed). The same model as Rebuild(file, elements): the
  /// factory is the one reader of its keys. nullptr when a factory asked for
  /// something else than it did then (a changed value took another branch):
  /// use Rebuild. Throws InputError as the live reads do (an out-of-range
  /// value; the message may then differ from BuildModel's: use Rebuild or
  /// BuildModel for it).
  std::shared_ptr<const Model> Replay(const CaseFile& file, const std::vector<std::size_t>& elements,
                                      const std::vector<std::vector<std::size_t>>& reads) const;

  /// The typed patch for runs that set `keys` (resolved in the template's
  /// document, sprung/case_key.h), value i setting key i: for each key, the
  /// elements whose factory read it (ElementsReading) and the key relative
  /// to their table. nullopt, with `why`, when a key is not a number or
  /// quantity (a scalar or a whole vector: one value for every component),
  /// is read by something else than elements, or is read by an element that
  /// does not take it (the elements and keys that do:
  /// engine/src/elements/element_patch.h).
  std::optional<ModelPatchPlan> PlanPatch(const std::vector<CaseKey>& keys,
                                          std::string* why = nullptr) const;
  /// The model with the values `values_si` (SI, as the factories' getters
  /// return them: value j for every parameter with value == j) set into
  /// copies of the elements of `plan`, the other elements shared with
  /// model(): equal to BuildModel of the template's document with those keys
  /// set (same elements, same numbers), without the document or the
  /// factories. nullptr when an element refuses a value as its factory would
  /// (out of range): the document paths then give the factory's message.
  std::shared_ptr<const Model> Patch(const ModelPatchPlan& plan,
                                     std::span<const double> values_si) const;
  /// Patch into `run`, a thread's run model reused run after run: the first
  /// call (or one with a plan patching other elements) makes run's model and
  /// copies of the plan's elements as Patch; the next ones set the values
  /// into those copies in place (ForceElement parameters assigned, derived
  /// constants recomputed: no allocation, the same numbers as Patch). The
  /// returned model is run's (or model() for an empty plan), valid as long
  /// as run is not patched again (PatchedModel); nullptr as Patch.
  const Model* PatchInto(const ModelPatchPlan& plan, std::span<const double> values_si,
                         PatchedModel& run) const;

 private:
  std::unique_ptr<CaseFile> file_;
  std::unique_ptr<ModelBuildRecord> record_;
  std::shared_ptr<const Model> model_;
};

/// Loads `path` (a case .toml, or a folder holding case.toml) and builds the model.
std::shared_ptr<const Model> LoadModel(const std::filesystem::path& path,
                                       CaseSolverSettings* solver = nullptr);

/// Resolves a case argument: a .toml file, or a folder with case.toml in it.
std::filesystem::path ResolveCasePath(const std::filesystem::path& path);

}  // namespace sprung
