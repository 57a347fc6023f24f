#include <gtest/gtest.h>
#include <unistd.h>
#include <xlsxwriter.h>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include "sprung/doe/factors.h"
#include "sprung/random.h"
#include "sprung/errors.h"

namespace sprung::doe {
namespace {

namespace fs = std::filesystem;
const fs::path kData = fs::path(SPRUNG_TEST_DATA_DIR) / "doe";

fs::path SheetTempDir(const std::string& name) {
  const fs::path p =
      fs::path(::testing::TempDir()) / ("sprung_doe_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

fs::path WriteText(const fs::path& dir, const std::string& name, const std::string& text) {
  const fs::path p = dir / name;
  std::ofstream(p, std::ios::binary) << text;
  return p;
}

// Expects an InputError whose message contains every fragment.
template <typename F>
void ExpectInputError(F f, std::initializer_list<std::string> fragments) {
  try {
    f();
    ADD_FAILURE() << "no InputError thrown";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    for (const auto& frag : fragments) {
      EXPECT_NE(msg.find(frag), std::string::npos) << "message: " << msg << "\nmissing: " << frag;
    }
  }
}

TEST(DoeMapUnit, UniformLogUniformDiscrete) {
  Factor f;
  f.name = "k";
  f.key = "spring.k";
  f.low = 4;
  f.high = 8;
  EXPECT_DOUBLE_EQ(MapUnit(f, 0.0).value, 4.0);
  EXPECT_DOUBLE_EQ(MapUnit(f, 0.25).value, 5.0);
  EXPECT_DOUBLE_EQ(MapUnit(f, 1.0).value, 8.0);
  EXPECT_EQ(MapUnit(f, 0.25).text, "5");
  f.distribution = Distribution::kLogUniform;
  f.low = 0.1;
  f.high = 10;
  EXPECT_NEAR(MapUnit(f, 0.5).value, 1.0, 1e-15);  // geometric midpoint
  EXPECT_NEAR(MapUnit(f, 0.25).value, std::sqrt(0.1), 1e-15);
  EXPECT_DOUBLE_EQ(MapUnit(f, 1.0).value, 10.0);
  f.distribution = Distribution::kDiscrete;
  f.levels = {"nominal", "hot", "cold"};
  EXPECT_EQ(MapUnit(f, 0.0).text, "nominal");
  EXPECT_EQ(MapUnit(f, 0.3333).text, "nominal");
  EXPECT_EQ(MapUnit(f, 0.3334).text, "hot");
  EXPECT_EQ(MapUnit(f, 0.9999).text, "cold");
  EXPECT_EQ(MapUnit(f, 1.0).text, "cold");
  EXPECT_TRUE(MapUnit(f, 0.5).is_text());
  f.levels = {"3", "4"};
  EXPECT_EQ(MapUnit(f, 0.7).value, 4.0);
  EXPECT_FALSE(MapUnit(f, 0.7).is_text());
}

TEST(DoeMapUnit, TruncatedNormalInvertsItsCdf) {
  Factor f;
  f.name = "t";
  f.key = "motor.torque_scale";
  f.distribution = Distribution::kNormal;
  f.mean = 1.0;
  f.sd = 0.1;
  f.low = 0.8;
  f.high = 1.25;
  const double pa = NormalCdf(-2.0), pb = NormalCdf(2.5);
  for (double u : {0.0, 0.01, 0.3, 0.5, 0.9, 0.999, 1.0}) {
    const double x = MapUnit(f, u).value;
    EXPECT_GE(x, f.low);
    EXPECT_LE(x, f.high);
    EXPECT_NEAR((NormalCdf((x - 1.0) / 0.1) - pa) / (pb - pa), u, 1e-12) << u;
  }
  // Interval far in the upper tail (mirrored computation keeps precision).
  f.low = 1.6;
  f.high = 1.7;  // 6 to 7 sd above the mean
  const double x = MapUnit(f, 0.5).value;
  EXPECT_GT(x, 1.6);
  EXPECT_LT(x, 1.62);
}

TEST(DoeFormatNumber, ShortestRoundTrip) {
  EXPECT_EQ(FormatNumber(0.1), "0.1");
  EXPECT_EQ(FormatNumber(5), "5");
  EXPECT_EQ(FormatNumber(-2.5e-7), "-2.5e-07");
  const double x = 1.0 / 3.0;
  double back = 0;
  ASSERT_TRUE(ParseNumber(FormatNumber(x), false, &back));
  EXPECT_EQ(back, x);
  EXPECT_TRUE(ParseNumber(" 1,5 ", true, &back));
  EXPECT_EQ(back, 1.5);
  EXPECT_FALSE(ParseNumber("1,5", false, &back));
  EXPECT_FALSE(ParseNumber("1.5 mm", false, &back));
  EXPECT_TRUE(ParseNumber("+3", false, &back));
  EXPECT_EQ(back, 3.0);
}

// FormatNumber writes numbers with its own shortest formatter
// (doe/src/shortest_number.cpp): the characters must be std::to_chars's,
// for every binary exponent (each significand's edge values: the irregular
// spacing at 2^52, the largest, and their neighbours), random bit patterns,
// short decimals and their neighbours (interval ends exactly on a
// decimal), values exactly halfway between two shortest decimals (ties to
// even), integers, both notations and the change between them.
TEST(DoeFormatNumber, SameCharactersAsToChars) {
  std::size_t checked = 0, differ = 0;
  std::string first_difference;
  const auto check = [&](double v) {
    char buf[64];
    const std::string expected(buf, std::to_chars(buf, buf + sizeof(buf), v).ptr);
    const std::string got = FormatNumber(v);
    ++checked;
    if (got != expected && differ++ == 0) first_difference = expected + " written as " + got;
  };
  Rng rng(16);
  for (std::uint64_t biased = 0; biased < 2047; ++biased) {
    for (const std::uint64_t fraction : {std::uint64_t{0}, std::uint64_t{1}, std::uint64_t{2},
                                         (std::uint64_t{1} << 51), (std::uint64_t{1} << 52) - 1}) {
      const std::uint64_t bits = biased << 52 | fraction;
      double v;
      std::memcpy(&v, &bits, sizeof(v));
      for (const double w : {v, -v, std::nextafter(v, 0.0), std::nextafter(v, 1e308)}) check(w);
    }
    for (int i = 0; i < 40; ++i) {
      const std::uint64_t bits = biased << 52 | (rng.Next() & ((std::uint64_t{1} << 52) - 1));
      double v;
      std::memcpy(&v, &bits, sizeof(v));
      check(v);
    }
  }
  for (int i = 0; i < 200000; ++i) {
    const std::uint64_t bits = rng.Next();
    double v;
    std::memcpy(&v, &bits, sizeof(v));
    if (std::isfinite(v)) check(v);
  }
  for (int e = -25; e <= 25; ++e)
    for (int k = 1; k < 400; k += 3) {
      const double v = k * std::pow(10.0, e);
      for (const double w : {v, -v, std::nextafter(v, 0.0), std::nextafter(v, 1e308)}) check(w);
    }
  for (long k = 1; k < 200000; k += 7) {
    check(static_cast<double>(k));
    check(k / 1000.0);
    check(std::ldexp(static_cast<double>(4 * k + 1), 46 - 2));  // halfway: ...x.25, ...x.75 at 2^50
    check(k * 1e14);
  }
  EXPECT_EQ(FormatNumber(1316436775194682.25), "1316436775194682.2");  // tie: the even digit
  EXPECT_EQ(FormatNumber(4.75e21), "4.75e+21");  // the decimal on the interval's (even) end
  EXPECT_EQ(FormatNumber(1e-5), "1e-05");
  EXPECT_EQ(FormatNumber(0.0001), "1e-04");  // shorter than 0.0001
  EXPECT_EQ(FormatNumber(0.001), "0.001");   // as long as 1e-03: fixed
  EXPECT_EQ(FormatNumber(123456789012345680.0), "123456789012345680");  // std::to_chars's fixed integer
  EXPECT_GT(checked, 400000u);
  EXPECT_EQ(differ, 0u) << "of " << checked << " numbers; the first: " << first_difference;
}

TEST(DoeFactorSheet, CsvCommaDecimalPoint) {
  const auto f = ReadFactorSheet(kData / "factors_comma.csv");
  ASSERT_EQ(f.size(), 5u);
  EXPECT_EQ(f[0].name, "k_axial");
  EXPECT_EQ(f[0].key, "spring[*].axial.k");
  EXPECT_EQ(f[0].distribution, Distribution::kUniform);
  EXPECT_EQ(f[0].low, 4.0);
  EXPECT_EQ(f[0].high, 8.0);
  EXPECT_EQ(f[0].unit, "N/mm");
  EXPECT_EQ(f[1].distribution, Distribution::kLogUniform);
  EXPECT_EQ(f[1].unit, "N s/m");
  EXPECT_EQ(f[2].distribution, Distribution::kNormal);
  EXPECT_EQ(f[2].mean, 1.0);
  EXPECT_EQ(f[2].sd, 0.1);
  EXPECT_EQ(f[3].levels, (std::vector<std::string>{"nominal", "hot", "cold"}));
  EXPECT_EQ(f[4].levels, (std::vector<std::string>{"3", "4"}));
}

TEST(DoeFactorSheet, CsvSemicolonDecimalCommaBomCrlf) {
  const auto f = ReadFactorSheet(kData / "factors_semicolon.csv");
  ASSERT_EQ(f.size(), 2u);
  EXPECT_EQ(f[0].name, "k_axial");  // BOM stripped
  EXPECT_EQ(f[0].low, 4.5);
  EXPECT_EQ(f[0].high, 8.25);
  EXPECT_EQ(f[1].distribution, Distribution::kLogUniform);
  EXPECT_EQ(f[1].low, 0.25);
  EXPECT_EQ(f[1].high, 1.5);
  EXPECT_EQ(f[1].unit, "kg");
}

// Unquoted fields are trimmed, quoted ones keep their separators (CRLF lines).
TEST(DoeFactorSheet, QuotedFieldsBlanksAndCrlf) {
  const fs::path dir = SheetTempDir("quoted_crlf");
  const fs::path p = WriteText(dir, "f.csv",
                               "name,key,distribution,low,high,unit\r\n"
                               " k_axial ,spring[*].axial.k,uniform, 4 ,8,\"N/mm\"\r\n"
                               "\"curve, hot\",motor.curve,discrete,,,\"\"\r\n");
  ExpectInputError([&] { ReadFactorSheet(p); }, {"curve, hot"});  // a discrete factor without levels
  const fs::path q = WriteText(dir, "g.csv",
                               "name,key,distribution,low,high,unit\r\n"
                               " k_axial ,spring[*].axial.k,uniform, 4 ,8,\"N/mm\"\r\n");
  const auto f = ReadFactorSheet(q);
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(f[0].name, "k_axial");
  EXPECT_EQ(f[0].low, 4.0);
  EXPECT_EQ(f[0].unit, "N/mm");
}

TEST(DoeFactorSheet, ErrorsNameFileRowAndColumn) {
  const fs::path dir = SheetTempDir("sheet_errors");
  ExpectInputError([&] { ReadFactorSheet(kData / "factors_bad_distribution.csv"); },
                   {"factors_bad_distribution.csv:3", "column 'distribution' (C)", "weibull",
                    "expected uniform, loguniform, normal or discrete"});
  const std::string head = "name,key,distribution,low,high,unit\n";
  ExpectInputError(
      [&] { ReadFactorSheet(WriteText(dir, "lh.csv", head + "k,a.k,uniform,8,4,N/mm\n")); },
      {"lh.csv:2", "column 'low' (D)", "greater than high", "8", "4"});
  ExpectInputError(
      [&] { ReadFactorSheet(WriteText(dir, "log.csv", head + "k,a.k,loguniform,0,4,N/mm\n")); },
      {"log.csv:2", "column 'low'", "low > 0"});
  ExpectInputError(
      [&] {
        ReadFactorSheet(WriteText(dir, "miss.csv", "name,key,distribution,low\nk,a.k,uniform,1\n"));
      },
      {"miss.csv:2", "missing column 'high'", "name, key, distribution, low"});
  ExpectInputError(
      [&] { ReadFactorSheet(WriteText(dir, "quote.csv", head + "k,a.k,uniform,1,2,\"N/mm\n")); },
      {"quote.csv:2", "unterminated quote in cell 6"});
  ExpectInputError(
      [&] { ReadFactorSheet(WriteText(dir, "after.csv", head + "\"k\"x,a.k,uniform,1,2,\n")); },
      {"after.csv:2", "text after the closing quote in cell 1"});
  ExpectInputError([&] { ReadFactorSheet(WriteText(dir, "nokey.csv", "name,low,high\nk,1,2\n")); },
                   {"nokey.csv", "missing column 'key'"});
  ExpectInputError(
      [&] { ReadFactorSheet(WriteText(dir, "unk.csv", "name,key,lo,high\nk,a.k,1,2\n")); },
      {"unk.csv:1", "unknown column 'lo'", "(C)"});
  ExpectInputError(
      [&] {
        ReadFactorSheet(
            WriteText(dir, "dup.csv", head + "k,a.k,uniform,1,2,\nk,b.k,uniform,1,2,\n"));
      },
      {"dup.csv:3", "column 'name' (A)", "duplicate factor 'k'", "dup.csv:2"});
  ExpectInputError(
      [&] {
        ReadFactorSheet(
            WriteText(dir, "dupkey.csv", head + "k,a.k,uniform,1,2,\nj,a.k,uniform,1,2,\n"));
      },
      {"dupkey.csv:3", "duplicate case key 'a.k'"});
  ExpectInputError(
      [&] { ReadFactorSheet(WriteText(dir, "num.csv", head + "k,a.k,uniform,one,2,\n")); },
      {"num.csv:2", "column 'low' (D)", "'one' is not a number"});
  // Default unit check: sprung::ParseUnit.
  ExpectInputError(
      [&] { ReadFactorSheet(WriteText(dir, "unit0.csv", head + "k,a.k,uniform,1,2,N/furlong\n")); },
      {"unit0.csv:2", "column 'unit' (F)", "unknown unit 'N/furlong'"});
  SheetOptions no_check;
  no_check.check_units = false;
  EXPECT_EQ(ReadFactorSheet(WriteText(dir, "unit1.csv", head + "k,a.k,uniform,1,2,N/furlong\n"),
                            no_check)[0]
                .unit,
            "N/furlong");
  // Unit check by a caller-provided parser.
  SheetOptions opt;
  opt.validate_unit = [](std::string_view u) {
    if (u != "N/mm" && u != "kg") throw InputError("unknown unit token '" + std::string(u) + "'");
  };
  ExpectInputError(
      [&] {
        ReadFactorSheet(WriteText(dir, "unit.csv", head + "k,a.k,uniform,1,2,N/furlong\n"), opt);
      },
      {"unit.csv:2", "column 'unit' (F)", "unknown unit 'N/furlong'"});
  // Case validation callback: rethrown with sheet, row and column.
  opt.validate_unit = nullptr;
  opt.validate_factor = [](const Factor& f) {
    if (f.key.rfind("spring", 0) != 0) throw std::runtime_error("unknown case key '" + f.key + "'");
  };
  ExpectInputError(
      [&] {
        ReadFactorSheet(
            WriteText(dir, "case.csv", head + "k,spring.k,uniform,1,2,\nm,pmp.mass,uniform,1,2,\n"),
            opt);
      },
      {"case.csv:3", "column 'key' (B)", "factor 'm'", "unknown case key 'pmp.mass'"});
  ExpectInputError([&] { ReadFactorSheet(dir / "absent.csv"); }, {"absent.csv", "cannot open"});
}

// Writes a factor sheet with libxlsxwriter (shared strings, or inline strings
// in constant-memory mode), on a second worksheet named "Factors".
void WriteXlsx(const fs::path& path, bool constant_memory) {
  lxw_workbook_options o = {};
  o.constant_memory = constant_memory ? LXW_TRUE : LXW_FALSE;
  lxw_workbook* wb = workbook_new_opt(path.c_str(), &o);
  lxw_worksheet* notes = workbook_add_worksheet(wb, "Notes");
  worksheet_write_string(notes, 0, 0, "not the factors", nullptr);
  lxw_worksheet* ws = workbook_add_worksheet(wb, "Factors");
  const char* head[] = {"name", "key", "distribution", "low", "high", "unit", "levels"};
  for (int c = 0; c < 7; ++c)
    worksheet_write_string(ws, 0, static_cast<lxw_col_t>(c), head[c], nullptr);
  worksheet_write_string(ws, 1, 0, "k_axial", nullptr);
  worksheet_write_string(ws, 1, 1, "spring[*].axial.k", nullptr);
  worksheet_write_string(ws, 1, 2, "uniform", nullptr);
  worksheet_write_number(ws, 1, 3, 4.5, nullptr);
  worksheet_write_number(ws, 1, 4, 8, nullptr);
  worksheet_write_string(ws, 1, 5, "N/mm", nullptr);
  // Row 3 left empty; row 4 with a gap in column G (levels) and a late column.
  worksheet_write_string(ws, 3, 0, "curve", nullptr);
  worksheet_write_string(ws, 3, 1, "motor.curve", nullptr);
  worksheet_write_string(ws, 3, 2, "discrete", nullptr);
  worksheet_write_string(ws, 3, 6, "nominal|hot", nullptr);
  worksheet_write_string(ws, 4, 0, "bad", nullptr);
  worksheet_write_string(ws, 4, 1, "x.y", nullptr);
  worksheet_write_string(ws, 4, 2, "uniform", nullptr);
  worksheet_write_number(ws, 4, 3, 9, nullptr);
  worksheet_write_number(ws, 4, 4, 1, nullptr);
  ASSERT_EQ(workbook_close(wb), LXW_NO_ERROR);
}

TEST(DoeFactorSheet, XlsxSharedAndInlineStringsNamedSheet) {
  const fs::path dir = SheetTempDir("xlsx");
  for (bool cm : {false, true}) {
    const fs::path p = dir / (cm ? "inline.xlsx" : "shared.xlsx");
    WriteXlsx(p, cm);
    SheetOptions opt;
    opt.sheet = "Factors";
    // Row 5 has low > high: the error names the sheet and the cell.
    ExpectInputError([&] { ReadFactorSheet(p, opt); }, {p.filename().string(), "[Factors] cell D5",
                                                        "column 'low'", "greater than high"});
    opt.validate_factor = [](const Factor& f) {};
    // First sheet is "Notes": not a factor sheet.
    ExpectInputError([&] { ReadFactorSheet(p); }, {"[Notes]", "unknown column 'not the factors'"});
    opt.sheet = "Nope";
    ExpectInputError([&] { ReadFactorSheet(p, opt); }, {"no worksheet named 'Nope'", "'Factors'"});
  }
}

TEST(DoeFactorSheet, XlsxValuesReadExactly) {
  const fs::path dir = SheetTempDir("xlsx_values");
  const fs::path p = dir / "f.xlsx";
  lxw_workbook* wb = workbook_new(p.c_str());
  lxw_worksheet* ws = workbook_add_worksheet(wb, nullptr);
  const char* head[] = {"name", "key", "low", "high", "unit", "distribution", "levels"};
  for (int c = 0; c < 7; ++c)
    worksheet_write_string(ws, 0, static_cast<lxw_col_t>(c), head[c], nullptr);
  worksheet_write_string(ws, 1, 0, "k", nullptr);
  worksheet_write_string(ws, 1, 1, "spring.k", nullptr);
  worksheet_write_number(ws, 1, 2, 0.125, nullptr);
  worksheet_write_number(ws, 1, 3, 1e5, nullptr);
  worksheet_write_string(ws, 1, 4, "N/m", nullptr);
  worksheet_write_string(ws, 1, 5, "loguniform", nullptr);
  worksheet_write_string(ws, 2, 0, "n", nullptr);
  worksheet_write_string(ws, 2, 1, "suspension.count", nullptr);
  worksheet_write_string(ws, 2, 5, "discrete", nullptr);
  worksheet_write_string(ws, 2, 6, "3|4", nullptr);
  worksheet_write_string(ws, 3, 0, "m", nullptr);
  worksheet_write_string(ws, 3, 1, "pump.mass", nullptr);
  worksheet_write_string(ws, 3, 2, "0.25", nullptr);  // a number stored as text
  worksheet_write_number(ws, 3, 3, 30, nullptr);
  worksheet_write_string(ws, 3, 4, "kg", nullptr);
  ASSERT_EQ(workbook_close(wb), LXW_NO_ERROR);
  const auto f = ReadFactorSheet(p);
  ASSERT_EQ(f.size(), 3u);
  EXPECT_EQ(f[2].low, 0.25);
  EXPECT_EQ(f[2].high, 30.0);
  EXPECT_EQ(f[0].low, 0.125);
  EXPECT_EQ(f[0].high, 1e5);
  EXPECT_EQ(f[0].distribution, Distribution::kLogUniform);
  EXPECT_EQ(f[1].levels, (std::vector<std::string>{"3", "4"}));
}

TEST(DoeDesignSheet, InlineUnitsRunIdsAndStrings) {
  const auto d = ReadDesignSheet(kData / "design_inline_units.csv");
  ASSERT_EQ(d.size(), 3u);
  EXPECT_EQ(d.keys,
            (std::vector<std::string>{"spring[*].axial.k", "motor.curve", "motor.torque_scale"}));
  EXPECT_EQ(d.units, (std::vector<std::string>{"N/mm", "", ""}));
  EXPECT_EQ(d.run_ids, (std::vector<std::size_t>{10, 11, 12}));
  EXPECT_EQ(d.rows[1][0].value, 6.25);
  EXPECT_EQ(d.rows[1][1].text, "hot");
  EXPECT_TRUE(d.rows[1][1].is_text());
  EXPECT_EQ(d.rows[2][2].value, 1.1);
}

TEST(DoeDesignSheet, UnitRowAndDecimalComma) {
  const auto d = ReadDesignSheet(kData / "design_unit_row.csv");
  ASSERT_EQ(d.size(), 2u);
  EXPECT_EQ(d.units, (std::vector<std::string>{"N/mm", "kg", ""}));
  EXPECT_EQ(d.run_ids, (std::vector<std::size_t>{0, 1}));
  EXPECT_EQ(d.rows[0][0].value, 5.5);
  EXPECT_EQ(d.rows[1][1].value, 2.5);
  EXPECT_EQ(d.rows[1][2].text, "hot");
}

TEST(DoeDesignSheet, Errors) {
  const fs::path dir = SheetTempDir("design_errors");
  ExpectInputError([&] { ReadDesignSheet(WriteText(dir, "dupid.csv", "run_id,a.k\n1,2\n1,3\n")); },
                   {"dupid.csv:3", "duplicate run_id 1"});
  ExpectInputError([&] { ReadDesignSheet(WriteText(dir, "badid.csv", "run_id,a.k\n1.5,2\n")); },
                   {"badid.csv:2", "column 'run_id' (A)", "not a non-negative integer"});
  ExpectInputError([&] { ReadDesignSheet(WriteText(dir, "empty.csv", "run_id,a.k\n1,\n")); },
                   {"empty.csv:2", "column 'a.k' (B)", "empty cell"});
  ExpectInputError([&] { ReadDesignSheet(WriteText(dir, "dupk.csv", "a.k,a.k\n1,2\n")); },
                   {"dupk.csv:1", "duplicate case key 'a.k'"});
  SheetOptions opt;
  opt.validate_factor = [](const Factor& f) {
    if (f.key != "a.k") throw InputError("unknown case key '" + f.key + "'");
  };
  ExpectInputError([&] { ReadDesignSheet(WriteText(dir, "key.csv", "a.k,b.k\n1,2\n"), opt); },
                   {"key.csv:1", "column 'b.k' (B)", "unknown case key 'b.k'"});
}

}  // namespace
}  // namespace sprung::doe
