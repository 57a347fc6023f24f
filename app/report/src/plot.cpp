#include "sprung/report/plot.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <system_error>
#include <thread>

#include "sprung/errors.h"
#include "sprung/report/html_report.h"

extern char** environ;

namespace sprung::report {

namespace fs = std::filesystem;

void RenderOptions::Validate() const {
  if (!(timeout_s > 0.0) || !std::isfinite(timeout_s)) {
    throw InputError("plot options: timeout_s = " + std::to_string(timeout_s) +
                     " s, expected a positive number of seconds");
  }
  if (max_points < 100) {
    throw InputError("plot options: max_points = " + std::to_string(max_points) +
                     ", expected at least 100");
  }
}

// ---------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------
namespace {

const char* const kColors[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
                               "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"};
constexpr int kNumColors = sizeof(kColors) / sizeof(kColors[0]);

std::string AutoColor(const std::string& color, std::size_t index) {
  return color.empty() ? kColors[index % kNumColors] : color;
}


// A gnuplot string expression for literal text: single-quoted pieces (no
// escapes, no backquote substitution) joined by "\n" for line breaks.
std::string Quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') {
      out += "''";
    } else if (c == '\n') {
      out += "'.\"\\n\".'";
    } else if (c == '\r' || c == '\t') {
      out += ' ';
    } else {
      out += c;
    }
  }
  out += "'";
  return out;
}

// `%.10g`: std::to_chars with chars_format::general and precision 10 is
// specified as printf's conversion in the "C" locale (inf, nan and their
// signs too), so the same text, at a fraction of snprintf's cost (issue 15,
// session 12: the gap map's 8 640 cells of `sprung gap`, 86 M instructions).
std::string Num(double v) {
  char buf[40];
  const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 10);
  return std::string(buf, r.ptr);
}

bool Finite(double v) { return std::isfinite(v); }

/// A fresh private temporary folder, removed on destruction unless kept.
class TempDir {
 public:
  TempDir() {
    std::error_code ec;
    fs::path base = fs::temp_directory_path(ec);
    if (ec) base = "/tmp";
    std::string templ = (base / "sprung-plot-XXXXXX").string();
    std::vector<char> buf(templ.begin(), templ.end());
    buf.push_back('\0');
    if (::mkdtemp(buf.data()) == nullptr) {
      throw InputError("cannot create a temporary folder in '" + base.string() +
                       "': " + std::error_code(errno, std::generic_category()).message());
    }
    path_ = buf.data();
  }
  ~TempDir() {
    if (!keep_) {
      std::error_code ec;
      fs::remove_all(path_, ec);
    }
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const fs::path& path() const { return path_; }
  void Keep() { keep_ = true; }

 private:
  fs::path path_;
  bool keep_ = false;
};

void WriteText(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << text;
  out.close();
  if (!out) throw InputError("cannot write temporary file '" + p.string() + "'");
}

std::string ReadText(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) return {};
  std::ostringstream ss;
  ss << in.rdbuf();
  return std::move(ss).str();
}

std::string GnuplotExecutable(const RenderOptions& options) {
  if (!options.gnuplot.empty()) return options.gnuplot;
  if (const char* env = std::getenv("SPRUNG_GNUPLOT"); env && *env) return env;
  return "gnuplot";
}

struct ProcessResult {
  bool started = false;
  bool timed_out = false;
  int exit_code = -1;
  std::string error;  // why it could not start
};

/// Runs `argv` with stdin from /dev/null and stdout/stderr into files.
ProcessResult RunProcess(const std::vector<std::string>& argv, const fs::path& out_file,
                         const fs::path& err_file, double timeout_s) {
  ProcessResult r;
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 1, out_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0600);
  posix_spawn_file_actions_addopen(&actions, 2, err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0600);
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = -1;
  const int rc = ::posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) {
    r.error =
        "cannot start '" + argv[0] + "': " + std::error_code(rc, std::generic_category()).message();
    return r;
  }
  r.started = true;
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                            std::chrono::duration<double>(timeout_s));
  auto pause = std::chrono::milliseconds(1);
  int status = 0;
  for (;;) {
    const pid_t w = ::waitpid(pid, &status, WNOHANG);
    if (w == pid) break;
    if (w < 0 && errno != EINTR) {
      r.error = "waitpid failed: " + std::error_code(errno, std::generic_category()).message();
      return r;
    }
    if (std::chrono::steady_clock::now() > deadline) {
      ::kill(pid, SIGKILL);
      while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
      }
      r.timed_out = true;
      return r;
    }
    std::this_thread::sleep_for(pause);
    pause = std::min(pause * 2, std::chrono::milliseconds(20));
  }
  if (WIFEXITED(status)) {
    r.exit_code = WEXITSTATUS(status);
  } else if (WIFSIGNALED(status)) {
    r.error = "killed by signal " + std::to_string(WTERMSIG(status));
  }
  return r;
}

std::string LastLines(const std::string& text, std::size_t max_chars) {
  std::string t = text;
  while (!t.empty() && (t.back() == '\n' || t.back() == ' ')) t.pop_back();
  if (t.size() > max_chars) t = "..." + t.substr(t.size() - max_chars);
  return t;
}

