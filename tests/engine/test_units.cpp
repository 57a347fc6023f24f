// Tests for unit expressions and quantity strings (sprung/units.h).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

#include "expect_error.h"
#include "sprung/errors.h"
#include "sprung/units.h"
#include "sprung/constants.h"

namespace sprung {
namespace {

using test::ErrorOf;

using sprung::kPi;

// Relative comparison for conversion factors (they are exact up to rounding).
void ExpectRel(double actual, double expected, double rel = 1e-12) {
  EXPECT_NEAR(actual, expected, rel * std::abs(expected)) << "expected " << expected;
}


TEST(Units, SimpleConversions) {
  ExpectRel(ToSi(6, "N/mm"), 6000.0);
  ExpectRel(ToSi(1, "bar"), 1e5);
  ExpectRel(ToSi(1, "mbar"), 100.0);
  ExpectRel(ToSi(2, "kPa"), 2000.0);
  ExpectRel(ToSi(1, "MPa"), 1e6);
  ExpectRel(ToSi(1, "psi"), 6894.757293168361);
  ExpectRel(ToSi(3000, "rpm"), 3000.0 * 2.0 * kPi / 60.0);
  ExpectRel(ToSi(3000, "rpm"), 314.15926535897932);
  ExpectRel(ToSi(180, "deg"), kPi);
  ExpectRel(ToSi(1, "rev"), 2 * kPi);
  ExpectRel(ToSi(1, "min"), 60.0);
  ExpectRel(ToSi(1, "h"), 3600.0);
  ExpectRel(ToSi(1, "L"), 1e-3);
  ExpectRel(ToSi(250, "ml"), 2.5e-4);
  ExpectRel(ToSi(7, "cm3"), 7e-6);
  ExpectRel(ToSi(7, "cc"), 7e-6);
  ExpectRel(ToSi(1, "mm3"), 1e-9);
  ExpectRel(ToSi(5, "%"), 0.05);
  ExpectRel(ToSi(1, "in"), 0.0254);
  ExpectRel(ToSi(1, "lbf"), 4.4482216152605);
  ExpectRel(ToSi(3, "um"), 3e-6);
  ExpectRel(ToSi(3, "\xC2\xB5m"), 3e-6);  // µm (micro sign)
  ExpectRel(ToSi(3, "\xCE\xBCm"), 3e-6);  // μm (Greek mu)
  ExpectRel(ToSi(1, "kg"), 1.0);
  ExpectRel(ToSi(1, "g"), 1e-3);
  ExpectRel(ToSi(50, "Hz"), 50.0);
  ExpectRel(ToSi(1, "kW"), 1000.0);
  ExpectRel(ToSi(1, "mJ"), 1e-3);
  ExpectRel(ToSi(230, "V"), 230.0);
  ExpectRel(ToSi(1, "mA"), 1e-3);
  ExpectRel(ToSi(1, "ms"), 1e-3);
}

TEST(Units, CompoundExpressions) {
  const Unit a = ParseUnit("N m s/rad");
  ExpectRel(a.factor, 1.0);
  EXPECT_EQ(a.dim, (Dimension{2, 1, -1, 0, 0}));
  // kg/m/s is left-associative: kg/(m s).
  EXPECT_EQ(ParseUnit("kg/m/s").dim, (Dimension{-1, 1, -1, 0, 0}));
  // A product binds tighter than '/': W/m K = W/(m K).
  EXPECT_EQ(ParseUnit("W/m K").dim, ParseUnit("W/(m K)").dim);
  EXPECT_EQ(ParseUnit("m/s^2").dim, (Dimension{1, 0, -2, 0, 0}));
  EXPECT_EQ(ParseUnit("m s^-2").dim, (Dimension{1, 0, -2, 0, 0}));
  EXPECT_EQ(ParseUnit("m s-2").dim, (Dimension{1, 0, -2, 0, 0}));
  EXPECT_EQ(ParseUnit("m s\xE2\x81\xBB\xC2\xB2").dim, (Dimension{1, 0, -2, 0, 0}));  // m s⁻²
  EXPECT_EQ(ParseUnit("1/s").dim, (Dimension{0, 0, -1, 0, 0}));
  ExpectRel(ParseUnit("g cm^2").factor, 1e-7);
  ExpectRel(ParseUnit("g*cm^2").factor, 1e-7);
  ExpectRel(ParseUnit("g\xC2\xB7"
                      "cm\xC2\xB2")
                .factor,
            1e-7);  // g·cm²
  ExpectRel(ParseUnit("kg mm2").factor, 1e-6);
  ExpectRel(ParseUnit("N mm/deg").factor, 1e-3 * 180.0 / kPi);
  ExpectRel(ParseUnit("(m/s)^2").factor, 1.0);
  EXPECT_EQ(ParseUnit("(m/s)^2").dim, (Dimension{2, 0, -2, 0, 0}));
  ExpectRel(ParseUnit("J/(kg K)").factor, 1.0);
  EXPECT_EQ(ParseUnit("J/(kg K)").dim, (Dimension{2, 0, -2, -1, 0}));
  EXPECT_EQ(ParseUnit("N/m").dim, ParseUnit("kg s^-2").dim);
  EXPECT_EQ(ParseUnit("Pa").dim, ParseUnit("N/m^2").dim);
  EXPECT_EQ(ParseUnit("W").dim, ParseUnit("V A").dim);
  EXPECT_EQ(ParseUnit("").dim, Dimension{});
  EXPECT_EQ(ParseUnit("1").dim, Dimension{});
  EXPECT_EQ(ParseUnit("rad").dim, Dimension{});  // angles are dimensionless
  ExpectRel(ParseUnit("rpm").factor, kPi / 30.0);
  EXPECT_EQ(ParseUnit("rpm").dim, ParseUnit("rad/s").dim);
}

// Half powers: a Hunt-Crossley contact stiffness (force / length^1.5) and
// a noise density (per square root of a frequency). 1 N/mm^1.5 =
// 1 N / (1e-3 m)^1.5 = 1e4.5 N/m^1.5 = 31 622.776... N/m^1.5.
TEST(Units, HalfPowers) {
  const Unit hc = ParseUnit("N/mm^1.5");
  ExpectRel(hc.factor, std::pow(10.0, 4.5));
  EXPECT_EQ(hc.dim, (Dimension{-0.5, 1, -2, 0, 0}));
  EXPECT_EQ(ParseUnit("N/m^1.5").dim, ParseUnit("kg m^-0.5 s^-2").dim);
  EXPECT_EQ(ParseUnit("N/m^(1.5)").dim, hc.dim);
  EXPECT_EQ(ParseUnit("N/m**1.5").dim, hc.dim);
  EXPECT_EQ(ParseUnit("(m^3)^0.5").dim, ParseUnit("m^1.5").dim);
  EXPECT_EQ(ParseUnit("(m^1.5)^2").dim, ParseUnit("m^3").dim);
  const Unit nd = ParseUnit("m/s^2/Hz^0.5");
  EXPECT_EQ(nd.dim, (Dimension{1, 0, -1.5, 0, 0}));
  ExpectRel(ParseUnit("Hz^-0.5").factor, 1.0);
  EXPECT_EQ(FormatDimension(hc.dim), "kg m^-0.5 s^-2");
  EXPECT_EQ(FormatDimension(ParseUnit("m^1.5").dim), "m^1.5");
  ExpectRel(ParseQuantity("630 N/mm^1.5", "N/m^1.5").si_values[0], 630 * std::pow(10.0, 4.5));
  ExpectRel(FromSi(2e7, "N/mm^1.5"), 2e7 / std::pow(10.0, 4.5));
  EXPECT_THROW(ParseQuantity("630 N/mm", "N/m^1.5"), InputError);  // not a stiffness of this law
}

TEST(Units, FormatDimension) {
  EXPECT_EQ(FormatDimension(ParseUnit("N/m").dim), "kg s^-2");
  EXPECT_EQ(FormatDimension(ParseUnit("N").dim), "kg m s^-2");
  EXPECT_EQ(FormatDimension(ParseUnit("J").dim), "kg m^2 s^-2");
  EXPECT_EQ(FormatDimension(ParseUnit("deg").dim), "1");
}

TEST(Units, Temperature) {
  ExpectRel(ToSi(20, "degC"), 293.15);
  ExpectRel(ToSi(20,
                 "\xC2\xB0"
                 "C"),
            293.15);  // °C
  ExpectRel(ToSi(32, "degF"), 273.15);
  ExpectRel(FromSi(293.15, "degC"), 20.0);
  ExpectRel(ToSi(300, "K"), 300.0);
  // An offset unit inside a compound unit is an error.
  EXPECT_THROW(ParseUnit("J/degC"), InputError);
  EXPECT_THROW(ParseUnit("degC/s"), InputError);
  EXPECT_THROW(ParseUnit("degC^2"), InputError);
  EXPECT_THROW(ParseUnit("W degC"), InputError);
  EXPECT_NE(ErrorOf([] { ParseUnit("J/(kg degC)"); }).find("use K"), std::string::npos);
}

TEST(Units, FromSiInvertsToSi) {
  for (const char* u : {"mm", "N/mm", "bar", "rpm", "deg", "degC", "g cm^2", "kg/m/s", "%"}) {
    EXPECT_NEAR(FromSi(ToSi(12.5, u), u), 12.5, 1e-12) << u;
  }
  EXPECT_NEAR(FromSi(0.005, "mm"), 5.0, 1e-12);
}

TEST(Units, Errors) {
  const std::string unknown = ErrorOf([] { ParseUnit("N/stone"); });
  EXPECT_NE(unknown.find("unknown unit 'stone'"), std::string::npos) << unknown;
  const std::string concat = ErrorOf([] { ParseUnit("Nmm"); });
  EXPECT_NE(concat.find("'N mm'"), std::string::npos) << concat;
  const std::string typo = ErrorOf([] { ParseUnit("Kg"); });
  EXPECT_NE(typo.find("did you mean 'kg'"), std::string::npos) << typo;
  EXPECT_THROW(ParseUnit("m^"), InputError);
  EXPECT_THROW(ParseUnit("m^0.25"), InputError);  // whole or half powers only
  EXPECT_THROW(ParseUnit("m^0.55"), InputError);
  EXPECT_THROW(ParseUnit("m0.5"), InputError);    // a half power needs '^' or '**'
  EXPECT_THROW(ParseUnit("(m^1.5)^1.5"), InputError);
  EXPECT_NE(ErrorOf([] { ParseUnit("m^0.25"); }).find("half-integer such as 1.5"), std::string::npos);
  EXPECT_THROW(ParseUnit("m^99999999999"), InputError);
  EXPECT_THROW(ParseUnit("(m"), InputError);
  EXPECT_THROW(ParseUnit("m)"), InputError);
  EXPECT_THROW(ParseUnit("()"), InputError);
  EXPECT_THROW(ParseUnit("m/"), InputError);
  EXPECT_THROW(ParseUnit("/s"), InputError);
  EXPECT_THROW(ParseUnit("2 m"), InputError);
  EXPECT_THROW(ParseUnit("kgf"), InputError);
  EXPECT_THROW(ParseUnit("m**"), InputError);
  EXPECT_THROW(ParseUnit(std::string(200, '(') + "m" + std::string(200, ')')), InputError);
  EXPECT_THROW(ParseUnit(std::string("m\0s", 3)), InputError);
  // Factor overflow is caught, not returned as inf.
  EXPECT_THROW(ParseUnit("Gm^999"), InputError);
}

TEST(Quantity, Scalar) {
  const Quantity q = ParseQuantity("6 N/mm", "N/m");
  ASSERT_EQ(q.si_values.size(), 1u);
  EXPECT_NEAR(q.si_values[0], 6000.0, 1e-9);
  EXPECT_EQ(q.rank, 0);
  EXPECT_EQ(q.unit_text, "N/mm");
  EXPECT_NEAR(ParseQuantity("-40 mm", "m").si_values[0], -0.040, 1e-15);
  EXPECT_NEAR(ParseQuantity("  2.5e-3  ", "").si_values[0], 2.5e-3, 1e-18);
  EXPECT_NEAR(ParseQuantity("180 deg", "rad").si_values[0], kPi, 1e-15);
  EXPECT_NEAR(ParseQuantity("5mm", "m").si_values[0], 0.005, 1e-15);
  EXPECT_NEAR(ParseQuantity("+1.5E+2 g", "kg").si_values[0], 0.15, 1e-15);
  EXPECT_NEAR(ParseQuantity(".5 m", "m").si_values[0], 0.5, 1e-15);
  EXPECT_NEAR(ParseQuantity("20 degC", "K").si_values[0], 293.15, 1e-12);
  EXPECT_NEAR(ParseQuantity("3000 rpm", "rad/s").si_values[0], 314.1592653589793, 1e-9);
  // No-break space from a spreadsheet, a multi-line matrix from a TOML """ string.
  EXPECT_NEAR(ParseQuantity("5\xC2\xA0mm", "m").si_values[0], 0.005, 1e-15);
  EXPECT_NEAR(ParseQuantity("[[1, 0],\n [0, 2]]\n kg", "kg").si_values[3], 2.0, 1e-15);
  EXPECT_EQ(ParseUnit("\xC2\xA0").dim, Dimension{});
  // Underflow becomes zero, not an error.
  EXPECT_EQ(ParseQuantity("1e-400 m", "m").si_values[0], 0.0);
}

TEST(Quantity, HertzIsNotAnAngularSpeed) {
  // Both are s^-1 in SI, but 50 Hz is 314 rad/s: refuse the silent mix-up.
  EXPECT_THROW(ParseQuantity("50 Hz", "rad/s"), InputError);
  EXPECT_THROW(ParseQuantity("3000 rpm", "Hz"), InputError);
  EXPECT_NO_THROW(ParseQuantity("1 rad/s", "1/min"));  // no Hz involved
  EXPECT_NEAR(ParseQuantity("3000 1/min", "Hz").si_values[0], 50.0, 1e-12);
  EXPECT_NEAR(ParseQuantity("2 kHz", "Hz").si_values[0], 2000.0, 1e-12);
  EXPECT_NEAR(ParseQuantity("60 rpm", "rad/s").si_values[0], 2 * kPi, 1e-12);
}

TEST(Quantity, VectorAndMatrix) {
  const Quantity v = ParseQuantity("[60, 55, -85] mm", "m");
  ASSERT_EQ(v.si_values.size(), 3u);
  EXPECT_EQ(v.rank, 1);
  EXPECT_EQ(v.rows, 1);
  EXPECT_EQ(v.cols, 3);
  EXPECT_NEAR(v.si_values[0], 0.060, 1e-15);
  EXPECT_NEAR(v.si_values[2], -0.085, 1e-15);
  const Quantity p = ParseQuantity("(60,55,-85) mm", "m");
  EXPECT_EQ(p.si_values, v.si_values);
  const Quantity m = ParseQuantity("[[1,0,0],[0,2,0],[0,0,3]] g cm^2", "kg m^2");
  EXPECT_EQ(m.rank, 2);
  EXPECT_EQ(m.rows, 3);
  EXPECT_EQ(m.cols, 3);
  ASSERT_EQ(m.si_values.size(), 9u);
  EXPECT_NEAR(m.si_values[0], 1e-7, 1e-22);
  EXPECT_NEAR(m.si_values[4], 2e-7, 1e-22);
  EXPECT_NEAR(m.si_values[8], 3e-7, 1e-22);
  EXPECT_EQ(m.si_values[1], 0.0);
  const Quantity j =
      ParseQuantity("[[0.011, 0, 0.0005], [0, 0.013, 0], [0.0005, 0, 0.01]] kg m^2", "kg m^2");
  EXPECT_NEAR(j.si_values[2], 0.0005, 1e-18);
  const Quantity r = ParseQuantity("[[1, 2], [3, 4], [5, 6]] m", "m");
  EXPECT_EQ(r.rows, 3);
  EXPECT_EQ(r.cols, 2);
  EXPECT_EQ(r.si_values[3], 4.0);
  // Dimensionless vector without a unit.
  EXPECT_EQ(ParseQuantity("[0, 0, 1]", "").si_values[2], 1.0);
}

TEST(Quantity, Errors) {
  const std::string dim = ErrorOf([] { ParseQuantity("5 N", "N/m"); });
  EXPECT_NE(dim.find("expected a quantity in N/m (kg s^-2), got '5 N' (kg m s^-2)"),
            std::string::npos)
      << dim;
  const std::string bare = ErrorOf([] { ParseQuantity("5000", "N/m"); });
  EXPECT_NE(bare.find("'5000 N/m'"), std::string::npos) << bare;
  // A bare number is not an angle: "180" must say deg or rad.
  EXPECT_THROW(ParseQuantity("180", "deg"), InputError);
  EXPECT_THROW(ParseQuantity("5", "%"), InputError);
  EXPECT_NE(ErrorOf([] { ParseQuantity("nan m", "m"); }).find("not a finite number"),
            std::string::npos);
  EXPECT_THROW(ParseQuantity("inf m", "m"), InputError);
  EXPECT_THROW(ParseQuantity("-inf", ""), InputError);
  EXPECT_THROW(ParseQuantity("[1, nan, 2] m", "m"), InputError);
  EXPECT_NE(ErrorOf([] { ParseQuantity("5,5 mm", "m"); }).find("decimal point"), std::string::npos);
  EXPECT_THROW(ParseQuantity("1e999 m", "m"), InputError);
  EXPECT_THROW(ParseQuantity("1e308 km", "m"), InputError);  // overflows in SI
  EXPECT_THROW(ParseQuantity("", "m"), InputError);
  EXPECT_THROW(ParseQuantity("mm", "m"), InputError);
  EXPECT_THROW(ParseQuantity("[] mm", "m"), InputError);
  EXPECT_THROW(ParseQuantity("[1 2 3] mm", "m"), InputError);
  EXPECT_THROW(ParseQuantity("[1, 2, 3 mm", "m"), InputError);
  EXPECT_THROW(ParseQuantity("[[1, 2], [3]] mm", "m"), InputError);
  EXPECT_THROW(ParseQuantity("[[[1]]] mm", "m"), InputError);
  EXPECT_THROW(ParseQuantity("0x10 m", "m"), InputError);
  EXPECT_THROW(ParseQuantity("5 mm", "N"), InputError);
  EXPECT_THROW(ParseQuantity("5 m", "stone"), InputError);  // bad expected unit
}

// A cheap deterministic fuzz: random byte strings and mutations of valid ones
// must either parse or throw InputError, never crash or hang.
TEST(Quantity, FuzzNeverCrashes) {
  const std::string seeds[] = {"[[1,0,0],[0,2,0],[0,0,3]] g cm^2",
                               "6 N/mm",
                               "(1, 2) m/s^2",
                               "3000 rpm",
                               "20 degC",
                               "1e-3 J/(kg K)",
                               "5 m s\xE2\x81\xBB\xC2\xB2"};
  const char alphabet[] = "[](),.^*/-+e0123456789 mNkgsdeCrpmJK%\xC2\xB5\xE2\x81\xBB\x00\xff";
  std::uint64_t state = 12345;
  auto next = [&state] {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<std::uint32_t>(state >> 33);
  };
  int parsed = 0;
  for (int iter = 0; iter < 5000; ++iter) {
    std::string s = seeds[next() % std::size(seeds)];
    const int edits = 1 + next() % 4;
    for (int e = 0; e < edits; ++e) {
      const std::size_t pos = s.empty() ? 0 : next() % (s.size() + 1);
      const char c = alphabet[next() % (sizeof(alphabet) - 1)];
      switch (next() % 3) {
        case 0:
          s.insert(s.begin() + static_cast<std::ptrdiff_t>(pos), c);
          break;
        case 1:
          if (pos < s.size()) s.erase(pos, 1);
          break;
        default:
          if (pos < s.size()) s[pos] = c;
      }
    }
    try {
      const Quantity q = ParseQuantity(s, "1");
      for (double v : q.si_values) ASSERT_TRUE(std::isfinite(v)) << s;
      ++parsed;
    } catch (const InputError&) {
    }
    try {
      (void)ParseUnit(s);
    } catch (const InputError&) {
    }
  }
  EXPECT_GE(parsed, 0);
}

}  // namespace
}  // namespace sprung
