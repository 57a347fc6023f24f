// Effects declared next to their physics (sprung/effect_form.h) and the
// listing of `sprung effects` generated from them (issue 17, issue 18): every
// registered element has a declaration and appears in the listing, every
// TOML snippet the listing prints loads as a case (its keys are real keys of
// the section), every declared fit form is a candidate of the library, and
// the worked-example effect [friction_ripple] is a candidate whose snippet
// switches it on.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include "sprung/case_file.h"
#include "sprung/case_loader.h"
#include "sprung/effect_form.h"
#include "sprung/force_element.h"
#include "sprung/model.h"
#include "sprung/validate/candidates.h"

namespace sprung::validate {
namespace {

const std::filesystem::path kHousehold =
    std::filesystem::path(SPRUNG_SOURCE_DIR) / "cases/household-r600a/case.toml";

std::string ReadText(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The case text without the (single-table) section `name` and its subtables.
std::string WithoutSection(const std::string& text, const std::string& name) {
  std::istringstream in(text);
  std::string out, line;
  bool skip = false;
  while (std::getline(in, line)) {
    if (!line.empty() && line[0] == '[') {
      const std::string h = line.substr(0, line.find(']') + 1);
      skip = h == "[" + name + "]" || h.rfind("[" + name + ".", 0) == 0;
    }
    if (!skip) out += line + "\n";
  }
  return out;
}

TEST(EffectDeclarations, EveryRegisteredElementIsDeclaredAndListed) {
  const std::string listing = FormatEffectListing(nullptr);
  const auto& entries = ElementRegistry::Builtin().entries();
  ASSERT_GE(entries.size(), 13u);
  const auto engine = EngineEffectDeclarations();
  for (const auto& e : entries) {
    const auto it = std::find_if(engine.begin(), engine.end(),
                                 [&](const EffectDeclaration* d) { return d->section == e.section; });
    ASSERT_NE(it, engine.end()) << e.section;
    const EffectDeclaration& d = **it;
    EXPECT_EQ(e.description, d.models);
    EXPECT_FALSE(d.keys.empty()) << e.section;
    EXPECT_NE(listing.find("\n" + e.section + ": " + d.models), std::string::npos) << e.section;
    for (const auto& k : d.keys)
      EXPECT_NE(listing.find("  " + k.name + " ("), std::string::npos) << e.section << "." << k.name;
  }
  // The measurement-side and case-loader effects too.
  EXPECT_NE(listing.find("\nsensor: "), std::string::npos);
  EXPECT_NE(listing.find("\ncrank_unbalance: "), std::string::npos);
  // The lines to switch an effect on, from its keys' examples.
  EXPECT_NE(listing.find("    [friction_ripple]\n    torque_amplitude = \"0.02 N m\"\n    phase = "
                         "\"45 deg\"\n"),
            std::string::npos)
      << listing;
}

TEST(EffectDeclarations, EverySnippetLoadsAsACase) {
  const std::string base = ReadText(kHousehold);
  for (const EffectDeclaration* d : EffectDeclarations()) {
    const std::string snippet = EffectSnippet(*d);
    // The effect's section from the snippet replaces the case's own (an array
    // of tables gets one more element).
    const std::string text = (d->array ? base : WithoutSection(base, d->section)) + "\n" + snippet;
    std::shared_ptr<const Model> model;
    try {
      model = BuildModel(CaseFile::Parse(text, kHousehold));
    } catch (const std::exception& e) {
      ADD_FAILURE() << d->section << ": " << e.what() << "\nsnippet:\n" << snippet;
      continue;
    }
    // An element's snippet switches the element on.
    if (ElementRegistry::Builtin().Find(d->section)) {
      bool found = false;
      for (const auto& el : model->elements()) found = found || el->type() == d->section;
      EXPECT_TRUE(found) << d->section;
    }
  }
}

TEST(EffectDeclarations, EveryFormIsACandidateOfTheLibrary) {
  const CaseFile base = CaseFile::Load(std::filesystem::path(SPRUNG_SOURCE_DIR) /
                                       "tests/data/validate/hidden/case.toml");
  std::vector<std::string> notes;
  const auto lib = BuiltinCandidates(base, &notes);
  std::set<std::string> names;
  for (const auto& c : lib) names.insert(c.name);
  std::set<std::string> declared;
  for (const EffectDeclaration* d : EffectDeclarations())
    for (const auto& f : d->forms) {
      EXPECT_TRUE(declared.insert(f.name).second) << "two forms named " << f.name;
      EXPECT_TRUE(names.count(f.name)) << f.name << " (the hidden case leaves nothing out)";
    }
  EXPECT_EQ(names.size(), declared.size());
  // Library order follows EffectForm::order.
  const auto at = [&](const std::string& n) {
    return std::find_if(lib.begin(), lib.end(), [&](const Candidate& c) { return c.name == n; }) -
           lib.begin();
  };
  EXPECT_LT(at("tube_stiffness"), at("bearing_friction"));
  EXPECT_LT(at("bearing_friction"), at("friction_ripple"));
  EXPECT_LT(at("friction_ripple"), at("motor_pulsation"));
  EXPECT_LT(at("sensor_orientation"), at("placebo_force_y"));
}

TEST(EffectDeclarations, FrictionRippleCandidateSwitchesTheEffectOn) {
  const CaseFile base = CaseFile::Load(std::filesystem::path(SPRUNG_SOURCE_DIR) /
                                       "tests/data/validate/hidden/case.toml");
  const auto lib = SelectCandidates(BuiltinCandidates(base, nullptr), {"friction_ripple"});
  ASSERT_EQ(lib.size(), 1u);
  const Candidate& c = lib[0];
  ASSERT_EQ(c.parameters.size(), 2u);
  // (T_2 cos, T_2 sin) = 0.02 N m at 45 degrees.
  const double t = 0.02 / std::sqrt(2.0);
  CaseFile f = base;
  c.apply(f, {t, t});
  const auto model = BuildModel(f);
  const ForceElement* e = model->FindElementByType("friction_ripple");
  ASSERT_NE(e, nullptr);
  EXPECT_NE(e->Describe().find("T_2 = 0.02 N m"), std::string::npos) << e->Describe();
  EXPECT_NE(e->Describe().find("phase 45 deg"), std::string::npos) << e->Describe();
  EXPECT_EQ(c.snippet({t, t}),
            "[friction_ripple]\ntorque_amplitude = \"0.02 N m\"\nphase = \"45 deg\"\n");
  ASSERT_TRUE(c.derived);
  EXPECT_EQ(c.derived({t, t})[0].second, "0.02 N m");
  EXPECT_EQ(CheckPlausibility(c, {t, t}), "");
  EXPECT_NE(CheckPlausibility(c, {0.035, 0.035}), "");  // |T_2| = 0.049 N m > 0.04 N m
}

// One spring's own lateral law (session 9: the scorecard's
// spring_lateral(one spring) class was right 0 of 5 with only the all-spring
// form): spring 2 takes k, the others keep the [spring_law] law. The engine
// refused this case before (spring 1 checked [spring_law] for unused keys
// before spring 2 had its own law read) - every form is built by
// CandidateLibrary.EveryCandidateWritesACaseTheEngineAccepts too.
TEST(EffectDeclarations, OneSpringLateralFormChangesThatSpringOnly) {
  const CaseFile base = CaseFile::Load(std::filesystem::path(SPRUNG_SOURCE_DIR) /
                                       "tests/data/validate/hidden/case.toml");
  const auto lib =
      SelectCandidates(BuiltinCandidates(base, nullptr), {"spring_lateral_stiffness_spring2"});
  ASSERT_EQ(lib.size(), 1u);
  const Candidate& c = lib[0];
  EXPECT_EQ(c.group, "spring_lateral_stiffness");
  EXPECT_TRUE(c.refit);
  EXPECT_DOUBLE_EQ(c.parameters[0].start, 3500.0);  // the spring's current lateral k, N/m
  for (int first : {0, 1}) {  // spring 2 alone, or with spring 1 (its form applied on top)
    CaseFile f = base;
    if (first) SelectCandidates(BuiltinCandidates(base, nullptr),
                                {"spring_lateral_stiffness_spring1"})[0].apply(f, {4000.0});
    c.apply(f, {5200.0});
    const auto model = BuildModel(f);
    int springs = 0;
    for (const auto& e : model->elements()) {
      const std::string d = e->Describe();
      if (d.rfind("spring '", 0) != 0) continue;
      const bool own = springs == 1 || (first && springs == 0);
      const std::string k = springs == 1 ? "5200" : springs == 0 && first ? "4000" : "3500";
      EXPECT_NE(d.find("lateral linear k = " + k), std::string::npos) << own << ": " << d;
      ++springs;
    }
    EXPECT_EQ(springs, 4);
  }
  EXPECT_NE(c.snippet({5200.0}).find("# in [[spring]] number 2"), std::string::npos)
      << c.snippet({5200.0});
  EXPECT_NE(c.snippet({5200.0}).find("lateral = { type = \"linear\", k = \"5200 N/m\" }"),
            std::string::npos)
      << c.snippet({5200.0});
}

}  // namespace
}  // namespace sprung::validate
