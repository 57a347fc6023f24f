// Tests of the report toolkit: gnuplot SVG plots and HTML reports.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <future>
#include <sstream>
#include <thread>

#include "sprung/errors.h"
#include "sprung/report/html_report.h"
#include "sprung/report/plot.h"

namespace fs = std::filesystem;
using namespace sprung::report;

namespace {

bool HaveGnuplot() {
  static const bool have = GnuplotAvailable();
  return have;
}

#define REQUIRE_GNUPLOT() \
  if (!HaveGnuplot()) GTEST_SKIP() << "gnuplot not available"

bool Contains(const std::string& s, const std::string& what) {
  return s.find(what) != std::string::npos;
}

std::size_t Count(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t p = 0; (p = s.find(what, p)) != std::string::npos; p += what.size()) ++n;
  return n;
}

Plot StartStopPlot(int n = 2000) {
  Plot p;
  p.title = "Start-up: pump unit displacement";
  p.x_label = "time (s)";
  p.y_label = "displacement (mm)";
  p.y2_label = "motor torque (N m)";
  Series x = Series::Make("disp_x_mm", {}, {});
  Series z = Series::Make("disp_z_mm", {}, {});
  Series tq = Series::Make("torque_N_m", {}, {}, Series::kSteps, 2);
  for (int i = 0; i < n; ++i) {
    const double t = i * 1e-3;
    x.x.push_back(t);
    x.y.push_back(3.0 * std::exp(-t) * std::sin(40.0 * t));
    z.x.push_back(t);
    z.y.push_back(i == n / 2 ? std::nan("") : 1.5 * std::cos(25.0 * t));
    tq.x.push_back(t);
    tq.y.push_back(t < 0.3 ? 8.0 : 2.0);
  }
  p.series = {x, z, tq};
  p.vertical_markers = {{0.3, "motor on"}, {1.5, "motor off"}};
  p.horizontal_markers = {{2.5, "allowed 2.5 mm"}};
  return p;
}

}  // namespace

TEST(Decimate, KeepsPeaksAndOrder) {
  const std::size_t n = 100000;
  std::vector<double> x(n), y(n);
  for (std::size_t i = 0; i < n; ++i) {
    x[i] = static_cast<double>(i);
    y[i] = std::sin(i * 0.001);
  }
  y[54321] = 10.0;  // a single-sample spike
  y[77777] = -7.0;
  y[30000] = std::nan("");  // a gap
  std::vector<double> xd, yd;
  DecimateMinMax(x, y, 2000, &xd, &yd);
  ASSERT_EQ(xd.size(), yd.size());
  EXPECT_LE(xd.size(), 2010u);
  EXPECT_GT(xd.size(), 1000u);
  EXPECT_EQ(xd.front(), 0.0);
  EXPECT_EQ(xd.back(), static_cast<double>(n - 1));
  EXPECT_TRUE(std::is_sorted(xd.begin(), xd.end()));
  bool has_spike = false, has_dip = false, has_gap = false;
  for (std::size_t i = 0; i < xd.size(); ++i) {
    has_spike |= xd[i] == 54321.0 && yd[i] == 10.0;
    has_dip |= xd[i] == 77777.0 && yd[i] == -7.0;
    has_gap |= xd[i] == 30000.0 && std::isnan(yd[i]);
  }
  EXPECT_TRUE(has_spike);
  EXPECT_TRUE(has_dip);
  EXPECT_TRUE(has_gap);
  // Short input is returned unchanged.
  std::vector<double> sx = {1, 2, 3}, sy = {4, 5, 6};
  DecimateMinMax(sx, sy, 100, &xd, &yd);
  EXPECT_EQ(xd, sx);
  EXPECT_EQ(yd, sy);
}

