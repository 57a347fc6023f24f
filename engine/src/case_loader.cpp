#include "sprung/case_loader.h"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <algorithm>
#include <array>
#include <numbers>
#include <set>

#include "elements/element_patch.h"
#include "sprung/case_key.h"
#include "sprung/effect_form.h"
#include "sprung/errors.h"
#include "sprung/constants.h"

namespace sprung {

namespace {

using sprung::kPi;

// Sections handled by the loader itself (everything else must be an element).
const std::set<std::string> kCoreSections = {"case",      "block",    "crank",  "slider_crank",
                                             "simulation", "responses", "sensor", "solver",
                                             "spring_law", "meshes",   "optimisation", "doe",
                                             "crank_unbalance", "drive"};

void CheckInertia(const CaseNode& node, const std::string& key, const Eigen::Matrix3d& J) {
  if ((J - J.transpose()).cwiseAbs().maxCoeff() > 1e-12 * (1.0 + J.cwiseAbs().maxCoeff()))
    node.Fail(key, "a symmetric inertia matrix");
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(J);
  const Eigen::Vector3d ev = es.eigenvalues();
  if (!(ev.minCoeff() > 0)) node.Fail(key, "a positive-definite inertia matrix (eigenvalues > 0)");
  // Triangle inequality of principal moments (physically realisable body).
  if (ev(0) + ev(1) < ev(2) * (1 - 1e-9))
    node.Fail(key, "principal moments satisfying the triangle inequality J1 + J2 >= J3");
}

Parts ReadParts(const CaseNode& root) {
  Parts parts;
  {
    const CaseNode b = root.Table("block");
    parts.block.mass = b.ScalarInRange("mass", "kg", 1e-6, 1e4);
    parts.block.cg = b.Vector3("cg", "m");
    parts.block.inertia = b.Matrix3("inertia", "kg m^2");
    CheckInertia(b, "inertia", parts.block.inertia);
  }
  {
    const CaseNode c = root.Table("crank");
    CrankPart& k = parts.crank;
    k.axis_point = c.Vector3("axis_point", "m", Eigen::Vector3d::Zero());
    k.mass = c.ScalarInRange("mass", "kg", 1e-6, 1e3);
    k.cg_height = c.ScalarInRange("cg_height", "m", -1.0, 1.0);
    k.unbalance = c.ScalarInRange("unbalance", "kg m", 0.0, 10.0, 0.0);
    k.unbalance_angle = c.Scalar("unbalance_angle", "rad", kPi);
    k.inertia_transverse = c.ScalarInRange("inertia_transverse", "kg m^2", 1e-12, 100.0);
    k.inertia_polar = c.ScalarInRange("inertia_polar", "kg m^2", 1e-12, 100.0);
    if (k.inertia_polar > 2.0 * k.inertia_transverse * (1 + 1e-9))
      c.Fail("inertia_polar", "I_cp <= 2 I_ct (triangle inequality of the crank's inertia)");
  }
  {
    const CaseNode s = root.Table("slider_crank");
    SliderCrankGeometry& g = parts.slider_crank;
    g.eccentricity = s.ScalarInRange("eccentricity", "m", 1e-5, 1.0);
    g.rod_length = s.ScalarInRange("rod_length", "m", 1e-5, 10.0);
    g.pin_offset = s.ScalarInRange("pin_offset", "m", -1.0, 1.0, 0.0);
    g.pin_height = s.ScalarInRange("pin_height", "m", -1.0, 1.0, 0.0);
    g.bore = s.ScalarInRange("bore", "m", 1e-4, 1.0);
    parts.reciprocating_mass = s.ScalarInRange("reciprocating_mass", "kg", 0.0, 100.0);
    if (!(g.rod_length > g.eccentricity + std::abs(g.pin_offset)))
      s.Fail("rod_length", "a rod longer than the crank radius plus the pin offset (L > e + |delta| = " +
                               std::to_string((g.eccentricity + std::abs(g.pin_offset)) * 1e3) + " mm)");
  }
  // Effect [crank_unbalance]: an extra static unbalance m e at angle `phase`
  // from the crank pin, rigidly on the crank. It is a mass redistribution
  // within the crank assembly (m_c and the inertia about the CG unchanged):
  // the unbalance vectors add, u e^{i beta} = u_c e^{i beta_c} + m e e^{i phase},
  // so the crank CG moves by (m e / m_c) towards `phase` and the mass matrix,
  // the bias terms, gravity and the energy stay exact (model.md section 2).
  if (auto u = root.OptionalTable("crank_unbalance")) {
    if (u->Bool("enabled", true)) {
      const double me = u->ScalarInRange("mass_radius", "kg m", 0.0, 1.0);
      const double phase = u->Scalar("phase", "rad", 0.0);
      CrankPart& k = parts.crank;
      const double x = k.unbalance * std::cos(k.unbalance_angle) + me * std::cos(phase);
      const double y = k.unbalance * std::sin(k.unbalance_angle) + me * std::sin(phase);
      const double total = std::hypot(x, y);
      if (total > 0.0) {
        k.unbalance = total;
        k.unbalance_angle = std::atan2(y, x);
      }
      if (k.unbalance / k.mass > 0.1)
        u->Fail("mass_radius", "a resultant crank CG offset (unbalance / crank mass) below 100 mm");
      u->CheckAllKeysUsed();
    }
  }
  return parts;
}

// Declaration of the [crank_unbalance] effect read in ReadParts (sprung/effect_form.h).
std::string AdaptCrankUnbalance(const CaseFile& base, EffectForm&) {
  return effect_form::Enabled(base, "crank_unbalance")
             ? "crank_unbalance left out: already on in the case"
             : "";
}

std::vector<CaseAssignment> AssignCrankUnbalance(const CaseFile&, std::span<const double> x,
                                                 bool display) {
  const double me = std::hypot(x[0], x[1]), phase = std::atan2(x[1], x[0]);
  if (display)
    return {{"crank_unbalance.mass_radius", effect_form::QuotedQuantity(me, "g mm", 4)},
            {"crank_unbalance.phase", effect_form::QuotedQuantity(phase, "deg", 4)}};
  return {{"crank_unbalance.mass_radius", effect_form::QuotedQuantity(me, "kg m")},
          {"crank_unbalance.phase", effect_form::Quoted(effect_form::Quantity(phase, "1", 12) + " rad")}};
}

EffectDeclaration DeclareCrankUnbalance() {
  EffectDeclaration d;
  d.section = "crank_unbalance";
  d.models =
      "effect: extra static unbalance m e on the crank at angle phase from the pin (a mass "
      "redistribution: the crank CG moves by m e / m_c)";
  d.keys = {{"mass_radius", "kg m", "", "\"150 g mm\"", "static unbalance m e"},
            {"phase", "rad", "\"0 rad\"", "\"60 deg\"", "angle from the crank pin"}};
  EffectForm f;
  f.name = "crank_unbalance";
  f.description =
      "extra static unbalance m e on the crank at angle phase from the pin; fitted as m e cos, m "
      "e sin";
  f.order = 80;
  // A balancing error of a household crank: below 500 g mm (a 5 g mass at 10 cm).
  f.parameters = {{"me_cos", "kg m", 0, -1e-3, 1e-3, -5e-4, 5e-4, "crank balancing, |m e| <= 500 g mm"},
                  {"me_sin", "kg m", 0, -1e-3, 1e-3, -5e-4, 5e-4, "crank balancing, |m e| <= 500 g mm"}};
  f.polar = true;
  f.pair = {"mass_radius", "g mm", 5e-4, "m e above 500 g mm"};
  f.adapt = &AdaptCrankUnbalance;
  f.assign = &AssignCrankUnbalance;
  d.forms = {f};
  return d;
}

}  // namespace

const std::vector<EffectDeclaration>& CoreEffectDeclarations() {
  static const std::vector<EffectDeclaration> declarations = {DeclareCrankUnbalance()};
  return declarations;
}

std::filesystem::path ResolveCasePath(const std::filesystem::path& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    const auto p = path / "case.toml";
    if (!std::filesystem::exists(p))
      throw InputError("case folder '" + path.string() + "' has no case.toml");
    return p;
  }
  if (!std::filesystem::exists(path, ec))
    throw InputError("case '" + path.string() + "' does not exist");
  return path;
}

