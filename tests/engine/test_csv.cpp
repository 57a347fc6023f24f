// Tests for the numeric CSV reader (sprung/csv.h).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "expect_error.h"
#include "sprung/csv.h"
#include "sprung/errors.h"

namespace sprung {
namespace {

using test::ErrorOf;
using test::Contains;



TEST(Csv, CommaSeparated) {
  const CsvTable t = ParseCsv("time_s,pressure_pa\n0,1e5\n0.5,1.5e5\n", "p.csv");
  ASSERT_EQ(t.columns.size(), 2u);
  EXPECT_EQ(t.columns[0], "time_s");
  EXPECT_EQ(t.rows(), 2u);
  EXPECT_DOUBLE_EQ(t.Column("pressure_pa")[1], 1.5e5);
  EXPECT_EQ(t.line_of_row[0], 2);
  EXPECT_EQ(t.line_of_row[1], 3);
  EXPECT_EQ(t.Find("time_s"), 0);
  EXPECT_EQ(t.Find("nope"), -1);
}

TEST(Csv, SemicolonDecimalCommaBomCrlf) {
  // What a German-locale spreadsheet writes.
  const std::string text =
      "\xEF\xBB\xBF"
      "speed_rpm;torque_nm\r\n"
      "0;1,25\r\n"
      "2900,5;-0,5\r\n"
      "\r\n"
      "3000;0\r\n";
  const CsvTable t = ParseCsv(text, "motor.csv");
  ASSERT_EQ(t.columns.size(), 2u);
  EXPECT_EQ(t.columns[0], "speed_rpm");  // BOM stripped
  ASSERT_EQ(t.rows(), 3u);
  EXPECT_DOUBLE_EQ(t.Column("torque_nm")[0], 1.25);
  EXPECT_DOUBLE_EQ(t.Column("speed_rpm")[1], 2900.5);
  EXPECT_DOUBLE_EQ(t.Column("torque_nm")[1], -0.5);
  EXPECT_EQ(t.line_of_row[2], 5);  // blank line skipped but counted
}

TEST(Csv, TabSeparatedAndLoneCr) {
  const CsvTable t = ParseCsv("a\tb\r1\t2\r3,5\t4\r", "tab.txt");
  ASSERT_EQ(t.rows(), 2u);
  EXPECT_DOUBLE_EQ(t.data[0][1], 3.5);
  EXPECT_DOUBLE_EQ(t.data[1][1], 4.0);
}

TEST(Csv, QuotesCommentsHeaderKeys) {
  const std::string text =
      "# accelerometer_position_mm: 60, 0, -20\n"
      "# sample_rate_hz: 10000\n"
      "#just a comment\n"
      "\"time_s\", \"acc, x (m/s2)\" ,acc_z_ms2\n"
      "0, \"1.5\", 2\n"
      "# a comment between rows\n"
      "1e-4,-1.5,  3  \n";
  const CsvTable t = ParseCsv(text, "bench.csv");
  ASSERT_EQ(t.columns.size(), 3u);
  EXPECT_EQ(t.columns[1], "acc, x (m/s2)");
  EXPECT_EQ(t.header.at("accelerometer_position_mm"), "60, 0, -20");
  EXPECT_EQ(t.header.at("sample_rate_hz"), "10000");
  EXPECT_EQ(t.header.size(), 2u);
  ASSERT_EQ(t.rows(), 2u);
  EXPECT_DOUBLE_EQ(t.data[1][0], 1.5);
  EXPECT_DOUBLE_EQ(t.data[0][1], 1e-4);
  EXPECT_DOUBLE_EQ(t.data[2][1], 3.0);
  EXPECT_EQ(t.line_of_row[1], 7);
}

TEST(Csv, TrailingSeparatorsAndEmptyRows) {
  // Spreadsheets often leave "a,b," and ",," lines.
  const CsvTable t = ParseCsv("a,b,\n1,2,\n,,\n3,4\n", "x.csv");
  EXPECT_EQ(t.columns.size(), 2u);
  EXPECT_EQ(t.rows(), 2u);
}

TEST(Csv, SplitCsvLine) {
  const auto c = SplitCsvLine(R"(1,"a ""quoted"", b", x ,)", ',');
  ASSERT_EQ(c.size(), 4u);
  EXPECT_EQ(c[0], "1");
  EXPECT_EQ(c[1], "a \"quoted\", b");
  EXPECT_EQ(c[2], " x ");
  EXPECT_EQ(c[3], "");
  EXPECT_EQ(SplitCsvLine("", ';').size(), 1u);
  EXPECT_THROW(SplitCsvLine("1,\"abc", ','), InputError);
  EXPECT_THROW(SplitCsvLine("\"a\"b,1", ','), InputError);
}

// The factor sheets' form: unquoted cells trimmed, quoted ones kept inside
// their quotes; a tab separator is not a blank.
TEST(Csv, SplitCsvLineTrimsUnquotedCellsOnly) {
  const auto c = SplitCsvLine(" k_axial ,\t4 , \" N/mm \" ,,x", ',', /*trim_unquoted=*/true);
  ASSERT_EQ(c.size(), 5u);
  EXPECT_EQ(c[0], "k_axial");
  EXPECT_EQ(c[1], "4");
  EXPECT_EQ(c[2], " N/mm ");
  EXPECT_EQ(c[3], "");
  EXPECT_EQ(c[4], "x");
  const auto t = SplitCsvLine(" a \t\t b\t", '\t', /*trim_unquoted=*/true);
  ASSERT_EQ(t.size(), 4u);
  EXPECT_EQ(t[0], "a");
  EXPECT_EQ(t[1], "");
  EXPECT_EQ(t[2], "b");
  EXPECT_EQ(t[3], "");
}

TEST(Csv, MissingValues) {
  CsvReadOptions opt;
  opt.allow_missing = true;
  const CsvTable t = ParseCsv("a,b\n1,\n2,NaN\n3,4\n", "m.csv", opt);
  EXPECT_TRUE(std::isnan(t.data[1][0]));
  EXPECT_TRUE(std::isnan(t.data[1][1]));
  EXPECT_DOUBLE_EQ(t.data[1][2], 4.0);
  const std::string e = ErrorOf([] { ParseCsv("a,b\n1,\n", "m.csv"); });
  EXPECT_TRUE(Contains(e, "m.csv:2: column 'b': empty cell")) << e;
  EXPECT_THROW(ParseCsv("a,b\n1,nan\n", "m.csv"), InputError);
  EXPECT_THROW(ParseCsv("a,b\n1,inf\n", "m.csv", opt), InputError);  // inf never accepted
}

TEST(Csv, Errors) {
  const std::string ragged = ErrorOf([] { ParseCsv("a,b,c\n1,2,3\n4,5\n", "r.csv"); });
  EXPECT_TRUE(Contains(ragged, "r.csv:3: 2 cells, expected 3")) << ragged;
  const std::string text = ErrorOf([] { ParseCsv("x,y\n1,2\n3,abc\n", "t.csv"); });
  EXPECT_TRUE(Contains(text, "t.csv:3: column 'y': 'abc' is not a number")) << text;
  const std::string dup = ErrorOf([] { ParseCsv("x,y,x\n1,2,3\n", "d.csv"); });
  EXPECT_TRUE(Contains(dup, "d.csv:1: duplicate column name 'x' (columns 1 and 3)")) << dup;
  EXPECT_TRUE(Contains(ErrorOf([] { ParseCsv("", "e.csv"); }), "empty file"));
  EXPECT_TRUE(Contains(ErrorOf([] { ParseCsv("# only\n\n", "e.csv"); }), "empty file"));
  EXPECT_TRUE(Contains(ErrorOf([] { ParseCsv("a,b\n", "h.csv"); }), "no data rows"));
  EXPECT_TRUE(Contains(ErrorOf([] { ParseCsv("1,2\n3,4\n", "n.csv"); }), "header line"));
  EXPECT_TRUE(Contains(ErrorOf([] { ParseCsv("a,,b\n1,2,3\n", "n.csv"); }), "no name"));
  // Decimal comma with a comma separator is a clear error, not a silent split.
  EXPECT_THROW(ParseCsv("a,b\n1,5,2\n", "c.csv"), InputError);
  // Both separators of thousands and decimals: ambiguous.
  EXPECT_THROW(ParseCsv("a;b\n1.000,5;2\n", "c.csv"), InputError);
  EXPECT_TRUE(
      Contains(ErrorOf([] { ParseCsv(std::string("a,b\n1,\0\n", 8), "bin"); }), "NUL byte"));
  EXPECT_TRUE(Contains(ErrorOf([] {
                         ParseCsv(
                             "\xFF\xFE"
                             "a\0,\0",
                             "u16.csv");
                       }),
                       "UTF-16"));
  EXPECT_TRUE(Contains(ErrorOf([] { ParseCsv("a,b\n1,\"2\n", "q.csv"); }), "q.csv:2:"));
  EXPECT_TRUE(Contains(ErrorOf([] { ParseCsv("a,b\n1,1e999\n", "o.csv"); }), "out of range"));
}

TEST(Csv, HugeLinesAndSeparatorOnlyHeader) {
  EXPECT_TRUE(Contains(ErrorOf([] { ParseCsv(std::string(1 << 20, ',') + "\n1\n", "h.csv"); }),
                       "no column names"));
  std::string wide = "a";
  std::string row = "1";
  for (int i = 1; i < 20000; ++i) {
    wide += ",c" + std::to_string(i);
    row += ",2.5";
  }
  const CsvTable t = ParseCsv(wide + "\n" + row + "\n", "wide.csv");
  EXPECT_EQ(t.columns.size(), 20000u);
  EXPECT_DOUBLE_EQ(t.data[19999][0], 2.5);
  EXPECT_THROW(ParseCsv("a\n" + std::string(1 << 20, '9') + "\n", "long.csv"), InputError);
}

TEST(Csv, RequiredColumnsAndColumnLookup) {
  CsvReadOptions opt;
  opt.required_columns = {"time_s", "crank_speed_rpm"};
  const std::string e = ErrorOf([&] { ParseCsv("time_s,crank_sped_rpm\n0,1\n", "b.csv", opt); });
  EXPECT_TRUE(Contains(e, "missing column 'crank_speed_rpm'")) << e;
  EXPECT_TRUE(Contains(e, "did you mean 'crank_sped_rpm'")) << e;
  EXPECT_TRUE(Contains(e, "time_s, crank_sped_rpm")) << e;
  const CsvTable t = ParseCsv("time_s,x\n0,1\n", "b.csv");
  const std::string c = ErrorOf([&] { t.Column("y"); });
  EXPECT_TRUE(Contains(c, "no column 'y'")) << c;
}

TEST(Csv, OptionsValidate) {
  CsvReadOptions opt;
  EXPECT_NO_THROW(opt.Validate());
  opt.separator = '|';
  EXPECT_THROW(opt.Validate(), InputError);
  opt.separator = ';';
  opt.comment = ';';
  EXPECT_THROW(opt.Validate(), InputError);
  opt.comment = '#';
  opt.required_columns = {"a", "a"};
  EXPECT_THROW(opt.Validate(), InputError);
  // Forced separator: a ';' file read as ',' is one column with text.
  CsvReadOptions comma;
  comma.separator = ',';
  EXPECT_THROW(ParseCsv("a;b\n1;2\n", "f.csv", comma), InputError);
}

TEST(Csv, ReadFileAndSharedPressureMap) {
  const auto dir = std::filesystem::temp_directory_path() / "sprung_test_csv";
  std::filesystem::create_directories(dir);
  const auto file = dir / "small.csv";
  {
    std::ofstream out(file, std::ios::binary);
    out << "x_m;y_n\r\n0;0\r\n0,01;50\r\n";
  }
  const CsvTable t = ReadCsv(file);
  EXPECT_DOUBLE_EQ(t.Column("x_m")[1], 0.01);
  EXPECT_EQ(t.path, file);
  std::filesystem::remove_all(dir);
  EXPECT_TRUE(Contains(ErrorOf([&] { ReadCsv(file); }), "no such file"));

  // The household map (the case's copy of shared/spec/pmap_household.csv,
  // present in every checkout).
  const std::filesystem::path pmap =
      std::filesystem::path(SPRUNG_SOURCE_DIR) / "cases" / "household-r600a" / "pmap_household.csv";
  const CsvTable p = ReadCsv(pmap);
  ASSERT_EQ(p.columns.size(), 2u);
  EXPECT_EQ(p.columns[0], "crank_angle_deg");
  EXPECT_EQ(p.rows(), 721u);
  EXPECT_DOUBLE_EQ(p.Column("crank_angle_deg").front(), -180.0);
  EXPECT_DOUBLE_EQ(p.Column("crank_angle_deg").back(), 180.0);
}

// Deterministic fuzz: mutated CSV text must parse or throw InputError.
TEST(Csv, FuzzNeverCrashes) {
  const std::string seed =
      "\xEF\xBB\xBF# k: v\r\n\"a\";b;c\r\n1,5;2;3\r\n4;\"5\";6e-3\r\n\r\n7;8;9\r\n";
  const char alphabet[] = ",;\t\"\r\n#:. e-+0123456789abn\xff\x00";
  std::uint64_t state = 42;
  auto next = [&state] {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<std::uint32_t>(state >> 33);
  };
  int ok = 0;
  for (int iter = 0; iter < 3000; ++iter) {
    std::string s = seed;
    for (int e = 0, n = 1 + next() % 6; e < n; ++e) {
      const std::size_t pos = next() % (s.size() + 1);
      const char c = alphabet[next() % (sizeof(alphabet) - 1)];
      if (next() % 2 == 0) {
        s.insert(s.begin() + static_cast<std::ptrdiff_t>(pos), c);
      } else if (pos < s.size()) {
        s.erase(pos, 1);
      }
    }
    CsvReadOptions opt;
    opt.allow_missing = next() % 2 == 0;
    try {
      const CsvTable t = ParseCsv(s, "fuzz.csv", opt);
      ASSERT_EQ(t.data.size(), t.columns.size());
      for (const auto& col : t.data) ASSERT_EQ(col.size(), t.line_of_row.size());
      ++ok;
    } catch (const InputError&) {
    }
  }
  EXPECT_GT(ok, 0);
}

}  // namespace
}  // namespace sprung