/// Common script head: SVG terminal, output file, fonts, grid and border.
std::string Preamble(const fs::path& svg, int width, int height, const RenderOptions& options) {
  std::ostringstream s;
  s << "set terminal svg size " << width << "," << height << " fixed noenhanced font "
    << Quote(options.font) << " background '#ffffff' rounded linewidth 1\n";
  s << "set output " << Quote(svg.string()) << "\n";
  s << "set encoding utf8\n";
  s << "set border lc rgb '#404040'\n";
  s << "set tics textcolor rgb '#202020'\n";
  s << "set style line 100 lt 1 lc rgb '#d8d8d8' lw 1\n";
  s << "set key opaque box lc rgb '#c0c0c0' samplen 2 spacing 1.1\n";
  // Titles two points larger than the base font.
  if (const auto comma = options.font.rfind(','); comma != std::string::npos) {
    const double size = std::atof(options.font.c_str() + comma + 1);
    if (size > 0) s << "set title font '," << Num(size + 2) << "'\n";
  }
  s << "set style textbox opaque noborder margins 1,1\n";
  return s.str();
}

/// Runs the script `script` in `dir` and returns the SVG (or an error SVG).
std::string RunGnuplot(const TempDir& dir, const std::string& script, const std::string& title,
                       int width, int height, const RenderOptions& options, RenderInfo* info) {
  const fs::path script_path = dir.path() / "plot.gp";
  const fs::path svg_path = dir.path() / "plot.svg";
  WriteText(script_path, script);
  const std::string exe = GnuplotExecutable(options);
  ProcessResult pr = RunProcess({exe, script_path.string()}, dir.path() / "stdout.txt",
                                dir.path() / "stderr.txt", options.timeout_s);
  std::string message;
  if (!pr.started) {
    message = pr.error + " (is gnuplot installed? set SPRUNG_GNUPLOT to its path)";
  } else if (pr.timed_out) {
    message = "gnuplot did not finish within " + Num(options.timeout_s) + " s and was stopped";
  } else if (pr.exit_code != 0) {
    message = "gnuplot failed" +
              (pr.exit_code > 0 ? " (exit code " + std::to_string(pr.exit_code) + ")"
                                : std::string(pr.error.empty() ? "" : " (" + pr.error + ")")) +
              ": " + LastLines(ReadText(dir.path() / "stderr.txt"), 600);
  }
  std::string svg;
  if (message.empty()) {
    svg = ReadText(svg_path);
    if (svg.find("</svg>") == std::string::npos) {
      message =
          "gnuplot wrote no complete SVG: " + LastLines(ReadText(dir.path() / "stderr.txt"), 600);
    }
  }
  if (!message.empty()) {
    if (info) {
      info->ok = false;
      info->message = message;
    }
    return ErrorSvg(title, message, std::min(width, 900), 140);
  }
  // gnuplot's "<title>gnuplot_plot_N</title>" would show as a meaningless tooltip.
  for (std::size_t pos = 0; (pos = svg.find("<title>gnuplot_plot_", pos)) != std::string::npos;) {
    const std::size_t end = svg.find("</title>", pos);
    if (end == std::string::npos) break;
    svg.erase(pos, end + 8 - pos);
  }
  // Embedded bitmaps (heat maps) must stay crisp when the browser scales them.
  for (std::size_t pos = 0; (pos = svg.find("<image ", pos)) != std::string::npos; pos += 7) {
    svg.insert(pos + 7, "image-rendering='optimizeSpeed' style='image-rendering:pixelated' ");
  }
  if (info) {
    info->ok = true;
    info->message.clear();
  }
  return svg;
}

/// Shared wrapper: sets up the folder, calls `build(dir)` that returns the
/// script, runs gnuplot and turns any error into an error SVG.
template <typename Build>
std::string Render(const std::string& title, int width, int height, const RenderOptions& options,
                   RenderInfo* info, Build&& build) {
  RenderInfo local;
  RenderInfo* out = info ? info : &local;
  *out = RenderInfo{};
  try {
    options.Validate();
    if (width < 50 || height < 50 || width > 20000 || height > 20000) {
      throw InputError("plot size " + std::to_string(width) + " x " + std::to_string(height) +
                       " px, expected 50 to 20000 px each way");
    }
    TempDir dir;
    if (options.keep_files) {
      dir.Keep();
      out->work_dir = dir.path().string();
    }
    const fs::path svg_path = dir.path() / "plot.svg";
    std::string script = Preamble(svg_path, width, height, options);
    script += build(dir.path(), out);
    return RunGnuplot(dir, script, title, width, height, options, out);
  } catch (const std::bad_alloc&) {
    throw;
  } catch (const std::exception& e) {
    out->ok = false;
    out->message = e.what();
    return ErrorSvg(title, e.what(), std::clamp(width, 300, 900), 140);
  }
}

void CheckRange(const std::optional<std::pair<double, double>>& r, const char* what) {
  if (r && (!Finite(r->first) || !Finite(r->second) || r->first == r->second)) {
    throw InputError(std::string(what) + " [" + Num(r->first) + ", " + Num(r->second) +
                     "] is not a valid range (two different finite values expected)");
  }
}

std::string RangeText(const std::pair<double, double>& r) {
  return "[" + Num(r.first) + ":" + Num(r.second) + "]";
}