// What a recorded build (ModelTemplate) keeps: for each element, its registry
// entry and table index and the values its factory read; the values the rest
// of the build read (parts, settings, responses, which elements exist).
struct ModelBuildRecord {
  struct Element {
    std::size_t entry = 0;  // index in ElementRegistry::Builtin().entries()
    int index = 0;          // table index within the section
    std::vector<const void*> reads;
    std::optional<CaseNode> node;  // the table its factory was given
    CaseReadTape tape;             // the factory's reads, with their results
  };
  std::vector<Element> elements;  // in model order
  std::vector<const void*> core;
};

namespace {

// BuildModel, recording what was read where when `record` is given (the
// recording switches the document's read log around every element factory).
std::shared_ptr<const Model> BuildModelRecorded(const CaseFile& file, CaseSolverSettings* solver,
                                                ModelBuildRecord* record) {
  if (record) file.RecordReads(&record->core);
  const CaseNode root = file.Root();
  std::string name = file.path().parent_path().filename().string();
  if (name.empty()) name = file.path().stem().string();
  if (auto c = root.OptionalTable("case")) {
    name = c->String("name", name);
    c->String("description", "");
    c->CheckAllKeysUsed();
  }
  Parts parts = ReadParts(root);

  SimulationSettings sim;
  if (auto s = root.OptionalTable("simulation")) {
    sim.t_end = s->ScalarInRange("t_end", "s", 1e-3, 1e4);
    sim.theta0 = s->Scalar("theta0", "rad", -kPi);
  } else {
    root.Fail("simulation", "a [simulation] table with t_end");
  }
  if (auto m = root.OptionalTable("motor")) {
    sim.t_on = m->ScalarInRange("t_on", "s", 0.0, sim.t_end, 0.0);
    sim.t_off = m->ScalarInRange("t_off", "s", 0.0, 1e4, sim.t_end);
    if (sim.t_off <= sim.t_on) m->Fail("t_off", "t_off > t_on");
  } else {
    sim.t_on = 0.0;
    sim.t_off = sim.t_end;
  }

  // [drive]: free crank (default) or a prescribed crank angle from a test-bench file.
  std::shared_ptr<const PrescribedDrive> drive;
  if (auto d = root.OptionalTable("drive")) {
    const std::string mode = d->Choice("mode", {"free", "prescribed"}, "free");
    if (mode == "prescribed") {
      PrescribedDriveOptions o;
      o.smoothing = d->ScalarInRange("smoothing", "s", 1e-5, 1.0, o.smoothing);
      o.t_zero = sim.t_on + d->ScalarInRange("time_offset", "s", -1e4, 1e4, 0.0);
      const std::filesystem::path path = d->Path("file");
      drive = std::make_shared<const PrescribedDrive>(PrescribedDrive::FromFile(path, o));
      sim.theta0 = drive->Eval(0.0).theta;  // the start angle is the measured one
    } else {
      // Free mode ignores the prescribed-mode keys (switching is one key).
      if (d->Has("file")) d->String("file");
      d->Scalar("smoothing", "s", 0.0);
      d->Scalar("time_offset", "s", 0.0);
    }
    d->CheckAllKeysUsed();
  }

  if (root.Has("gravity")) {
    const CaseNode g = root.Table("gravity");
    sim.gravity = g.Bool("enabled", true) ? g.Vector3("g", "m/s^2", sim.gravity)
                                          : Eigen::Vector3d::Zero().eval();
  }

  SensorSettings sensor;
  if (auto s = root.OptionalTable("sensor")) {
    sensor.point = s->Vector3("point", "m");
    sensor.highpass_hz = s->ScalarInRange("highpass", "Hz", 0.0, 1e3, 0.5);
    sensor.sample_rate_hz = s->ScalarInRange("sample_rate", "Hz", 1.0, 1e7, 5000.0);
    sensor.orientation = s->Vector3("orientation", "rad", Eigen::Vector3d::Zero());
    s->CheckAllKeysUsed();
  }

  ResponseSettings responses;
  if (auto r = root.OptionalTable("responses")) {
    responses.start_window = r->ScalarInRange("start_window", "s", 1e-3, 1e3, 0.5);
    responses.steady_window = r->ScalarInRange("steady_window", "s", 1e-3, 1e3, 0.2);
    responses.output_rate = r->ScalarInRange("output_rate", "Hz", 10.0, 1e6, 5000.0);
    for (const CaseNode& p : r->Tables("point")) {
      NamedPoint np;
      np.name = p.String("name");
      np.b = p.Vector3("position", "m");
      p.CheckAllKeysUsed();
      responses.points.push_back(np);
    }
    r->CheckAllKeysUsed();
  }
  if (root.OptionalTable("sensor")) {
    bool have = false;
    for (const auto& p : responses.points) have |= p.name == "sensor";
    if (!have) responses.points.insert(responses.points.begin(), {"sensor", sensor.point});
  }
  if (responses.steady_window > sim.t_off - sim.t_on)
    root.Fail("responses", "a steady_window shorter than the powered time t_off - t_on");

  if (solver) {
    if (auto s = root.OptionalTable("solver")) {
      solver->integrator.method = ParseIntegratorMethod(s->Choice("method", {"adams", "bdf", "dp5", "imex"}, ToString(solver->integrator.method)));
      solver->integrator.rtol = s->ScalarInRange("rtol", "1", 1e-13, 1e-2, solver->integrator.rtol);
      solver->integrator.atol_scale =
          s->ScalarInRange("atol_scale", "1", 1e-15, 1e-2, solver->integrator.atol_scale);
      solver->integrator.max_step = s->ScalarInRange("max_step", "s", 0.0, 10.0, 0.0);
      s->CheckAllKeysUsed();
    }
  } else if (auto s = root.OptionalTable("solver")) {
    s->Choice("method", {"adams", "bdf", "dp5", "imex"}, "adams");
    s->Scalar("rtol", "1", 0.0);
    s->Scalar("atol_scale", "1", 0.0);
    s->Scalar("max_step", "s", 0.0);
    s->CheckAllKeysUsed();
  }
  if (auto sl = root.OptionalTable("spring_law")) {
    static const std::set<std::string> allowed = {"axial", "lateral", "axial_damping",
                                                  "lateral_damping", "wire_diameter",
                                                  "coil_diameter"};
    for (const auto& k : sl->Keys())
      if (!allowed.count(k))
        sl->Fail(k, "one of axial, lateral, axial_damping, lateral_damping, wire_diameter, "
                    "coil_diameter (unknown key)");
  }

  // Force elements: every other top-level table must be a registered element.
  const ElementRegistry& registry = ElementRegistry::Builtin();
  std::vector<std::unique_ptr<ForceElement>> elements;
  const ElementBuildContext ctx{parts, sim, root};
  bool have_gravity = false;
  bool have_spring = false;  // an enabled [[spring]] was built: it read [spring_law]
  std::vector<std::string> keys = root.Keys();
  // Build in registry order so that element order does not depend on the file.
  for (std::size_t entry_index = 0; entry_index < registry.entries().size(); ++entry_index) {
    const auto& entry = registry.entries()[entry_index];
    if (!root.Has(entry.section)) continue;
    const std::vector<CaseNode> nodes = root.Tables(entry.section);
    const std::size_t built_before = elements.size();
    for (std::size_t i = 0; i < nodes.size(); ++i) {
      if (!nodes[i].Bool("enabled", true)) {
        continue;
      }
      if (record) {
        record->elements.push_back({entry_index, static_cast<int>(i), {}, nodes[i], {}});
        ModelBuildRecord::Element& rec = record->elements.back();
        file.RecordReads(&rec.reads);
        rec.tape.Record(
            [&] { elements.push_back(entry.factory(nodes[i], static_cast<int>(i), ctx)); });
        file.RecordReads(&record->core);
      } else {
        elements.push_back(entry.factory(nodes[i], static_cast<int>(i), ctx));
      }
    }
    if (entry.section == "gravity") have_gravity = true;
    if (entry.section == "spring" && elements.size() > built_before) have_spring = true;
  }
  for (const auto& key : keys) {
    if (kCoreSections.count(key) || registry.Find(key)) continue;
    std::string known;
    for (const auto& e : registry.entries()) known += (known.empty() ? "" : ", ") + e.section;
    root.Fail(key, "a known section (core: block, crank, slider_crank, simulation, sensor, "
                   "responses, solver, spring_law, crank_unbalance, drive; elements: " + known + ")");
  }
  if (!have_gravity) {
    // Gravity is on unless the case switches it off explicitly.
    const auto* g = registry.Find("gravity");
    const CaseFile empty = CaseFile::Parse("", file.path());
    elements.insert(elements.begin(), g->factory(empty.Root(), 0, ctx));
    // Built from nothing in the case: no read of it, never rebuilt.
    if (record)
      record->elements.insert(record->elements.begin(),
                              {static_cast<std::size_t>(g - registry.entries().data()), 0, {},
                               std::nullopt, {}});
  }
  // Unused keys anywhere under the visited tables.
  for (const char* core : {"block", "crank", "slider_crank", "simulation"})
    if (auto t = root.OptionalTable(core)) t->CheckAllKeysUsed();
  // [spring_law] is read by the springs that do not set a key themselves:
  // checked once all of them are built (a key no spring reads is refused).
  if (have_spring)
    if (auto t = root.OptionalTable("spring_law")) t->CheckAllKeysUsed();

  if (record) file.RecordReads(nullptr);
  return std::make_shared<const Model>(name, file.path(), std::move(parts), sim,
                                       std::move(responses), sensor, std::move(elements),
                                       std::move(drive));
}

}  // namespace

