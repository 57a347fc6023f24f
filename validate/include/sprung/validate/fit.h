// The virtual bench and the fits of `sprung calibrate` and `sprung diagnose`: a case and a
// measurement turned into weighted residual vectors (model minus measured,
// divided by each channel's noise sigma per window: pre-start samples and the
// residual where the motion is, see NoiseCell), through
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
  /// With `align`: every evaluated model also gets the time shift that
  /// minimises its training chi2 (one Gauss-Newton step from the alignment,
  /// at most refine_offset_max_s), applied to its held-out samples too. The
  /// alignment is found against the base model, and an effect that delays
  /// or hastens the run-up (a torque build-up, friction) is otherwise
  /// absorbed into the trigger offset: the fitted model could not use it.
  bool refine_offset = true;
  double refine_offset_max_s = 2e-3;  ///< largest refinement of the trigger offset, s
  double model_rate_factor = 4.0;  ///< model output rate / measurement rate
  /// Tachometer speed: sigma floor per window as a fraction of the median
  /// speed there (a pulse timed to this fraction of its interval); samples
  /// next to a pulse whose held value jumps by more than 3x it are not fitted.
  double tacho_sigma_relative = 1e-3;
  void Validate() const;           ///< throws InputError
};

/// The noise sigma used for one channel in one window, and where it came from.
struct NoiseCell {
  std::string channel, window;
  double sigma = 0;           ///< used, channel SI unit
  double sigma_prestart = 0;  ///< from the samples before motor-on (0: none, e.g. an encoder at rest)
  double sigma_motion = 0;    ///< from the second differences of the base residual in the window
  std::string source;         ///< "pre-start" or "motion (second differences)"
  std::size_t n = 0;          ///< fitted samples (training + held out) in the window
  /// Record samples behind the fitted ones: more than n for a held speed
  /// (a tachometer), whose n counts one sample per held value.
  std::size_t n_record = 0;
  double n_eff = 0;           ///< effective samples of the residual there (n / tau)
  double n_sigma = 0;         ///< effective samples behind `sigma` (its relative variance 2 / n_sigma)
};

/// The samples of a held channel (a tachometer's speed: one value per pulse
/// interval) that carry independent measurements: of `candidates` (sorted
/// sample indices into y), the one nearest the middle of each run of
/// identical finite values of y; a run without a candidate gives none.
/// Samples between two pulses repeat one measurement, so fitting them all
/// would weigh a held value by its length (tens of samples per value at 2
/// pulses/rev) in the chi2, the fit and every test.
std::vector<std::size_t> OneSamplePerHeldValue(const std::vector<double>& y,
                                               const std::vector<std::size_t>& candidates);

/// Centred moving average of a uniformly sampled signal over `window_s`
/// (the encoder speed of the bench: the angle differentiated over the window
/// is the mean speed over it). The ends use the part of the window inside.
std::vector<double> MovingAverageCentred(const std::vector<double>& t, const std::vector<double>& x,
                                         double window_s);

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
  /// Largest per-model refinement of the offset (FitSetupOptions::refine_offset; 0 = off), s.
  double refine_offset_max_s = 0;
  std::string alignment_note;
  std::vector<validate::TimeWindow> all_windows;  ///< start, steady, stop of the case
  std::vector<validate::TimeWindow> windows;      ///< the chosen ones
  std::vector<std::string> channels;
  std::map<std::string, validate::NoiseEstimate> noise;  ///< pre-start noise per chosen channel
  /// Noise per channel and window (PrepareFit: the larger of the pre-start
  /// sigma and the sigma where the motion is, from the second differences of
  /// the base model's residual, corrected for the noise autocorrelation).
  std::vector<NoiseCell> noise_cells;
  /// Per chosen channel: the sigma of each training / held-out sample (SI).
  std::vector<std::vector<double>> sigma_train, sigma_holdout;
  std::map<std::string, double> sigma_max;  ///< largest sigma per channel (for ranking residuals)
  /// Smallest effective sample count behind a sigma used (DiagnoseOptions::noise_estimate_samples).
  double noise_estimate_samples = 0;
  /// Encoder speed: the model's crank speed is averaged over this window like
  /// the bench's (s; 0 = not an encoder or no smoothing stated).
  double speed_smoothing_s = 0;
  /// The speed chain the model's crank speed goes through: the header's, or
  /// (speed_chain_detected) the one DetectSpeedChain found in the data.
  SpeedSource speed_chain;
  bool speed_chain_detected = false;
  std::string speed_chain_note;  ///< where the chain comes from, for the command's output
  /// Per chosen channel: sample indices used for training / held out (finite measured values).
  std::vector<std::vector<std::size_t>> train, holdout;
  std::size_t n_train = 0, n_holdout = 0;
  double n_eff_ratio = 1;  ///< sum_c n_c / tau_c / sum_c n_c over the training samples
  double model_rate_hz = 0;
  double rtol = 0;
  std::vector<std::string> notes;
  /// Windows not (fully) covered by the record and its holes, and the speed
  /// chain detected from the data of a file that does not state it, each
  /// naming the file (also in `notes`): for the command's summary.
  std::vector<std::string> record_notes;
};

FitSetup PrepareFit(const std::filesystem::path& case_path, const std::filesystem::path& measured,
                    const FitSetupOptions& options);

/// The model's crank speed (rad/s) on its own grid through the setup's speed
/// chain: an encoder's moving average, a tachometer's held pulse-interval
/// speed (TachometerSpeed from the model's crank angle), or unchanged.
std::vector<double> ChainSpeedOnModelGrid(const FitSetup& setup, const BenchChannels& model);

/// A model channel (SI) at the measurement times setup.t as the bench records
/// it (the speed through the setup's chain, a tachometer's evaluated at the
/// sample times themselves), the others interpolated linearly.
std::vector<double> ModelAtSamples(const FitSetup& setup, const BenchChannels& model,
                                   const std::string& channel);

/// Weighted residuals of a case document (after the setup's base edits).
struct Residuals {
  bool ok = false;
  std::string message;
  std::vector<double> train, holdout;  ///< (model - measured) / sigma, channel-major
  /// The model's times moved by this refinement of the trigger offset
  /// (FitSetupOptions::refine_offset; `model` holds the moved times), s.
  double time_shift_s = 0;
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
  /// Refinement of the trigger offset at the optimum (Residuals::time_shift_s), s.
  double time_shift_s = 0;
  std::string message;
};

/// Fits x (parameters) by least squares on the training samples. Jacobian
/// columns run in parallel (TBB); deterministic.
FitOutcome FitCase(const FitSetup& setup, const std::vector<validate::FitParameter>& parameters,
                   const CaseEdit& edit, const validate::LeastSquaresOptions& options);

/// Makes data-file paths of a case absolute (so a copy written elsewhere still finds them).
void AbsolutizeDataPaths(CaseFile& file, const std::filesystem::path& case_file);

/// NRMSE and RMSE per channel and window of a case against the measurement
/// (all windows; the spectral metrics, dominant frequency and ISO rating, are
/// not computed).
std::vector<validate::ChannelMetrics> WindowMetrics(const FitSetup& setup,
                                                    const BenchChannels& model);

}  // namespace sprung::validate
