// Bad case input is refused with a message naming the file, the key and what
// was expected (issue: case files). Nothing crashes.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <utility>
#include <vector>

#include "rig.h"
#include "sprung/errors.h"

namespace sprung {
namespace {

using ::testing::HasSubstr;

std::string HouseholdText() {
  std::ifstream in(test::HouseholdCase());
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  const auto pos = s.find(from);
  EXPECT_NE(pos, std::string::npos) << "test setup: '" << from << "' not in the case";
  if (pos != std::string::npos) s.replace(pos, from.size(), to);
  return s;
}

// Builds the household case from modified text; returns the error message.
std::string ErrorOf(const std::string& text) {
  const std::filesystem::path dir = std::filesystem::path(test::HouseholdCase()).parent_path();
  try {
    const CaseFile f = CaseFile::Parse(text, dir / "bad_case.toml");
    BuildModel(f);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(CaseErrors, TheReferenceCaseLoads) {
  EXPECT_EQ(ErrorOf(HouseholdText()), "");
}

TEST(CaseErrors, UnknownKeyIsNamedWithASuggestion) {
  const std::string msg = ErrorOf(Replace(HouseholdText(), "mass = \"3.8 kg\"", "mas = \"3.8 kg\""));
  EXPECT_THAT(msg, HasSubstr("bad_case.toml"));
  EXPECT_THAT(msg, HasSubstr("mas"));
  EXPECT_THAT(msg, HasSubstr("'mass'"));                     // the key it expected
  EXPECT_THAT(msg, ::testing::ContainsRegex("toml:[0-9]+:"));  // and the line
}

TEST(CaseErrors, UnknownSectionIsNamed) {
  const std::string msg = ErrorOf(HouseholdText() + "\n[sprngs]\nk = \"1 N/m\"\n");
  EXPECT_THAT(msg, HasSubstr("sprngs"));
  EXPECT_THAT(msg, HasSubstr("bad_case.toml"));
}

TEST(CaseErrors, MissingKeyIsNamed) {
  const std::string msg = ErrorOf(Replace(HouseholdText(), "rod_length = \"35 mm\"\n", ""));
  EXPECT_THAT(msg, HasSubstr("rod_length"));
}

TEST(CaseErrors, WrongUnitIsNamedWithTheExpectedDimension) {
  const std::string msg =
      ErrorOf(Replace(HouseholdText(), "k = \"5000 N/m\"", "k = \"5000 N\""));
  EXPECT_THAT(msg, HasSubstr("5000 N"));
  EXPECT_THAT(msg, HasSubstr("N/m"));
}

// [spring_law] is shared: a spring may set a law itself (the others still
// read the shared one), but a shared key that no spring reads is refused,
// checked once every spring is built, whatever order the springs come in.
TEST(CaseErrors, SpringLawKeyNoSpringReadsIsRefused) {
  const std::string own = "installed_compression = \"0 mm\"\nlateral = { type = \"linear\", "
                          "k = \"3000 N/m\" }\n";
  std::string one = HouseholdText();
  one = Replace(one, "installed_compression = \"0 mm\"\n", own);  // the first spring only
  EXPECT_EQ(ErrorOf(one), "");
  std::string all = HouseholdText();
  for (int i = 0; i < 4; ++i) all = Replace(all, "installed_compression = \"0 mm\"\n\n", "@@\n");
  for (int i = 0; i < 4; ++i) all = Replace(all, "@@\n", own + "\n");
  const std::string msg = ErrorOf(all);
  EXPECT_THAT(msg, HasSubstr("bad_case.toml"));
  EXPECT_THAT(msg, HasSubstr("lateral"));
  EXPECT_THAT(msg, HasSubstr("spring_law"));
  // No [[spring]] enabled: the shared law is not checked (nothing reads it
  // because the springs are switched off, not because a key is misspelt).
  std::string off = HouseholdText();
  for (int i = 0; i < 4; ++i) off = Replace(off, "installed_compression = \"0 mm\"\n\n", "@@\n");
  for (int i = 0; i < 4; ++i)
    off = Replace(off, "@@\n", "installed_compression = \"0 mm\"\nenabled = false\n\n");
  EXPECT_EQ(ErrorOf(off), "");
}

// A stopper's Hunt-Crossley stiffness has a half-power unit: a value in
// another unit is refused with the key and the form expected; one in
// N/mm^1.5 is taken.
TEST(CaseErrors, StopperStiffnessNeedsAHalfPowerUnit) {
  const std::string stopper = "\n[[stopper]]\ntype = \"radial\"\npoint = \"[60, 55, -85] mm\"\n"
                              "axis = [0, 0, 1]\nclearance = \"1 mm\"\nstiffness = ";
  EXPECT_EQ(ErrorOf(HouseholdText() + stopper + "\"630 N/mm^1.5\"\n"), "");
  for (const char* bad : {"\"2e7 N/m\"", "\"2e7 kg/m^1.5\"", "\"x N/m^1.5\""}) {
    const std::string msg = ErrorOf(HouseholdText() + stopper + bad + "\n");
    EXPECT_THAT(msg, HasSubstr("stiffness")) << bad;
    EXPECT_THAT(msg, HasSubstr("a Hunt-Crossley stiffness such as")) << bad;
  }
}

TEST(CaseErrors, NumberWithoutUnitIsRefused) {
  const std::string msg = ErrorOf(Replace(HouseholdText(), "mass = \"3.8 kg\"", "mass = 3.8"));
  EXPECT_THAT(msg, HasSubstr("mass"));
  EXPECT_THAT(msg, HasSubstr("kg"));
}

TEST(CaseErrors, NegativeMassIsRefused) {
  const std::string msg = ErrorOf(Replace(HouseholdText(), "\"3.8 kg\"", "\"-3.8 kg\""));
  EXPECT_THAT(msg, HasSubstr("mass"));
  EXPECT_THAT(msg, HasSubstr("-3.8"));
}

TEST(CaseErrors, NonPositiveDefiniteInertiaIsRefused) {
  const std::string msg = ErrorOf(Replace(
      HouseholdText(), "[[0.011, 0, 0.0005], [0, 0.013, 0], [0.0005, 0, 0.01]] kg m^2",
      "[[0.011, 0, 0.02], [0, 0.013, 0], [0.02, 0, 0.01]] kg m^2"));
  EXPECT_THAT(msg, HasSubstr("inertia"));
  EXPECT_THAT(msg, HasSubstr("positive-definite"));
}

TEST(CaseErrors, AsymmetricInertiaIsRefused) {
  const std::string msg = ErrorOf(Replace(
      HouseholdText(), "[[0.011, 0, 0.0005], [0, 0.013, 0], [0.0005, 0, 0.01]] kg m^2",
      "[[0.011, 0, 0.0005], [0, 0.013, 0], [0.0, 0, 0.01]] kg m^2"));
  EXPECT_THAT(msg, HasSubstr("symmetric"));
}

TEST(CaseErrors, ZeroLengthSpringAxisIsRefused) {
  std::string t = HouseholdText();
  t = Replace(t, "axis = [0, 0, 1]", "axis = [0, 0, 0]");
  const std::string msg = ErrorOf(t);
  EXPECT_THAT(msg, HasSubstr("axis"));
  EXPECT_THAT(msg, HasSubstr("non-zero length"));
}

TEST(CaseErrors, RodShorterThanCrankRadiusIsRefused) {
  const std::string msg =
      ErrorOf(Replace(HouseholdText(), "rod_length = \"35 mm\"", "rod_length = \"5 mm\""));
  EXPECT_THAT(msg, HasSubstr("rod_length"));
  EXPECT_THAT(msg, HasSubstr("crank radius"));
}

TEST(CaseErrors, NonMonotonicTableIsRefusedNamingTheFile) {
  const auto dir = std::filesystem::temp_directory_path() / "sprung_test_case_errors";
  std::filesystem::create_directories(dir);
  {
    std::ofstream f(dir / "motor.csv");
    f << "speed_rpm,torque_Nm\n0,2.0\n1000,2.2\n900,2.5\n3000,0\n";
  }
  std::string t = test::RigToml({});
  t += "[motor]\ntype = \"table\"\nfile = \"motor.csv\"\nline_frequency = \"50 Hz\"\n"
       "pole_pairs = 1\nt_on = \"0 s\"\nt_off = \"1 s\"\n";
  std::string msg;
  try {
    test::ModelFromToml(t, dir.string());
  } catch (const InputError& e) {
    msg = e.what();
  }
  EXPECT_THAT(msg, HasSubstr("motor.csv"));
  EXPECT_THAT(msg, HasSubstr("increasing"));
}

TEST(CaseErrors, MissingDataFileIsNamed) {
  const std::string msg = ErrorOf(
      Replace(HouseholdText(), "map = \"pmap_household.csv\"", "map = \"no_such_map.csv\""));
  EXPECT_THAT(msg, HasSubstr("no_such_map.csv"));
}

TEST(CaseErrors, BadChoiceListsTheChoices) {
  const std::string msg =
      ErrorOf(Replace(HouseholdText(), "type = \"kloss\"", "type = \"klos\""));
  EXPECT_THAT(msg, HasSubstr("klos"));
  EXPECT_THAT(msg, HasSubstr("kloss"));
  EXPECT_THAT(msg, HasSubstr("table"));
}

// A DoE run builds its model from a copy of the base case (CaseFile's copy
// constructor copies the parsed document, no re-parse): the copy must build
// the same model and report the same errors, with the same line numbers, as
// the document it was copied from, and a Set on it must not touch the base.
std::string BuildError(const CaseFile& f) {
  try {
    BuildModel(f);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

void ExpectSameModel(const Model& a, const Model& b) {
  EXPECT_EQ(a.name(), b.name());
  EXPECT_EQ(a.NumStates(), b.NumStates());
  EXPECT_EQ(a.TotalMass(), b.TotalMass());
  EXPECT_EQ(a.parts().block.inertia, b.parts().block.inertia);
  EXPECT_EQ(a.parts().crank.unbalance, b.parts().crank.unbalance);
  EXPECT_EQ(a.simulation().t_end, b.simulation().t_end);
  EXPECT_EQ(a.DiscontinuityTimes(), b.DiscontinuityTimes());
  ASSERT_EQ(a.elements().size(), b.elements().size());
  for (std::size_t i = 0; i < a.elements().size(); ++i) {
    EXPECT_EQ(a.elements()[i]->type(), b.elements()[i]->type());
    EXPECT_EQ(a.elements()[i]->name(), b.elements()[i]->name());
    EXPECT_EQ(a.elements()[i]->Describe(), b.elements()[i]->Describe());
  }
}

TEST(CaseErrors, CopyBuildsTheSameModelAndLeavesTheBaseAlone) {
  const std::filesystem::path dir = std::filesystem::path(test::HouseholdCase()).parent_path();
  const CaseFile base = CaseFile::Parse(HouseholdText(), dir / "case.toml");
  const auto reference = BuildModel(CaseFile::Parse(HouseholdText(), dir / "case.toml"));
  const CaseFile copy = base;
  ExpectSameModel(*BuildModel(copy), *reference);
  ExpectSameModel(*BuildModel(base), *reference);

  CaseFile run = base;  // one DoE run
  run.SetQuantity("block.mass", 4.5, "kg");
  run.SetString("spring_law.axial.k", "6.5 N/mm");
  EXPECT_EQ(BuildModel(run)->parts().block.mass, 4.5);
  EXPECT_EQ(base.Get("block.mass"), "3.8 kg");
  EXPECT_EQ(base.Get("spring_law.axial.k"), "5000 N/m");
  ExpectSameModel(*BuildModel(base), *reference);
  // The same run from a re-parse of the text with the same assignments.
  CaseFile reparsed = CaseFile::Parse(HouseholdText(), dir / "case.toml");
  reparsed.Set("block.mass", "\"4.5 kg\"");
  reparsed.Set("spring_law.axial.k", "\"6.5 N/mm\"");
  ExpectSameModel(*BuildModel(run), *BuildModel(reparsed));
  // A copy of the run keeps its assignments; a Set on the base after the
  // copy does not reach the copy.
  CaseFile base2 = base;
  const CaseFile run2 = run;
  base2.SetQuantity("block.mass", 9.0, "kg");
  EXPECT_EQ(BuildModel(run2)->parts().block.mass, 4.5);
  ExpectSameModel(*BuildModel(run2), *BuildModel(run));
}

TEST(CaseErrors, CopyReportsTheSameErrorsWithTheSameLines) {
  const std::filesystem::path dir = std::filesystem::path(test::HouseholdCase()).parent_path();
  for (const auto& [from, to] : std::vector<std::pair<std::string, std::string>>{
           {"mass = \"3.8 kg\"", "mass = \"3.8 N\""},              // wrong dimension
           {"mass = \"3.8 kg\"", "mas = \"3.8 kg\""},              // unknown key
           {"bore = \"25 mm\"", "bore = \"25 mm\"\nbroe = 1"},   // two unknown keys
           {"pole_pairs = 1", "pole_pairs = 1.5"},                  // type
           {"rod_length = \"35 mm\"", "rod_length = \"5 mm\""},     // relation
           {"map = \"pmap_household.csv\"", "map = \"no_such_map.csv\""}}) {
    const std::string text = Replace(HouseholdText(), from, to);
    const CaseFile f = CaseFile::Parse(text, dir / "bad_case.toml");
    const std::string expected = ErrorOf(text);
    ASSERT_NE(expected, "") << to;
    const CaseFile copy = f;
    EXPECT_EQ(BuildError(copy), expected);
    const CaseFile copy_of_copy = copy;
    EXPECT_EQ(BuildError(copy_of_copy), expected);
    EXPECT_EQ(BuildError(f), expected);  // the original after its copies were used
  }
  // The message names a line (the key's line in the file).
  const std::string text = Replace(HouseholdText(), "mass = \"3.8 kg\"", "mass = \"3.8 N\"");
  const CaseFile copy = CaseFile::Parse(text, dir / "bad_case.toml");
  const CaseFile g = copy;
  EXPECT_THAT(BuildError(g), HasSubstr("bad_case.toml:15: block.mass = \"3.8 N\""));
  // A bad value set on a copy names the override, also in a copy of the copy.
  CaseFile run = CaseFile::Parse(HouseholdText(), dir / "case.toml");
  run.SetString("block.mass", "3.8 N");
  const CaseFile run_copy = run;
  EXPECT_THAT(BuildError(run_copy), HasSubstr("case.toml (value set by an override): block.mass"));
  EXPECT_EQ(BuildError(run_copy), BuildError(run));
}

TEST(CaseErrors, SyntaxErrorHasALine) {
  const std::string msg = ErrorOf(Replace(HouseholdText(), "[block]", "[block"));
  EXPECT_THAT(msg, HasSubstr("bad_case.toml"));
  EXPECT_THAT(msg, ::testing::ContainsRegex(":[0-9]+"));
}

}  // namespace
}  // namespace sprung
