// Effects declared next to their physics (sprung/effect_form.h) and the
// listing of `sprung effects` generated from them (issue 17, issue 18): every
// registered element has a declaration and appears in the listing, every
// TOML snippet the listing prints loads as a case (its keys are real keys of
// the section), and every declared fit form is a candidate of the library.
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

std::string Read(const std::filesystem::path& p) {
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
  ASSERT_GE(entries.size(), 12u);
  const auto engine = EngineEffectDeclarations();
  for (const auto& e : entries) {
    const auto it = std::find_if(engine.begin(), engine.end(),
                                 [&](const EffectDeclaration* d) { return d->section == e.section; });
    ASSERT_NE(it, engine.end()) << e.section;
    const EffectDeclaration& d = **it;
    EXPECT_EQ(e.description, d.models);
    EXPECT_FALSE(d.keys.empty()) << e.section;
    const std::string header = (d.array ? "[[" + e.section + "]]" : "[" + e.section + "]") + ": ";
    EXPECT_NE(listing.find("\n" + header + d.models), std::string::npos) << e.section;
    for (const auto& k : d.keys)
      EXPECT_NE(listing.find("  " + k.name + " ("), std::string::npos) << e.section << "." << k.name;
  }
  // The measurement-side and case-loader effects too.
  EXPECT_NE(listing.find("\n[sensor]: "), std::string::npos);
  EXPECT_NE(listing.find("\n[crank_unbalance]: "), std::string::npos);
  // The lines to switch an effect on, from its keys' examples.
  EXPECT_NE(listing.find("    [oil_damping]\n    point = \"[8, 0, -45] mm\"\n    c = \"15 N s/m\"\n"),
            std::string::npos)
      << listing;
}

TEST(EffectDeclarations, EverySnippetLoadsAsACase) {
  const std::string base = Read(kHousehold);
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
  EXPECT_LT(at("bearing_friction"), at("motor_pulsation"));
  EXPECT_LT(at("sensor_orientation"), at("placebo_force_y"));
}

}  // namespace
}  // namespace sprung::validate