void MarkerCommands(std::ostringstream& s, const std::vector<Marker>& vertical,
                    const std::vector<Marker>& horizontal) {
  for (const auto& m : vertical) {
    if (!Finite(m.value)) continue;
    s << "set arrow from first " << Num(m.value) << ", graph 0 to first " << Num(m.value)
      << ", graph 1 nohead lc rgb '#606060' dt 2 lw 1 front\n";
    if (!m.label.empty()) {
      s << "set label " << Quote(m.label) << " at first " << Num(m.value)
        << ", graph 0.98 rotate by 90 right offset -0.7,0 textcolor rgb '#404040' boxed front\n";
    }
  }
  for (const auto& m : horizontal) {
    if (!Finite(m.value)) continue;
    s << "set arrow from graph 0, first " << Num(m.value) << " to graph 1, first " << Num(m.value)
      << " nohead lc rgb '#606060' dt 2 lw 1 front\n";
    if (!m.label.empty()) {
      s << "set label " << Quote(m.label) << " at graph 0.01, first " << Num(m.value)
        << " left offset 0,0.6 textcolor rgb '#404040' boxed front\n";
    }
  }
}

struct Bins {
  std::vector<double> center, count, width;
  std::size_t used = 0, skipped = 0;
};

Bins ComputeBins(const std::vector<double>& values, int bins,
                 const std::optional<std::pair<double, double>>& range, bool normalize) {
  std::vector<double> v;
  v.reserve(values.size());
  Bins b;
  for (double d : values) {
    if (Finite(d)) {
      v.push_back(d);
    } else {
      ++b.skipped;
    }
  }
  if (v.empty()) return b;
  std::sort(v.begin(), v.end());
  double lo = range ? std::min(range->first, range->second) : v.front();
  double hi = range ? std::max(range->first, range->second) : v.back();
  if (hi <= lo) {
    const double half = lo == 0.0 ? 0.5 : 0.05 * std::abs(lo);
    lo -= half;
    hi += half;
  }
  int n_bins = bins;
  if (n_bins <= 0) {
    const double n = static_cast<double>(v.size());
    const double iqr =
        v[static_cast<std::size_t>(0.75 * (n - 1))] - v[static_cast<std::size_t>(0.25 * (n - 1))];
    if (iqr > 0.0) {
      const double h = 2.0 * iqr / std::cbrt(n);
      n_bins = static_cast<int>(std::ceil((hi - lo) / h));
    } else {
      n_bins = static_cast<int>(std::ceil(std::log2(n))) + 1;
    }
    n_bins = std::clamp(n_bins, 5, 100);
  }
  const double w = (hi - lo) / n_bins;
  b.count.assign(n_bins, 0.0);
  for (double d : v) {
    if (d < lo || d > hi) continue;
    int k = static_cast<int>((d - lo) / w);
    k = std::clamp(k, 0, n_bins - 1);
    b.count[k] += 1.0;
    ++b.used;
  }
  for (int k = 0; k < n_bins; ++k) {
    b.center.push_back(lo + (k + 0.5) * w);
    b.width.push_back(w);
    if (normalize && b.used > 0) b.count[k] /= static_cast<double>(b.used) * w;
  }
  return b;
}

std::string WithStyle(Series::Style style) {
  switch (style) {
    case Series::kPoints:
      return "with points pt 7 ps 0.5";
    case Series::kLinesPoints:
      return "with linespoints pt 7 ps 0.5";
    case Series::kImpulses:
      return "with impulses";
    case Series::kSteps:
      return "with steps";
    case Series::kLines:
    default:
      return "with lines";
  }
}

std::string TitleOrNot(const std::string& label) {
  return label.empty() ? "notitle" : "title " + Quote(label);
}

}  // namespace

// ---------------------------------------------------------------------------
// Public helpers
// ---------------------------------------------------------------------------

std::string ErrorSvg(const std::string& title, const std::string& message, int width_px,
                     int height_px) {
  // Wrap the message into lines of at most ~95 characters.
  std::vector<std::string> lines;
  std::string current;
  std::istringstream words(message);
  for (std::string word; words >> word;) {
    if (!current.empty() && current.size() + 1 + word.size() > 95) {
      lines.push_back(current);
      current.clear();
    }
    if (!current.empty()) current += ' ';
    current += word;
  }
  if (!current.empty()) lines.push_back(current);
  if (lines.size() > 12) lines.resize(12);
  const int h = std::max(height_px, 60 + 16 * static_cast<int>(lines.size()));
  std::ostringstream s;
  s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width_px << "\" height=\"" << h
    << "\" viewBox=\"0 0 " << width_px << " " << h << "\">\n";
  s << "<rect x=\"1\" y=\"1\" width=\"" << width_px - 2 << "\" height=\"" << h - 2
    << "\" fill=\"#fff8f0\" stroke=\"#d08030\" stroke-width=\"2\"/>\n";
  s << "<text x=\"12\" y=\"26\" font-family=\"Arial,sans-serif\" font-size=\"15\" "
       "font-weight=\"bold\" fill=\"#803000\">"
    << HtmlEscape("Plot not drawn" + (title.empty() ? std::string() : ": " + title)) << "</text>\n";
  int y = 50;
  for (const auto& line : lines) {
    s << "<text x=\"12\" y=\"" << y
      << "\" font-family=\"Arial,sans-serif\" font-size=\"12\" fill=\"#402000\">" << HtmlEscape(line)
      << "</text>\n";
    y += 16;
  }
  s << "</svg>\n";
  return s.str();
}

