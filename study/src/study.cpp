#include "sprung/study/study.h"

#include <array>
#include <cmath>
#include <mutex>
#include <optional>

#include "sprung/case_key.h"
#include "sprung/case_loader.h"
#include "sprung/errors.h"
#include "sprung/reused_slot.h"
#include "sprung/units.h"

namespace sprung::study {

std::vector<KeyValue> ToKeyValues(const doe::ValueDesign& d, const std::vector<doe::FactorValue>& v) {
  std::vector<KeyValue> out;
  out.reserve(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) {
    KeyValue kv;
    kv.key = d.keys[i];
    kv.unit = i < d.units.size() ? d.units[i] : "";
    if (v[i].is_text()) kv.text = v[i].text;
    else kv.value = v[i].value;
    out.push_back(kv);
  }
  return out;
}

void ApplyKeyValue(CaseFile& file, const KeyValue& kv) {
  const CaseKey key = ResolveCaseKey(file, kv.key);
  if (!kv.text.empty()) SetCaseKeyText(file, key, kv.text);
  else SetCaseKey(file, key, kv.value, kv.unit);
}

CaseStudy::CaseStudy(const std::filesystem::path& case_path, bool with_gap)
    : base_(CaseFile::Load(ResolveCasePath(case_path))) {
  CaseSolverSettings solver;
  const auto model = BuildModel(base_, &solver);
  template_ = std::make_unique<const ModelTemplate>(base_);
  case_name_ = model->name();
  options_.integrator = solver.integrator;
  if (with_gap) meshes_ = LoadCaseMeshes(base_, &gap_context_);
  // The base run is simulated here (it must succeed; its responses name a
  // run's); with meshes its poses are recorded and its gap responses,
  // whose names do not depend on the event (GapResponseNames), are
  // computed by baseline() when first asked (a sweep never asks: issue 15,
  // session 12, the base event's ComputeGap was ~2 ms of a warm study's
  // setup). The same responses in the same order as RunModel's.
  SimulationOptions base_options = options_;
  base_options.record_poses = options_.record_poses || meshes_.has_value();
  baseline_ = Simulate(*BuildWith({}), base_options);
  if (!baseline_.ok)
    throw InputError(base_.path().string() + ": the base case itself fails to simulate: " +
                     baseline_.message);
  for (const auto& r : baseline_.responses) response_names_.push_back(r.name);
  if (meshes_)
    for (auto& name : GapResponseNames(*meshes_)) response_names_.push_back(std::move(name));
  sweep_options_ = options_;
  sweep_options_.name_responses = false;
}

std::shared_ptr<const Model> CaseStudy::BuildWith(const std::vector<KeyValue>& values) const {
  std::vector<std::string> keys;
  keys.reserve(values.size());
  for (const auto& kv : values) keys.push_back(kv.key);
  BuildPlan plan = PlanBuild(keys);
  plan.documents.reset();  // one run: a fresh copy (a pooled one is read once by a whole build)
  return BuildWith(plan, values);
}

struct BuildPlan::DocumentPool {
  std::mutex mutex;
  std::vector<std::unique_ptr<CaseFile>> free;
};

namespace {

// A working copy of the base case from a plan's pool, returned to it after the build.
class PooledCaseDocument {
 public:
  PooledCaseDocument(BuildPlan::DocumentPool& pool, const CaseFile& base) : pool_(pool) {
    {
      std::lock_guard<std::mutex> lock(pool_.mutex);
      if (!pool_.free.empty()) {
        doc_ = std::move(pool_.free.back());
        pool_.free.pop_back();
      }
    }
    if (!doc_) {
      // A new working copy, read once by a whole build as every later run's
      // copy will have been (so that an element's check of unused keys sees
      // the keys the loader itself reads, e.g. the motor's t_on and t_off).
      doc_ = std::make_unique<CaseFile>(base);
      BuildModel(*doc_);
    }
  }
  ~PooledCaseDocument() {
    std::lock_guard<std::mutex> lock(pool_.mutex);
    pool_.free.push_back(std::move(doc_));
  }
  PooledCaseDocument(const PooledCaseDocument&) = delete;
  PooledCaseDocument& operator=(const PooledCaseDocument&) = delete;
  CaseFile& doc() { return *doc_; }

