#include "sprung/study/study.h"

#include "sprung/case_key.h"
#include "sprung/case_loader.h"
#include "sprung/errors.h"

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
  case_name_ = model->name();
  options_.integrator = solver.integrator;
  if (with_gap) meshes_ = LoadCaseMeshes(base_, &gap_context_);
  baseline_ = Run({}, options_);
  if (!baseline_.ok)
    throw InputError(base_.path().string() + ": the base case itself fails to simulate: " +
                     baseline_.message);
  for (const auto& r : baseline_.responses) response_names_.push_back(r.name);
}

std::shared_ptr<const Model> CaseStudy::BuildWith(const std::vector<KeyValue>& values) const {
  CaseFile copy = base_;
  for (const auto& kv : values) ApplyKeyValue(copy, kv);
  return BuildModel(copy);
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

SimulationResult CaseStudy::Run(const std::vector<KeyValue>& values,
                                const SimulationOptions& options) const {
  return RunModel(*BuildWith(values), options);
}

SimulationResult CaseStudy::RunModel(const Model& model, const SimulationOptions& options) const {
  if (!meshes_) return Simulate(model, options);
  SimulationOptions o = options;
  o.record_poses = true;
  SimulationResult r = Simulate(model, o);
  if (r.ok) {
    geometry::GapOptions go;
    go.shell_side = false;  // the pump side gives the minimum gap and the per-part gaps
    // Study accuracy (never optimistic): 0.01 mm for every vertex within 3 mm
    // of the global minimum and at every part minimum, the global minimum
    // exact; the other vertices only certified above those (study mode).
    go.tolerance_m = 1e-5;
    go.all_vertices = false;
    const geometry::GapResult gap =
        geometry::ComputeGap(*gap_context_, geometry::ToGeometryPoses(r.poses), go);
    for (auto& resp : GapResponses(*meshes_, gap)) r.responses.push_back(std::move(resp));
  }
  if (!options.record_poses) r.poses.clear();
  return r;
}

}  // namespace sprung::study
