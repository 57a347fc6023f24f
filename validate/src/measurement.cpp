#include "sprung/validate/measurement.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>

#include "format.h"
#include "sprung/atomic_file.h"
#include "sprung/csv.h"
#include "sprung/errors.h"
#include "sprung/validate/signals.h"
#include "sprung/constants.h"

namespace sprung::validate {
namespace {

using internal::Fmt;
using sprung::kNaN;

constexpr std::string_view kKeyPosition = "accelerometer_position_mm";
constexpr std::string_view kKeyHighpass = "accelerometer_highpass_hz";
constexpr std::string_view kKeyRate = "sample_rate_hz";
constexpr std::string_view kKeySpeedSource = "speed_source";
constexpr std::string_view kKeyEncoderCounts = "encoder_counts_per_rev";
constexpr std::string_view kKeySpeedSmoothing = "speed_smoothing_s";
constexpr std::string_view kKeyTachoPulses = "tacho_pulses_per_rev";
constexpr std::string_view kKeyTachoTimeout = "tacho_timeout_s";

std::string Trim(std::string_view s) {
  std::size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return std::string(s.substr(b, e - b));
}

std::string Lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::string Join(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : ", ") + s;
  return out.empty() ? "(none)" : out;
}

bool ParseNumber(const std::string& text, double* value) {
  const std::string s = Trim(text);
  if (s.empty()) return false;
  char* end = nullptr;
  *value = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size() && std::isfinite(*value);
}

std::string Where(const std::filesystem::path& path) { return path.string(); }

// Column-name prefixes of the known quantities, to refuse a wrong unit suffix.
struct Quantity {
  std::string_view prefix;
  std::string_view expected;
};
constexpr Quantity kQuantities[] = {
    {"time_", "time_s"},
    {"crank_angle_", "crank_angle_deg"},
    {"crank_speed_", "crank_speed_rpm"},
    {"cylinder_pressure_", "cylinder_pressure_bar"},
    {"acc_x_", "acc_x_ms2"},
    {"acc_y_", "acc_y_ms2"},
    {"acc_z_", "acc_z_ms2"},
};

void CheckColumnName(const std::filesystem::path& path, const std::string& name) {
  if (FindKnownColumn(name)) return;
  const std::string low = Lower(name);
  if (FindKnownColumn(low)) {
    throw InputError(Where(path) + ": line of column names: column '" + name +
                     "': names are case-sensitive; expected '" + low + "'");
  }
  for (const Quantity& q : kQuantities) {
    if (low.rfind(q.prefix, 0) == 0) {
      const ColumnInfo* info = FindKnownColumn(q.expected);
      throw InputError(Where(path) + ": line of column names: column '" + name +
                       "' has a unit suffix the format does not allow; expected '" +
                       std::string(q.expected) + "' in " + std::string(info->file_unit) +
                       ": convert the values and rename the column (sprung does not guess "
                       "units)");
    }
  }
}

void UnitProblem(const MeasurementReadOptions& options, Measurement* m, const std::string& text) {
  if (options.unit_checks_are_errors) {
    throw InputError(text + " (set unit_checks_are_errors = false to read it anyway)");
  }
  m->notes.push_back("warning: " + text);
}

void CheckUnits(const MeasurementReadOptions& options, const std::map<std::string, std::vector<double>>& raw,
                Measurement* m) {
  const std::string file = Where(m->source);
  if (auto it = raw.find("cylinder_pressure_bar"); it != raw.end()) {
    const double med = FiniteMedian(it->second);
    if (std::isfinite(med) && med > 200.0) {
      UnitProblem(options, m,
                  file + ": column 'cylinder_pressure_bar' has a median of " + Fmt(med, 5) +
                      ": did you write " + (med >= 2e4 ? "Pa" : "kPa") +
                      "? (expected absolute pressure in bar, typically 0.1 to 40)");
    }
    double mn = std::numeric_limits<double>::infinity();
    for (double v : it->second) {
      if (std::isfinite(v)) mn = std::min(mn, v);
    }
    if (mn < -0.5) {
      m->notes.push_back("warning: cylinder_pressure_bar has negative values (min " + Fmt(mn, 4) +
                         " bar): the format expects absolute pressure, is it gauge pressure?");
    }
  }
  for (const char* axis : {"acc_x_ms2", "acc_y_ms2", "acc_z_ms2"}) {
    auto it = raw.find(axis);
    if (it == raw.end()) continue;
    double mx = 0;
    for (double v : it->second) {
      if (std::isfinite(v)) mx = std::max(mx, std::abs(v));
    }
    if (mx > 1e4) {
      UnitProblem(options, m,
                  file + ": column '" + axis + "' reaches |a| = " + Fmt(mx, 5) +
                      " m/s^2: did you write mm/s^2? (expected m/s^2; a compressor block "
                      "stays far below 1e4 m/s^2)");
    }
  }
  const auto angle = raw.find("crank_angle_deg");
  const auto speed = raw.find("crank_speed_rpm");
  if (speed != raw.end()) {
    double mx = 0;
    for (double v : speed->second) {
      if (std::isfinite(v)) mx = std::max(mx, std::abs(v));
    }
    if (angle != raw.end() && mx > 0) {
      // Speed implied by the angle (deg/s / 6 = rpm), central differences.
      const auto& t = m->t;
      const auto& a = angle->second;
      const auto& s = speed->second;
      double num = 0, den = 0;
      for (std::size_t i = 1; i + 1 < t.size(); ++i) {
        const double rpm_angle = (a[i + 1] - a[i - 1]) / (t[i + 1] - t[i - 1]) / 6.0;
        if (!std::isfinite(rpm_angle) || !std::isfinite(s[i]) || std::abs(s[i]) < 0.1 * mx)
          continue;
        num += rpm_angle * s[i];
        den += s[i] * s[i];
      }
      if (den > 0) {
        const double ratio = num / den;  // rpm from angle / rpm column
        if (std::abs(ratio - 1.0) > 0.2) {
          std::string guess;
          if (std::abs(ratio / (60.0 / (2.0 * std::numbers::pi)) - 1.0) < 0.1) {
            guess = ": crank_speed_rpm looks like rad/s";
          } else if (std::abs(ratio / 60.0 - 1.0) < 0.1) {
            guess = ": crank_speed_rpm looks like rev/s (Hz)";
          } else if (std::abs(ratio / (std::numbers::pi / 180.0) - 1.0) < 0.1) {
            guess = ": crank_angle_deg looks like rad";
          } else if (std::abs(ratio / 6.0 - 1.0) < 0.1) {
            guess = ": crank_speed_rpm looks like deg/s";
          }
          UnitProblem(options, m,
                      file + ": crank_angle_deg and crank_speed_rpm disagree: the angle's rate "
                             "is " +
                          Fmt(ratio, 4) + " times the speed column" + guess +
                          " (expected the angle in deg and the speed in rpm)");
        }
      }
    } else if (m->t.size() >= 2 && m->t.back() - m->t.front() > 2.0 && mx > 0 && mx < 600.0) {
      m->notes.push_back("warning: crank_speed_rpm never exceeds " + Fmt(mx, 4) +
                         " rpm over " + Fmt(m->t.back() - m->t.front(), 4) +
                         " s: did you write rad/s or Hz? (expected rpm)");
    }
  }
}

void ParseHeader(const std::map<std::string, std::string>& header, Measurement* m) {
  const std::string file = Where(m->source);
  for (const auto& [key_raw, value_raw] : header) {
    const std::string key = Trim(key_raw), value = Trim(value_raw);
    m->header[key] = value;
    if (key == kKeyPosition) {
      std::string s = value;
      for (char& c : s) {
        if (c == '[' || c == ']' || c == '(' || c == ')' || c == ';') c = ' ';
      }
      std::vector<std::string> parts;
      std::stringstream ss(s);
      std::string item;
      while (std::getline(ss, item, ',')) parts.push_back(item);
      std::array<double, 3> p{};
      bool good = parts.size() == 3;
      for (std::size_t i = 0; good && i < 3; ++i) good = ParseNumber(parts[i], &p[i]);
      if (!good) {
        throw InputError(file + ": header '# " + key + ": " + value +
                         "': expected three numbers 'x, y, z' in mm (block frame B)");
      }
      for (double& v : p) v *= 1e-3;
      m->accelerometer_position_m = p;
    } else if (key == kKeyHighpass) {
      double v = 0;
      if (!ParseNumber(value, &v) || v < 0) {
        throw InputError(file + ": header '# " + key + ": " + value +
                         "': expected a number >= 0 in Hz (first-order high-pass corner of "
                         "the IEPE sensor; 0 = DC coupled)");
      }
      m->accelerometer_highpass_hz = v;
      m->highpass_from_header = true;
    } else if (key == kKeyRate) {
      double v = 0;
      if (!ParseNumber(value, &v) || !(v > 0)) {
        throw InputError(file + ": header '# " + key + ": " + value +
                         "': expected a number > 0 in Hz");
      }
      m->header_sample_rate_hz = v;
    } else if (key == kKeySpeedSource) {
      m->speed_source.kind = value;
    } else if (key == kKeyEncoderCounts) {
      double v = 0;
      if (!ParseNumber(value, &v) || !(v >= 1) || v != std::floor(v) || v > 1e9) {
        throw InputError(file + ": header '# " + key + ": " + value +
                         "': expected a whole number >= 1 (encoder counts per revolution)");
      }
      m->speed_source.encoder_counts_per_rev = static_cast<int>(v);
    } else if (key == kKeySpeedSmoothing) {
      double v = 0;
      if (!ParseNumber(value, &v) || !(v >= 0) || v > 1) {
        throw InputError(file + ": header '# " + key + ": " + value +
                         "': expected a number 0..1 in s (window over which the encoder angle "
                         "is differentiated)");
      }
      m->speed_source.smoothing_s = v;
    } else if (key == kKeyTachoPulses) {
      double v = 0;
      if (!ParseNumber(value, &v) || !(v >= 1) || v != std::floor(v) || v > 1e5) {
        throw InputError(file + ": header '# " + key + ": " + value +
                         "': expected a whole number 1..100000 (tachometer pulses per revolution)");
      }
      m->speed_source.tacho_pulses_per_rev = static_cast<int>(v);
    } else if (key == kKeyTachoTimeout) {
      double v = 0;
      if (!ParseNumber(value, &v) || !(v > 0) || v > 100) {
        throw InputError(file + ": header '# " + key + ": " + value +
                         "': expected a number > 0 in s (the tachometer reads 0 when the last "
                         "pulse is older)");
      }
      m->speed_source.tacho_timeout_s = v;
    } else {
      m->notes.push_back("header key '" + key + "' (value '" + value + "') is not used");
    }
  }
  if (!m->highpass_from_header) {
    m->notes.push_back("no accelerometer_highpass_hz in the header: using the default 0.5 Hz");
  }
}

void FillGaps(Measurement* m, const std::vector<std::pair<std::size_t, std::size_t>>& gaps) {
  // gaps: (index of the sample after the gap, samples missing).
  if (gaps.empty()) return;
  const double dt = m->nominal_dt_s;
  std::vector<double> t;
  std::vector<int> lines;
  std::vector<std::uint8_t> filled;
  std::map<std::string, std::vector<double>> ch, unk;
  auto all = [&](auto&& f) {
    for (auto& [name, v] : m->channels_si) f(ch[name], v);
    for (auto& [name, v] : m->unknown_columns) f(unk[name], v);
  };
  std::size_t g = 0, inserted = 0;
  for (std::size_t i = 0; i < m->t.size(); ++i) {
    if (g < gaps.size() && gaps[g].first == i) {
      const double t0 = m->t[i - 1], t1 = m->t[i];
      for (std::size_t k = 1; k <= gaps[g].second; ++k) {
        const double tk = t0 + static_cast<double>(k) * dt;
        if (!(tk < t1 - 0.25 * dt)) break;
        const double u = (tk - t0) / (t1 - t0);
        t.push_back(tk);
        lines.push_back(0);
        filled.push_back(1);
        all([&](std::vector<double>& out, const std::vector<double>& v) {
          out.push_back(v[i - 1] + u * (v[i] - v[i - 1]));
        });
        ++inserted;
      }
      ++g;
    }
    t.push_back(m->t[i]);
    lines.push_back(m->line_of_sample[i]);
    filled.push_back(0);
    all([&](std::vector<double>& out, const std::vector<double>& v) { out.push_back(v[i]); });
  }
  m->t = std::move(t);
  m->line_of_sample = std::move(lines);
  m->filled = std::move(filled);
  m->channels_si = std::move(ch);
  m->unknown_columns = std::move(unk);
  m->notes.push_back("filled " + std::to_string(inserted) + " missing samples in " +
                     std::to_string(gaps.size()) + (gaps.size() == 1 ? " time gap" : " time gaps") +
                     " by linear interpolation on the nominal grid (dt " + Fmt(dt) +
                     " s), as requested (fill_gaps); they are flagged in `filled`");
}

}  // namespace

