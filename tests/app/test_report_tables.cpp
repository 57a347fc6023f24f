// Tests of the report toolkit: CSV, XLSX, streaming CSV and JSON output.
#include <gtest/gtest.h>
#include <unistd.h>

#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "sprung/csv.h"
#include "sprung/errors.h"
#include "sprung/report/csv_stream.h"
#include "sprung/report/json_output.h"
#include "sprung/report/table.h"

namespace fs = std::filesystem;
using sprung::InputError;
using namespace sprung::report;

namespace {

// A fresh folder per test, removed afterwards.
class TempFolder {
 public:
  TempFolder() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = fs::temp_directory_path() / ("sprung-report-test-" + std::to_string(::getpid()) + "-" +
                                         info->test_suite_name() + "-" + info->name());
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempFolder() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  fs::path operator/(const std::string& name) const { return path_ / name; }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void Spit(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << text;
}

}  // namespace

TEST(FormatDouble, RoundTripsExactly) {
  const double values[] = {0.1,
                           1.0 / 3.0,
                           -2.5e-300,
                           6.02214076e23,
                           123456789.0,
                           1e-9,
                           -0.0,
                           std::numeric_limits<double>::max(),
                           std::numeric_limits<double>::denorm_min()};
  for (double v : values) {
    const std::string s = FormatDoubleRoundTrip(v);
    double back = 0.0;
    const auto res = std::from_chars(s.data(), s.data() + s.size(), back);
    EXPECT_EQ(res.ec, std::errc()) << s;
    EXPECT_EQ(back, v) << s;
    EXPECT_EQ(std::signbit(back), std::signbit(v)) << s;
  }
  EXPECT_EQ(FormatDoubleRoundTrip(0.1), "0.1");  // shortest form, not 0.10000000000000001
  EXPECT_EQ(FormatDoubleRoundTrip(std::nan("")), "nan");
  EXPECT_EQ(FormatDoubleRoundTrip(-INFINITY), "-inf");
}

TEST(Csv, QuotesOnlyWhereNeeded) {
  EXPECT_EQ(QuoteCsvField("plain"), "plain");
  EXPECT_EQ(QuoteCsvField("a,b"), "\"a,b\"");
  EXPECT_EQ(QuoteCsvField("say \"hi\""), "\"say \"\"hi\"\"\"");
  EXPECT_EQ(QuoteCsvField("two\nlines"), "\"two\nlines\"");
  EXPECT_EQ(QuoteCsvField(" padded"), "\" padded\"");
}

TEST(Csv, WriteCsvReadsBackBitIdenticalWithEngineReader) {
  TempFolder dir;
  Table t;
  t.columns = {"run", "time_s", "disp_x_mm"};
  std::vector<double> times, disps;
  for (int i = 0; i < 50; ++i) {
    const double time = i * 0.001 + 1.0 / 3.0;
    const double disp = std::sin(i * 0.7) * 1e-3 / 7.0;
    times.push_back(time);
    disps.push_back(disp);
    t.rows.push_back({static_cast<long long>(i), time, disp});
  }
  const fs::path file = dir / "sub/results.csv";
  WriteCsv(file, t);
  ASSERT_TRUE(fs::exists(file));
  EXPECT_FALSE(fs::exists(fs::path(file.string() + ".tmp." + std::to_string(::getpid()))));
  const sprung::CsvTable back = sprung::ReadCsv(file);
  ASSERT_EQ(back.columns, t.columns);
  ASSERT_EQ(back.rows(), 50u);
  for (std::size_t r = 0; r < 50; ++r) {
    EXPECT_EQ(back.data[0][r], static_cast<double>(r));
    EXPECT_EQ(back.data[1][r], times[r]);  // bit-identical
    EXPECT_EQ(back.data[2][r], disps[r]);
  }
}

TEST(Csv, WriteCsvHandlesTextEmptyAndNan) {
  TempFolder dir;
  Table t;
  t.columns = {"name", "value_N", "note"};
  t.rows.push_back({std::string("spring, front"), std::nan(""), std::monostate{}});
  t.rows.push_back({std::string("x"), 2.0, std::string("said \"ok\"")});
  WriteCsv(dir / "t.csv", t);
  EXPECT_EQ(Slurp(dir / "t.csv"),
            "name,value_N,note\n\"spring, front\",nan,\nx,2,\"said \"\"ok\"\"\"\n");
  const RecoveredCsv rec = RecoverCsv(dir / "t.csv");
  ASSERT_EQ(rec.rows.size(), 2u);
  EXPECT_EQ(rec.rows[0][0], "spring, front");
  EXPECT_EQ(rec.rows[0][2], "");
  EXPECT_EQ(rec.rows[1][2], "said \"ok\"");
}

TEST(Csv, RaggedTableIsInputError) {
  TempFolder dir;
  Table t;
  t.columns = {"a", "b"};
  t.rows.push_back({1.0});
  EXPECT_THROW(WriteCsv(dir / "bad.csv", t), InputError);
  EXPECT_FALSE(fs::exists(dir / "bad.csv"));
  EXPECT_THROW(TableFromColumns({"a", "b"}, {{1.0, 2.0}, {1.0}}), InputError);
}

TEST(RecoverCsv, TruncatesPartialLastLine) {
  TempFolder dir;
  const fs::path file = dir / "r.csv";
  Spit(file, "a,b\n1,2\n3,4\n5,");
  const RecoveredCsv rec = RecoverCsv(file);
  EXPECT_EQ(rec.columns, (std::vector<std::string>{"a", "b"}));
  ASSERT_EQ(rec.rows.size(), 2u);
  EXPECT_EQ(rec.rows[1], (std::vector<std::string>{"3", "4"}));
  EXPECT_EQ(rec.bytes_removed, 2u);
  EXPECT_EQ(Slurp(file), "a,b\n1,2\n3,4\n");
  // Idempotent on a clean file.
  EXPECT_EQ(RecoverCsv(file).bytes_removed, 0u);
  EXPECT_EQ(Slurp(file), "a,b\n1,2\n3,4\n");
}

TEST(RecoverCsv, PartialQuotedFieldWithNewlineIsRemoved) {
  TempFolder dir;
  const fs::path file = dir / "q.csv";
  Spit(file, "id,text\r\n1,\"ok\"\r\n2,\"multi\nline");  // killed inside a quoted field
  const RecoveredCsv rec = RecoverCsv(file);
  ASSERT_EQ(rec.rows.size(), 1u);
  EXPECT_EQ(rec.rows[0][1], "ok");
  EXPECT_EQ(Slurp(file), "id,text\r\n1,\"ok\"\r\n");
}

TEST(RecoverCsv, PartialHeaderLeavesEmptyFile) {
  TempFolder dir;
  Spit(dir / "h.csv", "time_s,for");
  const RecoveredCsv rec = RecoverCsv(dir / "h.csv");
  EXPECT_TRUE(rec.columns.empty());
  EXPECT_EQ(fs::file_size(dir / "h.csv"), 0u);
  EXPECT_THROW(RecoverCsv(dir / "missing.csv"), InputError);
}

TEST(RecoverCsv, RaggedCompleteRowIsInputErrorNamingLine) {
  TempFolder dir;
  Spit(dir / "g.csv", "a,b\n1,2\n3\n");
  try {
    RecoverCsv(dir / "g.csv");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("g.csv:3"), std::string::npos) << e.what();
  }
}

