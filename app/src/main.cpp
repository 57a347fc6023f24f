// The `sprung` command line. Exit codes: 0 success, 2 bad input (file, key,
// value), 3 a simulation or some runs of a study failed, 4 internal error.
#include <CLI/CLI.hpp>
#include <cxxabi.h>

#include <cstdlib>
#include <exception>
#include <filesystem>
#include <memory>
#include <typeinfo>
#include <iostream>

#include "commands.h"
#include "sprung/errors.h"
#include "sprung/force_element.h"

namespace sprung::app {
std::string Version() { return "0.1.0"; }

namespace {

std::string Demangle(const char* name) {
  int status = 0;
  std::unique_ptr<char, void (*)(void*)> p(abi::__cxa_demangle(name, nullptr, nullptr, &status),
                                           std::free);
  return status == 0 && p ? std::string(p.get()) : std::string(name);
}

// The chain of std::nested_exception causes of e, innermost last.
void PrintCauses(const std::exception& e, int depth) {
  try {
    std::rethrow_if_nested(e);
  } catch (const std::exception& inner) {
    std::cerr << "sprung: detail: caused by (" << Demangle(typeid(inner).name()) << "): " << inner.what()
              << "\n";
    if (depth < 10) PrintCauses(inner, depth + 1);
  } catch (...) {
    std::cerr << "sprung: detail: caused by a non-standard exception\n";
  }
}

// --verbose: what a person needs to report or reproduce the failure, after
// the one-line message: the command, version, working folder, the error's
// type, the chain of nested causes, and what the exit code means.
void PrintErrorDetail(const std::exception& e, int argc, char** argv, int code) {
  std::cerr << "sprung: detail: command:";
  for (int i = 0; i < argc; ++i) std::cerr << ' ' << argv[i];
  std::cerr << "\nsprung: detail: version " << Version() << ", working folder "
            << std::filesystem::current_path().string() << "\n";
  std::cerr << "sprung: detail: error type " << Demangle(typeid(e).name()) << "\n";
  PrintCauses(e, 1);
  const char* meaning = code == kExitBadInput    ? "bad input: fix the file, key or value named above"
                        : code == kExitRunFailed ? "a simulation or some runs failed; see the results table"
                                                 : "internal error: a bug in sprung; please report the lines above";
  std::cerr << "sprung: detail: exit code " << code << " (" << meaning << ")\n";
}

// The case and measurement arguments of a fit command (calibrate, diagnose).
void AddFitInputs(CLI::App* app, FitArgs& a) {
  app->add_option("case", a.case_path, "Case file or folder")->required();
  app->add_option("--measured", a.measured, "Test-bench CSV (model.md section 9)")->required();
}

// The fit controls shared by calibrate and diagnose; the help texts give
// each command's defaults.
void AddFitControls(CLI::App* app, FitArgs& a, const std::string& holdout_help,
                    const std::string& rtol_help, const std::string& evaluations_help,
                    const std::string& default_out) {
  app->add_option("--channels", a.channels,
                  "Channels, e.g. acc_x_ms2,acc_y_ms2 (default acc_x/y/z_ms2, crank_speed_rpm)");
  app->add_option("--windows", a.windows, "Windows of start,steady,stop (default all)");
  app->add_option("--holdout", a.holdout, holdout_help);
  app->add_option("--rtol", a.rtol, rtol_help);
  app->add_option("--max-evaluations", a.max_evaluations, evaluations_help);
  app->add_flag("--no-align", a.no_align, "Do not shift the measurement by the trigger offset found");
  app->add_option("-o,--out", a.out_dir, "Output folder (default " + default_out + ")");
}

}  // namespace
}  // namespace sprung::app