std::shared_ptr<const Model> BuildModel(const CaseFile& file, CaseSolverSettings* solver) {
  return BuildModelRecorded(file, solver, nullptr);
}

ModelTemplate::ModelTemplate(const CaseFile& file)
    : file_(std::make_unique<CaseFile>(file)), record_(std::make_unique<ModelBuildRecord>()) {
  try {
    model_ = BuildModelRecorded(*file_, nullptr, record_.get());
  } catch (...) {
    file_->RecordReads(nullptr);
    throw;
  }
}

ModelTemplate::~ModelTemplate() = default;

std::optional<std::vector<std::size_t>> ModelTemplate::ElementsReading(
    const std::vector<std::string>& paths, std::string* why) const {
  std::vector<const void*> ids;
  for (const auto& p : paths)
    for (const void* id : file_->ValueIds(p)) ids.push_back(id);
  std::sort(ids.begin(), ids.end());
  const auto read = [&ids](const std::vector<const void*>& reads) {
    for (const void* r : reads)
      if (std::binary_search(ids.begin(), ids.end(), r)) return true;
    return false;
  };
  if (read(record_->core)) {
    if (why) *why = "a key the model's parts, settings, responses or element list read";
    return std::nullopt;
  }
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < record_->elements.size(); ++i)
    if (read(record_->elements[i].reads)) out.push_back(i);
  return out;
}