 private:
  BuildPlan::DocumentPool& pool_;
  std::unique_ptr<CaseFile> doc_;
};

}  // namespace

BuildPlan CaseStudy::PlanBuild(const std::vector<std::string>& keys,
                               const std::vector<std::string>& units) const {
  BuildPlan plan;
  plan.addresses = keys;
  plan.documents = std::make_shared<BuildPlan::DocumentPool>();
  std::vector<std::string> paths;
  try {
    for (const auto& k : keys) {
      plan.keys.push_back(ResolveCaseKey(base_, k));
      paths.insert(paths.end(), plan.keys.back().elements.begin(), plan.keys.back().elements.end());
    }
    if (auto elements = template_->ElementsReading(paths, &plan.why)) {
      plan.rebuild_all = false;
      plan.elements = std::move(*elements);
      plan.reads = template_->ReadsOf(plan.elements, paths);
    }
  } catch (const InputError& e) {
    plan.keys.clear();
    plan.rebuild_all = true;
    plan.why = e.what();
  }
  if (plan.rebuild_all) {
    plan.patch_why = "the model is rebuilt whole: " + plan.why;
  } else if (units.size() != keys.size()) {
    plan.patch_why = "no units given";
  } else {
    try {
      for (std::size_t i = 0; i < keys.size(); ++i) {
        CheckCaseKeyUnit(plan.keys[i], units[i]);
        const Unit u = ParseUnit(units[i]);
        plan.to_si.emplace_back(u.factor, u.offset);
      }
      plan.units = units;
      plan.patch = template_->PlanPatch(plan.keys, &plan.patch_why);
    } catch (const InputError& e) {
      plan.patch_why = e.what();
    }
    if (!plan.patch) {
      plan.units.clear();
      plan.to_si.clear();
    }
  }
  return plan;
}

namespace {

// The values of a typed patch (in the plan's units) in SI, as the case's
// quantity parser converts a value written in the unit (units.cpp
// ParseQuantity: factor * value + offset; a plain number as it is), into
// `buffer` (or `more` beyond its 16). Empty when one is not finite.
std::optional<std::span<const double>> PatchValuesSi(const BuildPlan& plan,
                                                     std::span<const double> values,
                                                     std::array<double, 16>& buffer,
                                                     std::vector<double>& more) {
  SPRUNG_ASSERT(values.size() == plan.to_si.size());
  double* si = buffer.data();
  if (values.size() > buffer.size()) {
    more.resize(values.size());
    si = more.data();
  }
  for (std::size_t i = 0; i < values.size(); ++i) {
    const auto [factor, offset] = plan.to_si[i];
    si[i] = factor * values[i] + offset;
    if (!std::isfinite(values[i]) || !std::isfinite(si[i])) return std::nullopt;
  }
  return std::span<const double>(si, values.size());
}

}  // namespace

std::shared_ptr<const Model> CaseStudy::PatchWith(const BuildPlan& plan,
                                                  std::span<const double> values) const {
  if (!plan.patch) return nullptr;
  std::array<double, 16> buffer;
  std::vector<double> more;
  const auto si = PatchValuesSi(plan, values, buffer, more);
  return si ? template_->Patch(*plan.patch, *si) : nullptr;
}

const Model* CaseStudy::PatchInto(const BuildPlan& plan, std::span<const double> values,
                                  PatchedModel& run) const {
  if (!plan.patch) return nullptr;
  std::array<double, 16> buffer;
  std::vector<double> more;
  const auto si = PatchValuesSi(plan, values, buffer, more);
  return si ? template_->PatchInto(*plan.patch, *si, run) : nullptr;
}

std::shared_ptr<const Model> CaseStudy::BuildWith(const BuildPlan& plan,
                                                  const std::vector<KeyValue>& values) const {
  SPRUNG_ASSERT(values.size() == plan.addresses.size());
  if (plan.patch && values.size() <= 16) {
    // Numbers in the plan's units: the typed patch (else the document, below).
    std::array<double, 16> numbers;
    bool same_form = true;
    for (std::size_t i = 0; i < values.size() && same_form; ++i) {
      same_form = values[i].text.empty() && values[i].unit == plan.units[i];
      numbers[i] = values[i].value;
    }
    if (same_form)
      if (auto model = PatchWith(plan, {numbers.data(), values.size()})) return model;
  }
  if (plan.keys.empty() && !values.empty()) {
    CaseFile copy = base_;
    for (const auto& kv : values) ApplyKeyValue(copy, kv);  // throws for the unresolved key
    return BuildModel(copy);
  }
  const auto build = [&](CaseFile& doc) {
    for (std::size_t i = 0; i < values.size(); ++i) {
      SPRUNG_ASSERT(values[i].key == plan.addresses[i]);
      if (!values[i].text.empty()) SetCaseKeyText(doc, plan.keys[i], values[i].text);
      else SetCaseKey(doc, plan.keys[i], values[i].value, values[i].unit);
    }
    if (plan.rebuild_all) return BuildModel(doc);
    if (plan.reads.size() == plan.elements.size()) {
      // The factories replayed on the template's values, the plan's values
      // read from `doc`: no document lookups but those.
      try {
        if (auto model = template_->Replay(doc, plan.elements, plan.reads)) return model;
      } catch (const InputError&) {
        // An invalid value: the paths below give the model or the error as always.
      }
    }
    try {
      return template_->Rebuild(doc, plan.elements);
    } catch (const InputError&) {
      // An invalid value (or a check across elements): the full build gives
      // the model or the error it always gave.
      return BuildModel(doc);
    }
  };
  bool numbers = plan.documents != nullptr;
  for (const auto& kv : values) numbers = numbers && kv.text.empty();
  if (!numbers) {  // a text level may change a value's form: a fresh copy
    CaseFile copy = base_;
    return build(copy);
  }
  PooledCaseDocument doc(*plan.documents, base_);
  return build(doc.doc());
}

std::vector<std::pair<std::string, double>> CaseStudy::ResponseValues(
    const SimulationResult& r) const {
  std::vector<std::pair<std::string, double>> out;
  out.reserve(response_names_.size());
  for (std::size_t i = 0; i < response_names_.size(); ++i) {
    // A run has the base run's responses in the same order (names unique):
    // take them by position, by name only if not.
    const std::string& n = response_names_[i];
    const bool same = i < r.responses.size() && r.responses[i].name == n;
    out.emplace_back(n, same ? r.responses[i].value : r.Get(n));
  }
  return out;
}

std::vector<double> CaseStudy::ResponseNumbers(const SimulationResult& r) const {
  if (r.responses.empty() && r.response_values.size() == response_names_.size()) return r.response_values;
  std::vector<double> out(response_names_.size());
  for (std::size_t i = 0; i < response_names_.size(); ++i) {
    // By position, by name only if not (as ResponseValues).
    const std::string& n = response_names_[i];
    const bool same = i < r.responses.size() && r.responses[i].name == n;
    out[i] = same ? r.responses[i].value : r.Get(n);
  }
  return out;
}

SimulationResult CaseStudy::RunValues(const Model& model) const {
  // The responses' order depends only on the response points (and on the
  // gap's meshes, the study's): the same points as the base case's, the
  // values by position in the order of response_names().
  const auto& points = model.responses().points;
  const auto& base_points = template_->model()->responses().points;
  bool same = points.size() == base_points.size();
  for (std::size_t i = 0; i < points.size() && same; ++i) same = points[i].name == base_points[i].name;
  if (same) return RunModel(model, sweep_options_);
  SimulationResult r = RunModel(model, options_);
  if (r.ok) r.response_values = ResponseNumbers(r);
  r.responses.clear();
  return r;
}

SimulationResult CaseStudy::Run(const std::vector<KeyValue>& values,
                                const SimulationOptions& options) const {
  return RunModel(*BuildWith(values), options);
}

const SimulationResult& CaseStudy::baseline() const {
  std::call_once(*baseline_gap_, [this] {
    if (!meshes_) return;
    AddGapResponses(baseline_, options_);
    if (!options_.record_poses) baseline_.poses.clear();
  });
  return baseline_;
}

SimulationResult CaseStudy::RunModel(const Model& model, const SimulationOptions& options) const {
  if (!meshes_) return Simulate(model, options);
  SimulationOptions o = options;
  o.record_poses = true;
  SimulationResult r = Simulate(model, o);
  AddGapResponses(r, options);
  if (!options.record_poses) r.poses.clear();
  return r;
}

void CaseStudy::AddGapResponses(SimulationResult& r, const SimulationOptions& options) const {
  if (r.ok) {
    geometry::GapOptions go;
    go.shell_side = false;  // the pump side gives the minimum gap and the per-part gaps
    // Study accuracy (never optimistic): 0.01 mm for every vertex within 3 mm
    // of the global minimum and at every part minimum, the global minimum
    // exact; the other vertices only certified above those (study mode).
    go.tolerance_m = 1e-5;
    go.all_vertices = false;
    go.regions = false;  // the responses are the minima: no critical regions
    // The poses converted into a vector of this thread kept from run to run
    // (one block instead of a fresh one per run, which glibc maps anew above
    // its mmap threshold: 35-42 page faults, 0.35-0.4 ms per run on a
    // virtual machine); a run nested in a run of this thread (none today)
    // takes its own.
    thread_local ReusedSlot<std::vector<geometry::Pose>> thread_poses;
    ReusedSlotLease<std::vector<geometry::Pose>> poses(thread_poses);
    geometry::ToGeometryPoses(r.poses, &*poses);
    const geometry::GapResult gap = geometry::ComputeGap(*gap_context_, *poses, go);
    for (auto& resp : GapResponses(*meshes_, gap)) {
      if (options.name_responses) r.responses.push_back(std::move(resp));
      else r.response_values.push_back(resp.value);
    }
  }
}

}  // namespace sprung::study