const std::vector<ColumnInfo>& KnownColumns() {
  static const std::vector<ColumnInfo> columns = {
      {"time_s", "s", "s", 1.0, "time from motor on"},
      {"crank_angle_deg", "deg", "rad", std::numbers::pi / 180.0,
       "encoder crank angle relative to the block, unwrapped, 0 = TDC"},
      {"crank_speed_rpm", "rpm", "rad/s", 2.0 * std::numbers::pi / 60.0,
       "crank speed relative to the block"},
      {"cylinder_pressure_bar", "bar", "Pa", 1e5, "absolute cylinder pressure"},
      {"acc_x_ms2", "m/s^2", "m/s^2", 1.0, "block accelerometer, x_B, AC coupled"},
      {"acc_y_ms2", "m/s^2", "m/s^2", 1.0, "block accelerometer, y_B, AC coupled"},
      {"acc_z_ms2", "m/s^2", "m/s^2", 1.0, "block accelerometer, z_B, AC coupled"},
  };
  return columns;
}

const ColumnInfo* FindKnownColumn(std::string_view name) {
  for (const ColumnInfo& c : KnownColumns()) {
    if (c.name == name) return &c;
  }
  return nullptr;
}

bool IsHoleStep(double step_s, double nominal_dt_s) {
  return step_s >= HoleMinStep(nominal_dt_s);
}

