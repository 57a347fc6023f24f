// The report of `sprung sweep` (report_sweep.h).
#include "format.h"
#include "report_sweep.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <map>
#include <nlohmann/json.hpp>
#include <numeric>
#include <sstream>

#include "sprung/doe/sensitivity.h"
#include "sprung/errors.h"
#include "sprung/report/html_report.h"
#include "sprung/report/json_output.h"
#include "sprung/report/plot.h"
#include "sprung/report/table.h"

namespace sprung::app {

namespace {

using report::Cell;


}  // namespace

void WriteSweepReport(const std::filesystem::path& out, const std::string& case_name,
                      const SweepArgs& args, const doe::ValueDesign& design,
                      const doe::UnitDesign& unit_design, const doe::ResultsTable& table,
                      const std::vector<std::string>& analysed, const doe::RunSummary& summary) {
  report::HtmlReport html("sprung sweep: " + case_name);
  html.SetProgramVersion("sprung " + Version());
  html.AddSection("Study");
  html.AddKeyValues({{"case", case_name},
                     {"sampler", args.sampler},
                     {"seed", static_cast<long long>(args.seed)},
                     {"runs", static_cast<long long>(summary.total)},
                     {"ok", static_cast<long long>(summary.ok)},
                     {"failed", static_cast<long long>(summary.failed)},
                     {"wall time (s)", summary.elapsed_s},
                     {"results table", summary.table_path.string()}});
  report::Table ft;
  ft.columns = {"factor", "case key", "unit"};
  for (std::size_t i = 0; i < design.names.size(); ++i)
    ft.rows.push_back({design.names[i], design.keys[i], design.units[i]});
  html.AddTable(ft, "Factors");

  // Numeric columns of the table (NaN for failed runs and text levels).
  auto column = [&](const std::string& name) -> std::vector<double> {
    return table.Find(name) >= 0 ? table.Numbers(name) : std::vector<double>{};
  };
  std::vector<std::vector<double>> fdata;  // one per factor; empty if absent
  for (std::size_t i = 0; i < design.names.size(); ++i)
    fdata.push_back(column(doe::ColumnName(design.names[i], design.units[i])));
  const std::size_t n_rows = table.run_ids.size();

  html.AddSection("Responses");
  for (const auto& r : analysed) {
    report::Histogram h;
    h.title = r;
    h.x_label = r;
    h.values = column(r);
    html.AddFigure(report::RenderSvg(h), "Distribution of " + r + " over the runs.");
  }
  {
    report::ScatterMatrix sm;
    for (std::size_t i = 0; i < fdata.size() && sm.names.size() < 4; ++i)
      if (!fdata[i].empty()) {
        sm.names.push_back(design.names[i]);
        sm.columns.push_back(fdata[i]);
      }
    for (const auto& r : analysed)
      if (sm.names.size() < 7) {
        sm.names.push_back(r);
        sm.columns.push_back(column(r));
      }
    sm.title = "Scatter matrix of factors and responses";
    html.AddFigure(report::RenderSvg(sm), "Pairwise scatter of factors and responses.");
  }

  html.AddSection("Main effects");
  for (const auto& r : analysed) {
    const auto y = column(r);
    report::Plot p;
    p.title = "Main effects on " + r;
    p.x_label = "factor position in its range (0 = low, 1 = high)";
    p.y_label = r;
    for (std::size_t i = 0; i < fdata.size(); ++i) {
      if (fdata[i].empty()) continue;
      const auto& x = fdata[i];
      double lo = 1e300, hi = -1e300;
      for (double v : x)
        if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
      if (!(hi > lo)) continue;
      // Binned means (5 bins over the factor's range).
      const int nb = 5;
      std::vector<double> sum(nb, 0), cnt(nb, 0), bx, by;
      for (std::size_t k = 0; k < x.size() && k < y.size(); ++k) {
        if (!std::isfinite(x[k]) || !std::isfinite(y[k])) continue;
        const int b = std::min(nb - 1, static_cast<int>((x[k] - lo) / (hi - lo) * nb));
        sum[b] += y[k];
        cnt[b] += 1;
      }
      for (int b = 0; b < nb; ++b)
        if (cnt[b] > 0) {
          bx.push_back((b + 0.5) / nb);
          by.push_back(sum[b] / cnt[b]);
        }
      p.series.push_back(report::Series::Make(design.names[i], bx, by, report::Series::kLinesPoints));
    }
    if (!p.series.empty())
      html.AddFigure(report::RenderSvg(p), "Mean of " + r + " in five bins of each factor.");
  }

  // Sensitivity: SRC and PRCC from any design; Sobol' from Saltelli; Morris.
  html.AddSection("Sensitivity");
  std::vector<std::vector<double>> x;
  for (std::size_t k = 0; k < n_rows; ++k) {
    std::vector<double> row;
    for (const auto& f : fdata) row.push_back(f.empty() ? NAN : f[k]);
    x.push_back(row);
  }
  report::Table st;
  st.columns = {"response", "factor", "SRC", "PRCC", "R2_of_linear_fit"};
  nlohmann::json sj = nlohmann::json::object();
  for (const auto& r : analysed) {
    std::vector<std::vector<double>> xs;
    std::vector<double> ys;
    const auto y = column(r);
    for (std::size_t k = 0; k < y.size(); ++k) {
      bool good = std::isfinite(y[k]);
      for (double v : x[k]) good &= std::isfinite(v);
      if (good) {
        xs.push_back(x[k]);
        ys.push_back(y[k]);
      }
    }
    if (ys.size() < design.names.size() + 2) continue;
    try {
      const auto reg = doe::StandardizedRegression(xs, ys);
      const auto prcc = doe::PartialRankCorrelation(xs, ys);
      report::BarChart bc;
      bc.title = "Sensitivity of " + r;
      bc.y_label = "coefficient (-)";
      bc.categories = design.names;
      bc.groups.push_back(report::BarChart::Group::Make("SRC", reg.src));
      bc.groups.push_back(report::BarChart::Group::Make("PRCC", prcc));
      html.AddFigure(report::RenderSvg(bc), "Standardised regression (R^2 = " + Fmt(reg.r2, 3) +
                                                ") and partial rank correlation coefficients of " +
                                                r + ".");
      for (std::size_t i = 0; i < design.names.size(); ++i) {
        st.rows.push_back({r, design.names[i], reg.src[i], prcc[i], reg.r2});
        sj[r][design.names[i]] = {{"src", reg.src[i]}, {"prcc", prcc[i]}};
      }
    } catch (const std::exception& e) {
      html.AddNote("No regression for " + r + ": " + e.what());
    }
    if (args.sampler == "saltelli") {
      try {
        const auto si = doe::SobolIndicesFromSaltelli(design.names.size(), y);
        report::BarChart bc;
        bc.title = "Sobol' indices of " + r;
        bc.y_label = "index (-)";
        bc.categories = design.names;
        bc.groups.push_back(report::BarChart::Group::Make("S1", si.s1, si.s1_low, si.s1_high));
        bc.groups.push_back(report::BarChart::Group::Make("ST", si.st, si.st_low, si.st_high));
        html.AddFigure(report::RenderSvg(bc),
                       "First-order and total Sobol' indices with 95 % bootstrap intervals.");
        for (std::size_t i = 0; i < design.names.size(); ++i)
          sj[r][design.names[i]]["sobol_s1"] = si.s1[i], sj[r][design.names[i]]["sobol_st"] = si.st[i];
      } catch (const std::exception& e) {
        html.AddNote("No Sobol' indices for " + r + ": " + e.what());
      }
    }
    if (args.sampler == "morris") {
      try {
        const auto mr = doe::MorrisIndices(unit_design, y, design.names.size());
        report::BarChart bc;
        bc.title = "Morris screening of " + r;
        bc.y_label = r + " per factor range";
        bc.categories = design.names;
        bc.groups.push_back(report::BarChart::Group::Make("mu*", mr.mu_star));
        bc.groups.push_back(report::BarChart::Group::Make("sigma", mr.sigma));
        html.AddFigure(report::RenderSvg(bc), "Morris mu* and sigma.");
        for (std::size_t i = 0; i < design.names.size(); ++i)
          sj[r][design.names[i]]["morris_mu_star"] = mr.mu_star[i],
          sj[r][design.names[i]]["morris_sigma"] = mr.sigma[i];
      } catch (const std::exception& e) {
        html.AddNote("No Morris indices for " + r + ": " + e.what());
      }
    }
  }
  html.AddTable(st, "Standardised regression and partial rank correlation coefficients");
  report::WriteCsv(out / "sensitivity.csv", st);
  report::WriteJson(out / "sensitivity.json", sj);

  // Best and worst runs of the first analysed response.
  if (!analysed.empty()) {
    const auto y = column(analysed[0]);
    std::vector<std::size_t> idx;
    for (std::size_t k = 0; k < y.size(); ++k)
      if (std::isfinite(y[k])) idx.push_back(k);
    std::sort(idx.begin(), idx.end(), [&](auto a, auto b) { return y[a] < y[b]; });
    html.AddSection("Best and worst runs (by " + analysed[0] + ")");
    report::Table bw;
    bw.columns = {"rank", "run_id"};
    for (std::size_t i = 0; i < design.names.size(); ++i) bw.columns.push_back(design.names[i]);
    for (const auto& r : analysed) bw.columns.push_back(r);
    auto add = [&](std::size_t k, const std::string& rank) {
      std::vector<Cell> row = {rank, static_cast<long long>(table.run_ids[k])};
      for (const auto& f : fdata) row.push_back(f.empty() ? Cell() : Cell(f[k]));
      for (const auto& r : analysed) {
        const auto col = column(r);
        row.push_back(col.empty() ? Cell() : Cell(col[k]));
      }
      bw.rows.push_back(row);
    };
    for (std::size_t i = 0; i < std::min<std::size_t>(5, idx.size()); ++i)
      add(idx[i], "best " + std::to_string(i + 1));
    for (std::size_t i = 0; i < std::min<std::size_t>(5, idx.size()); ++i)
      add(idx[idx.size() - 1 - i], "worst " + std::to_string(i + 1));
    html.AddTable(bw);
  }
  html.Write(out / "report.html");
}

}  // namespace sprung::app
