// CaseStudy::PlanBuild / BuildWith(plan, values) (study.h) over
// ModelTemplate (case_loader.h): a DoE run's model derived from the study's
// base model by rebuilding only the force elements its factors feed equals
// the model BuildModel makes from the same document, down to the last bit of
// every response, for each factor kind of the household sweep
// (cases/household-r600a/factors.csv: a [spring_law] law key shared by the
// four springs, a vector quantity set as one value, a plain number); the
// elements no factor touches are shared; a key that feeds the parts,
// settings or element list rebuilds the whole model.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <string>
#include <vector>

#include "sprung/case_loader.h"
#include "sprung/doe/factors.h"
#include "sprung/doe/runner.h"
#include "sprung/doe/samplers.h"
#include "sprung/errors.h"
#include "sprung/study/study.h"
#include "sprung/study/sweep_design.h"

namespace sprung::study {
namespace {

namespace fs = std::filesystem;

const CaseStudy& HouseholdStudy() {
  static const CaseStudy s(fs::path(SPRUNG_SOURCE_DIR) / "cases/household-r600a", false);
  return s;
}

// The model of the old path: copy of the case, keys set, BuildModel.
std::shared_ptr<const Model> FullRebuild(const CaseStudy& study, const std::vector<KeyValue>& kv) {
  CaseFile copy = study.base();
  for (const auto& v : kv) ApplyKeyValue(copy, v);
  return BuildModel(copy);
}

std::vector<std::string> Keys(const std::vector<KeyValue>& kv) {
  std::vector<std::string> keys;
  for (const auto& v : kv) keys.push_back(v.key);
  return keys;
}

std::set<std::string> ElementNames(const Model& m, const std::vector<std::size_t>& idx) {
  std::set<std::string> names;
  for (std::size_t i : idx) names.insert(m.elements()[i]->name());
  return names;
}

// Simulates both models and requires every response to be the same double
// bit for bit; returns the patched run's responses.
std::vector<double> ExpectSameResponses(const CaseStudy& study, const Model& patched,
                                        const Model& full) {
  const SimulationResult a = Simulate(patched, study.options());
  const SimulationResult b = Simulate(full, study.options());
  EXPECT_TRUE(a.ok) << a.message;
  EXPECT_TRUE(b.ok) << b.message;
  EXPECT_EQ(a.rhs_evals_total, b.rhs_evals_total);
  std::vector<double> values;
  EXPECT_EQ(a.responses.size(), b.responses.size());
  for (std::size_t i = 0; i < a.responses.size() && i < b.responses.size(); ++i) {
    EXPECT_EQ(a.responses[i].name, b.responses[i].name);
    EXPECT_EQ(std::bit_cast<std::uint64_t>(a.responses[i].value),
              std::bit_cast<std::uint64_t>(b.responses[i].value))
        << a.responses[i].name << ": " << a.responses[i].value << " vs " << b.responses[i].value;
    values.push_back(a.responses[i].value);
  }
  return values;
}

struct FactorCase {
  KeyValue kv;
  std::set<std::string> rebuilt;  // names of the elements the key feeds
};

TEST(BuildPlan, PatchedModelEqualsRebuiltForEachHouseholdFactorKind) {
  const CaseStudy& study = HouseholdStudy();
  const std::set<std::string> springs = {"spring1", "spring2", "spring3", "spring4"};
  const std::vector<FactorCase> cases = {
      {{"spring_law.axial.k", 6.1, "N/mm", ""}, springs},
      {{"spring_law.lateral.k", 2.7, "N/mm", ""}, springs},
      {{"discharge_tube.k_translational", 2.05, "N/mm", ""}, {"discharge_tube"}},
      {{"motor.torque_scale", 0.85, "", ""}, {"motor"}},
  };
  std::vector<double> base;
  for (const auto& r : study.baseline().responses) base.push_back(r.value);
  for (const FactorCase& c : cases) {
    SCOPED_TRACE(c.kv.key);
    const BuildPlan plan = study.PlanBuild({c.kv.key});
    ASSERT_FALSE(plan.rebuild_all) << plan.why;
    const auto patched = study.BuildWith(plan, {c.kv});
    const auto full = FullRebuild(study, {c.kv});
    EXPECT_EQ(ElementNames(*patched, plan.elements), c.rebuilt);
    ASSERT_EQ(patched->elements().size(), full->elements().size());
    for (std::size_t i = 0; i < full->elements().size(); ++i) {
      EXPECT_EQ(patched->elements()[i]->name(), full->elements()[i]->name());
      EXPECT_EQ(patched->elements()[i]->Describe(), full->elements()[i]->Describe());
    }
    // The value reached the simulation (a test that can fail): the
    // responses moved away from the base case's.
    const std::vector<double> v = ExpectSameResponses(study, *patched, *full);
    EXPECT_NE(v, base);
    // The elements no factor feeds are the base model's, shared.
    const auto again = study.BuildWith(plan, {c.kv});
    for (std::size_t i = 0; i < again->elements().size(); ++i) {
      const bool rebuilt = c.rebuilt.count(again->elements()[i]->name()) > 0;
      EXPECT_EQ(again->elements()[i].get() == patched->elements()[i].get(), !rebuilt)
          << again->elements()[i]->name();
    }
  }
}

TEST(BuildPlan, AllFourFactorsOfTheSweepAtOnce) {
  const CaseStudy& study = HouseholdStudy();
  const auto point = [](double ka, double kl, double kt, double ts) {
    return std::vector<KeyValue>{{"spring_law.axial.k", ka, "N/mm", ""},
                                 {"spring_law.lateral.k", kl, "N/mm", ""},
                                 {"discharge_tube.k_translational", kt, "N/mm", ""},
                                 {"motor.torque_scale", ts, "", ""}};
  };
  const std::vector<KeyValue> a = point(3.9, 4.3, 0.95, 1.17), b = point(6.4, 2.6, 2.1, 0.83);
  const BuildPlan plan = study.PlanBuild(Keys(a));
  ASSERT_FALSE(plan.rebuild_all) << plan.why;
  EXPECT_EQ(plan.elements.size(), 6u);
  // Run after run on the plan's reused working copy: each run's model is
  // that of its own values only.
  std::vector<std::vector<double>> seen;
  for (const auto* kv : {&a, &b, &a}) {
    seen.push_back(ExpectSameResponses(study, *study.BuildWith(plan, *kv), *FullRebuild(study, *kv)));
  }
  EXPECT_NE(seen[0], seen[1]);
  EXPECT_EQ(seen[0], seen[2]);
  // The plain BuildWith(values) takes the same path, on a fresh copy.
  const auto f1 = study.BuildWith(b), f2 = study.BuildWith(b);
  ExpectSameResponses(study, *f1, *FullRebuild(study, b));
  for (std::size_t i = 0; i < f1->elements().size(); ++i) {
    const bool rebuilt =
        std::find(plan.elements.begin(), plan.elements.end(), i) != plan.elements.end();
    EXPECT_EQ(f1->elements()[i].get() == f2->elements()[i].get(), !rebuilt)
        << f1->elements()[i]->name();
  }
}

// The factories replayed on the template's recorded reads (CaseReadTape),
// only the factors' values read from the run's document, give the model the
// document gives; a value that takes the factory down another branch stops
// the replay (nullptr) and the plan still gives the full build's model.
TEST(BuildPlan, ReplayedFactoriesGiveTheRebuiltModel) {
  const CaseStudy& study = HouseholdStudy();
  const std::vector<KeyValue> kv = {{"spring_law.axial.k", 6.3, "N/mm", ""},
                                    {"spring_law.lateral.k", 2.9, "N/mm", ""},
                                    {"discharge_tube.k_translational", 1.7, "N/mm", ""},
                                    {"motor.torque_scale", 1.13, "", ""}};
  const BuildPlan plan = study.PlanBuild(Keys(kv));
  ASSERT_FALSE(plan.rebuild_all) << plan.why;
  ASSERT_EQ(plan.reads.size(), plan.elements.size());
  // The reads of the factors' values: each spring the two laws' k, the tube
  // its stiffness three times (Has, IsList, Vector3), the motor its scale.
  for (std::size_t k = 0; k < plan.reads.size(); ++k) {
    const std::string& name = study.model_template().model()->elements()[plan.elements[k]]->name();
    const std::size_t expected = name.rfind("spring", 0) == 0 ? 2u : name == "discharge_tube" ? 3u : 1u;
    EXPECT_EQ(plan.reads[k].size(), expected) << name;
  }
  CaseFile doc = study.base();
  for (std::size_t i = 0; i < kv.size(); ++i) SetCaseKey(doc, plan.keys[i], kv[i].value, kv[i].unit);
  const auto replayed = study.model_template().Replay(doc, plan.elements, plan.reads);
  ASSERT_NE(replayed, nullptr);
  const auto full = FullRebuild(study, kv);
  for (std::size_t i = 0; i < full->elements().size(); ++i)
    EXPECT_EQ(replayed->elements()[i]->Describe(), full->elements()[i]->Describe());
  std::vector<double> base;
  for (const auto& r : study.baseline().responses) base.push_back(r.value);
  EXPECT_NE(ExpectSameResponses(study, *replayed, *full), base);

  // Another branch: an exponential axial law reads k0, kB, xB, not k.
  const BuildPlan law = study.PlanBuild({"spring_law.axial.type"});
  ASSERT_FALSE(law.rebuild_all) << law.why;
  CaseFile expo = study.base();
  expo.Set("spring_law.axial", "{ type = \"exponential\", k0 = \"5 N/mm\", kB = \"9 N/mm\", xB = \"5 mm\" }");
  EXPECT_EQ(study.model_template().Replay(expo, law.elements, law.reads), nullptr);
  const KeyValue level{"spring_law.axial.type", 0.0, "", "table"};
  EXPECT_THROW(study.BuildWith(law, {level}), InputError);  // as the full build: no file key
}

// The sweep's rows (study::SweepEvaluator: the plan's typed patch)
// are those of full rebuilds (a copy of the case, the keys set, BuildModel)
// byte for byte, on 1 and 2 threads.
TEST(BuildPlan, SweepTableEqualsFullRebuildsOnOneAndTwoThreads) {
  const CaseStudy& study = HouseholdStudy();
  const fs::path dir = fs::path(::testing::TempDir()) / "sprung_build_plan_sweep";
  fs::remove_all(dir);
  const std::vector<doe::Factor> factors =
      doe::ReadFactorSheet(fs::path(SPRUNG_SOURCE_DIR) / "cases/household-r600a/factors.csv");
  doe::LhsOptions lo;
  lo.runs = 4;
  lo.dims = factors.size();
  lo.seed = 7;
  lo.criterion = doe::LhsOptions::Criterion::kRandom;
  const doe::ValueDesign design = doe::MapDesign(factors, doe::LatinHypercube(lo));
  const doe::EvaluateFn full = [&](std::size_t, const std::vector<doe::FactorValue>& values) {
    const SimulationResult r = Simulate(*FullRebuild(study, ToKeyValues(design, values)), study.options());
    doe::RunResult rr;
    rr.status = r.ok ? "ok" : "failed";
    rr.message = r.message;
    rr.responses = study.ResponseValues(r);
    return rr;
  };
  const auto table = [&](const doe::EvaluateFn& evaluate, std::size_t threads, const std::string& name) {
    doe::RunnerOptions o;
    o.table_path = dir / (name + ".csv");
    o.response_names = study.response_names();
    o.threads = threads;
    o.sync = false;
    o.progress_to_stderr = false;
    const doe::RunSummary s = doe::RunSweep(design, evaluate, o);
    EXPECT_EQ(s.ok, design.size());
    std::ifstream in(s.table_path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  const std::string reference = table(full, 1, "full");
  // The sweep's runs take the typed patch (a test of it, not of the document path).
  ASSERT_TRUE(study.PlanBuild(design.keys, design.units).patch);
  const doe::EvaluateFn sweep = SweepEvaluator(study, design);
  EXPECT_EQ(table(sweep, 1, "sweep1"), reference);
  EXPECT_EQ(table(sweep, 2, "sweep2"), reference);
  fs::remove_all(dir);
}

// The typed patch (BuildPlan::patch, ModelTemplate::Patch): the factors'
// values set straight into copies of the elements they feed give the model
// the document gives (the elements describe themselves alike, every
// response bit for bit, the same right-hand sides), for each kind of key
// the patchable elements take; the other elements are the base model's.
TEST(BuildPlan, TypedPatchGivesTheRebuiltModel) {
  const CaseStudy& study = HouseholdStudy();
  const std::vector<FactorCase> cases = {
      {{"spring_law.axial.k", 6.1, "N/mm", ""}, {"spring1", "spring2", "spring3", "spring4"}},
      {{"spring_law.lateral.k", 2.7, "N/mm", ""}, {"spring1", "spring2", "spring3", "spring4"}},
      {{"spring_law.axial_damping", 11.0, "N s/m", ""}, {"spring1", "spring2", "spring3", "spring4"}},
      {{"spring[1].installed_compression", 0.4, "mm", ""}, {"spring2"}},
      {{"discharge_tube.k_translational", 2.05, "N/mm", ""}, {"discharge_tube"}},
      {{"discharge_tube.c_translational", 3.0, "N s/m", ""}, {"discharge_tube"}},
      {{"motor.torque_scale", 0.85, "", ""}, {"motor"}},
  };
  std::vector<double> base;
  for (const auto& r : study.baseline().responses) base.push_back(r.value);
  const Model& templ = *study.model_template().model();
  for (const FactorCase& c : cases) {
    SCOPED_TRACE(c.kv.key);
    const BuildPlan plan = study.PlanBuild({c.kv.key}, {c.kv.unit});
    ASSERT_TRUE(plan.patch) << plan.patch_why;
    std::set<std::string> patched_names;
    for (const auto& p : plan.patch->parameters) patched_names.insert(templ.elements()[p.element]->name());
    EXPECT_EQ(patched_names, c.rebuilt);
    const double value = c.kv.value;
    const auto patched = study.PatchWith(plan, {&value, 1});
    ASSERT_NE(patched, nullptr);
    const auto full = FullRebuild(study, {c.kv});
    ASSERT_EQ(patched->elements().size(), full->elements().size());
    // The base model's parts and settings (Model::WithElements), the state
    // layout of the full build.
    EXPECT_EQ(patched->source(), full->source());
    EXPECT_EQ(&patched->source(), &templ.source());  // shared, not copied
    EXPECT_EQ(patched->name(), full->name());
    EXPECT_EQ(patched->NumStates(), full->NumStates());
    EXPECT_EQ(patched->crank_cg_cos_m(), full->crank_cg_cos_m());
    EXPECT_EQ(patched->responses().points.size(), full->responses().points.size());
    for (std::size_t i = 0; i < full->elements().size(); ++i) {
      EXPECT_EQ(patched->StateOffset(i), full->StateOffset(i));
      EXPECT_EQ(patched->elements()[i]->Describe(), full->elements()[i]->Describe());
      const bool rebuilt = c.rebuilt.count(full->elements()[i]->name()) > 0;
      EXPECT_EQ(patched->elements()[i].get() == templ.elements()[i].get(), !rebuilt)
          << full->elements()[i]->name();
      // The output channels of the full build, those of the base model's
      // element shared (ForceElement::SameIdentityAs), not declared again.
      const auto& channels = patched->elements()[i]->OutputChannels();
      const auto& full_channels = full->elements()[i]->OutputChannels();
      ASSERT_EQ(channels.size(), full_channels.size());
      for (std::size_t o = 0; o < channels.size(); ++o) {
        EXPECT_EQ(channels[o].name, full_channels[o].name);
        EXPECT_EQ(channels[o].unit, full_channels[o].unit);
        EXPECT_EQ(channels[o].role, full_channels[o].role);
      }
      EXPECT_EQ(&channels, &templ.elements()[i]->OutputChannels()) << full->elements()[i]->name();
      EXPECT_EQ(patched->elements()[i]->type(), full->elements()[i]->type());
      EXPECT_EQ(patched->elements()[i]->NumStates(), full->elements()[i]->NumStates());
    }
    EXPECT_NE(ExpectSameResponses(study, *patched, *full), base);
    // BuildWith(plan, values) in the plan's units takes the same patch.
    const auto via = study.BuildWith(plan, {c.kv});
    for (std::size_t i = 0; i < via->elements().size(); ++i)
      EXPECT_EQ(via->elements()[i]->Describe(), patched->elements()[i]->Describe());
  }
}

// A thread's run model reused run after run (CaseStudy::PatchInto): the
// values of each run set in place into the same copies (the same model
// object, no new element), giving each run the model PatchWith (a fresh
// copy) and the full rebuild give, whatever ran before it on that run model
// (another run's values, a refused run); the base model is not written.
TEST(BuildPlan, TypedPatchIntoAReusedRunModelGivesEachRunsModel) {
  const CaseStudy& study = HouseholdStudy();
  const std::vector<std::string> keys = {"spring_law.axial.k", "spring[1].installed_compression",
                                         "discharge_tube.k_translational", "motor.torque_scale"};
  const std::vector<std::string> units = {"N/mm", "mm", "N/mm", ""};
  const BuildPlan plan = study.PlanBuild(keys, units);
  ASSERT_TRUE(plan.patch) << plan.patch_why;
  const Model& templ = *study.model_template().model();
  std::vector<std::string> base_described;
  for (const auto& e : templ.elements()) base_described.push_back(e->Describe());
  const std::vector<std::vector<double>> runs = {
      {6.1, 0.4, 2.05, 0.85},  // the first run: makes the run model
      {3.7, -1.5, 0.9, 1.15},
      {6.1, 0.4, -1.0, 0.85},  // refused (negative tube stiffness)
      {6.1, 0.4, 2.05, 0.85},  // the first run's values again
  };
  PatchedModel run;
  const Model* first = nullptr;
  std::vector<std::vector<double>> responses;
  for (std::size_t r = 0; r < runs.size(); ++r) {
    SCOPED_TRACE(r);
    const Model* into = study.PatchInto(plan, runs[r], run);
    const auto fresh = study.PatchWith(plan, runs[r]);
    if (r == 2) {
      EXPECT_EQ(into, nullptr);
      EXPECT_EQ(fresh, nullptr);
      continue;
    }
    ASSERT_NE(into, nullptr);
    ASSERT_NE(fresh, nullptr);
    if (first == nullptr) first = into;
    EXPECT_EQ(into, first);  // the same run model, patched in place
    ASSERT_EQ(into->elements().size(), fresh->elements().size());
    for (std::size_t i = 0; i < into->elements().size(); ++i) {
      EXPECT_EQ(into->elements()[i]->Describe(), fresh->elements()[i]->Describe());
      EXPECT_EQ(&into->elements()[i]->OutputChannels(), &templ.elements()[i]->OutputChannels());
    }
    std::vector<KeyValue> kv;
    for (std::size_t k = 0; k < keys.size(); ++k) kv.push_back({keys[k], runs[r][k], units[k], ""});
    responses.push_back(ExpectSameResponses(study, *into, *FullRebuild(study, kv)));
  }
  ASSERT_EQ(responses.size(), 3u);
  EXPECT_NE(responses[0], responses[1]);
  EXPECT_EQ(responses[0], responses[2]);
  for (std::size_t i = 0; i < templ.elements().size(); ++i)
    EXPECT_EQ(templ.elements()[i]->Describe(), base_described[i]);
}

// What the typed patch does not take goes through the document, with its
// messages: an out-of-range value (the element refuses it, the factory's
// error follows), a key of an element without a patch, a unit other than
// the plan's.
TEST(BuildPlan, TypedPatchRefusalsGoThroughTheDocument) {
  const CaseStudy& study = HouseholdStudy();
  const BuildPlan tube = study.PlanBuild({"discharge_tube.k_translational"}, {"N/mm"});
  ASSERT_TRUE(tube.patch) << tube.patch_why;
  const double negative = -1.0;
  EXPECT_EQ(study.PatchWith(tube, {&negative, 1}), nullptr);
  EXPECT_THROW(study.BuildWith(tube, {{"discharge_tube.k_translational", -1.0, "N/mm", ""}}),
               InputError);
  const BuildPlan motor = study.PlanBuild({"motor.torque_scale"}, {""});
  ASSERT_TRUE(motor.patch) << motor.patch_why;
  const double huge = 5e3;
  EXPECT_EQ(study.PatchWith(motor, {&huge, 1}), nullptr);
  EXPECT_THROW(study.BuildWith(motor, {{"motor.torque_scale", 5e3, "", ""}}), InputError);
  const double nan = std::nan("");
  EXPECT_EQ(study.PatchWith(motor, {&nan, 1}), nullptr);
  // The gas and friction elements take no typed patch: the plan says why
  // and the runs go through the document as before.
  for (const KeyValue& kv : {KeyValue{"gas.n_ramp", 4.0, "", ""},
                             KeyValue{"friction.coulomb", 0.02, "N m", ""}}) {
    SCOPED_TRACE(kv.key);
    const BuildPlan plan = study.PlanBuild({kv.key}, {kv.unit});
    EXPECT_FALSE(plan.rebuild_all);
    EXPECT_FALSE(plan.patch);
    EXPECT_NE(plan.patch_why.find("takes no typed patch"), std::string::npos) << plan.patch_why;
    ExpectSameResponses(study, *study.BuildWith(plan, {kv}), *FullRebuild(study, {kv}));
  }
  // A value in another unit than the plan's: the document converts it.
  const KeyValue in_n_per_m{"discharge_tube.k_translational", 1800.0, "N/m", ""};
  ExpectSameResponses(study, *study.BuildWith(tube, {in_n_per_m}), *FullRebuild(study, {in_n_per_m}));
  // No units given, or a key that shapes the model: no patch.
  EXPECT_FALSE(study.PlanBuild({"motor.torque_scale"}).patch);
  EXPECT_FALSE(study.PlanBuild({"block.mass"}, {"kg"}).patch);
}

TEST(BuildPlan, KeysThatShapeTheModelRebuildItWhole) {
  const CaseStudy& study = HouseholdStudy();
  // Read by the loader itself: parts, the motor's switch-off time (into the
  // simulation settings), whether an element exists.
  for (const std::string key : {"block.mass", "motor.t_off", "discharge_tube.enabled"}) {
    SCOPED_TRACE(key);
    const BuildPlan plan = study.PlanBuild({key});
    EXPECT_TRUE(plan.rebuild_all);
    EXPECT_FALSE(plan.why.empty());
  }
  // Still the same model as before.
  const std::vector<KeyValue> kv = {{"block.mass", 4.1, "kg", ""},
                                    {"motor.torque_scale", 1.1, "", ""}};
  const BuildPlan plan = study.PlanBuild(Keys(kv));
  ASSERT_TRUE(plan.rebuild_all);
  ExpectSameResponses(study, *study.BuildWith(plan, kv), *FullRebuild(study, kv));
  // A key that does not exist fails per run, naming it, as before.
  const BuildPlan bad = study.PlanBuild({"spring_law.axial.kk"});
  EXPECT_TRUE(bad.rebuild_all);
  EXPECT_THROW(study.BuildWith(bad, {{"spring_law.axial.kk", 5.0, "N/mm", ""}}), InputError);
  // An out-of-range value on the fast path gives the full build's error.
  const BuildPlan tube = study.PlanBuild({"discharge_tube.k_translational"});
  ASSERT_FALSE(tube.rebuild_all);
  EXPECT_THROW(study.BuildWith(tube, {{"discharge_tube.k_translational", -1.0, "N/mm", ""}}),
               InputError);
}

}  // namespace
}  // namespace sprung::study