TEST(CsvStreamWriter, CreatesAppendsAndResumes) {
  TempFolder dir;
  const fs::path file = dir / "runs/doe.csv";
  const std::vector<std::string> cols = {"run_id", "k_N_per_m", "gap_min_mm", "status"};
  {
    CsvStreamWriter w(file, cols, {.sync_each_row = false});
    EXPECT_TRUE(w.existing_rows().empty());
    w.Append({0LL, 1500.0, 2.25, std::string("ok")});
    w.Append({1LL, 1600.0, std::nan(""), std::string("diverged, step 3")});
    EXPECT_EQ(w.rows_appended(), 2u);
  }
  EXPECT_EQ(
      Slurp(file),
      "run_id,k_N_per_m,gap_min_mm,status\n0,1500,2.25,ok\n1,1600,nan,\"diverged, step 3\"\n");
  // Simulate a kill -9 in the middle of a line, then resume.
  {
    std::ofstream out(file, std::ios::app | std::ios::binary);
    out << "2,1700,1.";
  }
  {
    CsvStreamWriter w(file, cols);
    ASSERT_EQ(w.existing_rows().size(), 2u);
    EXPECT_EQ(w.existing_rows()[1][3], "diverged, step 3");
    w.Append({2LL, 1700.0, 1.5, std::string("ok")});
  }
  const RecoveredCsv rec = RecoverCsv(file);
  ASSERT_EQ(rec.rows.size(), 3u);
  EXPECT_EQ(rec.rows[2], (std::vector<std::string>{"2", "1700", "1.5", "ok"}));
  EXPECT_EQ(rec.bytes_removed, 0u);
}