std::shared_ptr<const Model> ModelTemplate::Rebuild(const CaseFile& file,
                                                    const std::vector<std::size_t>& elements) const {
  if (elements.empty()) return model_;
  const Model& base = *model_;
  const ElementRegistry& registry = ElementRegistry::Builtin();
  const CaseNode root = file.Root();
  const ElementBuildContext ctx{base.parts(), base.simulation(), root};
  std::vector<std::shared_ptr<const ForceElement>> out = base.elements();
  std::vector<CaseNode> nodes;  // the tables of the section of the previous element
  std::size_t nodes_entry = registry.entries().size();
  for (std::size_t i : elements) {
    SPRUNG_ASSERT(i < out.size());
    const ModelBuildRecord::Element& rec = record_->elements[i];
    const auto& entry = registry.entries()[rec.entry];
    if (rec.entry != nodes_entry) {
      nodes = root.Tables(entry.section);
      nodes_entry = rec.entry;
    }
    SPRUNG_ASSERT(static_cast<std::size_t>(rec.index) < nodes.size());
    // As BuildModel reads it before the factory (the factory's check of
    // unused keys then sees it read).
    nodes[static_cast<std::size_t>(rec.index)].Bool("enabled", true);
    out[i] = entry.factory(nodes[static_cast<std::size_t>(rec.index)], rec.index, ctx);
  }
  return base.WithElements(std::move(out));
}

