// Every form of a key address (sprung/case_key.h) through every front end at
// library level: the study run of a sweep (factor sheet and design sheet),
// the optimisation variables, the calibration keys of calibrate and
// diagnose --calibrate; and the same messages from each for a key that does
// not exist and for a form that does not fit the key.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "sprung/case_key.h"
#include "sprung/doe/factors.h"
#include "sprung/doe/samplers.h"
#include "sprung/errors.h"
#include "sprung/study/calibration_keys.h"
#include "sprung/study/optimize_problem.h"
#include "sprung/study/study.h"
#include "sprung/units.h"

namespace sprung::study {
namespace {

namespace fs = std::filesystem;

const fs::path kHouseholdCase = fs::path(SPRUNG_SOURCE_DIR) / "cases/household-r600a";
const fs::path kOptimCase = fs::path(SPRUNG_SOURCE_DIR) / "cases/household-r600a-optim";

// The household study without the gap responses (one baseline simulation).
const CaseStudy& KeyFormsStudy() {
  static const CaseStudy study(kHouseholdCase, /*with_gap=*/false);
  return study;
}

fs::path TempFile(const std::string& name, const std::string& text) {
  const fs::path dir = fs::temp_directory_path() / ("sprung_keys_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path p = dir / name;
  std::ofstream(p) << text;
  return p;
}

std::string Message(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no error)";
}

// SI values of a case value.
std::vector<double> Si(const CaseFile& f, const std::string& path, const std::string& unit) {
  return ParseQuantity(f.Get(path), unit).si_values;
}

// Checks a document after the forms below were set (values in SI).
void ExpectForms(const CaseFile& f, double tube_x, double tube_yz, double spring_z,
                 double compression_2) {
  const auto tube = Si(f, "discharge_tube.k_translational", "N/m");
  ASSERT_EQ(tube.size(), 3u);
  EXPECT_NEAR(tube[0], tube_x, 1e-9 * tube_x);
  EXPECT_NEAR(tube[1], tube_yz, 1e-9 * tube_yz);
  EXPECT_NEAR(tube[2], tube_yz, 1e-9 * tube_yz);
  for (int i = 0; i < 4; ++i) {
    const std::string s = "spring[" + std::to_string(i) + "]";
    EXPECT_NEAR(Si(f, s + ".point", "m")[2], spring_z, 1e-12) << s;
    EXPECT_NEAR(Si(f, s + ".installed_compression", "m")[0], i == 2 ? compression_2 : 0.0, 1e-12)
        << s;
  }
  // The other components keep their values.
  EXPECT_NEAR(Si(f, "spring[1].point", "m")[0], -0.060, 1e-12);
  EXPECT_NEAR(Si(f, "spring[3].point", "m")[1], -0.055, 1e-12);
}

TEST(KeyForms, StudyRunSetsEveryForm) {
  const CaseStudy& study = KeyFormsStudy();
  const std::vector<KeyValue> kv = {
      {"discharge_tube.k_translational", 2.0, "N/mm", ""},  // isotropic, another unit
      {"discharge_tube.k_translational.x", 1800.0, "N/m", ""},  // one component
      {"spring[*].point[2]", -88.0, "mm", ""},                 // one component of every element
      {"spring[2].installed_compression", 1.5, "mm", ""},      // one element
      {"motor.torque_scale", 0.95, "", ""},                    // a plain number
      {"motor.type", 0.0, "", "kloss"},                        // a text level
  };
  CaseFile f = study.base();
  for (const auto& k : kv) ApplyKeyValue(f, k);
  ExpectForms(f, 1800.0, 2000.0, -0.088, 1.5e-3);
  EXPECT_EQ(f.Get("motor.torque_scale"), "0.95");
  // The model builds with all of them, and runs.
  ASSERT_NE(study.BuildWith(kv), nullptr);
  // A whole vector as a text level (a design sheet cell).
  ApplyKeyValue(f, {"sensor.point", 0.0, "", "[40, 40, 20] mm"});
  EXPECT_EQ(f.Get("sensor.point"), "[40, 40, 20] mm");
}

TEST(KeyForms, FactorSheetAndDesignSheet) {
  const CaseStudy& study = KeyFormsStudy();
  // A factor sheet: one design point at the middle of every range.
  const fs::path factors = TempFile("factors.csv",
                                    "name,key,low,high,unit\n"
                                    "k_tube,discharge_tube.k_translational,1,3,N/mm\n"
                                    "k_tube_x,discharge_tube.k_translational[0],1000,2600,N/m\n"
                                    "spring_z,spring[*].point.z,-90,-86,mm\n"
                                    "comp_2,spring[2].installed_compression,0,3,mm\n");
  const auto fs_ = doe::ReadFactorSheet(factors);
  const doe::ValueDesign d = doe::MapDesign(fs_, {{0.5, 0.5, 0.5, 0.5}});
  CaseFile f = study.base();
  for (const auto& k : ToKeyValues(d, d.rows[0])) ApplyKeyValue(f, k);
  ExpectForms(f, 1800.0, 2000.0, -0.088, 1.5e-3);
  // A design sheet with units in the header, a vector cell and a text level.
  const fs::path design = TempFile(
      "design.csv",
      "discharge_tube.k_translational [N/mm],discharge_tube.k_translational.x [N/m],"
      "spring[*].point[2] [mm],spring[2].installed_compression [mm],sensor.point,motor.type\n"
      "2,1800,-88,1.5,\"[40, 40, 20] mm\",kloss\n");
  const doe::ValueDesign ds = doe::ReadDesignSheet(design);
  CaseFile g = study.base();
  for (const auto& k : ToKeyValues(ds, ds.rows[0])) ApplyKeyValue(g, k);
  ExpectForms(g, 1800.0, 2000.0, -0.088, 1.5e-3);
  EXPECT_EQ(g.Get("sensor.point"), "[40, 40, 20] mm");
  ASSERT_NE(study.BuildWith(ToKeyValues(ds, ds.rows[0])), nullptr);
}

TEST(KeyForms, OptimizeVariables) {
  const fs::path vars = TempFile("variables.csv",
                                 "name,key,low,high,unit\n"
                                 "a,shell.a,75,100,mm\n"
                                 "k_tube,discharge_tube.k_translational,0.8,3,N/mm\n"
                                 "k_tube_x,discharge_tube.k_translational.x,800,3000,N/m\n"
                                 "spring_z,spring[*].point[2],-90,-80,mm\n"
                                 "comp_2,spring[2].installed_compression,0,3,mm\n");
  const OptimizeModel m(kOptimCase, "", vars, OptimizeSettings{});
  const auto& v = m.variables();
  ASSERT_EQ(v.size(), 5u);
  // Start values from the case, in the sheet's units.
  EXPECT_DOUBLE_EQ(v[1].initial, 1.5);     // [1500, 1500, 1500] N/m: their common value
  EXPECT_DOUBLE_EQ(v[2].initial, 1500.0);  // component x
  EXPECT_DOUBLE_EQ(v[3].initial, -85.0);   // z of every spring
  EXPECT_DOUBLE_EQ(v[4].initial, 0.0);
  CaseFile f = m.study().base();
  for (const auto& k : m.KeysAt({90.0, 2.0, 1800.0, -88.0, 1.5})) ApplyKeyValue(f, k);
  ExpectForms(f, 1800.0, 2000.0, -0.088, 1.5e-3);
}

TEST(KeyForms, CalibrationKeys) {
  const CaseFile& base = KeyFormsStudy().base();
  const auto keys = ParseCalibrationKeys(
      "discharge_tube.k_translational:500:6000, discharge_tube.k_translational[0]:0.5 N/mm:6 N/mm,"
      "spring[*].point.z, spring[2].installed_compression:0:3 mm",
      base);
  ASSERT_EQ(keys.size(), 4u);
  EXPECT_EQ(keys[0].unit, "N/m");
  EXPECT_DOUBLE_EQ(keys[0].initial, 1500.0);
  EXPECT_DOUBLE_EQ(keys[0].lower, 500.0);
  EXPECT_DOUBLE_EQ(keys[0].upper, 6000.0);
  EXPECT_DOUBLE_EQ(keys[1].lower, 500.0);  // bounds with their own unit
  EXPECT_DOUBLE_EQ(keys[1].upper, 6000.0);
  EXPECT_DOUBLE_EQ(keys[2].initial, -0.085);  // default bounds: half to twice
  EXPECT_DOUBLE_EQ(keys[2].lower, -0.17);
  EXPECT_DOUBLE_EQ(keys[2].upper, -0.0425);
  EXPECT_EQ(keys[3].unit, "mm");
  EXPECT_DOUBLE_EQ(keys[3].upper, 0.003);
  CaseFile f = base;
  ApplyCalibrationKeys(f, keys, {2000.0, 1800.0, -0.088, 1.5e-3});
  ExpectForms(f, 1800.0, 2000.0, -0.088, 1.5e-3);
  // A factor sheet as --keys, in another unit than the case's.
  const fs::path sheet = TempFile("keys.csv",
                                  "name,key,low,high,unit\n"
                                  "k_tube,discharge_tube.k_translational,0.5,6,N/mm\n");
  const auto ks = ParseCalibrationKeys(sheet.string(), base);
  ASSERT_EQ(ks.size(), 1u);
  EXPECT_DOUBLE_EQ(ks[0].initial, 1500.0);
  EXPECT_DOUBLE_EQ(ks[0].upper, 6000.0);
}

TEST(KeyForms, SameMessagesInEveryFrontEnd) {
  const CaseStudy& study = KeyFormsStudy();
  const std::string missing = "key 'discharge_tube.k_translationl' does not exist in the case; "
                              "nearest existing keys: discharge_tube.k_translational";
  const std::string form =
      "discharge_tube.point is a vector of 3 mm with different components ('[-20, 50, 0] mm'): "
      "give one value for all components or name one, discharge_tube.point[0]";
  // Study run (sweep, design, optimisation iterates).
  EXPECT_NE(Message([&] { study.BuildWith({{"discharge_tube.k_translationl", 1, "N/m", ""}}); })
                .find(missing),
            std::string::npos);
  // Calibration keys.
  EXPECT_NE(Message([&] { ParseCalibrationKeys("discharge_tube.k_translationl", study.base()); })
                .find(missing),
            std::string::npos);
  EXPECT_NE(Message([&] { ParseCalibrationKeys("discharge_tube.point", study.base()); }).find(form),
            std::string::npos);
  // Optimisation variables (the sheet, row and column named too).
  for (const std::string key : {"discharge_tube.k_translationl", "discharge_tube.point"}) {
    const fs::path vars = TempFile("bad_variables.csv", "name,key,low,high,unit\n"
                                                        "a,shell.a,75,100,mm\n"
                                                        "x," + key + ",0.8,3,mm\n");
    const std::string m =
        Message([&] { (void)OptimizeModel(kOptimCase, "", vars, OptimizeSettings{}); });
    EXPECT_NE(m.find("bad_variables.csv"), std::string::npos) << m;
    EXPECT_NE(m.find(key == "discharge_tube.point" ? form : missing), std::string::npos) << m;
  }
  // A vector of the wrong size as a design level; a unit of another dimension.
  CaseFile f = study.base();
  EXPECT_NE(Message([&] { ApplyKeyValue(f, {"discharge_tube.k_translational", 0, "", "[1, 2] N/m"}); })
                .find("discharge_tube.k_translational is a vector of 3 N/m: '[1, 2] N/m' has 2 "
                      "values: give one value for all components, 3, or name one, "
                      "discharge_tube.k_translational[0]"),
            std::string::npos);
  EXPECT_NE(Message([&] { ApplyKeyValue(f, {"discharge_tube.k_translational", 2, "mm", ""}); })
                .find("unit 'mm' does not fit"),
            std::string::npos);
}

}  // namespace
}  // namespace sprung::study
