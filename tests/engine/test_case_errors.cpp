// Bad case input is refused with a message naming the file, the key and what
// was expected (issue: case files). Nothing crashes.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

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

TEST(CaseErrors, SyntaxErrorHasALine) {
  const std::string msg = ErrorOf(Replace(HouseholdText(), "[block]", "[block"));
  EXPECT_THAT(msg, HasSubstr("bad_case.toml"));
  EXPECT_THAT(msg, ::testing::ContainsRegex(":[0-9]+"));
}

}  // namespace
}  // namespace sprung