bool GnuplotAvailable(const RenderOptions& options) {
  try {
    TempDir dir;
    ProcessResult r = RunProcess({GnuplotExecutable(options), "--version"}, dir.path() / "out.txt",
                                 dir.path() / "err.txt", 30.0);
    return r.started && !r.timed_out && r.exit_code == 0;
  } catch (const std::exception&) {
    return false;
  }
}

void DecimateMinMax(const std::vector<double>& x, const std::vector<double>& y,
                    std::size_t max_points, std::vector<double>* x_out,
                    std::vector<double>* y_out) {
  SPRUNG_ASSERT(x.size() == y.size());
  SPRUNG_ASSERT(max_points >= 4);
  SPRUNG_ASSERT(x_out && y_out);
  const std::size_t n = x.size();
  if (n <= max_points) {
    *x_out = x;
    *y_out = y;
    return;
  }
  const std::size_t buckets = std::max<std::size_t>(1, (max_points - 2) / 2);
  const std::size_t bsize = (n + buckets - 1) / buckets;
  std::vector<std::size_t> keep;
  keep.reserve(max_points + 16);
  auto good = [&](std::size_t i) { return Finite(x[i]) && Finite(y[i]); };
  auto push = [&](std::size_t i) {
    if (keep.empty() || keep.back() < i) keep.push_back(i);
  };
  push(0);
  for (std::size_t start = 0; start < n; start += bsize) {
    const std::size_t end = std::min(n, start + bsize);
    std::size_t imin = n, imax = n;
    auto flush = [&]() {
      if (imin == n) return;
      push(std::min(imin, imax));
      push(std::max(imin, imax));
      imin = imax = n;
    };
    for (std::size_t i = start; i < end; ++i) {
      if (!good(i)) {
        flush();
        // One break per run of bad points.
        if (keep.empty() || good(keep.back())) push(i);
        continue;
      }
      if (imin == n || y[i] < y[imin]) imin = i;
      if (imax == n || y[i] > y[imax]) imax = i;
    }
    flush();
  }
  push(n - 1);
  x_out->clear();
  y_out->clear();
  x_out->reserve(keep.size());
  y_out->reserve(keep.size());
  for (std::size_t i : keep) {
    x_out->push_back(x[i]);
    y_out->push_back(y[i]);
  }
}

// ---------------------------------------------------------------------------
// Plot
// ---------------------------------------------------------------------------

std::string RenderSvg(const Plot& plot, const RenderOptions& options, RenderInfo* info) {
  return Render(
      plot.title, plot.width_px, plot.height_px, options, info,
      [&](const fs::path& dir, RenderInfo* out) {
        CheckRange(plot.x_range, "x_range");
        CheckRange(plot.y_range, "y_range");
        CheckRange(plot.y2_range, "y2_range");
        std::ostringstream s;
        s << "set title " << Quote(plot.title) << "\n";
        s << "set xlabel " << Quote(plot.x_label) << "\n";
        s << "set ylabel " << Quote(plot.y_label) << "\n";
        s << "set grid xtics ytics ls 100\n";
        if (plot.legend_position == "off") {
          s << "set key off\n";
        } else {
          // Only letters and spaces: a position, never arbitrary gnuplot code.
          std::string pos;
          for (char c : plot.legend_position) {
            if (std::isalpha(static_cast<unsigned char>(c)) || c == ' ') pos += c;
          }
          s << "set key " << (pos.empty() ? "top right" : pos) << "\n";
        }
        if (plot.log_x) s << "set logscale x\n";
        if (plot.log_y)
          s << "set logscale y"
            << "\n";
        if (plot.x_range) s << "set xrange " << RangeText(*plot.x_range) << "\n";
        if (plot.y_range) s << "set yrange " << RangeText(*plot.y_range) << "\n";
        // Data extent per y axis, to leave a margin so that lines at the extremes
        // do not disappear into the border.
        double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
        if (plot.equal_axes) s << "set size ratio -1\n";
        const bool y2 = std::any_of(plot.series.begin(), plot.series.end(),
                                    [](const Series& se) { return se.axis == 2; });
        if (y2) {
          s << "set ytics nomirror\nset y2tics\n";
          s << "set y2label " << Quote(plot.y2_label) << "\n";
          if (plot.log_y) s << "set logscale y2\n";
          if (plot.y2_range) s << "set y2range " << RangeText(*plot.y2_range) << "\n";
        }
        MarkerCommands(s, plot.vertical_markers, plot.horizontal_markers);

        std::vector<std::string> parts;
        std::vector<double> xd, yd;
        for (std::size_t k = 0; k < plot.series.size(); ++k) {
          const Series& se = plot.series[k];
          if (se.x.size() != se.y.size()) {
            throw InputError("series '" + se.label + "' has " + std::to_string(se.x.size()) +
                             " x values but " + std::to_string(se.y.size()) + " y values");
          }
          if (se.axis != 1 && se.axis != 2) {
            throw InputError("series '" + se.label + "': axis = " + std::to_string(se.axis) +
                             ", expected 1 (left) or 2 (right)");
          }
          DecimateMinMax(se.x, se.y, options.max_points, &xd, &yd);
          std::string data;
          data.reserve(xd.size() * 24);
          std::size_t finite = 0;
          bool last_blank = true;
          for (std::size_t i = 0; i < xd.size(); ++i) {
            if (Finite(xd[i]) && Finite(yd[i])) {
              if (se.axis == 1 || se.axis == 2) {
                lo[se.axis] = std::min(lo[se.axis], yd[i]);
                hi[se.axis] = std::max(hi[se.axis], yd[i]);
              }
              data += Num(xd[i]);
              data += ' ';
              data += Num(yd[i]);
              data += '\n';
              ++finite;
              last_blank = false;
            } else if (!last_blank) {
              data += '\n';  // one blank line: a break in the line
              last_blank = true;
            }
          }
          if (finite == 0) continue;  // gnuplot fails on a file with no points
          out->points_drawn += finite;
          const fs::path file = dir / ("series" + std::to_string(k) + ".dat");
          WriteText(file, data);
          std::ostringstream p;
          p << Quote(file.string()) << " using 1:2 axes x1y" << se.axis << " "
            << WithStyle(se.style) << " lw " << Num(se.line_width) << " lc rgb "
            << Quote(AutoColor(se.color, k)) << " " << TitleOrNot(se.label);
          parts.push_back(p.str());
        }
        if (parts.empty()) throw InputError("no data to plot (all series empty or non-finite)");
        for (int axis = 1; axis <= 2; ++axis) {
          const bool given = axis == 1 ? plot.y_range.has_value() : plot.y2_range.has_value();
          if (given || plot.log_y || !(lo[axis] <= hi[axis])) continue;
          double pad = 0.04 * (hi[axis] - lo[axis]);
          if (pad == 0.0) pad = lo[axis] == 0.0 ? 0.5 : 0.05 * std::abs(lo[axis]);
          s << "set " << (axis == 1 ? "yrange [" : "y2range [") << Num(lo[axis] - pad) << ":"
            << Num(hi[axis] + pad) << "]\n";
        }
        s << "plot ";
        for (std::size_t i = 0; i < parts.size(); ++i) s << (i ? ", \\\n     " : "") << parts[i];
        s << "\n";
        return s.str();
      });
}

