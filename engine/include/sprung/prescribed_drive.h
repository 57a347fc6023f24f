// Prescribed drive mode ([drive] mode = "prescribed", issue 7): the crank
// angle relative to the block is a given function theta(t) taken from a
// test-bench file (model.md section 9), and only the six block degrees of
// freedom are integrated:
//   M_bb du_b/dt = Q_b - h_b - M_b,theta theta_ddot(t)
// (the crank equation is dropped; the crank's reaction on the block acts
// through the coupling terms). See docs/case-file.md, "[drive]".
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace sprung {

class CaseNode;

/// theta(t) and its first two derivatives, rad, rad/s, rad/s^2.
struct DriveSample {
  double theta = 0.0;
  double omega = 0.0;
  double alpha = 0.0;
};

/// Options of the smoothing of a measured crank angle.
struct PrescribedDriveOptions {
  /// Half-width of the local cubic fit (tricube weights) around each sample, s.
  double smoothing = 0.002;
  /// Simulation time of the file's time_s = 0: t_sim = t_on + time_offset + time_s, s.
  double t_zero = 0.0;
  void Validate() const;
};

/// A smooth (C2) crank angle history built from sampled, possibly noisy and
/// quantised encoder angles: on a uniform grid of nodes (spacing <= smoothing/2,
/// from the first to the last sample) a tricube-weighted local cubic fit over
/// +-smoothing gives theta, theta_dot, theta_ddot; between nodes a quintic
/// Hermite interpolant of these is used. Before the first sample and after the last one the crank
/// is held at the end angle (speed and acceleration 0). Immutable.
class PrescribedDrive {
 public:
  /// From samples: time (s, strictly increasing, in file time) and unwrapped
  /// angle (rad). `source` names the data in messages. Throws InputError.
  PrescribedDrive(std::vector<double> time_s, const std::vector<double>& theta_rad,
                  const PrescribedDriveOptions& options, std::string source);

  /// Reads a section 9 test-bench file: '#' comment lines, columns by name,
  /// time_s and crank_angle_<unit> (e.g. crank_angle_deg); rows whose time or
  /// angle is empty/NaN are skipped (counted in Describe()). Throws InputError
  /// for a missing column, non-increasing time, too few samples, a smoothing
  /// window holding fewer than 5 samples.
  static PrescribedDrive FromFile(const std::filesystem::path& path,
                                  const PrescribedDriveOptions& options);

  /// theta, dtheta/dt, d2theta/dt2 at simulation time t (s).
  DriveSample Eval(double t) const;

  /// Simulation times of the first and last sample, s (the held ends start there).
  double t_first() const { return t_.front(); }
  double t_last() const { return t_.back(); }
  std::size_t num_samples() const { return t_.size(); }
  std::size_t skipped_rows() const { return skipped_rows_; }
  const PrescribedDriveOptions& options() const { return options_; }
  std::string Describe() const;

 private:
  PrescribedDriveOptions options_;
  std::string source_;
  std::vector<double> t_;           // sample times (simulation time), s
  std::vector<double> tg_;          // interpolation nodes, uniform, s
  double dt_grid_ = 0.0;            // node spacing, s
  std::vector<double> th_, w_, a_;  // smoothed theta, omega, alpha at tg_
  std::size_t skipped_rows_ = 0;
};

}  // namespace sprung