std::vector<std::pair<std::size_t, std::size_t>> HoleFreeRuns(const std::vector<double>& t,
                                                              double nominal_dt_s,
                                                              std::size_t begin, std::size_t end) {
  std::vector<std::pair<std::size_t, std::size_t>> runs;
  end = std::min(end, t.size());
  if (begin >= end) return runs;
  std::size_t start = begin;
  for (std::size_t i = begin + 1; i < end; ++i) {
    if (IsHoleStep(t[i] - t[i - 1], nominal_dt_s)) {
      runs.emplace_back(start, i);
      start = i;
    }
  }
  runs.emplace_back(start, end);
  return runs;
}

std::vector<TimeGap> Measurement::Holes() const {
  std::vector<TimeGap> out;
  for (const TimeGap& g : gaps) {
    if (g.hole) out.push_back(g);
  }
  return out;
}

bool Measurement::Has(std::string_view name) const {
  return channels_si.count(std::string(name)) > 0;
}

const std::vector<double>& Measurement::Channel(std::string_view name) const {
  auto it = channels_si.find(std::string(name));
  if (it == channels_si.end()) {
    std::vector<std::string> present;
    for (const auto& [n, v] : channels_si) present.push_back(n);
    throw InputError((source.empty() ? std::string("measurement") : source.string()) +
                     ": no channel '" + std::string(name) + "'; the file has time_s and: " +
                     Join(present));
  }
  return it->second;
}

