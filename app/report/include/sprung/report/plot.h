// Plots drawn by gnuplot into SVG text, for inline embedding in HTML reports
// or for writing as .svg files.
//
// Each Render*Svg call writes a gnuplot script and data files into its own
// fresh temporary folder, runs `gnuplot` as a child process, reads the SVG and
// removes the folder: calls are independent and may run in parallel threads.
// The functions never throw for a plot that cannot be drawn (gnuplot missing
// or failing, inconsistent data): they return a small SVG that says what went
// wrong, so that a report can always be written; RenderInfo tells the caller.
//
// Texts (titles, labels, legends) are drawn literally (no gnuplot "enhanced"
// markup), so `disp_x_mm` stays as written. Put units in the labels:
// "time (s)", "displacement (mm)".
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace sprung::report {

/// One data series of a Plot.
struct Series {
  enum Style { kLines, kPoints, kLinesPoints, kImpulses, kSteps };
  std::string label;      ///< legend entry ("" = not in the legend)
  std::vector<double> x;  ///< abscissae, same length as y
  std::vector<double> y;  ///< ordinates; NaN or inf breaks the line there
  Style style = kLines;
  std::string color;        ///< "#rrggbb" or a gnuplot colour name; "" = automatic
  double line_width = 1.5;  ///< in gnuplot line-width units (about 1 px)
  int axis = 1;             ///< 1 = left y axis, 2 = right y axis (Plot::y2_label)

  /// Convenience constructor (avoids -Wmissing-field-initializers on partial
  /// brace initialisation).
  static Series Make(std::string label, std::vector<double> x, std::vector<double> y,
                     Style style = kLines, int axis = 1) {
    Series s;
    s.label = std::move(label);
    s.x = std::move(x);
    s.y = std::move(y);
    s.style = style;
    s.axis = axis;
    return s;
  }

  /// As Make, but the line is broken (a NaN point between the two samples)
  /// wherever consecutive abscissae are at least `min_break_step` apart, e.g.
  /// a hole in a bench record: a plot never draws a line across missing data.
  /// min_break_step <= 0 or not finite: no breaks (same as Make).
  static Series MakeBroken(std::string label, const std::vector<double>& x,
                           const std::vector<double>& y, double min_break_step,
                           Style style = kLines, int axis = 1) {
    Series s = Make(std::move(label), {}, {}, style, axis);
    const std::size_t n = std::min(x.size(), y.size());
    s.x.reserve(n + 8);
    s.y.reserve(n + 8);
    const bool breaks = min_break_step > 0 && std::isfinite(min_break_step);
    for (std::size_t i = 0; i < n; ++i) {
      if (breaks && i > 0 && x[i] - x[i - 1] >= min_break_step) {
        s.x.push_back(0.5 * (x[i - 1] + x[i]));
        s.y.push_back(std::numeric_limits<double>::quiet_NaN());
      }
      s.x.push_back(x[i]);
      s.y.push_back(y[i]);
    }
    return s;
  }
};

/// A vertical or horizontal marker line with a text, e.g. "motor off" at a
/// time or an allowed limit at a value.
struct Marker {
  double value = 0.0;  ///< position in data units of the axis it crosses
  std::string label;
};

/// A line/point plot of one or more series against x, optionally with a second
/// y axis.
struct Plot {
  std::string title;
  std::string x_label;   ///< with unit, e.g. "time (s)"
  std::string y_label;   ///< with unit
  std::string y2_label;  ///< right axis, used by series with axis = 2
  std::vector<Series> series;
  bool log_x = false;  ///< logarithmic axes (non-positive values are not drawn)
  bool log_y = false;
  std::optional<std::pair<double, double>> x_range;  ///< [min, max]; automatic if absent
  std::optional<std::pair<double, double>> y_range;
  std::optional<std::pair<double, double>> y2_range;
  int width_px = 900;
  int height_px = 420;
  std::vector<Marker> vertical_markers;    ///< at x values (e.g. motor on/off times)
  std::vector<Marker> horizontal_markers;  ///< at y values (left axis), e.g. limits
  bool equal_axes = false;                 ///< same scale on x and y (orbits, x-y trajectories)
  /// Where the legend goes: a gnuplot `set key` position such as
  /// "top right", "bottom left", "outside right top", or "off".
  std::string legend_position = "top right";
};

/// Grouped bar chart (e.g. sensitivity indices per factor with confidence
/// intervals): one cluster of bars per category, one bar per group.
struct BarChart {
  struct Group {
    std::string name;            ///< legend entry
    std::vector<double> values;  ///< one per category
    /// Optional error bars, as absolute lower and upper ends (not deltas), one
    /// per category; both empty or both the size of values. NaN = no bar.
    std::vector<double> low, high;
    std::string color;  ///< "" = automatic

    /// Convenience constructor; low/high may be empty (no error bars).
    static Group Make(std::string name, std::vector<double> values, std::vector<double> low = {},
                      std::vector<double> high = {}) {
      Group g;
      g.name = std::move(name);
      g.values = std::move(values);
      g.low = std::move(low);
      g.high = std::move(high);
      return g;
    }
  };
  std::string title;
  std::string y_label;  ///< with unit (or "(-)" for indices)
  std::vector<std::string> categories;
  std::vector<Group> groups;
  std::optional<std::pair<double, double>> y_range;
  int width_px = 900;
  int height_px = 420;
};

/// Histogram of values; bins are computed here (deterministic), NaN and
/// infinite values are skipped and counted in the title.
struct Histogram {
  std::string title;
  std::string x_label;  ///< with unit
  std::vector<double> values;
  int bins = 0;  ///< 0 = automatic (Freedman-Diaconis, between 5 and 100)
  std::optional<std::pair<double, double>> range;  ///< binned range; default min..max
  bool normalize = false;  ///< y is the probability density (1/unit) instead of counts
  std::vector<Marker> vertical_markers;  ///< e.g. a limit or a measured value
  std::string color;                     ///< "" = default blue
  int width_px = 700;
  int height_px = 420;
};

/// Colour map of z over a grid, e.g. the gap (mm) between pump unit and shell
/// against shell azimuth (deg) and height (mm). The grid may be non-uniform;
/// each value is drawn as a cell reaching halfway to its neighbours.
struct HeatMap {
  enum Palette {
    kViridis,     ///< perceptually uniform, dark blue (low) to yellow (high)
    kGray,        ///< black to white
    kCoolWarm,    ///< diverging blue-white-red, for signed values
    kRedToGreen,  ///< red (low, e.g. small gap = danger) to green (high)
  };
  std::string title;
  std::string x_label;    ///< with unit
  std::string y_label;    ///< with unit
  std::string cb_label;   ///< colour bar label, with unit
  std::vector<double> x;  ///< nx strictly increasing values
  std::vector<double> y;  ///< ny strictly increasing values
  std::vector<double> z;  ///< ny*nx values, row-major: z[j*nx + i] at (x[i], y[j]); NaN = blank
  Palette palette = kViridis;
  std::optional<std::pair<double, double>> z_range;  ///< colour range; default min..max
  int width_px = 900;
  int height_px = 480;
};

/// Matrix of pairwise scatter plots of several variables (e.g. DOE factors and
/// responses), with a histogram of each variable on the diagonal.
struct ScatterMatrix {
  std::string title;
  std::vector<std::string> names;            ///< one per variable, with unit
  std::vector<std::vector<double>> columns;  ///< columns[v][i], all the same length
  std::vector<std::size_t> highlight;        ///< row indices drawn in red on top
  std::string highlight_label = "selected";  ///< legend text of the highlighted points
  int cell_px = 200;                         ///< size of one cell of the matrix
};

/// How plots are rendered.
struct RenderOptions {
  /// gnuplot executable: a path, or a name searched in PATH. The environment
  /// variable SPRUNG_GNUPLOT overrides the default when this is left empty.
  std::string gnuplot;
  double timeout_s = 120.0;  ///< gnuplot is killed after this long (s), > 0
  /// Series longer than this are decimated keeping the minimum and maximum of
  /// each bucket (so peaks stay visible); >= 100.
  std::size_t max_points = 20000;
  std::string font = "Arial,12";  ///< gnuplot font spec "name,size"
  bool keep_files = false;        ///< keep the temporary folder (for debugging), path in RenderInfo
  /// Throws InputError for out-of-range values.
  void Validate() const;
};

/// What happened during rendering.
struct RenderInfo {
  bool ok = false;               ///< true if gnuplot produced the SVG
  std::string message;           ///< error text if !ok (also drawn into the SVG)
  std::string work_dir;          ///< temporary folder (kept only with keep_files)
  std::size_t points_drawn = 0;  ///< data points written after decimation
};

/// Renders a plot to SVG text (starting with "<?xml" or "<svg"). Never throws
/// except std::bad_alloc; see the file comment. `info` may be null.
std::string RenderSvg(const Plot& plot, const RenderOptions& options = {},
                      RenderInfo* info = nullptr);
std::string RenderSvg(const BarChart& chart, const RenderOptions& options = {},
                      RenderInfo* info = nullptr);
std::string RenderSvg(const Histogram& histogram, const RenderOptions& options = {},
                      RenderInfo* info = nullptr);
std::string RenderSvg(const HeatMap& map, const RenderOptions& options = {},
                      RenderInfo* info = nullptr);
std::string RenderSvg(const ScatterMatrix& matrix, const RenderOptions& options = {},
                      RenderInfo* info = nullptr);

/// A small SVG showing `title` and an error message (what RenderSvg returns on
/// failure).
std::string ErrorSvg(const std::string& title, const std::string& message, int width_px = 600,
                     int height_px = 120);

/// True if the gnuplot of `options` can be started (runs `gnuplot --version`).
bool GnuplotAvailable(const RenderOptions& options = {});

/// Min/max-preserving decimation: splits the points into about max_points/2
/// buckets by index and keeps, in their original order, the points holding the
/// minimum and maximum y of each bucket (plus the first and last point).
/// Non-finite y values are kept (one per run) as line breaks.
/// Precondition: x.size() == y.size(), max_points >= 4. Returns the input
/// unchanged if it has no more than max_points points.
void DecimateMinMax(const std::vector<double>& x, const std::vector<double>& y,
                    std::size_t max_points, std::vector<double>* x_out, std::vector<double>* y_out);

}  // namespace sprung::report
