#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cstdint>
#include <limits>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "sprung/doe/factors.h"
#include "sprung/doe/runner.h"
#include "sprung/doe/samplers.h"
#include "sprung/errors.h"

namespace sprung::doe {
namespace {

namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  const fs::path p = fs::path(::testing::TempDir()) /
                     ("sprung_doe_run_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<Factor> Factors() {
  Factor k;
  k.name = "k_axial";
  k.key = "spring[*].axial.k";
  k.low = 4;
  k.high = 8;
  k.unit = "N/mm";
  Factor c;
  c.name = "c";
  c.key = "spring_law.axial.c";
  c.distribution = Distribution::kLogUniform;
  c.low = 0.1;
  c.high = 10;
  c.unit = "N s/m";
  Factor curve;
  curve.name = "curve";
  curve.key = "motor.curve";
  curve.distribution = Distribution::kDiscrete;
  curve.levels = {"nominal", "hot, dry", "cold"};  // a comma: quoted in the CSV
  return {k, c, curve};
}

ValueDesign Design(std::size_t n) {
  LhsOptions o;
  o.runs = n;
  o.dims = 3;
  o.seed = 99;
  o.criterion = LhsOptions::Criterion::kRandom;
  return MapDesign(Factors(), LatinHypercube(o));
}

const std::vector<std::string> kResponses = {"max_disp_mm", "energy_J"};

// Analytic "simulation": fails for run ids = 3 mod 7 (by throwing) and for
// the "cold" curve with k > 7 (by status).
RunResult Evaluate(std::size_t id, const std::vector<FactorValue>& v) {
  if (id % 7 == 3)
    throw std::runtime_error("solver diverged at t = 0.12 s, run " + std::to_string(id));
  RunResult r;
  if (v[2].text == "cold" && v[0].value > 7) {
    r.status = "failed";
    r.message = "gap closed,\nshell contact";
    return r;
  }
  const double curve = v[2].text == "nominal" ? 1.0 : 1.3;
  r.responses = {{"max_disp_mm", 10.0 / v[0].value * curve + std::sin(v[1].value)},
                 {"energy_J", v[0].value * v[1].value / 3.0}};
  return r;
}

RunnerOptions Options(const fs::path& dir, const std::string& name, std::size_t threads) {
  RunnerOptions o;
  o.table_path = dir / (name + ".csv");
  o.response_names = kResponses;
  o.threads = threads;
  o.progress_to_stderr = false;
  o.sync = false;  // tmpfs in tests; the code path with fdatasync is the same
  return o;
}

// The runner's thread pool on its own (sweeps and the optimiser's
// finite-difference batches): every index exactly once, at most `threads`
// bodies at a time, all of them concurrently when they can, exceptions
// propagated.
TEST(DoeRunner, ParallelForRunsEveryIndexOnceWithAtMostThreadsAtATime) {
  for (const std::size_t threads : {std::size_t{1}, std::size_t{2}, std::size_t{3}, std::size_t{0}}) {
    for (const std::size_t count : {std::size_t{0}, std::size_t{1}, std::size_t{7}, std::size_t{100}}) {
      std::vector<std::atomic<int>> hits(count);
      std::atomic<int> running{0}, peak{0};
      ParallelFor(count, threads, [&](std::size_t i) {
        const int now = ++running;
        int p = peak.load();
        while (now > p && !peak.compare_exchange_weak(p, now)) {
        }
        std::this_thread::sleep_for(std::chrono::microseconds(200));
        ++hits[i];
        --running;
      });
      for (std::size_t i = 0; i < count; ++i) EXPECT_EQ(hits[i].load(), 1) << threads << " " << count;
      if (threads > 0) {
        EXPECT_LE(peak.load(), static_cast<int>(threads));
      }
    }
  }
  // Two bodies that wait for each other finish only if both run at once:
  // 3 threads are 3 workers even on a machine with fewer cores.
  std::atomic<int> arrived{0};
  ParallelFor(3, 3, [&](std::size_t) {
    ++arrived;
    const auto t0 = std::chrono::steady_clock::now();
    while (arrived.load() < 3 && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(20)) {
      std::this_thread::yield();
    }
  });
  EXPECT_EQ(arrived.load(), 3);
  EXPECT_THROW(ParallelFor(50, 2,
                           [](std::size_t i) {
                             if (i == 17) throw std::runtime_error("run 17");
                           }),
               std::runtime_error);
}

TEST(DoeRunner, ColumnNamesAndHeader) {
  EXPECT_EQ(ColumnName("k_axial", "N/mm"), "k_axial_N_per_mm");
  EXPECT_EQ(ColumnName("J", "kg m^2"), "J_kg_m2");
  EXPECT_EQ(ColumnName("scale", ""), "scale");
  const auto h = TableHeader(Design(3), kResponses);
  EXPECT_EQ(h, (std::vector<std::string>{"run_id", "k_axial_N_per_mm", "c_N_s_per_m", "curve",
                                         "max_disp_mm", "energy_J", "status", "message"}));
}

TEST(DoeRunner, RowsReachTheStreamingFileAsTheyCompleteWithIntervalSync) {
  // With sync on, a long sync interval and write_interval_s = 0, every
  // finished row must still be in the streaming file (one write() per row)
  // before the next run starts: a killed process loses only the runs in flight.
  const fs::path dir = TempDir("interval_sync");
  const ValueDesign d = Design(12);
  RunnerOptions o = Options(dir, "s", 1);
  o.sync = true;
  o.sync_interval_s = 1e6;
  o.write_interval_s = 0.0;
  const fs::path stream = dir / "s.partial.csv";
  std::vector<std::size_t> lines_seen;
  const auto s = RunSweep(
      d,
      [&](std::size_t id, const std::vector<FactorValue>& v) {
        const std::string text = Slurp(stream);
        lines_seen.push_back(static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n')));
        RunResult r;
        r.responses = {{"max_disp_mm", v[0].value}, {"energy_J", static_cast<double>(id)}};
        return r;
      },
      o);
  EXPECT_EQ(s.ok, 12u);
  ASSERT_EQ(lines_seen.size(), 12u);
  // Header plus one line per run finished before (one thread: in order).
  for (std::size_t k = 0; k < lines_seen.size(); ++k) EXPECT_EQ(lines_seen[k], k + 1) << k;
  RunnerOptions bad = Options(dir, "bad", 1);
  bad.sync_interval_s = -1.0;
  EXPECT_THROW(bad.Validate(), InputError);
  bad.sync_interval_s = 1.0;
  bad.write_interval_s = -1.0;
  EXPECT_THROW(bad.Validate(), InputError);
  bad.write_interval_s = std::nan("");
  EXPECT_THROW(bad.Validate(), InputError);
}

TEST(DoeRunner, RowsAreWrittenInBatchesWithinTheWriteInterval) {
  // With a write interval longer than the sweep, the rows stay in memory
  // until the end (the streaming file holds only its header while the runs
  // go on), and then reach both files whole: the same tables as with one
  // write() per row. An fdatasync due writes the pending rows first.
  const fs::path dir = TempDir("batched");
  const ValueDesign d = Design(30);
  const fs::path stream = dir / "b.partial.csv";
  std::vector<std::size_t> lines_seen;
  const EvaluateFn watch = [&](std::size_t id, const std::vector<FactorValue>& v) {
    const std::string text = Slurp(stream);
    lines_seen.push_back(static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n')));
    return Evaluate(id, v);
  };
  RunnerOptions o = Options(dir, "b", 1);
  o.write_interval_s = 1e6;
  const auto batched = RunSweep(d, watch, o);
  ASSERT_EQ(lines_seen.size(), 30u);
  for (std::size_t k = 0; k < lines_seen.size(); ++k) EXPECT_EQ(lines_seen[k], 1u) << k;
  RunnerOptions each = Options(dir, "e", 1);
  each.write_interval_s = 0.0;
  const auto per_row = RunSweep(d, Evaluate, each);
  EXPECT_EQ(Slurp(batched.table_path), Slurp(per_row.table_path));
  EXPECT_EQ(Slurp(stream), Slurp(dir / "e.partial.csv"));
  // An fdatasync after every row also writes every row as it completes.
  lines_seen.clear();
  RunnerOptions synced = Options(dir, "b", 1);
  synced.sync = true;
  synced.sync_interval_s = 0.0;
  synced.write_interval_s = 1e6;
  fs::remove(stream);
  RunSweep(d, watch, synced);
  ASSERT_EQ(lines_seen.size(), 30u);
  for (std::size_t k = 0; k < lines_seen.size(); ++k) EXPECT_EQ(lines_seen[k], k + 1) << k;
}

TEST(DoeRunner, ASweepStoppedByItsProgressCallbackKeepsEveryFormattedRowOnce) {
  // The rows of a batch are formatted when it is written and counted in the
  // progress then; a progress callback that throws stops the sweep, and the
  // streaming file keeps each finished row exactly once (the batch the
  // callback stopped in included), so that a resume completes the same
  // table as an uninterrupted sweep.
  const fs::path dir = TempDir("progress_throws");
  const ValueDesign d = Design(30);
  RunnerOptions o = Options(dir, "t", 1);
  o.write_interval_s = 1e6;  // one batch until the end...
  o.sync = true;
  o.sync_interval_s = 0.0;   // ...but an fdatasync, hence a write, after every row
  o.progress_interval_s = 0;
  int calls = 0;
  o.progress = [&](const Progress&) {
    if (++calls == 12) throw std::runtime_error("stop");
  };
  EXPECT_THROW(RunSweep(d, Evaluate, o), std::runtime_error);
  const std::string partial = Slurp(dir / "t.partial.csv");
  std::vector<std::string> lines;
  for (std::size_t b = 0, e; (e = partial.find('\n', b)) != std::string::npos; b = e + 1)
    lines.push_back(partial.substr(b, e - b));
  ASSERT_EQ(lines.size(), 1u + 12u);  // header and the 12 rows formatted before the stop
  std::set<std::string> ids;
  for (std::size_t l = 1; l < lines.size(); ++l) ids.insert(lines[l].substr(0, lines[l].find(',')));
  EXPECT_EQ(ids.size(), 12u);
  o.progress = nullptr;
  const auto resumed = RunSweep(d, Evaluate, o);
  EXPECT_EQ(resumed.resumed, 12u);
  const auto whole = RunSweep(d, Evaluate, Options(dir, "w", 1));
  EXPECT_EQ(Slurp(resumed.table_path), Slurp(whole.table_path));
}

TEST(DoeRunner, ResponsesByPositionEqualResponsesByName) {
  // RunResult::values (the names are the sweep's) writes the same table as
  // the named responses; a wrong count is a failed row with a message.
  const fs::path dir = TempDir("by_position");
  const ValueDesign d = Design(20);
  const EvaluateFn by_position = [](std::size_t id, const std::vector<FactorValue>& v) {
    RunResult r = Evaluate(id, v);
    for (const auto& [name, value] : r.responses) r.values.push_back(value);
    r.responses.clear();
    return r;
  };
  const auto named = RunSweep(d, Evaluate, Options(dir, "named", 2));
  const auto positional = RunSweep(d, by_position, Options(dir, "positional", 2));
  EXPECT_EQ(Slurp(named.table_path), Slurp(positional.table_path));
  const auto short_result = [](std::size_t, const std::vector<FactorValue>&) {
    RunResult r;
    r.values = {1.0};
    return r;
  };
  const auto w = RunSweep(d, short_result, Options(dir, "short", 1));
  EXPECT_EQ(w.failed, 20u);
  EXPECT_NE(Slurp(w.table_path).find("callback returned 1 responses, expected 2"), std::string::npos);
}

TEST(DoeRunner, TablesIdenticalForAnyThreadCount) {
  const fs::path dir = TempDir("threads");
  const ValueDesign d = Design(97);
  std::string first;
  for (std::size_t threads : {1u, 2u, 4u}) {
    const auto s = RunSweep(d, Evaluate, Options(dir, "t" + std::to_string(threads), threads));
    EXPECT_EQ(s.total, 97u);
    EXPECT_EQ(s.evaluated, 97u);
    const std::string table = Slurp(s.table_path);
    if (first.empty()) first = table;
    EXPECT_EQ(table, first) << threads << " threads";
  }
  // 1 header + 97 rows, sorted by run id.
  std::istringstream in(first);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "run_id,k_axial_N_per_mm,c_N_s_per_m,curve,max_disp_mm,energy_J,status,message");
  std::size_t expect = 0, rows = 0;
  while (std::getline(in, line)) {
    EXPECT_EQ(line.substr(0, line.find(',')), std::to_string(expect++));
    ++rows;
  }
  EXPECT_EQ(rows, 97u);
  // Read back: responses of failed runs are NaN, values round-trip exactly.
  const ResultsTable rt = ReadResultsTable(dir / "t1.csv");
  ASSERT_EQ(rt.run_ids.size(), 97u);
  const auto k = rt.Numbers("k_axial_N_per_mm");
  const auto e = rt.Numbers("energy_J");
  const auto ok = rt.Ok();
  for (std::size_t i = 0; i < 97; ++i) {
    EXPECT_EQ(k[i], d.rows[i][0].value);
    EXPECT_EQ(std::isnan(e[i]), !ok[i]);
    if (ok[i]) {
      EXPECT_EQ(e[i], d.rows[i][0].value * d.rows[i][1].value / 3.0);
    }
  }
  EXPECT_THROW(rt.Numbers("nope"), InputError);
}

// The row's numbers are written straight into the row in shortest
// round-trip form (std::to_chars, as FormatNumber): read back, every
// response is the same double bit for bit, extremes and signs included.
TEST(DoeRunner, ResponsesReadBackBitForBit) {
  const fs::path dir = TempDir("bits");
  const std::vector<double> tricky = {0.1 + 0.2,
                                      1.0 / 3.0,
                                      -0.0,
                                      -2.5e-7,
                                      std::numeric_limits<double>::denorm_min(),
                                      std::numeric_limits<double>::min(),
                                      std::numeric_limits<double>::max(),
                                      -std::numeric_limits<double>::max(),
                                      123456789012345678.0,
                                      std::numeric_limits<double>::infinity(),
                                      -std::numeric_limits<double>::infinity()};
  const ValueDesign d = Design(static_cast<std::size_t>(tricky.size()));
  const auto evaluate = [&](std::size_t id, const std::vector<FactorValue>&) {
    RunResult r;
    const double x = tricky[id % tricky.size()];
    r.responses = {{"max_disp_mm", x}, {"energy_J", std::nextafter(x, 0.0) * (id % 2 ? -1 : 1)}};
    return r;
  };
  const auto s = RunSweep(d, evaluate, Options(dir, "bits", 2));
  EXPECT_EQ(s.ok, tricky.size());
  const ResultsTable rt = ReadResultsTable(s.table_path);
  const auto a = rt.Numbers("max_disp_mm"), b = rt.Numbers("energy_J");
  ASSERT_EQ(a.size(), tricky.size());
  const auto bits = [](double v) { return std::bit_cast<std::uint64_t>(v); };
  for (std::size_t i = 0; i < rt.run_ids.size(); ++i) {
    const std::size_t id = rt.run_ids[i];
    const double x = tricky[id % tricky.size()];
    EXPECT_EQ(bits(a[i]), bits(x)) << id << ": " << a[i];
    EXPECT_EQ(bits(b[i]), bits(std::nextafter(x, 0.0) * (id % 2 ? -1 : 1))) << id << ": " << b[i];
  }
}

TEST(DoeRunner, FailuresAreRecordedAndTheSweepGoesOn) {
  const fs::path dir = TempDir("failures");
  const ValueDesign d = Design(40);
  std::size_t expected_failed = 0;
  for (std::size_t i = 0; i < d.size(); ++i) {
    expected_failed += (i % 7 == 3) || (d.rows[i][2].text == "cold" && d.rows[i][0].value > 7);
  }
  const auto s = RunSweep(d, Evaluate, Options(dir, "f", 2));
  EXPECT_EQ(s.failed, expected_failed);
  EXPECT_EQ(s.ok, 40u - expected_failed);
  const std::string t = Slurp(s.table_path);
  EXPECT_NE(t.find("\n3,"), std::string::npos);
  EXPECT_NE(t.find(",,,failed,\"solver diverged at t = 0.12 s, run 3\"\n"), std::string::npos) << t;
  EXPECT_NE(t.find("\"hot, dry\""), std::string::npos);
  if (t.find("cold") != std::string::npos && expected_failed > 6) {
    EXPECT_NE(t.find("\"gap closed, shell contact\""), std::string::npos);
  }
  // Wrong response names are a failed row, not a crash.
  auto wrong = [](std::size_t, const std::vector<FactorValue>&) {
    RunResult r;
    r.responses = {{"energy_J", 1.0}, {"max_disp_mm", 2.0}};
    return r;
  };
  const auto w = RunSweep(d, wrong, Options(dir, "wrong", 1));
  EXPECT_EQ(w.failed, 40u);
  EXPECT_NE(Slurp(w.table_path)
                .find("returned response 'energy_J' at position 0, expected "
                      "'max_disp_mm'"),
            std::string::npos);
}

TEST(DoeRunner, ResumeAfterCrashMidLineEqualsUninterrupted) {
  const fs::path dir = TempDir("resume");
  const ValueDesign d = Design(60);
  const auto full = RunSweep(d, Evaluate, Options(dir, "full", 2));
  const std::string reference = Slurp(full.table_path);

  // Interrupted sweep: the streaming file holds the header, 25 rows and half
  // of a 26th row (kill -9 during write).
  RunnerOptions o = Options(dir, "crash", 3);
  RunSweep(d, Evaluate, o);
  const fs::path stream = dir / "crash.partial.csv";
  ASSERT_TRUE(fs::exists(stream));
  std::string text = Slurp(stream);
  std::size_t pos = 0;
  for (int l = 0; l < 26; ++l) pos = text.find('\n', pos) + 1;
  const std::size_t next = text.find('\n', pos);
  text = text.substr(0, pos + (next - pos) / 2);
  std::ofstream(stream, std::ios::binary | std::ios::trunc) << text;
  fs::remove(o.table_path);

  std::atomic<int> calls{0};
  auto counting = [&](std::size_t id, const std::vector<FactorValue>& v) {
    ++calls;
    return Evaluate(id, v);
  };
  const auto s = RunSweep(d, counting, o);
  EXPECT_EQ(s.resumed, 25u);
  EXPECT_EQ(s.evaluated, 35u);
  EXPECT_EQ(calls.load(), 35);
  EXPECT_EQ(Slurp(o.table_path), reference);
  // The streaming file is whole again: every line complete.
  const std::string healed = Slurp(stream);
  EXPECT_EQ(healed.back(), '\n');
  EXPECT_EQ(std::count(healed.begin(), healed.end(), '\n'), 61);

  // A second rerun evaluates nothing.
  calls = 0;
  const auto again = RunSweep(d, counting, o);
  EXPECT_EQ(again.resumed, 60u);
  EXPECT_EQ(calls.load(), 0);
  EXPECT_EQ(Slurp(o.table_path), reference);

  // retry_failed re-evaluates exactly the failed rows, same final table.
  o.retry_failed = true;
  const auto retry = RunSweep(d, counting, o);
  EXPECT_EQ(static_cast<std::size_t>(calls.load()), full.failed);
  EXPECT_EQ(retry.evaluated, full.failed);
  EXPECT_EQ(Slurp(o.table_path), reference);
}

TEST(DoeRunner, FinalTableReadBackFromTheStreamEqualsUninterrupted) {
  // The final table is read back from the streaming file: as a copy when
  // the rows are in run-id order (one thread, nothing resumed), else row by
  // row from their offsets. A resumed file with CRLF line ends (edited on
  // another system) is rewritten first, so that the offsets hold: the same
  // table either way, and the stream ends up as the runner writes it.
  const fs::path dir = TempDir("read_back");
  const ValueDesign d = Design(40);
  const auto one = RunSweep(d, Evaluate, Options(dir, "one", 1));
  const std::string reference = Slurp(one.table_path);
  EXPECT_EQ(Slurp(dir / "one.partial.csv"), reference);  // in order: the same bytes
  EXPECT_EQ(Slurp(RunSweep(d, Evaluate, Options(dir, "three", 3)).table_path), reference);

  RunnerOptions o = Options(dir, "crlf", 2);
  std::string head;
  std::size_t pos = 0;
  for (int l = 0; l < 16; ++l) {  // the header and 15 rows, with CRLF
    const std::size_t nl = reference.find('\n', pos);
    head += reference.substr(pos, nl - pos) + "\r\n";
    pos = nl + 1;
  }
  std::ofstream(dir / "crlf.partial.csv", std::ios::binary | std::ios::trunc) << head;
  const auto s = RunSweep(d, Evaluate, o);
  EXPECT_EQ(s.resumed, 15u);
  EXPECT_EQ(s.evaluated, 25u);
  EXPECT_EQ(Slurp(o.table_path), reference);
  const std::string stream = Slurp(dir / "crlf.partial.csv");
  EXPECT_EQ(stream.find('\r'), std::string::npos);
  EXPECT_EQ(std::count(stream.begin(), stream.end(), '\n'), 41);
}

TEST(DoeRunner, HeaderMismatchAndChangedDesignAreInputErrors) {
  const fs::path dir = TempDir("mismatch");
  const ValueDesign d = Design(10);
  RunnerOptions o = Options(dir, "m", 1);
  RunSweep(d, Evaluate, o);
  RunnerOptions other = o;
  other.response_names = {"max_disp_mm", "energy_kJ"};
  try {
    RunSweep(d, Evaluate, other);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("m.partial.csv"), std::string::npos) << m;
    EXPECT_NE(m.find("column 6 is 'energy_J'"), std::string::npos) << m;
    EXPECT_NE(m.find("'energy_kJ'"), std::string::npos) << m;
  }
  ValueDesign changed = d;
  changed.rows[4][0].value += 1;
  changed.rows[4][0].text = FormatNumber(changed.rows[4][0].value);
  try {
    RunSweep(changed, Evaluate, o);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("run 4 column 'k_axial_N_per_mm'"), std::string::npos) << m;
    EXPECT_NE(m.find("design changed"), std::string::npos) << m;
  }
  // A row edited by hand into something that is not CSV (an opening quote
  // never closed) is named by its file and line, not silently re-split.
  const fs::path stream = dir / "m.partial.csv";
  ASSERT_TRUE(fs::exists(stream));
  std::string text = Slurp(stream);
  std::size_t pos = 0;
  for (int l = 0; l < 2; ++l) pos = text.find('\n', pos) + 1;  // the start of line 3
  text.insert(pos, "\"");
  std::ofstream(stream, std::ios::binary | std::ios::trunc) << text;
  try {
    RunSweep(d, Evaluate, o);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("m.partial.csv:3: corrupt row (unterminated quote"), std::string::npos) << m;
  }
  RunnerOptions bad = o;
  bad.response_names = {"a", "a"};
  EXPECT_THROW(RunSweep(d, Evaluate, bad), InputError);
  bad.response_names = {};
  EXPECT_THROW(RunSweep(d, Evaluate, bad), InputError);
}