TEST(Series, MakeBrokenBreaksTheLineOnlyAtLongSteps) {
  // 5 kHz samples with a 0.4 s hole after t = 0.0008 s, and a 2-sample drop
  // (shorter than the break step) after t = 0.4016 s.
  const double dt = 2e-4;
  const std::vector<double> x = {0, dt, 2 * dt, 3 * dt, 4 * dt, 0.4 + 4 * dt, 0.4 + 5 * dt,
                                 0.4 + 8 * dt};
  const std::vector<double> y = {1, 2, 3, 4, 5, 6, 7, 8};
  const Series s = Series::MakeBroken("measured", x, y, 4.5 * dt);
  ASSERT_EQ(s.x.size(), x.size() + 1);  // one break: the hole, not the 2-sample drop
  EXPECT_EQ(s.label, "measured");
  EXPECT_TRUE(std::isnan(s.y[5]));
  EXPECT_DOUBLE_EQ(s.x[5], 0.5 * (x[4] + x[5]));  // inside the hole
  EXPECT_EQ(s.y[6], 6);
  EXPECT_EQ(s.y.back(), 8);
  // No break step: the same as Make.
  const Series u = Series::MakeBroken("m", x, y, 0);
  EXPECT_EQ(u.x, x);
  EXPECT_EQ(u.y, y);
}

TEST(Plot, LinePlotHasTitleLabelsAndLegend) {
  REQUIRE_GNUPLOT();
  RenderInfo info;
  const std::string svg = RenderSvg(StartStopPlot(), {}, &info);
  ASSERT_TRUE(info.ok) << info.message;
  EXPECT_TRUE(Contains(svg, "<svg"));
  EXPECT_TRUE(Contains(svg, "</svg>"));
  EXPECT_TRUE(Contains(svg, "Start-up: pump unit displacement"));
  EXPECT_TRUE(Contains(svg, "time (s)"));
  EXPECT_TRUE(Contains(svg, "disp_x_mm"));  // noenhanced: underscore kept literally
  EXPECT_TRUE(Contains(svg, "motor torque (N m)"));
  EXPECT_TRUE(Contains(svg, "motor off"));
  EXPECT_EQ(info.points_drawn, 3 * 2000u - 1);
}

TEST(Plot, LongSeriesIsDecimated) {
  REQUIRE_GNUPLOT();
  Plot p;
  p.title = "long";
  Series s = Series::Make("signal", {}, {});
  for (int i = 0; i < 300000; ++i) {
    s.x.push_back(i * 1e-5);
    s.y.push_back(std::sin(i * 1e-3) + (i == 123457 ? 50.0 : 0.0));
  }
  p.series = {s};
  RenderOptions opt;
  opt.max_points = 5000;
  RenderInfo info;
  const std::string svg = RenderSvg(p, opt, &info);
  ASSERT_TRUE(info.ok) << info.message;
  EXPECT_LE(info.points_drawn, 5002u);
  EXPECT_LT(svg.size(), 1000000u);
}

TEST(Plot, TextIsEscapedAndNotExecuted) {
  REQUIRE_GNUPLOT();
  Plot p;
  p.title = "it's <a&b> `touch /tmp/sprung_should_not_exist` \"q\"\nsecond line";
  p.x_label = "x 'quoted'";
  p.series = {Series::Make("a'b", {0, 1, 2}, {1, 4, 9}, Series::kLinesPoints)};
  RenderInfo info;
  const std::string svg = RenderSvg(p, {}, &info);
  ASSERT_TRUE(info.ok) << info.message;
  EXPECT_TRUE(Contains(svg, "&lt;a&amp;b"));
  EXPECT_TRUE(Contains(svg, "second line"));
  EXPECT_FALSE(fs::exists("/tmp/sprung_should_not_exist"));
}

TEST(Plot, BarChartWithErrorBars) {
  REQUIRE_GNUPLOT();
  BarChart c;
  c.title = "Sobol indices of the peak start-up displacement";
  c.y_label = "index (-)";
  c.categories = {"k_spring", "c_damper", "mass_pump", "shell_gap"};
  c.groups = {BarChart::Group::Make("S1", {0.42, 0.1, 0.3, 0.05}, {0.38, 0.05, 0.25, 0.0},
                                    {0.46, 0.15, 0.35, 0.1}),
              BarChart::Group::Make("ST", {0.5, 0.15, 0.33, 0.08})};
  RenderInfo info;
  const std::string svg = RenderSvg(c, {}, &info);
  ASSERT_TRUE(info.ok) << info.message;
  EXPECT_TRUE(Contains(svg, "<svg"));
  EXPECT_TRUE(Contains(svg, "Sobol indices"));
  EXPECT_TRUE(Contains(svg, "mass_pump"));
}