int main(int argc, char** argv) {
  using namespace sprung::app;
  CLI::App cli{"sprung: start/stop dynamics of hermetic compressor suspensions.\n"
               "SI units inside; case files carry explicit units. See README.md."};
  cli.set_version_flag("--version", Version());
  cli.require_subcommand(1);
  cli.fallthrough();  // -v / -q also after the sub-command
  GlobalOptions global;
  cli.add_flag("-v,--verbose", global.verbose, "More detail on errors and progress");
  cli.add_flag("-q,--quiet", global.quiet, "No progress on stderr");

  SimulateArgs sim;
  auto* simulate = cli.add_subcommand(
      "simulate", "Simulate one start/stop event; writes results/<case>/ with the report");
  simulate->add_option("case", sim.case_path, "Case file (.toml) or folder with case.toml")
      ->required();
  simulate->add_option("-o,--out", sim.out_dir, "Output folder (default results/<case>)");
  simulate->add_option("--method", sim.method, "Integrator: dp5 (default), arkode, adams, bdf, imex");
  simulate->add_option("--rtol", sim.rtol, "Relative tolerance (default 1e-6)");
  simulate->add_option("--output-rate", sim.output_rate_hz, "Time-series sample rate, Hz");
  simulate->add_flag("--no-report", sim.no_report, "Skip the HTML report");

  SweepArgs sw;
  auto* sweep = cli.add_subcommand(
      "sweep", "Design of experiments over case keys; writes results/<case>/sweep/");
  sweep->add_option("case", sw.case_path, "Case file or folder")->required();
  sweep->add_option("--factors", sw.factors, "Factor sheet (CSV or XLSX): name, key, low, high, distribution, unit");
  sweep->add_option("--design", sw.design, "Explicit design sheet (one row per run, one column per case key)");
  sweep->add_option("--sheet", sw.sheet, "XLSX worksheet name (default: the first)");
  sweep->add_option("--sampler", sw.sampler,
                    "lhs, maximin (default), sobol, factorial, ccd, saltelli, morris");
  sweep->add_option("-n,--runs", sw.runs,
                    "Runs (lhs, maximin, sobol), base runs N (saltelli: N(d+2) runs), trajectories (morris)");
  sweep->add_option("--levels", sw.levels, "Levels per factor (factorial) or grid levels (morris)");
  sweep->add_option("--seed", sw.seed, "Seed of the sampler (same seed, same design)");
  sweep->add_option("-j,--threads", sw.threads, "Threads (default: all cores)");
  sweep->add_option("--shard", sw.shard, "Run only shard i of N (\"i/N\", 1-based) for job arrays");
  sweep->add_option("-o,--out", sw.out_dir, "Output folder (default results/<case>/sweep)");
  sweep->add_option("--report-responses", sw.report_responses, "Responses analysed in the report");
  sweep->add_flag("--retry-failed", sw.retry_failed, "On resume, run failed runs again");
  sweep->add_flag("--no-gap", sw.no_gap, "Skip the gap responses of a case with [meshes] (faster)");
  sweep->add_flag("--no-report", sw.no_report, "Skip the HTML report");

  GapArgs gp;
  auto* gap = cli.add_subcommand(
      "gap", "Simulate, then the movement envelope and the minimum gap to the shell (needs [meshes])");
  gap->add_option("case", gp.case_path, "Case file or folder")->required();
  gap->add_option("-o,--out", gp.out_dir, "Output folder (default results/<case>/gap)");
  gap->add_flag("--brute-force", gp.brute_force, "Evaluate every pose and vertex (reference)");
  gap->add_option("-j,--threads", gp.threads, "Threads (default: all cores; the results do not depend on it)");
  gap->add_option("--envelope", gp.envelope,
                  "Envelope method: extrude (per-vertex excursion, milliseconds) or wrap (CGAL "
                  "alpha wrap of the moved meshes, seconds)")
      ->check(CLI::IsMember({"extrude", "wrap"}));

  SynthArgs sy;
  auto* synth = cli.add_subcommand(
      "synth", "Write a test-bench file (model.md section 9) from the model through a measurement "
               "chain: encoder or tachometer speed, sensor AC coupling, tilt and offset, noise, 1/f "
               "drift, quantisation, trigger offset, dropped samples, holes (seeded)");
  synth->add_option("case", sy.case_path, "Case file or folder")->required();
  synth->add_option("-o,--out", sy.out, "Output CSV (default results/<case>/synthetic_bench.csv)");
  synth->add_option("--rate", sy.sample_rate_hz, "Sample rate, Hz (default: the case's sensor)");
  synth->add_option("--trigger-offset", sy.trigger_offset_s, "Trigger offset, s");
  synth->add_option("--drop", sy.dropped_samples, "Number of dropped samples");
  synth->add_option("--nan", sy.nan_cells, "Number of blank cells");
  synth->add_option("--noise-scale", sy.noise_scale, "Factor on the default noise levels");
  synth->add_option("--seed", sy.seed, "Seed");
  synth->add_option("--chain", sy.chain,
                    "Measurement-chain preset: typical (encoder speed, 1/f drift; default) or ideal "
                    "(model speed plus white noise)")
      ->check(CLI::IsMember({"typical", "ideal"}));
  synth->add_option("--speed-source", sy.speed_source, "Crank speed from: direct, encoder, tachometer")
      ->check(CLI::IsMember({"direct", "encoder", "tachometer"}));
  synth->add_option("--encoder-counts", sy.encoder_counts_per_rev, "Encoder counts per revolution");
  synth->add_option("--speed-smoothing", sy.speed_smoothing_s, "Encoder differentiation window, s");
  synth->add_option("--tacho-pulses", sy.tacho_pulses_per_rev, "Tachometer pulses per revolution");
  synth->add_flag("--no-chain-header", sy.no_chain_header,
                  "Do not state the speed chain in the file header (a bench that does not say)");
  synth->add_option("--speed-noise", sy.speed_noise_rpm, "White noise sd on a direct speed, rpm");
  synth->add_option("--acc-noise", sy.acc_noise_ms2, "White accelerometer noise sd, m/s^2");
  synth->add_option("--acc-pink", sy.acc_pink_ms2, "1/f accelerometer drift RMS, m/s^2");
  synth->add_option("--acc-bits", sy.acc_bits, "Accelerometer ADC bits (0: none)");
  synth->add_option("--acc-range", sy.acc_range_ms2, "Accelerometer ADC range +-, m/s^2");
  synth->add_option("--acc-highpass", sy.acc_highpass_hz,
                    "Accelerometer AC-coupling corner, Hz (default: the case's [sensor] highpass)");
  synth->add_option("--sensor-offset", sy.sensor_offset_mm,
                    "dx,dy,dz mm: the sensor sits there from the point the header states")
      ->delimiter(',')->expected(3);
  synth->add_option("--sensor-tilt", sy.sensor_tilt_deg,
                    "rx,ry,rz deg: sensor tilt (rotation vector in block axes)")
      ->delimiter(',')->expected(3);
  synth->add_option("--holes", sy.holes, "Number of holes in the record");
  synth->add_option("--hole-length", sy.hole_length_s, "Length of each hole, s");
  synth->add_flag("--clean", sy.clean,
                  "No noise, drift or quantisation (the chain's filters, offset and gaps only)");

  CompareArgs cp;
  auto* compare = cli.add_subcommand(
      "compare", "Compare the model with a test-bench measurement: metrics per channel and window, "
                 "where the residual sits, overlays; keeps a history");
  compare->add_option("case", cp.case_path, "Case file or folder")->required();
  compare->add_option("--measured", cp.measured, "Test-bench CSV (model.md section 9)")->required();
  compare->add_option("-o,--out", cp.out_dir, "Output folder (default results/<case>/compare)");
  compare->add_flag("--no-align", cp.no_align, "Do not shift the measurement by the trigger offset found");

  CalibrateArgs cb;
  auto* calibrate = cli.add_subcommand(
      "calibrate", "Least-squares calibration of case keys against a test-bench measurement: "
                   "estimates with confidence intervals, correlations, error before/after, the calibrated case");
  AddFitInputs(calibrate, cb);
  calibrate->add_option("--keys", cb.keys,
                        "Case keys: k1,k2 (bounds half..twice the case value), k:low:high (case unit), "
                        "or a factor sheet CSV/XLSX with key, low, high, unit")
      ->required();
  AddFitControls(calibrate, cb, "Held-out samples: none (default), blocks, or a window name",
                 "Integrator rtol of the fit (default 1e-7; 0 = the case's)",
                 "Simulations at most (default 80)", "results/<case>/calibrate");

  DiagnoseArgs dg;
  auto* diagnose = cli.add_subcommand(
      "diagnose", "Which effect is missing? Fits every candidate effect of the library (and placebos) "
                  "to a measurement, ranks them (held-out error, AIC/BIC with n_eff) and gives a verdict");
  AddFitInputs(diagnose, dg);
  diagnose->add_option("--calibrate", dg.calibrate, "Calibration keys fitted jointly with each candidate (as calibrate --keys)");
  diagnose->add_option("--candidates", dg.candidates, "Only these candidates (comma list; default the whole library)");
  AddFitControls(diagnose, dg,
                 "Held-out samples: blocks (default: alternate 50 ms blocks), none, or a window name",
                 "Integrator rtol of the fits (default 1e-7: the fits need smooth residuals)",
                 "Simulations per candidate at most (default 40)", "results/<case>/diagnose");

  MergeArgs mg;
  auto* merge = cli.add_subcommand("merge", "Merge the part tables of a sharded sweep into one");
  merge->add_option("parts", mg.parts, "Part tables (results.partIofN.csv)")->required();
  merge->add_option("-o,--out", mg.out, "Merged table")->required();

  OptimizeArgs op;
  auto* optimize = cli.add_subcommand(
      "optimize", "Smallest parametric shell (volume or steel mass) and suspension design with a safe "
                  "gap, stress, force, frequency and stopper constraints; Pareto sweeps");
  optimize->add_option("case", op.case_path, "Case file or folder (needs [meshes])")->required();
  optimize->add_option("--variables", op.variables,
                       "Variables sheet (CSV/XLSX): name, key (case key or shell.<param>), low, high, unit")
      ->required();
  optimize->add_option("--shell", op.shell, "Parametric shell TOML (default <case folder>/shell.toml)");
  optimize->add_option("--objective", op.objective, "volume (inner volume, L) or mass (steel, kg)");
  optimize->add_option("--margin", op.margin, "Gap margin, e.g. 3mm (default: the case's safety_margin)");
  optimize->add_option("--max-stress", op.max_stress, "Allowable peak spring shear stress, MPa");
  optimize->add_option("--max-force", op.max_force, "Limit on the steady RMS force transmitted to the shell, N");
  optimize->add_option("--freq-window", op.freq_window, "Suspension frequencies inside lo:hi, Hz");
  optimize->add_flag("--no-stopper-contact", op.no_stopper_contact, "Require zero stopper force");
  optimize->add_flag("--gap-aggregate", op.gap_aggregate, "One aggregate gap constraint instead of one per sector");
  optimize->add_option("--solver", op.solver, "ipopt (default) or nlopt:<ALGORITHM>, e.g. nlopt:LN_COBYLA");
  optimize->add_option("--tol", op.tol, "Convergence tolerance (default 1e-6)");
  optimize->add_option("--max-iterations", op.max_iterations, "Iteration limit (default 100)");
  optimize->add_option("--max-evaluations", op.max_evaluations, "NLopt evaluation limit (0: none)");
  optimize->add_option("--time-budget", op.time_budget_s, "Wall-time budget, s: stops with the best feasible design");
  optimize->add_option("--fd-step", op.fd_step, "Relative finite-difference step (default: automatic)");
  optimize->add_option("--sim-rtol", op.sim_rtol, "Integrator rtol inside the loop (default 1e-8 with suspension variables)");
  optimize->add_option("--checkpoint", op.checkpoint, "Checkpoint file (default <out>/checkpoint.json)");
  optimize->add_flag("--resume", op.resume, "Resume from the checkpoint (same result as an uninterrupted run)");
  optimize->add_option("--pareto", op.pareto, "Epsilon-constraint sweep: gap (margin vs size) or force (force vs size)");
  optimize->add_option("--points", op.pareto_points, "Points of the Pareto sweep (default 5)");
  optimize->add_option("--pareto-range", op.pareto_range, "lo:hi of the swept bound (mm or N)");
  optimize->add_option("--select", op.select, "Sweep design shown with its gap map (1-based)");
  optimize->add_option("-o,--out", op.out_dir, "Output folder (default results/<case>/optimize)");
  optimize->add_flag("--no-report", op.no_report, "Skip the HTML report");
  optimize->add_option("-j,--threads", op.threads,
                       "Threads of the finite-difference batches, as in sweep (default: all cores)");

  ParetoArgs pa;
  auto* pareto = cli.add_subcommand("pareto", "Non-dominated set of a DoE results table");
  pareto->add_option("table", pa.table, "Results table (results.csv of sprung sweep)")->required();
  pareto->add_option("--objectives", pa.objectives, "Columns with sense, e.g. shell_force_rms_N:min,gap_min_mm:max")
      ->required();
  pareto->add_option("-o,--out", pa.out_dir, "Output folder (default <table folder>/pareto)");

  auto* effects = cli.add_subcommand("effects", "List the force elements and effects a case can use");
  std::string effects_case;
  effects->add_option("case", effects_case,
                      "Case: also list the diagnose candidates for it (parameters, units, bounds, "
                      "physical ranges, the TOML lines to switch each on)");

  try {
    cli.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = cli.exit(e);
    return code == 0 ? kExitOk : kExitBadInput;
  }

  try {
    if (*simulate) return RunSimulate(sim, global);
    if (*sweep) return RunSweep(sw, global);
    if (*merge) return RunMerge(mg, global);
    if (*gap) return RunGap(gp, global);
    if (*optimize) return RunOptimize(op, global);
    if (*pareto) return RunPareto(pa, global);
    if (*synth) return RunSynth(sy, global);
    if (*compare) return RunCompare(cp, global);
    if (*calibrate) return RunCalibrate(cb, global);
    if (*diagnose) return RunDiagnose(dg, global);
    if (*effects) return RunEffects(effects_case, global);
  } catch (const sprung::SolverError& e) {
    std::cerr << "sprung: " << e.what() << "\n";
    if (global.verbose) PrintErrorDetail(e, argc, argv, kExitRunFailed);
    return kExitRunFailed;
  } catch (const sprung::InputError& e) {
    std::cerr << "sprung: error: " << e.what() << "\n";
    if (global.verbose) PrintErrorDetail(e, argc, argv, kExitBadInput);
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "sprung: internal error: " << e.what()
              << (global.verbose ? "" : " (run with --verbose for detail)") << "\n";
    if (global.verbose) PrintErrorDetail(e, argc, argv, kExitInternal);
    return kExitInternal;
  }
  return kExitInternal;
}
