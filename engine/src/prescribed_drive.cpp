#include "sprung/prescribed_drive.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include "sprung/csv.h"
#include "sprung/errors.h"

namespace sprung {

namespace {

std::string Num(double v) {
  std::ostringstream os;
  os.precision(6);
  os << v;
  return os.str();
}

}  // namespace

void PrescribedDriveOptions::Validate() const {
  if (!(smoothing > 0.0 && smoothing <= 1.0))
    throw InputError("prescribed drive: smoothing must be in (0, 1] s, got " + Num(smoothing) +
                     " s");
  if (!std::isfinite(t_zero)) throw InputError("prescribed drive: the time offset must be finite");
}

PrescribedDrive::PrescribedDrive(std::vector<double> time_s, const std::vector<double>& theta,
                                 const PrescribedDriveOptions& options, std::string source)
    : options_(options), source_(std::move(source)), t_(std::move(time_s)) {
  options_.Validate();
  const std::size_t n = t_.size();
  if (n != theta.size())
    throw InputError(source_ + ": " + std::to_string(n) + " times but " +
                     std::to_string(theta.size()) + " crank angles");
  if (n < 8)
    throw InputError(source_ + ": " + std::to_string(n) +
                     " valid samples of time and crank angle; the prescribed drive needs at "
                     "least 8");
  for (std::size_t i = 1; i < n; ++i)
    if (!(t_[i] > t_[i - 1]))
      throw InputError(source_ + ": sample " + std::to_string(i + 1) + ": time " + Num(t_[i]) +
                       " s is not after the previous sample's " + Num(t_[i - 1]) +
                       " s (time must be strictly increasing)");
  const double h = options_.smoothing;
  // Nodes of the interpolant: a uniform grid of spacing <= h/2 from the first
  // to the last sample (fewer nodes than samples: the integrator's steps are
  // not limited by the sampling).
  const double span = t_.back() - t_.front();
  const std::size_t intervals =
      std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(span / (0.5 * h) - 1e-9)));
  dt_grid_ = span / static_cast<double>(intervals);
  tg_.resize(intervals + 1);
  th_.resize(intervals + 1);
  w_.resize(intervals + 1);
  a_.resize(intervals + 1);
  // At every node a weighted local cubic fit in the scaled offset
  // x = (t_j - t_node) / h with tricube weights (1 - |x|^3)^3, theta taken
  // relative to a nearby sample for conditioning.
  std::size_t lo = 0, hi = 0;
  for (std::size_t g = 0; g <= intervals; ++g) {
    const double tc = g == intervals ? t_.back() : t_.front() + g * dt_grid_;
    tg_[g] = tc;
    while (lo + 1 < n && tc - t_[lo] >= h) ++lo;
    if (hi < lo) hi = lo;
    while (hi + 1 < n && t_[hi + 1] - tc < h) ++hi;
    std::size_t count = 0;
    for (std::size_t j = lo; j <= hi; ++j) count += std::abs(t_[j] - tc) < h;
    if (count < 5)
      throw InputError(source_ + ": the smoothing window +-" + Num(h * 1e3) +
                       " ms around t = " + Num(tc) + " s holds only " + std::to_string(count) +
                       " samples; the local cubic fit needs 5 (use a larger [drive] smoothing, "
                       "or check for missing samples there)");
    const double ref = theta[lo];
    Eigen::Matrix4d N = Eigen::Matrix4d::Zero();
    Eigen::Vector4d b = Eigen::Vector4d::Zero();
    for (std::size_t j = lo; j <= hi; ++j) {
      const double x = (t_[j] - tc) / h;
      const double ax = std::abs(x);
      if (ax >= 1.0) continue;
      const double w1 = 1.0 - ax * ax * ax;
      const double w = w1 * w1 * w1;
      const Eigen::Vector4d phi(1.0, x, x * x, x * x * x);
      N.noalias() += w * phi * phi.transpose();
      b.noalias() += w * (theta[j] - ref) * phi;
    }
    const Eigen::LDLT<Eigen::Matrix4d> ldlt(N);
    const Eigen::Vector4d c = ldlt.solve(b);
    if (!c.allFinite() || !(ldlt.rcond() > 1e-12))
      throw InputError(
          source_ + ": the local cubic fit of the crank angle at t = " + Num(tc) +
          " s is singular (too few samples carry weight there; use a larger [drive] smoothing)");
    th_[g] = ref + c(0);
    w_[g] = c(1) / h;
    a_[g] = 2.0 * c(2) / (h * h);
  }
}

