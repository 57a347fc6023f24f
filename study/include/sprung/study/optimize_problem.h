// The shell-and-suspension optimisation problem of `sprung optimize`: design
// variables from a variables sheet (shell parameters "shell.<name>" and any
// case key), objective = shell size (inner volume in L or steel mass in kg),
// constraints = smooth gap per direction cluster >= margin, peak spring shear
// stress, steady transmitted force, suspension frequencies in a window, no
// stopper contact. Simulations are cached per suspension design: changing
// only shell parameters never re-simulates.
#pragma once

#include <atomic>
#include <filesystem>
#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "sprung/study/gap_eval.h"
#include "sprung/geometry/shell_model.h"
#include "sprung/optim/problem.h"
#include "sprung/study/study.h"

namespace sprung::study {

/// Settings of the constraints and of the smooth gap.
struct OptimizeSettings {
  geometry::ShellSizeKind size_kind = geometry::ShellSizeKind::kVolume;
  /// Gap margin, m (>= 0). NaN: the case's [meshes] safety_margin.
  double margin_m = std::numeric_limits<double>::quiet_NaN();
  double max_stress_pa = std::numeric_limits<double>::quiet_NaN();  ///< NaN: no constraint
  double max_force_n = std::numeric_limits<double>::quiet_NaN();    ///< NaN: no constraint
  double freq_lo_hz = std::numeric_limits<double>::quiet_NaN();     ///< NaN: no window
  double freq_hi_hz = std::numeric_limits<double>::quiet_NaN();
  bool no_stopper_contact = false;
  /// One KS aggregate gap constraint instead of one per direction cluster.
  bool gap_aggregate = false;
  /// Finite-difference relative step; 0: 1e-6 for shell-only problems, 3e-3
  /// when suspension variables need simulations (the adaptive integrator's
  /// results are only smooth above its tolerance).
  double fd_relative_step = 0.0;
  /// Integrator relative tolerance of the simulations inside the loop; 0:
  /// the case's, tightened to 1e-8 when suspension variables are present
  /// (smoother responses for the finite differences).
  double sim_rtol = 0.0;
  /// Threads of the finite-difference batches (the sweeps' runner,
  /// doe::ParallelFor, `sprung optimize -j`); 0 = all cores. The result does
  /// not depend on it.
  std::size_t threads = 0;
  geometry::EnvelopePointOptions points;
  geometry::SmoothGapOptions smooth;
  void Validate() const;
};

/// One design variable (a row of the variables sheet).
struct DesignVariable {
  std::string name;
  std::string key;   ///< case key, or "shell.<param>"
  std::string unit;  ///< unit of low/high/initial and of the optimiser's x
  double low = 0.0, high = 0.0, initial = 0.0;
  bool is_shell = false;
  geometry::ShellParam shell_param = geometry::ShellParam::kA;
};

/// What one simulation of a suspension design gives (cached).
struct SuspensionData {
  bool ok = false;
  std::string message;
  std::vector<Response> responses;
  std::vector<double> frequencies_hz;  ///< six suspension modes, ascending (empty if not computed)
  geometry::EnvelopePoints points;     ///< gap-critical pump points over the event
  std::vector<geometry::Pose> poses;   ///< kept only when asked for (exact gap check)
  double Get(const std::string& name) const;
};

/// Everything about one design (for reports).
struct DesignReport {
  bool ok = false;
  std::string message;
  double size = 0.0;  ///< L or kg
  geometry::ShellParams shell;
  std::vector<double> cluster_gap_mm;
  double gap_estimate_mm = 0.0;  ///< min of the smooth distance estimates
  std::shared_ptr<const SuspensionData> sim;
};

class OptimizeModel {
 public:
  /// Reads the case (file or folder), the parametric shell (`shell_path`, a
  /// TOML file with a [shell] table; empty: <case folder>/shell.toml) and
  /// the variables sheet. Throws InputError.
  OptimizeModel(const std::filesystem::path& case_path, const std::filesystem::path& shell_path,
                const std::filesystem::path& variables_path, const OptimizeSettings& settings);

  /// The optimisation problem (variables in the sheet units, objective in L
  /// or kg, constraints in mm / MPa / N / Hz). Thread-safe evaluation.
  optim::Problem MakeProblem() const;

  /// The design at x (variables in sheet units). Never throws for a failed
  /// simulation (ok = false and message).
  DesignReport Evaluate(const std::vector<double>& x) const;
  /// Case key assignments and shell at x.
  std::vector<KeyValue> KeysAt(const std::vector<double>& x) const;
  geometry::ShellParams ShellAt(const std::vector<double>& x) const;
  /// Simulation of the suspension design of x (cached; with_poses: not
  /// cached, poses kept).
  std::shared_ptr<const SuspensionData> Simulate(const std::vector<double>& x,
                                                 bool with_poses = false) const;

  const CaseStudy& study() const { return *study_; }
  const CaseMeshes& meshes() const { return *meshes_; }
  const std::vector<DesignVariable>& variables() const { return variables_; }
  const geometry::ShellParams& base_shell() const { return base_shell_; }
  const geometry::ShellWall& wall() const { return wall_; }
  const OptimizeSettings& settings() const { return settings_; }
  const std::filesystem::path& shell_path() const { return shell_path_; }
  double margin_m() const { return margin_m_; }
  /// Objective name and unit ("shell_volume", "L" / "shell_mass", "kg").
  std::string objective_name() const;
  std::string objective_unit() const;
  /// Size of a shell in the objective unit.
  double SizeOf(const geometry::ShellParams& s) const;
  /// Number of gap constraints (first in the constraint list) and their names.
  const std::vector<std::string>& gap_constraint_names() const { return gap_names_; }
  /// Index of a named extra constraint ("spring_stress_max_MPa",
  /// "shell_force_rms_N", "freq_min_Hz", "freq_max_Hz",
  /// "stopper_force_max_N"), or -1.
  int ConstraintIndex(const std::string& name) const;
  bool has_suspension_variables() const { return has_suspension_; }
  int simulations() const { return simulations_.load(); }

 private:
  SuspensionData RunSimulation(const std::vector<KeyValue>& kv, bool with_poses) const;

  std::unique_ptr<CaseStudy> study_;
  std::optional<CaseMeshes> meshes_;
  std::vector<DesignVariable> variables_;
  geometry::ShellParams base_shell_;
  geometry::ShellWall wall_;
  std::filesystem::path shell_path_;
  OptimizeSettings settings_;
  double margin_m_ = 0.0;
  bool has_suspension_ = false;
  bool need_modal_ = false;
  std::vector<std::string> gap_names_;
  std::vector<std::string> extra_names_;  ///< after the gap constraints
  mutable std::mutex mutex_;
  mutable std::map<std::vector<double>, std::shared_future<std::shared_ptr<const SuspensionData>>>
      cache_;
  mutable std::atomic<int> simulations_{0};
};

/// Reads a parametric shell: a TOML file with [shell] centre, a, b, c_lower,
/// c_upper (lengths with units), exponent_xy, exponent_z_lower,
/// exponent_z_upper, optional n_azimuth, n_lower, n_upper, wall_thickness,
/// density. Throws InputError naming the file and key.
void ReadShellFile(const std::filesystem::path& path, geometry::ShellParams* shell,
                   geometry::ShellWall* wall);

/// Writes the shell parameters as such a TOML file (lengths in mm). Atomic.
void WriteShellFile(const std::filesystem::path& path, const geometry::ShellParams& shell,
                    const geometry::ShellWall& wall);

}  // namespace sprung::study
