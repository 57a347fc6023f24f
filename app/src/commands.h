// The `sprung` sub-commands. Each returns a process exit code (see README:
// 0 success, 2 bad input, 3 failed runs, 4 internal error).
#pragma once

#include <filesystem>
#include <optional>
#include <cstdint>
#include <string>
#include <vector>

#include "sprung/validate/synth_case.h"

namespace sprung::app {

inline constexpr int kExitOk = 0;
inline constexpr int kExitBadInput = 2;
inline constexpr int kExitRunFailed = 3;
inline constexpr int kExitInternal = 4;

/// Program version for reports and metadata.
std::string Version();

struct GlobalOptions {
  bool verbose = false;
  bool quiet = false;  ///< no progress on stderr
};

struct SimulateArgs {
  std::filesystem::path case_path;
  std::filesystem::path out_dir;  ///< default results/<case>
  std::string method;             ///< override of the case's [solver] method
  double rtol = 0.0;              ///< override (0 = case/default)
  double output_rate_hz = 0.0;    ///< override
  bool no_report = false;
};
int RunSimulate(const SimulateArgs& args, const GlobalOptions& global);

struct SweepArgs {
  std::filesystem::path case_path;
  std::filesystem::path factors;      ///< factor sheet (CSV/XLSX), or
  std::filesystem::path design;       ///< explicit design sheet
  std::string sheet;                  ///< XLSX worksheet name
  std::string sampler = "maximin";    ///< lhs, maximin, sobol, factorial, ccd, saltelli, morris
  std::size_t runs = 0;               ///< runs (lhs, sobol), base runs (saltelli), trajectories (morris)
  std::size_t levels = 3;             ///< factorial levels per factor / morris grid levels
  std::uint64_t seed = 1;
  std::size_t threads = 0;
  std::string shard;                  ///< "i/N"
  std::filesystem::path out_dir;      ///< default results/<case>/sweep
  std::vector<std::string> report_responses;  ///< responses analysed in the report
  bool no_report = false;
  bool retry_failed = false;
  bool no_gap = false;                ///< skip the gap responses of a case with meshes
};
int RunSweep(const SweepArgs& args, const GlobalOptions& global);

struct GapArgs {
  std::filesystem::path case_path;
  std::filesystem::path out_dir;  ///< default results/<case>/gap
  bool brute_force = false;       ///< every pose and vertex (reference), not the fast path
  std::string envelope = "extrude";  ///< envelope method: "extrude" or "wrap" (CGAL alpha wrap)
  std::size_t threads = 0;           ///< threads of the gap and the envelopes (0: all cores)
};
int RunGap(const GapArgs& args, const GlobalOptions& global);

/// `sprung synth`: the case, the output file and the measurement chain
/// (validate::SynthCaseOptions; docs/measurements.md, "Measurement chains").
struct SynthArgs : validate::SynthCaseOptions {
  std::filesystem::path case_path;
  std::filesystem::path out;        ///< default results/<case>/synthetic_bench.csv
};
int RunSynth(const SynthArgs& args, const GlobalOptions& global);

struct CompareArgs {
  std::filesystem::path case_path;
  std::filesystem::path measured;
  std::filesystem::path out_dir;    ///< default results/<case>/compare
  bool no_align = false;
};
int RunCompare(const CompareArgs& args, const GlobalOptions& global);

/// Options shared by the commands that fit a case to a test-bench
/// measurement (calibrate, diagnose).
struct FitArgs {
  std::filesystem::path case_path;
  std::filesystem::path measured;
  std::string channels;             ///< comma list; default acc_x/y/z_ms2, crank_speed_rpm
  std::string windows;              ///< comma list of start, steady, stop; default all
  std::string holdout;              ///< none, blocks, or a window name
  double rtol = 1e-7;               ///< integrator rtol of the fit (0 = the case's)
  int max_evaluations = 0;          ///< simulations at most (per fit)
  int max_iterations = 0;
  bool no_align = false;
  std::filesystem::path out_dir;    ///< default results/<case>/<command>
};

struct CalibrateArgs : FitArgs {
  CalibrateArgs() {
    holdout = "none";
    max_evaluations = 80;
    max_iterations = 20;
  }
  std::string keys;                 ///< "k1,k2[:low:high]" or a factor sheet (key, low, high, unit)
};
int RunCalibrate(const CalibrateArgs& args, const GlobalOptions& global);

struct DiagnoseArgs : FitArgs {
  DiagnoseArgs() {
    holdout = "blocks";
    max_evaluations = 40;           // per candidate
    max_iterations = 25;
  }
  std::string calibrate;            ///< calibration keys fitted jointly (as CalibrateArgs::keys)
  std::string candidates;           ///< comma list of library names; default all
};
int RunDiagnose(const DiagnoseArgs& args, const GlobalOptions& global);
/// `sprung effects [CASE]`: the registry's sections; with a case, also every
/// diagnose candidate for it (parameters with units, start, fit bounds and
/// physical range, and the TOML lines that switch it on).
int RunEffects(const std::string& case_path, const GlobalOptions& global);

struct MergeArgs {
  std::vector<std::filesystem::path> parts;
  std::filesystem::path out;
};
int RunMerge(const MergeArgs& args, const GlobalOptions& global);

struct OptimizeArgs {
  std::filesystem::path case_path;
  std::filesystem::path variables;     ///< variables sheet (CSV/XLSX): name, key, low, high, unit
  std::filesystem::path shell;         ///< parametric shell TOML (default <case folder>/shell.toml)
  std::filesystem::path out_dir;       ///< default results/<case>/optimize
  std::filesystem::path checkpoint;    ///< default <out>/checkpoint.json
  std::string objective = "volume";    ///< volume (L) or mass (kg)
  std::string margin;                  ///< gap margin quantity, e.g. "3mm" (default: the case's)
  std::string max_stress;              ///< MPa
  std::string max_force;               ///< N
  std::string freq_window;             ///< "lo:hi" Hz
  bool no_stopper_contact = false;
  bool gap_aggregate = false;          ///< one KS gap constraint instead of one per sector
  std::string solver = "ipopt";        ///< ipopt or nlopt:<ALGORITHM>
  double tol = 1e-6;
  int max_iterations = 100;
  int max_evaluations = 0;
  double time_budget_s = 0.0;
  double fd_step = 0.0;                ///< 0: automatic
  double sim_rtol = 0.0;               ///< 0: automatic (1e-8 with suspension variables)
  bool resume = false;
  std::string pareto;                  ///< "", gap or force
  int pareto_points = 5;
  std::string pareto_range;            ///< "lo:hi" (mm for gap, N for force)
  int select = 0;                      ///< design shown with its gap map (1-based; 0: middle of the front)
  bool no_report = false;
  std::size_t threads = 0;             ///< finite-difference batch threads (0: all cores)
};
int RunOptimize(const OptimizeArgs& args, const GlobalOptions& global);

struct ParetoArgs {
  std::filesystem::path table;         ///< DoE results table (results.csv)
  std::string objectives;              ///< "a:min,b:max"
  std::filesystem::path out_dir;       ///< default <table folder>/pareto
};
int RunPareto(const ParetoArgs& args, const GlobalOptions& global);

/// Where a case's results go by default: results/<case name>.
std::filesystem::path DefaultOutDir(const std::string& case_name);

}  // namespace sprung::app