TEST(DoeRunner, ShardsMergeToTheFullTable) {
  const fs::path dir = TempDir("shards");
  const ValueDesign d = Design(50);
  const std::string reference = Slurp(RunSweep(d, Evaluate, Options(dir, "full", 2)).table_path);
  EXPECT_THROW(ParseShard("3/3"), InputError);
  EXPECT_THROW(ParseShard("1"), InputError);
  EXPECT_EQ(ParseShard("2/3").index, 2u);
  for (ShardMode mode : {ShardMode::kStrided, ShardMode::kContiguous}) {
    std::vector<fs::path> parts;
    std::size_t total = 0;
    for (std::size_t i = 0; i < 3; ++i) {
      RunnerOptions o =
          Options(dir, (mode == ShardMode::kStrided ? "strided" : "contig") + std::to_string(i), 1);
      o.run_ids = ShardRunIds(d.run_ids, ParseShard(std::to_string(i) + "/3"), mode);
      total += o.run_ids.size();
      if (mode == ShardMode::kStrided) {
        EXPECT_EQ(o.run_ids[1], i + 3);
      }
      const auto s = RunSweep(d, Evaluate, o);
      EXPECT_EQ(s.total, o.run_ids.size());
      parts.push_back(s.table_path);
    }
    EXPECT_EQ(total, 50u);
    const auto rep = MergeTables(parts, dir / "merged.csv", d.run_ids);
    EXPECT_EQ(rep.rows, 50u);
    EXPECT_TRUE(rep.missing.empty());
    EXPECT_EQ(rep.duplicates, 0u);
    EXPECT_EQ(Slurp(dir / "merged.csv"), reference);
    // Missing shard and duplicate part.
    const auto rep2 = MergeTables({parts[0], parts[0], parts[2]}, dir / "m2.csv", d.run_ids);
    EXPECT_EQ(rep2.missing.size(), ShardRunIds(d.run_ids, {1, 3}, mode).size());
    EXPECT_EQ(rep2.duplicates, ShardRunIds(d.run_ids, {0, 3}, mode).size());
  }
  // A part of another sweep is refused, naming the column.
  RunnerOptions o = Options(dir, "alien", 1);
  o.response_names = {"max_disp_mm", "energy_kJ"};
  const auto alien = RunSweep(d, Evaluate, o);
  try {
    MergeTables({dir / "full.csv", alien.table_path}, dir / "m3.csv");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("alien.csv: header column 6"), std::string::npos)
        << e.what();
  }
}

TEST(DoeRunner, ProgressCallbackReportsTheEnd) {
  const fs::path dir = TempDir("progress");
  const ValueDesign d = Design(20);
  RunnerOptions o = Options(dir, "p", 2);
  Progress last;
  int calls = 0;
  o.progress_interval_s = 0;  // report every run
  o.progress = [&](const Progress& p) {
    ++calls;
    EXPECT_LE(p.done, p.total);
    last = p;
  };
  RunSweep(d, Evaluate, o);
  EXPECT_EQ(calls, 21);  // 20 runs + final
  EXPECT_EQ(last.done, 20u);
  EXPECT_EQ(last.total, 20u);
  EXPECT_GE(last.rate_runs_per_s, 0.0);
  EXPECT_EQ(last.eta_s, 0.0);
}

}  // namespace
}  // namespace sprung::doe