// ---------------------------------------------------------------------------
// BarChart
// ---------------------------------------------------------------------------

std::string RenderSvg(const BarChart& chart, const RenderOptions& options, RenderInfo* info) {
  return Render(
      chart.title, chart.width_px, chart.height_px, options, info,
      [&](const fs::path& dir, RenderInfo* out) {
        CheckRange(chart.y_range, "y_range");
        const std::size_t nc = chart.categories.size();
        const std::size_t ng = chart.groups.size();
        if (nc == 0 || ng == 0) throw InputError("bar chart has no categories or no groups");
        double vmin = 0.0, vmax = 0.0;
        for (const auto& g : chart.groups) {
          if (g.values.size() != nc) {
            throw InputError("bar group '" + g.name + "' has " + std::to_string(g.values.size()) +
                             " values, expected one per category (" + std::to_string(nc) + ")");
          }
          if (g.low.size() != g.high.size() || (!g.low.empty() && g.low.size() != nc)) {
            throw InputError("bar group '" + g.name + "': error bars need low and high with " +
                             std::to_string(nc) + " values each (or both empty)");
          }
          for (double v : g.values) {
            if (Finite(v)) {
              vmin = std::min(vmin, v);
              vmax = std::max(vmax, v);
            }
          }
        }
        std::ostringstream s;
        s << "set title " << Quote(chart.title) << "\n";
        s << "set ylabel " << Quote(chart.y_label) << "\n";
        s << "set grid ytics ls 100\n";
        s << "set xzeroaxis lt 1 lc rgb '#404040' lw 1\n";
        s << "set style fill solid 0.85 border lc rgb '#303030'\n";
        s << "set key top right\n";
        s << "set xrange [-0.6:" << Num(static_cast<double>(nc) - 0.4) << "]\n";
        for (const auto& g : chart.groups) {  // error bar ends count for the range
          for (std::size_t i = 0; i < g.low.size(); ++i) {
            if (Finite(g.low[i]) && Finite(g.high[i])) {
              vmin = std::min({vmin, g.low[i], g.high[i]});
              vmax = std::max({vmax, g.low[i], g.high[i]});
            }
          }
        }
        if (chart.y_range) {
          s << "set yrange " << RangeText(*chart.y_range) << "\n";
        } else {
          if (vmin == vmax) vmax = 1.0;  // all zero
          const double pad = 0.06 * (vmax - vmin);
          s << "set yrange [" << Num(vmin < 0.0 ? vmin - pad : 0.0) << ":"
            << Num(vmax > 0.0 ? vmax + pad : 0.0) << "]\n";
        }
        std::size_t label_chars = 0;
        for (const auto& c : chart.categories) label_chars += c.size() + 2;
        const bool rotate = label_chars * 7 > static_cast<std::size_t>(chart.width_px) * 8 / 10;
        s << "set xtics scale 0 " << (rotate ? "rotate by 30 right " : "") << "(";
        for (std::size_t i = 0; i < nc; ++i) {
          s << (i ? ", " : "") << Quote(chart.categories[i]) << " " << i;
        }
        s << ")\n";
        const double w = 0.8 / static_cast<double>(ng);
        std::vector<std::string> parts;
        for (std::size_t g = 0; g < ng; ++g) {
          const auto& grp = chart.groups[g];
          std::string bars, errs;
          for (std::size_t i = 0; i < nc; ++i) {
            const double x = static_cast<double>(i) - 0.4 + w * (static_cast<double>(g) + 0.5);
            if (Finite(grp.values[i])) {
              bars += Num(x) + " " + Num(grp.values[i]) + " " + Num(w) + "\n";
              ++out->points_drawn;
            }
            if (!grp.low.empty() && Finite(grp.low[i]) && Finite(grp.high[i])) {
              // Drawn as three segments (x0 y0 dx dy): the bar and its two whiskers.
              const double lo = grp.low[i], hi = grp.high[i], ww = 0.15 * w;
              errs += Num(x) + " " + Num(lo) + " 0 " + Num(hi - lo) + "\n";
              errs += Num(x - ww) + " " + Num(lo) + " " + Num(2 * ww) + " 0\n";
              errs += Num(x - ww) + " " + Num(hi) + " " + Num(2 * ww) + " 0\n";
            }
          }
          const std::string color = AutoColor(grp.color, g);
          if (!bars.empty()) {
            const fs::path f = dir / ("bars" + std::to_string(g) + ".dat");
            WriteText(f, bars);
            parts.push_back(Quote(f.string()) + " using 1:2:3 with boxes lc rgb " + Quote(color) +
                            " " + TitleOrNot(grp.name));
          }
          if (!errs.empty()) {
            const fs::path f = dir / ("errors" + std::to_string(g) + ".dat");
            WriteText(f, errs);
            parts.push_back(Quote(f.string()) +
                            " using 1:2:3:4 with vectors nohead lc rgb '#000000' lw 1.2 notitle");
          }
        }
        if (parts.empty()) throw InputError("no data to plot (all bar values non-finite)");
        s << "plot ";
        for (std::size_t i = 0; i < parts.size(); ++i) s << (i ? ", \\\n     " : "") << parts[i];
        s << "\n";
        return s.str();
      });
}

