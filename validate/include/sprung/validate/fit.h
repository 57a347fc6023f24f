// The virtual bench and the fits of `sprung calibrate` and `sprung diagnose`: a case and a
// measurement turned into weighted residual vectors (model minus measured,
// divided by each channel's noise sigma from the pre-start samples), through
// the virtual sensor exactly as `sprung compare` does, split into training
// and held-out samples; case keys to fit; the fit itself (validate's
// Levenberg-Marquardt with the Jacobian columns simulated in parallel).
// The case keys to fit are parsed by sprung::study (calibration_keys.h).
#pragma once

#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "sprung/case_file.h"
#include "sprung/model.h"
#include "sprung/ode.h"
#include "sprung/simulation.h"
#include "sprung/validate/calibrate.h"
#include "sprung/validate/measurement.h"
#include "sprung/validate/metrics.h"
#include "sprung/validate/noise.h"

namespace sprung::validate {

/// The model's section 9 channels (SI) on a uniform grid that starts 0.2 s
/// before motor-on (the unit at rest in its equilibrium there).
struct BenchChannels {
  std::vector<double> t;  ///< s
  std::map<std::string, std::vector<double>>
      si;  ///< crank_angle_deg (rad), crank_speed_rpm (rad/s), cylinder_pressure_bar (Pa),
           ///< acc_*_ms2 (m/s^2)
};

/// Simulates `file` and returns its bench channels at `rate_hz`.
/// `sensor_highpass`: pass the accelerations through the sensor's first-order
/// high-pass (true for comparing; false for the raw specific force that the
/// bench emulator high-passes itself). `rtol` > 0 overrides the case's.
/// Throws SolverError if the simulation fails, InputError for a bad case.
/// `result_out`, `model_out` (may be null) receive the simulation and the model.
BenchChannels SimulateBenchChannels(const CaseFile& file, double rate_hz, bool sensor_highpass,
                                    double rtol = 0.0, SimulationResult* result_out = nullptr,
                                    std::shared_ptr<const Model>* model_out = nullptr);

struct FitSetupOptions {
  std::vector<std::string>
      channels;  ///< measured channels to fit; empty: acc_x/y/z_ms2 and crank_speed_rpm present
  std::vector<std::string> windows;  ///< of start, steady, stop; empty: all three
  /// Held-out samples: "blocks" (alternate 50 ms blocks in every window are
  /// held out), "none", or a window name (that window is held out, the others train).
  std::string holdout = "blocks";
  double block_s = 0.05;  ///< block length for "blocks", s
  double rtol = 1e-5;     ///< integrator rtol for the fits (0: the case's)
  bool align = true;      ///< shift the measurement by the trigger offset found on crank speed
  double model_rate_factor = 4.0;  ///< model output rate / measurement rate
  void Validate() const;           ///< throws InputError
};

/// Everything a fit needs, prepared once.
struct FitSetup {
  /// Loads the case twice (original and base).
  explicit FitSetup(const std::filesystem::path& case_file)
      : case_path(case_file),
        original(CaseFile::Load(case_file)),
        base(CaseFile::Load(case_file)) {}
  std::filesystem::path case_path;
  CaseFile original;  ///< the case as loaded (for writing a calibrated copy)
  CaseFile base;      ///< with the measurement's sensor position and high-pass
  std::string case_name;
  validate::Measurement measurement;
  std::vector<double> t;  ///< measurement times after alignment, s
  double offset_s = 0;    ///< trigger offset applied (s), 0 if not aligned
  std::string alignment_note;
  std::vector<validate::TimeWindow> all_windows;  ///< start, steady, stop of the case
  std::vector<validate::TimeWindow> windows;      ///< the chosen ones
  std::vector<std::string> channels;
  std::map<std::string, validate::NoiseEstimate> noise;  ///< per chosen channel
  /// Per chosen channel: sample indices used for training / held out (finite measured values).
  std::vector<std::vector<std::size_t>> train, holdout;
  std::size_t n_train = 0, n_holdout = 0;
  double n_eff_ratio = 1;  ///< sum_c n_c / tau_c / sum_c n_c over the training samples
  double model_rate_hz = 0;
  double rtol = 0;
  std::vector<std::string> notes;
};

FitSetup PrepareFit(const std::filesystem::path& case_path, const std::filesystem::path& measured,
                    const FitSetupOptions& options);

/// Weighted residuals of a case document (after the setup's base edits).
struct Residuals {
  bool ok = false;
  std::string message;
  std::vector<double> train, holdout;  ///< (model - measured) / sigma, channel-major
  BenchChannels model;                 ///< kept only if asked
};
Residuals EvaluateResiduals(const FitSetup& setup, const CaseFile& file, bool keep_model = false);

/// Applies parameter vector x (SI) to a copy of the base case.
using CaseEdit = std::function<void(CaseFile& file, const std::vector<double>& x)>;

struct FitOutcome {
  validate::LeastSquaresResult fit;
  double chi2_holdout = 0;  ///< held-out chi2 at the optimum
  double chi2_holdout_initial = 0;
  /// Mean NRMSE (by the measured range) over the fitted channels and all
  /// windows, at the start point and at the optimum.
  double mean_nrmse_initial = 0, mean_nrmse = 0;
  std::string message;
};

/// Fits x (parameters) by least squares on the training samples. Jacobian
/// columns run in parallel (TBB); deterministic.
FitOutcome FitCase(const FitSetup& setup, const std::vector<validate::FitParameter>& parameters,
                   const CaseEdit& edit, const validate::LeastSquaresOptions& options);

/// Makes data-file paths of a case absolute (so a copy written elsewhere still finds them).
void AbsolutizeDataPaths(CaseFile& file, const std::filesystem::path& case_file);

/// NRMSE per channel and window of a case against the measurement (all windows).
std::vector<validate::ChannelMetrics> WindowMetrics(const FitSetup& setup,
                                                    const BenchChannels& model);

}  // namespace sprung::validate
