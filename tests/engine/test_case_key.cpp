// Tests for key addressing (sprung/case_key.h): every form of an address and
// every error, on a small document.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <string>

#include "sprung/case_file.h"
#include "sprung/case_key.h"
#include "sprung/errors.h"
#include "sprung/units.h"

namespace sprung {
namespace {

constexpr const char* kKeyCaseText = R"(
[block]
mass = "3.8 kg"
cg = ["8 mm", "0 mm", "-45 mm"]
inertia = "[[0.011, 0, 0.0005], [0, 0.013, 0], [0.0005, 0, 0.01]] kg m^2"

[spring_law.axial]
k = "5 N/mm"

[[spring]]
point = "[60, 55, -85] mm"
axis = [0, 0, 1]
k = "5000 N/m"

[[spring]]
point = "[-60, 55, -85] mm"
axis = [0, 0, 1]
k = "5000 N/m"

[[spring]]
point = "[-60, -55, -85] mm"
axis = [0, 0, 1]
k = "5200 N/m"

[discharge_tube]
enabled = true
point = "[-20, 50, 0] mm"
k_translational = "[1500, 1500, 1500] N/m"
k_rotational = "[1, 2, 3] N m/rad"

[motor]
type = "kloss"
torque_scale = 1.0
slip = "0.3"
)";

CaseFile Doc() { return CaseFile::Parse(kKeyCaseText, "case.toml"); }

std::string Message(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

// Reads a key of a document as the loader would: SI values.
std::vector<double> Si(const CaseFile& f, const std::string& path, const std::string& unit) {
  return ParseQuantity(f.Get(path), unit).si_values;
}

TEST(CaseKey, ScalarQuantityInAnyUnit) {
  CaseFile f = Doc();
  const CaseKey k = ResolveCaseKey(f, "spring_law.axial.k");
  EXPECT_EQ(k.kind, CaseKey::Kind::kQuantity);
  EXPECT_EQ(k.rank, 0);
  EXPECT_EQ(k.unit, "N/mm");
  EXPECT_DOUBLE_EQ(CaseKeyValue(f, k), 5000.0);          // SI
  EXPECT_DOUBLE_EQ(CaseKeyValue(f, k, "N/m"), 5000.0);   // another unit
  EXPECT_DOUBLE_EQ(CaseKeyValue(f, k, "N/mm"), 5.0);
  SetCaseKey(f, k, 6500.0, "N/m");
  EXPECT_EQ(f.Get("spring_law.axial.k"), "6500 N/m");  // written as given
  SetCaseKeyText(f, k, "7 N/mm");
  EXPECT_DOUBLE_EQ(Si(f, "spring_law.axial.k", "N/m")[0], 7000.0);
}

TEST(CaseKey, PlainNumbers) {
  CaseFile f = Doc();
  const CaseKey k = ResolveCaseKey(f, "motor.torque_scale");
  EXPECT_EQ(k.kind, CaseKey::Kind::kNumber);
  EXPECT_DOUBLE_EQ(CaseKeyValue(f, k), 1.0);
  SetCaseKey(f, k, 0.85, "");
  EXPECT_EQ(f.Get("motor.torque_scale"), "0.85");
  SetCaseKey(f, k, 90, "%");  // a dimensionless unit
  EXPECT_DOUBLE_EQ(ParseQuantity(f.Get("motor.torque_scale"), "").si_values[0], 0.9);
  // A number written as a string is a number too.
  const CaseKey s = ResolveCaseKey(f, "motor.slip");
  EXPECT_EQ(s.kind, CaseKey::Kind::kNumber);
  EXPECT_DOUBLE_EQ(CaseKeyValue(f, s), 0.3);
}

TEST(CaseKey, VectorSetIsotropicallyByOneValue) {
  CaseFile f = Doc();
  const CaseKey k = ResolveCaseKey(f, "discharge_tube.k_translational");
  EXPECT_EQ(k.rank, 1);
  EXPECT_EQ(k.size, 3u);
  EXPECT_EQ(k.component, -1);
  EXPECT_EQ(k.Describe(), "a vector of 3 N/m");
  EXPECT_DOUBLE_EQ(CaseKeyValue(f, k, "N/mm"), 1.5);  // equal components: their value
  SetCaseKey(f, k, 2.5, "N/mm");
  EXPECT_EQ(Si(f, "discharge_tube.k_translational", "N/m"),
            (std::vector<double>{2500.0, 2500.0, 2500.0}));
  SetCaseKeyText(f, k, "1800 N/m");  // one value as text: every component
  EXPECT_EQ(Si(f, "discharge_tube.k_translational", "N/m"),
            (std::vector<double>{1800.0, 1800.0, 1800.0}));
  SetCaseKeyText(f, k, "[1, 2, 3] N/mm");  // a whole vector
  EXPECT_EQ(Si(f, "discharge_tube.k_translational", "N/m"),
            (std::vector<double>{1000.0, 2000.0, 3000.0}));
}

TEST(CaseKey, OneComponentByIndexOrName) {
  CaseFile f = Doc();
  for (const char* a : {"discharge_tube.k_rotational[2]", "discharge_tube.k_rotational.z"}) {
    const CaseKey k = ResolveCaseKey(f, a);
    EXPECT_EQ(k.path, "discharge_tube.k_rotational");
    EXPECT_EQ(k.component, 2);
    EXPECT_DOUBLE_EQ(CaseKeyValue(f, k), 3.0) << a;
  }
  const CaseKey y = ResolveCaseKey(f, "discharge_tube.k_rotational.y");
  SetCaseKey(f, y, 2500.0, "N mm/rad");  // the others keep their values and the case's unit
  EXPECT_EQ(f.Get("discharge_tube.k_rotational"), "[1, 2.5, 3] N m/rad");
  // A component of a TOML array of quantity strings, and of numbers.
  const CaseKey cg = ResolveCaseKey(f, "block.cg[2]");
  EXPECT_DOUBLE_EQ(CaseKeyValue(f, cg, "mm"), -45.0);
  SetCaseKey(f, cg, -0.05, "m");
  EXPECT_EQ(Si(f, "block.cg", "m"), (std::vector<double>{0.008, 0.0, -0.05}));
  const CaseKey axis = ResolveCaseKey(f, "spring[0].axis.x");
  SetCaseKey(f, axis, 0.5, "");
  EXPECT_EQ(f.Get("spring[0].axis"), "[0.5, 0, 1]");
  // A matrix component, row-major.
  const CaseKey j = ResolveCaseKey(f, "block.inertia[4]");
  EXPECT_DOUBLE_EQ(CaseKeyValue(f, j), 0.013);
}

TEST(CaseKey, EveryElementOrOneElementOfAnArrayOfTables) {
  CaseFile f = Doc();
  const CaseKey all = ResolveCaseKey(f, "spring[*].point");
  ASSERT_EQ(all.elements.size(), 3u);
  EXPECT_EQ(all.elements[2], "spring[2].point");
  SetCaseKeyText(f, all, "[10, 20, 30] mm");
  for (int i = 0; i < 3; ++i)
    EXPECT_EQ(f.Get("spring[" + std::to_string(i) + "].point"), "[10, 20, 30] mm");
  // One component in every element: each keeps its other components.
  CaseFile g = Doc();
  const CaseKey z = ResolveCaseKey(g, "spring[*].point.z");
  SetCaseKey(g, z, -90, "mm");
  EXPECT_EQ(g.Get("spring[1].point"), "[-60, 55, -90] mm");
  EXPECT_EQ(g.Get("spring[2].point"), "[-60, -55, -90] mm");
  EXPECT_DOUBLE_EQ(CaseKeyValue(g, z, "mm"), -90.0);
  // One element.
  const CaseKey one = ResolveCaseKey(g, "spring[2].k");
  EXPECT_DOUBLE_EQ(CaseKeyValue(g, one), 5200.0);
  SetCaseKey(g, one, 6, "N/mm");
  EXPECT_EQ(g.Get("spring[2].k"), "6 N/mm");
  EXPECT_EQ(g.Get("spring[1].k"), "5000 N/m");
}

TEST(CaseKey, TextAndBoolKeys) {
  CaseFile f = Doc();
  const CaseKey t = ResolveCaseKey(f, "motor.type");
  EXPECT_EQ(t.kind, CaseKey::Kind::kText);
  SetCaseKeyText(f, t, "table");
  EXPECT_EQ(f.Get("motor.type"), "table");
  EXPECT_NE(Message([&] { SetCaseKey(f, t, 3, ""); }).find("motor.type is a text: give a text level"),
            std::string::npos);
  const CaseKey b = ResolveCaseKey(f, "discharge_tube.enabled");
  SetCaseKeyText(f, b, "false");
  EXPECT_EQ(f.Get("discharge_tube.enabled"), "false");
  EXPECT_NE(Message([&] { SetCaseKeyText(f, b, "maybe"); }).find("true or false"),
            std::string::npos);
}

TEST(CaseKey, MissingKeyListsTheNearestKeys) {
  const CaseFile f = Doc();
  const std::string m = Message([&] { ResolveCaseKey(f, "discharge_tube.k_translationl"); });
  EXPECT_NE(m.find("case.toml: key 'discharge_tube.k_translationl' does not exist in the case"),
            std::string::npos)
      << m;
  EXPECT_NE(m.find("nearest existing keys: discharge_tube.k_translational"), std::string::npos)
      << m;
  // Element indices are offered as [*] too; an index past the end says so.
  const std::string s = Message([&] { ResolveCaseKey(f, "spring[*].kk"); });
  EXPECT_NE(s.find("nearest existing keys: spring[*].k"), std::string::npos) << s;
  const std::string r = Message([&] { ResolveCaseKey(f, "spring[7].k"); });
  EXPECT_NE(r.find("index 7 out of range, spring has 3 elements"), std::string::npos) << r;
  const std::string bad = Message([&] { ResolveCaseKey(f, "motor..type"); });
  EXPECT_NE(bad.find("does not exist"), std::string::npos) << bad;
}

TEST(CaseKey, FormThatDoesNotFitTheKey) {
  CaseFile f = Doc();
  // One value asked of a vector whose components differ.
  const CaseKey kr = ResolveCaseKey(f, "discharge_tube.k_rotational");
  EXPECT_NE(Message([&] { CaseKeyValue(f, kr); })
                .find("discharge_tube.k_rotational is a vector of 3 N m/rad with different "
                      "components ('[1, 2, 3] N m/rad'): give one value for all components or "
                      "name one, discharge_tube.k_rotational[0]"),
            std::string::npos);
  // A vector of the wrong size.
  const CaseKey kt = ResolveCaseKey(f, "discharge_tube.k_translational");
  EXPECT_NE(Message([&] { SetCaseKeyText(f, kt, "[1, 2] N/m"); })
                .find("discharge_tube.k_translational is a vector of 3 N/m: '[1, 2] N/m' has 2 "
                      "values: give one value for all components, 3, or name one, "
                      "discharge_tube.k_translational[0]"),
            std::string::npos);
  // A component of a scalar; past the end of a vector.
  EXPECT_NE(Message([&] { ResolveCaseKey(f, "spring_law.axial.k[0]"); })
                .find("spring_law.axial.k is a quantity in N/mm: it has no components"),
            std::string::npos);
  EXPECT_NE(Message([&] { ResolveCaseKey(f, "discharge_tube.point[3]"); })
                .find("component 3 does not exist (0 to 2, or .x .y .z)"),
            std::string::npos);
  // A unit of another dimension; a dimensional key without a unit.
  EXPECT_NE(Message([&] { SetCaseKey(f, kt, 2, "mm"); })
                .find("discharge_tube.k_translational is a vector of 3 N/m: unit 'mm' does not fit"),
            std::string::npos);
  EXPECT_NE(Message([&] { SetCaseKey(f, kt, 2, ""); }).find("give the value with a unit"),
            std::string::npos);
  // A table; an array of tables without an element.
  EXPECT_NE(Message([&] { ResolveCaseKey(f, "spring_law.axial"); })
                .find("key 'spring_law.axial' is a table: name one of its keys (k)"),
            std::string::npos);
  EXPECT_NE(Message([&] { ResolveCaseKey(f, "spring"); })
                .find("is an array of 3 tables: name a key in every element or in one, e.g. "
                      "spring[*].axis or spring[0].axis"),
            std::string::npos);
  // [*] over elements that differ, read as one value.
  EXPECT_NE(Message([&] { CaseKeyValue(f, ResolveCaseKey(f, "spring[*].k")); })
                .find("spring[*].k differs between the elements"),
            std::string::npos);
  // A failed set changes nothing.
  const std::string before = f.ToToml();
  EXPECT_THROW(SetCaseKey(f, kt, std::nan(""), "N/m"), InputError);
  EXPECT_EQ(f.ToToml(), before);
}

}  // namespace
}  // namespace sprung