// ---------------------------------------------------------------------------
// Histogram
// ---------------------------------------------------------------------------

std::string RenderSvg(const Histogram& h, const RenderOptions& options, RenderInfo* info) {
  return Render(
      h.title, h.width_px, h.height_px, options, info, [&](const fs::path& dir, RenderInfo* out) {
        CheckRange(h.range, "range");
        if (h.bins < 0 || h.bins > 100000) {
          throw InputError("histogram bins = " + std::to_string(h.bins) +
                           ", expected 0 (automatic) to 100000");
        }
        const Bins b = ComputeBins(h.values, h.bins, h.range, h.normalize);
        if (b.center.empty()) throw InputError("no data to plot (no finite values)");
        std::string data;
        for (std::size_t k = 0; k < b.center.size(); ++k) {
          data += Num(b.center[k]) + " " + Num(b.count[k]) + " " + Num(b.width[k]) + "\n";
        }
        out->points_drawn = b.used;
        const fs::path f = dir / "hist.dat";
        WriteText(f, data);
        std::string title = h.title;
        title += (title.empty() ? "" : " ") + std::string("(n = ") + std::to_string(b.used);
        if (b.skipped) title += ", " + std::to_string(b.skipped) + " non-finite skipped";
        const std::size_t outside = h.values.size() - b.skipped - b.used;
        if (outside) title += ", " + std::to_string(outside) + " outside the range";
        title += ")";
        std::ostringstream s;
        s << "set title " << Quote(title) << "\n";
        s << "set xlabel " << Quote(h.x_label) << "\n";
        s << "set ylabel " << Quote(h.normalize ? "probability density (1/x unit)" : "count")
          << "\n";
        s << "set grid xtics ytics ls 100\n";
        s << "set key off\n";
        s << "set yrange [0:*]\n";
        s << "set style fill solid 0.75 border lc rgb '#303030'\n";
        MarkerCommands(s, h.vertical_markers, {});
        s << "plot " << Quote(f.string()) << " using 1:2:3 with boxes lc rgb "
          << Quote(h.color.empty() ? std::string(kColors[0]) : h.color) << " notitle\n";
        return s.str();
      });
}

// ---------------------------------------------------------------------------
// HeatMap
// ---------------------------------------------------------------------------

namespace {

std::vector<double> CellEdges(const std::vector<double>& c) {
  std::vector<double> e(c.size() + 1);
  if (c.size() == 1) {
    const double half = c[0] == 0.0 ? 0.5 : 0.5 * std::abs(c[0]);
    e[0] = c[0] - half;
    e[1] = c[0] + half;
    return e;
  }
  for (std::size_t i = 1; i < c.size(); ++i) e[i] = 0.5 * (c[i - 1] + c[i]);
  e.front() = c.front() - (e[1] - c.front());
  e.back() = c.back() + (c.back() - e[c.size() - 1]);
  return e;
}

constexpr std::size_t kMaxHeatMapRectangles = 4000;

bool Uniform(const std::vector<double>& c) {
  if (c.size() < 3) return true;
  const double d = (c.back() - c.front()) / static_cast<double>(c.size() - 1);
  for (std::size_t i = 1; i < c.size(); ++i) {
    if (std::abs((c[i] - c[i - 1]) - d) > 1e-6 * std::abs(d)) return false;
  }
  return true;
}

void CheckAxis(const std::vector<double>& c, const char* name) {
  if (c.empty()) throw InputError(std::string("heat map: no ") + name + " values");
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (!Finite(c[i]) || (i > 0 && !(c[i] > c[i - 1]))) {
      throw InputError(std::string("heat map: ") + name + "[" + std::to_string(i) +
                       "] = " + Num(c[i]) + ", expected finite, strictly increasing values");
    }
  }
}

}  // namespace