TEST(CsvStreamWriter, HeaderMismatchIsInputError) {
  TempFolder dir;
  const fs::path file = dir / "a.csv";
  { CsvStreamWriter w(file, {"time_s", "x_mm"}, {.sync_each_row = false}); }
  try {
    CsvStreamWriter w(file, {"time_s", "x_m"});
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("x_mm"), std::string::npos) << m;
    EXPECT_NE(m.find("x_m]"), std::string::npos) << m;
  }
  EXPECT_THROW(CsvStreamWriter(dir / "b.csv", {}), InputError);
  EXPECT_THROW(CsvStreamWriter(dir / "c.csv", {"a", "a"}), InputError);
  CsvStreamWriter w(dir / "d.csv", {"a", "b"}, {.sync_each_row = false});
  EXPECT_THROW(w.Append({1.0}), InputError);
}

TEST(CsvStreamWriter, ConcurrentAppendsGiveCompleteLines) {
  TempFolder dir;
  const fs::path file = dir / "mt.csv";
  {
    CsvStreamWriter w(file, {"thread", "i", "value"}, {.sync_each_row = false});
    std::vector<std::thread> threads;
    for (int t = 0; t < 4; ++t) {
      threads.emplace_back([&w, t] {
        for (int i = 0; i < 200; ++i) {
          w.Append({static_cast<long long>(t), static_cast<long long>(i), i * 0.5 + t});
        }
      });
    }
    for (auto& th : threads) th.join();
    EXPECT_EQ(w.rows_appended(), 800u);
  }
  const sprung::CsvTable back = sprung::ReadCsv(file);
  ASSERT_EQ(back.rows(), 800u);
  std::vector<int> per_thread(4, 0);
  for (std::size_t r = 0; r < back.rows(); ++r) {
    const int t = static_cast<int>(back.data[0][r]);
    ASSERT_GE(t, 0);
    ASSERT_LT(t, 4);
    EXPECT_EQ(back.data[2][r], back.data[1][r] * 0.5 + t);
    ++per_thread[t];
  }
  for (int n : per_thread) EXPECT_EQ(n, 200);
}

TEST(Xlsx, WritesZipWithSheets) {
  TempFolder dir;
  Table a = TableFromColumns({"time_s", "force_N"}, {{0.0, 0.1, 0.2}, {1.5, std::nan(""), 3.0}});
  Table b;
  b.columns = {"factor", "S1", "note"};
  b.rows.push_back({std::string("k_spring"), 0.42, std::string("<main>")});
  b.rows.push_back({std::string("mass"), 1LL, std::monostate{}});
  b.rows.push_back({std::string("inf"), INFINITY, std::string("")});
  const fs::path file = dir / "out/summary.xlsx";
  WriteXlsx(file, {{"time series", a}, {"sensitivity [Sobol]", b}, {"time series", a}});
  ASSERT_TRUE(fs::exists(file));
  const std::string content = Slurp(file);
  ASSERT_GT(content.size(), 1000u);
  EXPECT_EQ(content.substr(0, 2), "PK");
  // No temporary file left behind.
  int files = 0;
  for (const auto& e : fs::directory_iterator(file.parent_path())) {
    (void)e;
    ++files;
  }
  EXPECT_EQ(files, 1);
}

TEST(Xlsx, BadInputIsInputError) {
  TempFolder dir;
  EXPECT_THROW(WriteXlsx(dir / "x.xlsx", {}), InputError);
  Table ragged;
  ragged.columns = {"a"};
  ragged.rows.push_back({1.0, 2.0});
  EXPECT_THROW(WriteXlsx(dir / "y.xlsx", {{"s", ragged}}), InputError);
  EXPECT_FALSE(fs::exists(dir / "y.xlsx"));
}

TEST(Xlsx, SheetNamesAreSanitised) {
  EXPECT_EQ(SanitizeSheetName("a/b:c?"), "a_b_c_");
  EXPECT_EQ(SanitizeSheetName(""), "Sheet");
  EXPECT_EQ(SanitizeSheetName(std::string(40, 'x')).size(), 31u);
}

TEST(Json, WritesFullPrecisionAndNullForNan) {
  TempFolder dir;
  nlohmann::json j;
  j["stiffness_N_per_m"] = 1.0 / 3.0;
  j["name"] = "pump <unit>";
  j["bad"] = std::nan("");
  j["runs"] = {1, 2, 3};
  const fs::path file = dir / "s/summary.json";
  WriteJson(file, j);
  const nlohmann::json back = nlohmann::json::parse(Slurp(file));
  EXPECT_EQ(back["stiffness_N_per_m"].get<double>(), 1.0 / 3.0);
  EXPECT_TRUE(back["bad"].is_null());
  EXPECT_EQ(back["name"], "pump <unit>");
  EXPECT_EQ(DumpJson(nlohmann::json{{"a", 1}}, -1), "{\"a\":1}");
}