std::string_view Measurement::SiUnit(std::string_view name) {
  const ColumnInfo* c = FindKnownColumn(name);
  return c ? c->si_unit : std::string_view();
}

void MeasurementReadOptions::Validate() const {
  if (!(gap_factor > 1.0) || !std::isfinite(gap_factor)) {
    throw InputError("MeasurementReadOptions.gap_factor = " + Fmt(gap_factor) +
                     "; expected a finite value > 1");
  }
}

Measurement ParseMeasurement(std::string_view text, const std::filesystem::path& virtual_path,
                             const MeasurementReadOptions& options) {
  options.Validate();
  CsvReadOptions csv_options;
  csv_options.allow_missing = true;
  csv_options.required_columns = {"time_s"};
  const CsvTable table = ParseCsv(text, virtual_path, csv_options);
  Measurement m;
  m.source = virtual_path;
  const std::string file = Where(virtual_path);
  ParseHeader(table.header, &m);

  for (const std::string& name : table.columns) CheckColumnName(virtual_path, name);
  const std::size_t rows = table.rows();
  if (rows < 2) {
    throw InputError(file + ": " + std::to_string(rows) +
                     " data rows; expected at least 2 samples");
  }
  const auto& t = table.Column("time_s");
  m.line_of_sample = table.line_of_row;
  for (std::size_t i = 0; i < rows; ++i) {
    if (!std::isfinite(t[i])) {
      throw InputError(file + ":" + std::to_string(table.line_of_row[i]) +
                       ": column 'time_s': empty or NaN; expected a time in s on every row");
    }
    if (i > 0 && !(t[i] > t[i - 1])) {
      throw InputError(file + ":" + std::to_string(table.line_of_row[i]) + ": column 'time_s': " +
                       Fmt(t[i], 12) + " s is not greater than " + Fmt(t[i - 1], 12) +
                       " s on line " + std::to_string(table.line_of_row[i - 1]) +
                       "; expected strictly increasing time");
    }
  }
  m.t = t;
  m.filled.assign(rows, 0);

  std::vector<std::string> present, absent;
  std::map<std::string, std::vector<double>> raw;
  for (const ColumnInfo& info : KnownColumns()) {
    if (info.name == "time_s") continue;
    const int idx = table.Find(info.name);
    if (idx < 0) {
      absent.emplace_back(info.name);
      continue;
    }
    present.emplace_back(info.name);
    const auto& col = table.data[static_cast<std::size_t>(idx)];
    raw[std::string(info.name)] = col;
    std::size_t nan_count = 0;
    int first_line = 0;
    std::vector<double> si(rows);
    for (std::size_t i = 0; i < rows; ++i) {
      if (!std::isfinite(col[i])) {
        if (nan_count++ == 0) first_line = table.line_of_row[i];
        si[i] = kNaN;
      } else {
        si[i] = col[i] * info.to_si;
      }
    }
    if (nan_count > 0) {
      m.notes.push_back(std::string(info.name) + ": " + std::to_string(nan_count) +
                        " empty/NaN cells (first on line " + std::to_string(first_line) +
                        "), kept as NaN; metrics skip them");
    }
    m.channels_si[std::string(info.name)] = std::move(si);
  }
  for (std::size_t c = 0; c < table.columns.size(); ++c) {
    if (FindKnownColumn(table.columns[c])) continue;
    m.notes.push_back("warning: unknown column '" + table.columns[c] +
                      "' kept unconverted in unknown_columns (section 9 names: time_s, "
                      "crank_angle_deg, crank_speed_rpm, cylinder_pressure_bar, acc_x_ms2, "
                      "acc_y_ms2, acc_z_ms2)");
    m.unknown_columns[table.columns[c]] = table.data[c];
  }
  m.notes.insert(m.notes.begin(), "columns present: time_s, " + Join(present) +
                                      "; not in the file: " + Join(absent));

  // Sampling: nominal step, rate check, gaps, irregular steps.
  std::vector<double> dts(rows - 1);
  for (std::size_t i = 1; i < rows; ++i) dts[i - 1] = t[i] - t[i - 1];
  m.nominal_dt_s = FiniteMedian(dts);
  m.sample_rate_hz = 1.0 / m.nominal_dt_s;
  if (m.header_sample_rate_hz &&
      std::abs(*m.header_sample_rate_hz - m.sample_rate_hz) > 1e-3 * *m.header_sample_rate_hz) {
    m.notes.push_back("header sample_rate_hz " + Fmt(*m.header_sample_rate_hz) +
                      " Hz disagrees with the time column (median dt " + Fmt(m.nominal_dt_s) +
                      " s = " + Fmt(m.sample_rate_hz) + " Hz); the time column is used");
  }
  std::vector<std::pair<std::size_t, std::size_t>> gaps;
  std::size_t irregular = 0;
  std::string gap_list;
  for (std::size_t i = 1; i < rows; ++i) {
    const double step = dts[i - 1];
    if (step > options.gap_factor * m.nominal_dt_s) {
      const auto missing = static_cast<std::size_t>(
          std::max(1.0, std::round(step / m.nominal_dt_s) - 1.0));
      gaps.emplace_back(i, missing);
      m.missing_samples += missing;
      m.gaps.push_back({i, t[i - 1], t[i], missing, table.line_of_row[i - 1],
                        missing >= kHoleMinMissingSamples});
      if (gaps.size() <= 10) {
        gap_list += (gap_list.empty() ? "" : "; ") + std::string("after t = ") +
                    Fmt(t[i - 1], 10) + " s (line " + std::to_string(table.line_of_row[i - 1]) +
                    "): " + std::to_string(missing) + " missing (step " + Fmt(step, 6) + " s)";
      }
    } else if (step < 0.5 * m.nominal_dt_s) {
      ++irregular;
    }
  }
  if (!gaps.empty()) {
    m.notes.push_back("time gaps (step > " + Fmt(options.gap_factor) + " x nominal dt " +
                      Fmt(m.nominal_dt_s) + " s): " + std::to_string(gaps.size()) + (gaps.size() == 1 ? " gap, " : " gaps, ") +
                      std::to_string(m.missing_samples) +
                      (m.missing_samples == 1 ? " sample missing: " : " samples missing: ") + gap_list +
                      (gaps.size() > 10 ? "; ..." : "") +
                      (options.fill_gaps ? "" : "; not filled (fill_gaps is off)"));
  }
  if (irregular > 0) {
    m.notes.push_back("warning: " + std::to_string(irregular) +
                      " time steps shorter than half the nominal dt: irregular sampling");
  }
  CheckUnits(options, raw, &m);
  if (options.fill_gaps) FillGaps(&m, gaps);
  return m;
}