std::string RenderSvg(const HeatMap& m, const RenderOptions& options, RenderInfo* info) {
  return Render(
      m.title, m.width_px, m.height_px, options, info, [&](const fs::path& dir, RenderInfo* out) {
        CheckAxis(m.x, "x");
        CheckAxis(m.y, "y");
        CheckRange(m.z_range, "z_range");
        const std::size_t nx = m.x.size(), ny = m.y.size();
        if (m.z.size() != nx * ny) {
          throw InputError("heat map: z has " + std::to_string(m.z.size()) + " values, expected " +
                           std::to_string(ny) + " x " + std::to_string(nx) + " = " +
                           std::to_string(nx * ny) + " (ny rows of nx, row-major)");
        }
        double zmin = std::numeric_limits<double>::infinity(), zmax = -zmin;
        for (double z : m.z) {
          if (Finite(z)) {
            zmin = std::min(zmin, z);
            zmax = std::max(zmax, z);
          }
        }
        if (!(zmin <= zmax)) throw InputError("no data to plot (all z values non-finite)");
        const std::vector<double> ex = CellEdges(m.x), ey = CellEdges(m.y);
        // Small or non-uniform grids: one rectangle per cell (crisp in every SVG
        // viewer). Large uniform grids: one embedded bitmap (compact).
        const bool image = nx * ny > kMaxHeatMapRectangles && Uniform(m.x) && Uniform(m.y);
        std::string data;
        data.reserve(nx * ny * 40);
        for (std::size_t j = 0; j < ny; ++j) {
          for (std::size_t i = 0; i < nx; ++i) {
            const double z = m.z[j * nx + i];
            if (image) {
              data += Num(m.x[i]) + " " + Num(m.y[j]) + " " + (Finite(z) ? Num(z) : "NaN") + "\n";
            } else if (Finite(z)) {
              data += Num(m.x[i]) + " " + Num(m.y[j]) + " " + Num(ex[i]) + " " + Num(ex[i + 1]) +
                      " " + Num(ey[j]) + " " + Num(ey[j + 1]) + " " + Num(z) + "\n";
            }
            out->points_drawn += Finite(z);
          }
          if (image) data += "\n";
        }
        const fs::path f = dir / "map.dat";
        WriteText(f, data);
        std::ostringstream s;
        s << "set title " << Quote(m.title) << "\n";
        s << "set xlabel " << Quote(m.x_label) << "\n";
        s << "set ylabel " << Quote(m.y_label) << "\n";
        s << "set cblabel " << Quote(m.cb_label) << "\n";
        s << "set key off\nset tics out\nset border front\n";
        s << "set xrange [" << Num(ex.front()) << ":" << Num(ex.back()) << "]\n";
        s << "set yrange [" << Num(ey.front()) << ":" << Num(ey.back()) << "]\n";
        switch (m.palette) {
          case HeatMap::kGray:
            s << "set palette gray\n";
            break;
          case HeatMap::kCoolWarm:
            s << "set palette defined (0 '#3b4cc0', 0.5 '#f2f2f2', 1 '#b40426')\n";
            break;
          case HeatMap::kRedToGreen:
            s << "set palette defined (0 '#d73027', 0.5 '#fee08b', 1 '#1a9850')\n";
            break;
          case HeatMap::kViridis:
          default:
            s << "set palette defined (0 '#440154', 0.25 '#3b528b', 0.5 '#21918c', "
                 "0.75 '#5ec962', 1 '#fde725')\n";
        }
        if (m.z_range) {
          s << "set cbrange " << RangeText(*m.z_range) << "\n";
        } else if (m.palette == HeatMap::kCoolWarm) {
          const double a = std::max({std::abs(zmin), std::abs(zmax), 1e-300});
          s << "set cbrange [" << Num(-a) << ":" << Num(a) << "]\n";
        } else if (zmin == zmax) {
          const double half = zmin == 0.0 ? 0.5 : 0.05 * std::abs(zmin);
          s << "set cbrange [" << Num(zmin - half) << ":" << Num(zmax + half) << "]\n";
        } else {
          s << "set cbrange [" << Num(zmin) << ":" << Num(zmax) << "]\n";
        }
        if (image) {
          s << "plot " << Quote(f.string()) << " using 1:2:3 with image notitle\n";
        } else {
          s << "set style fill solid 1.0 noborder\n";
          s << "plot " << Quote(f.string())
            << " using 1:2:3:4:5:6:7 with boxxyerror fc palette notitle\n";
        }
        return s.str();
      });
}

// ---------------------------------------------------------------------------
// ScatterMatrix
// ---------------------------------------------------------------------------