std::vector<std::vector<std::size_t>> ModelTemplate::ReadsOf(
    const std::vector<std::size_t>& elements, const std::vector<std::string>& paths) const {
  std::vector<const void*> ids;
  for (const auto& p : paths)
    for (const void* id : file_->ValueIds(p)) ids.push_back(id);
  std::sort(ids.begin(), ids.end());
  std::vector<std::vector<std::size_t>> out;
  out.reserve(elements.size());
  for (std::size_t i : elements) {
    SPRUNG_ASSERT(i < record_->elements.size());
    out.push_back(record_->elements[i].tape.EntriesReading(ids));
  }
  return out;
}

std::shared_ptr<const Model> ModelTemplate::Replay(
    const CaseFile& file, const std::vector<std::size_t>& elements,
    const std::vector<std::vector<std::size_t>>& reads) const {
  SPRUNG_ASSERT(reads.size() == elements.size());
  if (elements.empty()) return model_;
  const Model& base = *model_;
  const ElementRegistry& registry = ElementRegistry::Builtin();
  // The template's own document: the recorded calls name its tables (the
  // replay reads none of it; the live calls read `file`).
  const CaseNode root = file_->Root();
  const ElementBuildContext ctx{base.parts(), base.simulation(), root};
  std::vector<std::shared_ptr<const ForceElement>> out = base.elements();
  CaseReadTape::Memo memo;  // the springs read the one [spring_law] value once
  for (std::size_t k = 0; k < elements.size(); ++k) {
    const std::size_t i = elements[k];
    SPRUNG_ASSERT(i < out.size());
    const ModelBuildRecord::Element& rec = record_->elements[i];
    if (!rec.node) return nullptr;  // built from nothing in the case (default gravity)
    std::unique_ptr<ForceElement> built;
    const auto& entry = registry.entries()[rec.entry];
    if (!rec.tape.Replay(reads[k], file, [&] { built = entry.factory(*rec.node, rec.index, ctx); },
                         &memo))
      return nullptr;
    out[i] = std::move(built);
  }
  return base.WithElements(std::move(out));
}