PrescribedDrive PrescribedDrive::FromFile(const std::filesystem::path& path,
                                          const PrescribedDriveOptions& options) {
  options.Validate();
  CsvReadOptions ro;
  ro.allow_missing = true;
  ro.required_columns = {"time_s"};
  const CsvTable t = ReadCsv(path, ro);
  const std::vector<double>& time = t.Column("time_s");
  // The encoder angle: crank_angle_deg (model.md section 9) or crank_angle_rad.
  std::vector<double> angle;
  for (const std::string& c : t.columns) {
    if (c.rfind("crank_angle_", 0) != 0) continue;
    const std::string unit = c.substr(12);
    if (unit != "deg" && unit != "rad")
      throw InputError(
          path.string() + ": column '" + c +
          "': expected the crank angle in "
          "degrees or radians, crank_angle_deg (model.md section 9) or crank_angle_rad");
    angle = t.Column(c);
    if (unit == "deg")
      for (double& v : angle) v *= std::numbers::pi / 180.0;
    break;
  }
  if (angle.empty()) {
    std::string have;
    for (const auto& c : t.columns) have += (have.empty() ? "" : ", ") + c;
    throw InputError(path.string() +
                     ": no column 'crank_angle_deg' (the unwrapped encoder "
                     "angle of the crank relative to the block, 0 = TDC) for the prescribed "
                     "drive; the file has: " +
                     have);
  }
  std::vector<double> ts, th;
  std::vector<int> lines;
  std::size_t skipped = 0;
  for (std::size_t i = 0; i < t.rows(); ++i) {
    if (!std::isfinite(time[i]) || !std::isfinite(angle[i])) {
      ++skipped;
      continue;
    }
    if (!ts.empty()) {
      if (!(time[i] > ts.back()))
        throw InputError(path.string() + ":" + std::to_string(t.line_of_row[i]) +
                         ": time_s = " + Num(time[i]) + " is not after the previous sample's " +
                         Num(ts.back()) + " (line " + std::to_string(lines.back()) +
                         "): time must be strictly increasing");
      const double jump = angle[i] - th.back();
      if (std::abs(jump) > std::numbers::pi)
        throw InputError(path.string() + ":" + std::to_string(t.line_of_row[i]) +
                         ": the crank angle jumps by " + Num(jump * 180 / std::numbers::pi) +
                         " deg from the previous sample: the column must be the unwrapped "
                         "encoder angle (model.md section 9), sampled faster than half a "
                         "revolution per sample");
    }
    ts.push_back(time[i] + options.t_zero);
    th.push_back(angle[i]);
    lines.push_back(t.line_of_row[i]);
  }
  PrescribedDrive d(std::move(ts), th, options, path.string());
  d.skipped_rows_ = skipped;
  return d;
}

DriveSample PrescribedDrive::Eval(double t) const {
  if (t <= tg_.front()) return {th_.front(), 0.0, 0.0};
  if (t >= tg_.back()) return {th_.back(), 0.0, 0.0};
  const std::size_t last = tg_.size() - 1;
  std::size_t i0 = std::min(last - 1, static_cast<std::size_t>((t - tg_.front()) / dt_grid_));
  while (i0 > 0 && tg_[i0] > t) --i0;
  while (i0 + 1 < last && tg_[i0 + 1] <= t) ++i0;
  const std::size_t i1 = i0 + 1;
  const double H = tg_[i1] - tg_[i0];
  const double s = (t - tg_[i0]) / H, s2 = s * s, s3 = s2 * s, s4 = s3 * s, s5 = s4 * s;
  // Quintic Hermite basis on [0, 1] and its first two derivatives.
  const double h0 = 1 - 10 * s3 + 15 * s4 - 6 * s5, d0 = -30 * s2 + 60 * s3 - 30 * s4,
               e0 = -60 * s + 180 * s2 - 120 * s3;
  const double h1 = s - 6 * s3 + 8 * s4 - 3 * s5, d1 = 1 - 18 * s2 + 32 * s3 - 15 * s4,
               e1 = -36 * s + 96 * s2 - 60 * s3;
  const double h2 = 0.5 * s2 - 1.5 * s3 + 1.5 * s4 - 0.5 * s5,
               d2 = s - 4.5 * s2 + 6 * s3 - 2.5 * s4, e2 = 1 - 9 * s + 18 * s2 - 10 * s3;
  const double h3 = 1 - h0, d3 = -d0, e3 = -e0;
  const double h4 = -4 * s3 + 7 * s4 - 3 * s5, d4 = -12 * s2 + 28 * s3 - 15 * s4,
               e4 = -24 * s + 84 * s2 - 60 * s3;
  const double h5 = 0.5 * s3 - s4 + 0.5 * s5, d5 = 1.5 * s2 - 4 * s3 + 2.5 * s4,
               e5 = 3 * s - 12 * s2 + 10 * s3;
  const double p0 = th_[i0], v0 = H * w_[i0], a0 = H * H * a_[i0];
  const double p1 = th_[i1], v1 = H * w_[i1], a1 = H * H * a_[i1];
  DriveSample out;
  out.theta = h0 * p0 + h1 * v0 + h2 * a0 + h3 * p1 + h4 * v1 + h5 * a1;
  out.omega = (d0 * p0 + d1 * v0 + d2 * a0 + d3 * p1 + d4 * v1 + d5 * a1) / H;
  out.alpha = (e0 * p0 + e1 * v0 + e2 * a0 + e3 * p1 + e4 * v1 + e5 * a1) / (H * H);
  return out;
}

std::string PrescribedDrive::Describe() const {
  std::ostringstream os;
  os << "prescribed crank angle from " << source_ << ": " << t_.size()
     << " samples, t = " << t_.front() << " .. " << t_.back()
     << " s (simulation time), local cubic smoothing +-" << options_.smoothing * 1e3 << " ms";
  if (skipped_rows_ > 0)
    os << ", " << skipped_rows_ << " rows with a missing time or angle skipped";
  return os.str();
}

}  // namespace sprung