std::string RenderSvg(const ScatterMatrix& sm, const RenderOptions& options, RenderInfo* info) {
  const int nv = static_cast<int>(sm.columns.size());
  const int cell = std::clamp(sm.cell_px, 60, 1000);
  const int size = std::clamp(nv * cell + 90, 200, 4000);
  return Render(
      sm.title, size, size + 30, options, info, [&](const fs::path& dir, RenderInfo* out) {
        if (nv == 0) throw InputError("scatter matrix has no variables");
        if (sm.names.size() != sm.columns.size()) {
          throw InputError("scatter matrix: " + std::to_string(sm.names.size()) + " names but " +
                           std::to_string(nv) + " columns");
        }
        const std::size_t n = sm.columns[0].size();
        for (int v = 0; v < nv; ++v) {
          if (sm.columns[v].size() != n) {
            throw InputError("scatter matrix: column '" + sm.names[v] + "' has " +
                             std::to_string(sm.columns[v].size()) + " values, expected " +
                             std::to_string(n));
          }
        }
        for (std::size_t h : sm.highlight) {
          if (h >= n) {
            throw InputError("scatter matrix: highlight index " + std::to_string(h) +
                             " is beyond the " + std::to_string(n) + " rows");
          }
        }
        // Axis range per variable, padded by 5 %.
        std::vector<std::pair<double, double>> range(nv);
        for (int v = 0; v < nv; ++v) {
          double lo = std::numeric_limits<double>::infinity(), hi = -lo;
          for (double d : sm.columns[v]) {
            if (Finite(d)) {
              lo = std::min(lo, d);
              hi = std::max(hi, d);
            }
          }
          if (!(lo <= hi)) {
            lo = 0.0;
            hi = 1.0;
          } else if (lo == hi) {
            const double half = lo == 0.0 ? 0.5 : 0.05 * std::abs(lo);
            lo -= half;
            hi += half;
          } else {
            const double pad = 0.05 * (hi - lo);
            lo -= pad;
            hi += pad;
          }
          range[v] = {lo, hi};
        }
        auto row_text = [&](std::size_t r) {
          std::string line;
          for (int v = 0; v < nv; ++v) {
            const double d = sm.columns[v][r];
            if (v) line += ' ';
            line += Finite(d) ? Num(d) : std::string("NaN");
          }
          line += '\n';
          return line;
        };
        std::string data, hl;
        for (std::size_t r = 0; r < n; ++r) data += row_text(r);
        for (std::size_t h : sm.highlight) hl += row_text(h);
        out->points_drawn = n;
        const fs::path fdata = dir / "points.dat";
        const fs::path fhl = dir / "highlight.dat";
        WriteText(fdata, data);
        if (!hl.empty()) WriteText(fhl, hl);

        std::ostringstream s;
        std::string title = sm.title;
        if (!sm.highlight.empty()) {
          title += (title.empty() ? "" : "  ") + std::string("(red: ") + sm.highlight_label + ")";
        }
        s << "set key off\n";
        s << "set grid xtics ytics ls 100\n";
        s << "set tics font ',9' scale 0.5\n";
        s << "set xtics rotate by 30 right\n";
        s << "set style fill solid 0.75 border lc rgb '#303030'\n";
        s << "set datafile missing 'NaN'\n";
        const double left = 0.10, right = nv > 1 ? 0.93 : 0.98, bottom = 0.10, top = 0.94;
        s << "set multiplot layout " << nv << "," << nv << " title " << Quote(title) << " margins "
          << left << "," << right << "," << bottom << "," << top << " spacing 0.012,0.012\n";
        for (int i = 0; i < nv; ++i) {    // row: y variable
          for (int j = 0; j < nv; ++j) {  // column: x variable
            s << "set xlabel " << Quote(i == nv - 1 ? sm.names[j] : "") << " font ',10'\n";
            s << "set ylabel " << Quote(j == 0 ? sm.names[i] : "") << " font ',10'\n";
            s << "set format x " << (i == nv - 1 ? "'%g'" : "''") << "\n";
            s << "set xrange " << RangeText(range[j]) << "\n";
            if (i == j) {
              const Bins b = ComputeBins(sm.columns[i], 0, range[i], false);
              std::string hd;
              for (std::size_t k = 0; k < b.center.size(); ++k) {
                hd += Num(b.center[k]) + " " + Num(b.count[k]) + " " + Num(b.width[k]) + "\n";
              }
              if (hd.empty()) hd = Num(range[i].first) + " 0 1\n";
              const fs::path fh = dir / ("hist" + std::to_string(i) + ".dat");
              WriteText(fh, hd);
              s << "set format y ''\nset yrange [0:*]\n";
              s << "plot " << Quote(fh.string()) << " using 1:2:3 with boxes lc rgb '" << kColors[0]
                << "' notitle\n";
            } else {
              s << "set format y " << (j == 0 ? "'%g'" : "''") << "\n";
              s << "set yrange " << RangeText(range[i]) << "\n";
              if (i == 0 && j == nv - 1) {
                // Row 0 starts with a histogram: show its y scale on the right.
                s << "set y2range " << RangeText(range[0]) << "\nset y2tics\nset format y2 '%g'\n";
              }
              s << "plot " << Quote(fdata.string()) << " using " << j + 1 << ":" << i + 1
                << " with points pt 7 ps 0.35 lc rgb '" << kColors[0] << "' notitle";
              if (!hl.empty()) {
                s << ", " << Quote(fhl.string()) << " using " << j + 1 << ":" << i + 1
                  << " with points pt 7 ps 0.7 lc rgb '#d62728' notitle";
              }
              s << "\n";
              if (i == 0 && j == nv - 1) s << "unset y2tics\n";
            }
          }
        }
        s << "unset multiplot\n";
        return s.str();
      });
}

}  // namespace sprung::report