TEST(Plot, Histogram) {
  REQUIRE_GNUPLOT();
  Histogram h;
  h.title = "Minimum gap over 500 runs";
  h.x_label = "gap (mm)";
  for (int i = 0; i < 500; ++i) h.values.push_back(2.0 + std::sin(i * 12.9898) * 0.7);
  h.values.push_back(std::nan(""));
  h.vertical_markers = {{1.5, "limit"}};
  RenderInfo info;
  const std::string svg = RenderSvg(h, {}, &info);
  ASSERT_TRUE(info.ok) << info.message;
  EXPECT_TRUE(Contains(svg, "Minimum gap over 500 runs"));
  EXPECT_TRUE(Contains(svg, "1 non-finite skipped"));
  EXPECT_EQ(info.points_drawn, 500u);
}

TEST(Plot, HeatMapUniformAndNonUniform) {
  REQUIRE_GNUPLOT();
  HeatMap m;
  m.title = "Gap to the shell";
  m.x_label = "azimuth (deg)";
  m.y_label = "height (mm)";
  m.cb_label = "gap (mm)";
  m.palette = HeatMap::kRedToGreen;
  // 120 x 50 cells: large and uniform, drawn as one embedded bitmap.
  for (int i = 0; i < 120; ++i) m.x.push_back(i * 3.0);
  for (int j = 0; j < 50; ++j) m.y.push_back(j * 2.0);
  for (int j = 0; j < 50; ++j) {
    for (int i = 0; i < 120; ++i) {
      m.z.push_back(j == 3 && i == 3 ? std::nan("") : 3.0 + std::cos(i * 0.05) * (1 + j * 0.01));
    }
  }
  RenderInfo info;
  std::string svg = RenderSvg(m, {}, &info);
  ASSERT_TRUE(info.ok) << info.message;
  EXPECT_TRUE(Contains(svg, "Gap to the shell"));
  EXPECT_TRUE(Contains(svg, "gap (mm)"));
  EXPECT_TRUE(Contains(svg, "<image"));  // uniform grid: a bitmap
  EXPECT_EQ(info.points_drawn, 120u * 50u - 1u);
  m.y[49] = 150.0;  // non-uniform: rectangles
  m.palette = HeatMap::kCoolWarm;
  svg = RenderSvg(m, {}, &info);
  ASSERT_TRUE(info.ok) << info.message;
  EXPECT_FALSE(Contains(svg, "<image"));
  EXPECT_TRUE(Contains(svg, "azimuth (deg)"));
}

TEST(Plot, ScatterMatrix) {
  REQUIRE_GNUPLOT();
  ScatterMatrix sm;
  sm.title = "DOE: factors and response";
  sm.names = {"k (N/m)", "c (N s/m)", "gap_min (mm)"};
  sm.columns.resize(3);
  for (int i = 0; i < 200; ++i) {
    const double k = 1000 + (i * 37 % 200) * 5.0;
    const double c = 5 + (i * 91 % 200) * 0.1;
    sm.columns[0].push_back(k);
    sm.columns[1].push_back(c);
    sm.columns[2].push_back(4.0 - k / 1000 + c / 50);
  }
  sm.columns[1][5] = std::nan("");  // a failed run: skipped in its plots
  sm.highlight = {3, 17, 42};
  RenderInfo info;
  const std::string svg = RenderSvg(sm, {}, &info);
  ASSERT_TRUE(info.ok) << info.message;
  EXPECT_TRUE(Contains(svg, "DOE: factors and response"));
  EXPECT_TRUE(Contains(svg, "gap_min (mm)"));
}

TEST(Plot, LogAxesPointsAndImpulses) {
  REQUIRE_GNUPLOT();
  Plot p;
  p.title = "Transmissibility";
  p.x_label = "frequency (Hz)";
  p.y_label = "|T| (-)";
  p.log_x = true;
  p.log_y = true;
  std::vector<double> f, t;
  for (int i = 1; i <= 200; ++i) {
    f.push_back(i * 0.5);
    const double r = i * 0.5 / 12.0;
    t.push_back(std::sqrt((1 + 0.01 * r * r) / ((1 - r * r) * (1 - r * r) + 0.01 * r * r)));
  }
  p.series = {Series::Make("model", f, t), Series::Make("measured", {5, 10, 20}, {1.2, 3.0, 0.4},
                                                        Series::kPoints)};
  p.series[1].color = "black";
  p.series.push_back(Series::Make("", {12, 24}, {5, 0.5}, Series::kImpulses));
  p.legend_position = "bottom left";
  RenderInfo info;
  const std::string svg = RenderSvg(p, {}, &info);
  ASSERT_TRUE(info.ok) << info.message;
  EXPECT_TRUE(Contains(svg, "frequency (Hz)"));
  EXPECT_TRUE(Contains(svg, "measured"));
}