bool detail::PatchElement(const ForceElement& element, std::span<const ElementPatch> patches,
                          std::shared_ptr<ForceElement>& copy) {
  const std::string& type = element.type();
  if (type == "spring") return PatchSpring(element, patches, copy);
  if (type == "discharge_tube") return PatchDischargeTube(element, patches, copy);
  if (type == "motor") return PatchMotor(element, patches, copy);
  return false;
}

std::optional<ModelPatchPlan> ModelTemplate::PlanPatch(const std::vector<CaseKey>& keys,
                                                       std::string* why) const {
  ModelPatchPlan plan;
  const auto refuse = [why](const std::string& reason) -> std::optional<ModelPatchPlan> {
    if (why) *why = reason;
    return std::nullopt;
  };
  for (std::size_t j = 0; j < keys.size(); ++j) {
    const CaseKey& key = keys[j];
    if (key.kind != CaseKey::Kind::kNumber && key.kind != CaseKey::Kind::kQuantity)
      return refuse(key.address + ": not a number or quantity");
    if (!(key.rank == 0 || (key.rank == 1 && key.component < 0)))
      return refuse(key.address + ": not a scalar or a whole vector");
    const std::size_t dot = key.path.find('.');
    if (dot == std::string::npos) return refuse(key.address + ": not a key of a table");
    const std::string relative = key.path.substr(dot + 1);
    std::string reading_why;
    const auto elements = ElementsReading(key.elements, &reading_why);
    if (!elements) return refuse(key.address + ": " + reading_why);
    if (elements->empty()) return refuse(key.address + ": read by no element");
    // Each element must take the key (a dry run with the case's own value).
    double current = 0.0;
    try {
      current = CaseKeyValue(*file_, key);
    } catch (const InputError& e) {
      return refuse(key.address + ": " + e.what());
    }
    for (std::size_t i : *elements) {
      const detail::ElementPatch dry{relative, current};
      std::shared_ptr<ForceElement> dry_copy;
      if (!detail::PatchElement(*model_->elements()[i], {&dry, 1}, dry_copy))
        return refuse(key.address + ": element '" + model_->elements()[i]->name() +
                      "' takes no typed patch of " + relative);
      plan.parameters.push_back({i, relative, j});
    }
  }
  std::stable_sort(plan.parameters.begin(), plan.parameters.end(),
                   [](const auto& a, const auto& b) { return a.element < b.element; });
  return plan;
}