Measurement ReadMeasurement(const std::filesystem::path& path,
                            const MeasurementReadOptions& options) {
  // ReadCsv handles the file errors; parse the text ourselves via ParseCsv for
  // one code path: read the file first.
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw InputError(path.string() + ": cannot open the measurement file (does not exist or is "
                                     "not a regular file)");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string() + ": cannot open the measurement file for reading");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return ParseMeasurement(buffer.str(), path, options);
}

std::string FormatMeasurement(const Measurement& m, int significant_digits) {
  if (significant_digits < 6 || significant_digits > 17) {
    throw InputError("FormatMeasurement: significant_digits = " +
                     std::to_string(significant_digits) + "; expected 6..17");
  }
  std::ostringstream out;
  const double rate =
      m.sample_rate_hz > 0 ? m.sample_rate_hz : (m.t.size() >= 2 ? SampleRateFromTime(m.t) : 0.0);
  if (rate > 0) out << "# " << kKeyRate << ": " << Fmt(rate, 12) << "\n";
  out << "# " << kKeyHighpass << ": " << Fmt(m.accelerometer_highpass_hz, 12) << "\n";
  if (m.accelerometer_position_m) {
    const auto& p = *m.accelerometer_position_m;
    out << "# " << kKeyPosition << ": " << Fmt(p[0] * 1e3, 12) << ", " << Fmt(p[1] * 1e3, 12)
        << ", " << Fmt(p[2] * 1e3, 12) << "\n";
  }
  for (const auto& [key, value] : m.header) {
    if (key == kKeyRate || key == kKeyHighpass || key == kKeyPosition) continue;
    out << "# " << key << ": " << value << "\n";
  }
  std::vector<const std::vector<double>*> cols;
  std::vector<double> scale;
  out << "time_s";
  for (const ColumnInfo& info : KnownColumns()) {
    auto it = m.channels_si.find(std::string(info.name));
    if (it == m.channels_si.end()) continue;
    if (it->second.size() != m.t.size()) {
      throw InputError("FormatMeasurement: channel '" + it->first + "' has " +
                       std::to_string(it->second.size()) + " samples but time_s has " +
                       std::to_string(m.t.size()));
    }
    out << "," << info.name;
    cols.push_back(&it->second);
    scale.push_back(1.0 / info.to_si);
  }
  for (const auto& [name, v] : m.unknown_columns) {
    if (v.size() != m.t.size()) {
      throw InputError("FormatMeasurement: column '" + name + "' has " +
                       std::to_string(v.size()) + " samples but time_s has " +
                       std::to_string(m.t.size()));
    }
    out << "," << name;
    cols.push_back(&v);
    scale.push_back(1.0);
  }
  out << "\n";
  for (std::size_t i = 0; i < m.t.size(); ++i) {
    out << Fmt(m.t[i], significant_digits);
    for (std::size_t c = 0; c < cols.size(); ++c) {
      const double v = (*cols[c])[i];
      out << "," << (std::isfinite(v) ? Fmt(v * scale[c], significant_digits) : "nan");
    }
    out << "\n";
  }
  return out.str();
}

void WriteMeasurement(const std::filesystem::path& path, const Measurement& m,
                      int significant_digits) {
  WriteFileAtomic(path, FormatMeasurement(m, significant_digits));
}

}  // namespace sprung::validate