TEST(Plot, BadDataGivesErrorSvgNotException) {
  Plot p;
  p.title = "mismatch";
  p.series = {Series::Make("s", {1, 2, 3}, {1, 2})};
  RenderInfo info;
  const std::string svg = RenderSvg(p, {}, &info);
  EXPECT_FALSE(info.ok);
  EXPECT_TRUE(Contains(info.message, "3 x values but 2 y values")) << info.message;
  EXPECT_TRUE(Contains(svg, "<svg"));
  EXPECT_TRUE(Contains(svg, "Plot not drawn: mismatch"));

  HeatMap m;
  m.x = {0, 1};
  m.y = {0, 1};
  m.z = {1, 2, 3};
  EXPECT_FALSE((RenderSvg(m, {}, &info), info.ok));
  EXPECT_TRUE(Contains(info.message, "z has 3 values")) << info.message;

  Plot empty;
  empty.title = "nothing";
  EXPECT_FALSE((RenderSvg(empty, {}, &info), info.ok));
}

TEST(Plot, MissingGnuplotGivesErrorSvg) {
  RenderOptions opt;
  opt.gnuplot = "/nonexistent/gnuplot-xyz";
  EXPECT_FALSE(GnuplotAvailable(opt));
  RenderInfo info;
  const std::string svg = RenderSvg(StartStopPlot(10), opt, &info);
  EXPECT_FALSE(info.ok);
  EXPECT_TRUE(Contains(svg, "<svg"));
  EXPECT_TRUE(Contains(svg, "cannot start"));
  EXPECT_TRUE(Contains(info.message, "gnuplot-xyz")) << info.message;
}

TEST(Plot, GnuplotErrorIsReported) {
  REQUIRE_GNUPLOT();
  Plot p;
  p.title = "log of negatives";
  p.log_y = true;
  p.series = {Series::Make("neg", {1, 2, 3}, {-1, -2, -3})};
  RenderInfo info;
  const std::string svg = RenderSvg(p, {}, &info);
  EXPECT_FALSE(info.ok);
  EXPECT_TRUE(Contains(info.message, "gnuplot failed")) << info.message;
  EXPECT_TRUE(Contains(svg, "Plot not drawn"));
}

TEST(Plot, TemporaryFolderIsRemoved) {
  REQUIRE_GNUPLOT();
  RenderOptions keep;
  keep.keep_files = true;
  RenderInfo info;
  RenderSvg(StartStopPlot(10), keep, &info);
  ASSERT_TRUE(info.ok) << info.message;
  ASSERT_FALSE(info.work_dir.empty());
  EXPECT_TRUE(fs::exists(fs::path(info.work_dir) / "plot.gp"));
  fs::remove_all(info.work_dir);
  RenderSvg(StartStopPlot(10), {}, &info);
  EXPECT_TRUE(info.work_dir.empty());
}

TEST(Plot, RendersFromFourThreads) {
  REQUIRE_GNUPLOT();
  std::vector<std::future<std::pair<bool, std::string>>> jobs;
  for (int t = 0; t < 4; ++t) {
    jobs.push_back(std::async(std::launch::async, [t] {
      bool ok = true;
      std::string last;
      for (int k = 0; k < 3; ++k) {
        Plot p = StartStopPlot(500);
        p.title = "thread " + std::to_string(t) + " plot " + std::to_string(k);
        RenderInfo info;
        last = RenderSvg(p, {}, &info);
        ok = ok && info.ok && last.find(p.title) != std::string::npos;
      }
      return std::make_pair(ok, last);
    }));
  }
  for (int t = 0; t < 4; ++t) {
    auto [ok, svg] = jobs[t].get();
    EXPECT_TRUE(ok) << "thread " << t;
    EXPECT_TRUE(Contains(svg, "thread " + std::to_string(t) + " plot 2"));
  }
}