PatchedModel::PatchedModel() = default;
PatchedModel::~PatchedModel() = default;

std::shared_ptr<const Model> ModelTemplate::Patch(const ModelPatchPlan& plan,
                                                  std::span<const double> values_si) const {
  if (plan.parameters.empty()) return model_;
  PatchedModel run;
  if (!PatchInto(plan, values_si, run)) return nullptr;
  return run.model_;
}

const Model* ModelTemplate::PatchInto(const ModelPatchPlan& plan, std::span<const double> values_si,
                                      PatchedModel& run) const {
  if (plan.parameters.empty()) return model_.get();
  const Model& base = *model_;
  // run's copies serve this plan when they are of this template's model's
  // elements in the plan's order (one per run of equal `element`s).
  bool reuse = run.base_ == model_ && run.model_ != nullptr;
  std::size_t groups = 0;
  for (std::size_t k = 0; k < plan.parameters.size() && reuse; ++groups) {
    const std::size_t e = plan.parameters[k].element;
    reuse = groups < run.elements_.size() && run.elements_[groups] == e;
    while (k < plan.parameters.size() && plan.parameters[k].element == e) ++k;
  }
  reuse = reuse && groups == run.elements_.size();
  if (!reuse) {
    run.base_ = model_;
    run.elements_.clear();
    run.copies_.clear();
    run.model_.reset();
  }
  // The patches of one element (a few: no allocation up to 16).
  std::array<detail::ElementPatch, 16> buffer;
  std::vector<detail::ElementPatch> more;
  for (std::size_t k = 0, g = 0; k < plan.parameters.size(); ++g) {
    const std::size_t e = plan.parameters[k].element;
    std::size_t n = 0;
    more.clear();
    for (; k < plan.parameters.size() && plan.parameters[k].element == e; ++k) {
      const ModelPatchPlan::Parameter& p = plan.parameters[k];
      SPRUNG_ASSERT(p.value < values_si.size() && e < base.elements().size());
      const detail::ElementPatch patch{p.key, values_si[p.value]};
      if (n < buffer.size()) buffer[n] = patch;
      else more.push_back(patch);
      ++n;
    }
    std::span<const detail::ElementPatch> patches(buffer.data(), std::min(n, buffer.size()));
    if (n > buffer.size()) {
      more.insert(more.begin(), buffer.begin(), buffer.end());
      patches = more;
    }
    if (!reuse) {
      run.elements_.push_back(e);
      run.copies_.emplace_back();
    }
    if (!detail::PatchElement(*base.elements()[e], patches, run.copies_[g])) return nullptr;
  }
  if (!reuse) {
    std::vector<std::shared_ptr<const ForceElement>> out = base.elements();
    for (std::size_t g = 0; g < run.elements_.size(); ++g) out[run.elements_[g]] = run.copies_[g];
    run.model_ = base.WithElements(std::move(out));
  }
  return run.model_.get();
}

std::shared_ptr<const Model> LoadModel(const std::filesystem::path& path,
                                       CaseSolverSettings* solver) {
  const CaseFile file = CaseFile::Load(ResolveCasePath(path));
  return BuildModel(file, solver);
}

}  // namespace sprung