TEST(HtmlReport, EscapesTextAndEmbedsFigures) {
  HtmlReport r("Start/stop study <v2>");
  r.SetProgramVersion("sprung 0.1.0");
  r.SetGeneratedAt("2026-01-01 00:00:00 UTC");
  r.AddSection("Case");
  r.AddParagraph("Spring rate k < 2000 N/m & damping c > 0.\nSecond line.");
  r.AddKeyValues({{"mass_kg", 3.25}, {"springs", 4LL}, {"case file", std::string("a<b>.toml")}},
                 "Parameters");
  r.AddSubsection("Results");
  Table t;
  t.columns = {"run", "gap_min_mm", "status"};
  t.rows = {{1LL, 1.23456789, std::string("ok")}, {2LL, std::nan(""), std::string("<fail>")}};
  TableFormat fmt;
  fmt.caption = "Runs";
  fmt.significant_digits = 4;
  r.AddTable(t, fmt);
  r.AddFigure(ErrorSvg("first", "msg"), "A <figure>");
  r.AddFigure("<?xml version=\"1.0\"?>\n<svg id='x'><use xlink:href='#x'/></svg>", "Second");
  r.AddNote("Gap < limit in run 2");
  r.AddWarning("2 runs did not converge");
  r.AddPreformatted("[spring]\nk = 1500 # <N/m>");
  r.AddSection("Appendix");
  const std::string html = r.Html();
  EXPECT_EQ(r.figure_count(), 2u);
  EXPECT_TRUE(Contains(html, "<title>Start/stop study &lt;v2&gt;</title>"));
  EXPECT_TRUE(Contains(html, "k &lt; 2000 N/m &amp; damping"));
  EXPECT_FALSE(Contains(html, "k < 2000"));
  EXPECT_TRUE(Contains(html, "&lt;fail&gt;"));
  EXPECT_TRUE(Contains(html, "1.235"));
  EXPECT_TRUE(Contains(html, "<td class=\"num\">1.235</td>"));
  EXPECT_TRUE(Contains(html, "NaN"));
  EXPECT_EQ(Count(html, "<figure"), 2u);
  EXPECT_TRUE(Contains(html, "Figure 1: A &lt;figure&gt;"));
  EXPECT_FALSE(Contains(html, "<?xml"));
  EXPECT_TRUE(Contains(html, "id='fig2-x'"));
  EXPECT_TRUE(Contains(html, "href='#fig2-x'"));
  EXPECT_TRUE(Contains(html, "href=\"#sec-1-1\""));
  EXPECT_TRUE(Contains(html, "href=\"#sec-2\""));
  EXPECT_TRUE(Contains(html, "class=\"warning\""));
  EXPECT_TRUE(Contains(html, "# &lt;N/m&gt;"));
  EXPECT_TRUE(Contains(html, "sprung 0.1.0"));
  EXPECT_TRUE(Contains(html, "2026-01-01 00:00:00 UTC"));
  // Same content, same bytes.
  EXPECT_EQ(html, r.Html());
}

TEST(HtmlReport, WritesSelfContainedFileWithPlots) {
  HtmlReport r("Report with plots");
  r.AddSection("Plots");
  RenderInfo info;
  r.AddFigure(RenderSvg(StartStopPlot(1000), {}, &info), "Start-up");
  HeatMap m;
  m.title = "Gap map";
  m.x = {0, 90, 180, 270};
  m.y = {0, 10};
  m.z = {1, 2, 3, 4, 5, 6, 7, 8};
  r.AddFigure(RenderSvg(m), "Gap");
  const fs::path file =
      fs::temp_directory_path() / ("sprung-report-" + std::to_string(::getpid()) + "/r.html");
  r.Write(file);
  std::ifstream in(file);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string html = ss.str();
  EXPECT_EQ(Count(html, "<svg"), 2u);
  EXPECT_FALSE(Contains(html, "<script"));
  EXPECT_FALSE(Contains(html, "src=\"http"));
  if (HaveGnuplot()) {
    EXPECT_TRUE(info.ok) << info.message;
    EXPECT_TRUE(Contains(html, "Start-up: pump unit displacement"));
    EXPECT_TRUE(Contains(html, "id=\"fig1-gnuplot_canvas\""));
    EXPECT_TRUE(Contains(html, "id=\"fig2-gnuplot_canvas\""));
  }
  if (const char* keep = std::getenv("SPRUNG_KEEP_REPORT"); keep && *keep) {
    fs::copy_file(file, keep, fs::copy_options::overwrite_existing);
  }
  fs::remove_all(file.parent_path());
}
