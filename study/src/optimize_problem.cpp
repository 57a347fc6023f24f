#include "sprung/study/optimize_problem.h"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "sprung/atomic_file.h"
#include "sprung/case_key.h"
#include "sprung/doe/factors.h"
#include "sprung/doe/runner.h"
#include "sprung/equilibrium.h"
#include "sprung/errors.h"
#include "sprung/units.h"
#include "sprung/constants.h"

namespace sprung::study {

namespace {

using sprung::kNaN;

// Current value of a case key (any form of sprung/case_key.h) in the sheet's
// `unit` ("" plain number or SI): a vector addressed as a whole gives its
// common value (the sheet's scalar sets all its components).
double CurrentValue(const CaseFile& file, const std::string& key, const std::string& unit) {
  return CaseKeyValue(file, ResolveCaseKey(file, key), unit);
}

std::string Num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

}  // namespace

void OptimizeSettings::Validate() const {
  if (!std::isnan(margin_m) && !(margin_m >= 0 && margin_m < 0.1))
    throw InputError("optimize: --margin must be in [0, 100) mm, got " + Num(margin_m * 1e3) +
                     " mm");
  if (!std::isnan(max_stress_pa) && !(max_stress_pa > 0))
    throw InputError("optimize: --max-stress must be > 0 MPa");
  if (!std::isnan(max_force_n) && !(max_force_n > 0))
    throw InputError("optimize: --max-force must be > 0 N");
  if (std::isnan(freq_lo_hz) != std::isnan(freq_hi_hz) ||
      (!std::isnan(freq_lo_hz) && !(freq_lo_hz >= 0 && freq_hi_hz > freq_lo_hz)))
    throw InputError("optimize: --freq-window must be lo:hi in Hz with 0 <= lo < hi, e.g. 5:40");
  if (!(sim_rtol >= 0 && sim_rtol < 1e-2))
    throw InputError("optimize: --sim-rtol must be in [0, 0.01) (0: automatic)");
  if (!(fd_relative_step >= 0 && fd_relative_step < 0.1))
    throw InputError("optimize: --fd-step must be in [0, 0.1) (0: automatic)");
  points.Validate();
  smooth.Validate();
}

double SuspensionData::Get(const std::string& name) const {
  for (const auto& r : responses)
    if (r.name == name) return r.value;
  return kNaN;
}

void ReadShellFile(const std::filesystem::path& path, geometry::ShellParams* shell,
                   geometry::ShellWall* wall) {
  const CaseFile file = CaseFile::Load(path);
  const CaseNode s = file.Root().Table("shell");
  geometry::ShellParams p;
  p.centre_m = s.Vector3("centre", "m");
  p.a_m = s.ScalarInRange("a", "m", 1e-3, 10.0);
  p.b_m = s.ScalarInRange("b", "m", 1e-3, 10.0);
  p.c_lower_m = s.ScalarInRange("c_lower", "m", 1e-3, 10.0);
  p.c_upper_m = s.ScalarInRange("c_upper", "m", 1e-3, 10.0);
  p.exponent_xy = s.ScalarInRange("exponent_xy", "", 2.0, 50.0);
  p.exponent_z_lower = s.ScalarInRange("exponent_z_lower", "", 2.0, 50.0);
  p.exponent_z_upper = s.ScalarInRange("exponent_z_upper", "", 2.0, 50.0);
  p.n_azimuth = static_cast<int>(s.Integer("n_azimuth", 8, 4096, p.n_azimuth));
  p.n_lower = static_cast<int>(s.Integer("n_lower", 2, 4096, p.n_lower));
  p.n_upper = static_cast<int>(s.Integer("n_upper", 2, 4096, p.n_upper));
  geometry::ShellWall w;
  w.thickness_m = s.ScalarInRange("wall_thickness", "m", 1e-5, 0.05, w.thickness_m);
  w.density_kg_m3 = s.ScalarInRange("density", "kg/m^3", 1.0, 1e5, w.density_kg_m3);
  s.CheckAllKeysUsed();
  *shell = p;
  *wall = w;
}

void WriteShellFile(const std::filesystem::path& path, const geometry::ShellParams& s,
                    const geometry::ShellWall& w) {
  std::ostringstream os;
  os << "# Parametric shell (sprung optimize): two superquadric halves joined at z = centre z,\n"
     << "# (|x/a|^n + |y/b|^n)^(m/n) + |z/c|^m = 1, (c, m) = lower/upper values below/above.\n"
     << "[shell]\n"
     << "centre = \"[" << Num(s.centre_m.x() * 1e3) << ", " << Num(s.centre_m.y() * 1e3) << ", "
     << Num(s.centre_m.z() * 1e3) << "] mm\"\n"
     << "a = \"" << Num(s.a_m * 1e3) << " mm\"\n"
     << "b = \"" << Num(s.b_m * 1e3) << " mm\"\n"
     << "c_lower = \"" << Num(s.c_lower_m * 1e3) << " mm\"\n"
     << "c_upper = \"" << Num(s.c_upper_m * 1e3) << " mm\"\n"
     << "exponent_xy = " << Num(s.exponent_xy) << "\n"
     << "exponent_z_lower = " << Num(s.exponent_z_lower) << "\n"
     << "exponent_z_upper = " << Num(s.exponent_z_upper) << "\n"
     << "n_azimuth = " << s.n_azimuth << "\nn_lower = " << s.n_lower << "\nn_upper = " << s.n_upper
     << "\nwall_thickness = \"" << Num(w.thickness_m * 1e3) << " mm\"\n"
     << "density = \"" << Num(w.density_kg_m3) << " kg/m^3\"\n";
  WriteFileAtomic(path, os.str());
}

OptimizeModel::OptimizeModel(const std::filesystem::path& case_path,
                             const std::filesystem::path& shell_path,
                             const std::filesystem::path& variables_path,
                             const OptimizeSettings& settings)
    : settings_(settings) {
  settings_.Validate();
  study_ = std::make_unique<CaseStudy>(case_path, /*with_gap=*/false);
  const CaseFile& base = study_->base();
  meshes_ = LoadCaseMeshes(base);
  if (!meshes_)
    throw InputError(base.path().string() +
                     ": no [meshes] table: the optimisation needs the pump-unit mesh "
                     "(pump_unit, shell, unit, safety_margin; see docs/case-file.md)");
  shell_path_ = shell_path.empty() ? base.path().parent_path() / "shell.toml" : shell_path;
  if (!std::filesystem::exists(shell_path_))
    throw InputError(shell_path_.string() +
                     ": parametric shell file not found; give --shell FILE with a [shell] table "
                     "(centre, a, b, c_lower, c_upper, exponents; see docs/optimisation.md)");
  ReadShellFile(shell_path_, &base_shell_, &wall_);
  try {
    base_shell_.Validate();
  } catch (const InputError& e) {
    throw InputError(shell_path_.string() + ": " + e.what());
  }
  margin_m_ = std::isnan(settings_.margin_m) ? meshes_->safety_margin_m : settings_.margin_m;

  doe::SheetOptions so;
  so.validate_unit = [](std::string_view u) { (void)ParseUnit(u); };
  so.validate_factor = [&](const doe::Factor& f) {
    if (f.distribution == doe::Distribution::kDiscrete)
      throw InputError("design variable '" + f.name +
                       "': discrete levels are not supported; give low and high");
    if (f.key.rfind("shell.", 0) == 0) {
      geometry::ShellParam p;
      if (!geometry::ShellParamFromName(f.key.substr(6), &p))
        throw InputError("unknown shell parameter '" + f.key +
                         "'; expected shell.a, shell.b, shell.c_lower, shell.c_upper, "
                         "shell.exponent_xy, shell.exponent_z_lower, shell.exponent_z_upper, "
                         "shell.centre_x, shell.centre_y or shell.centre_z");
      if (geometry::ShellParamIsLength(p))
        (void)ParseQuantity("1 " + f.unit, "m");
      else if (!f.unit.empty())
        throw InputError("shell exponent '" + f.key + "' is dimensionless: leave the unit empty");
    } else {
      // The key exists, takes the sheet's unit and has one value to start from.
      const CaseKey k = ResolveCaseKey(base, f.key);
      CheckCaseKeyUnit(k, f.unit);
      (void)CaseKeyValue(base, k, f.unit);
    }
  };
  const auto factors = doe::ReadFactorSheet(variables_path, so);
  if (factors.empty()) throw InputError(variables_path.string() + ": no design variables");
  for (const auto& f : factors) {
    DesignVariable v;
    v.name = f.name;
    v.key = f.key;
    v.unit = f.unit;
    v.low = f.low;
    v.high = f.high;
    if (f.key.rfind("shell.", 0) == 0) {
      v.is_shell = true;
      geometry::ShellParamFromName(f.key.substr(6), &v.shell_param);
      const double si = geometry::GetShellParam(base_shell_, v.shell_param);
      v.initial = v.unit.empty() ? si : FromSi(si, v.unit);
    } else {
      has_suspension_ = true;
      v.initial = CurrentValue(base, f.key, f.unit);
    }
    v.initial = std::clamp(v.initial, v.low, v.high);
    variables_.push_back(v);
  }

  // Constraint names (fixed for the problem).
  const int clusters = settings_.points.sectors * (settings_.points.split_halves ? 2 : 1);
  if (settings_.gap_aggregate) {
    gap_names_ = {"gap (all points)"};
  } else {
    geometry::EnvelopePoints probe;  // names only
    for (int h = 0; h < (settings_.points.split_halves ? 2 : 1); ++h)
      for (int s = 0; s < settings_.points.sectors; ++s) {
        const double az = 360.0 * s / settings_.points.sectors;
        std::string name =
            settings_.points.split_halves ? (h == 0 ? "gap lower half" : "gap upper half") : "gap";
        if (settings_.points.sectors > 1) {
          char buf[48];
          std::snprintf(buf, sizeof buf, ", azimuth %+.0f deg", az > 180 ? az - 360 : az);
          name += buf;
        }
        gap_names_.push_back(name);
      }
    (void)clusters;
  }
  if (!std::isnan(settings_.max_stress_pa)) extra_names_.push_back("spring_stress_max_MPa");
  if (!std::isnan(settings_.max_force_n)) extra_names_.push_back("shell_force_rms_N");
  if (!std::isnan(settings_.freq_lo_hz)) {
    extra_names_.push_back("freq_min_Hz");
    extra_names_.push_back("freq_max_Hz");
    need_modal_ = true;
  }
  if (settings_.no_stopper_contact) extra_names_.push_back("stopper_force_max_N");
}

std::string OptimizeModel::objective_name() const {
  return settings_.size_kind == geometry::ShellSizeKind::kVolume ? "shell_volume" : "shell_mass";
}
std::string OptimizeModel::objective_unit() const {
  return settings_.size_kind == geometry::ShellSizeKind::kVolume ? "L" : "kg";
}
double OptimizeModel::SizeOf(const geometry::ShellParams& s) const {
  const double v = geometry::ShellSize(settings_.size_kind, s, wall_);
  return settings_.size_kind == geometry::ShellSizeKind::kVolume ? v * 1e3 : v;
}

int OptimizeModel::ConstraintIndex(const std::string& name) const {
  for (std::size_t i = 0; i < extra_names_.size(); ++i)
    if (extra_names_[i] == name) return static_cast<int>(gap_names_.size() + i);
  return -1;
}

geometry::ShellParams OptimizeModel::ShellAt(const std::vector<double>& x) const {
  geometry::ShellParams s = base_shell_;
  for (std::size_t i = 0; i < variables_.size(); ++i)
    if (variables_[i].is_shell)
      geometry::SetShellParam(s, variables_[i].shell_param,
                              variables_[i].unit.empty() ? x[i] : ToSi(x[i], variables_[i].unit));
  return s;
}

std::vector<KeyValue> OptimizeModel::KeysAt(const std::vector<double>& x) const {
  std::vector<KeyValue> kv;
  for (std::size_t i = 0; i < variables_.size(); ++i)
    if (!variables_[i].is_shell)
      kv.push_back(KeyValue{variables_[i].key, x[i], variables_[i].unit, ""});
  return kv;
}

SuspensionData OptimizeModel::RunSimulation(const std::vector<KeyValue>& kv,
                                            bool with_poses) const {
  SuspensionData d;
  std::shared_ptr<const Model> model;
  try {
    model = study_->BuildWith(kv);
  } catch (const InputError& e) {
    d.message = std::string("invalid design: ") + e.what();
    return d;
  }
  SimulationOptions o = study_->options();
  o.record_poses = true;
  if (settings_.sim_rtol > 0)
    o.integrator.rtol = settings_.sim_rtol;
  else if (has_suspension_)
    o.integrator.rtol = std::min(o.integrator.rtol, 1e-8);
  ++simulations_;
  const SimulationResult r = ::sprung::Simulate(*model, o);
  if (!r.ok) {
    d.message = "simulation failed: " + r.message;
    return d;
  }
  d.responses = r.responses;
  if (need_modal_) {
    const ModalResult modal = ModalAnalysis(*model, r.equilibrium);
    if (!modal.ok) {
      d.message = "modal analysis failed: " + modal.message;
      return d;
    }
    for (const auto& m : modal.modes) d.frequencies_hz.push_back(m.frequency_hz);
  }
  auto poses = geometry::ToGeometryPoses(r.poses);
  d.points = geometry::SelectEnvelopePoints(meshes_->pump, poses, base_shell_, settings_.points);
  if (with_poses) d.poses = std::move(poses);
  d.ok = true;
  return d;
}

std::shared_ptr<const SuspensionData> OptimizeModel::Simulate(const std::vector<double>& x,
                                                              bool with_poses) const {
  const auto kv = KeysAt(x);
  if (with_poses) return std::make_shared<SuspensionData>(RunSimulation(kv, true));
  std::vector<double> key;
  for (const auto& k : kv) key.push_back(k.value);
  std::promise<std::shared_ptr<const SuspensionData>> promise;
  std::shared_future<std::shared_ptr<const SuspensionData>> future;
  bool compute = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = cache_.find(key);
    if (it == cache_.end()) {
      future = promise.get_future().share();
      cache_.emplace(key, future);
      compute = true;
    } else {
      future = it->second;
    }
  }
  if (compute) {
    try {
      promise.set_value(std::make_shared<SuspensionData>(RunSimulation(kv, false)));
    } catch (const std::exception& e) {
      auto d = std::make_shared<SuspensionData>();
      d->message = std::string("simulation failed: ") + e.what();
      promise.set_value(d);
    }
  }
  return future.get();
}

DesignReport OptimizeModel::Evaluate(const std::vector<double>& x) const {
  DesignReport d;
  d.shell = ShellAt(x);
  try {
    d.shell.Validate();
  } catch (const InputError& e) {
    d.message = std::string("invalid shell: ") + e.what();
    return d;
  }
  d.size = SizeOf(d.shell);
  d.sim = Simulate(x);
  if (!d.sim->ok) {
    d.message = d.sim->message;
    return d;
  }
  const geometry::SmoothGap g =
      geometry::EvaluateSmoothGap(d.sim->points, d.shell, settings_.smooth);
  if (settings_.gap_aggregate)
    d.cluster_gap_mm = {g.aggregate_m * 1e3};
  else
    for (double v : g.cluster_gap_m) d.cluster_gap_mm.push_back(v * 1e3);
  d.gap_estimate_mm = g.min_estimate_m * 1e3;
  d.ok = true;
  return d;
}

optim::Problem OptimizeModel::MakeProblem() const {
  optim::Problem p("sprung optimize " + study_->case_name());
  for (const auto& v : variables_) {
    optim::Variable var;
    var.name = v.name;
    var.unit = v.unit;
    var.lower = v.low;
    var.upper = v.high;
    var.initial = v.initial;
    var.scale = v.high > v.low ? v.high - v.low : std::max(std::abs(v.initial), 1e-12);
    p.AddVariable(var);
  }
  const double margin_mm = margin_m_ * 1e3;
  for (const auto& n : gap_names_) p.AddConstraint({n, "mm", margin_mm, optim::kInf});
  for (const auto& n : extra_names_) {
    if (n == "spring_stress_max_MPa")
      p.AddConstraint({n, "MPa", -optim::kInf, settings_.max_stress_pa * 1e-6});
    if (n == "shell_force_rms_N") p.AddConstraint({n, "N", -optim::kInf, settings_.max_force_n});
    if (n == "freq_min_Hz") p.AddConstraint({n, "Hz", settings_.freq_lo_hz, optim::kInf});
    if (n == "freq_max_Hz") p.AddConstraint({n, "Hz", -optim::kInf, settings_.freq_hi_hz});
    if (n == "stopper_force_max_N") p.AddConstraint({n, "N", -optim::kInf, 1e-3});
  }
  p.SetObjective(objective_name(), objective_unit());
  optim::FiniteDifferenceOptions fd;
  fd.relative_step = settings_.fd_relative_step > 0 ? settings_.fd_relative_step
                     : has_suspension_              ? 3e-3
                                                    : 1e-6;
  fd.parallel = true;
  // The sweeps' runner: one thread-count option (-j) for sweeps and the
  // optimiser's finite-difference batches (optim cannot include doe; the
  // study layer joins them).
  fd.runner = [threads = settings_.threads](std::size_t count,
                                            const std::function<void(std::size_t)>& body) {
    doe::ParallelFor(count, threads, body);
  };
  p.SetFiniteDifference(fd);
  p.SetEvaluate([this](const std::vector<double>& x) {
    optim::Evaluation e;
    const DesignReport d = Evaluate(x);
    if (!d.ok) {
      e.ok = false;
      e.message = d.message;
      return e;
    }
    e.f = d.size;
    e.g = d.cluster_gap_mm;
    for (const auto& n : extra_names_) {
      if (n == "freq_min_Hz")
        e.g.push_back(d.sim->frequencies_hz.front());
      else if (n == "freq_max_Hz")
        e.g.push_back(d.sim->frequencies_hz.back());
      else
        e.g.push_back(d.sim->Get(n));
    }
    for (double v : e.g)
      if (std::isnan(v)) {
        e.ok = false;
        e.message =
            "a constraint response is NaN (e.g. spring_stress_max_MPa needs the coil geometry "
            "wire_diameter and coil_diameter in [spring_law])";
        return e;
      }
    return e;
  });
  return p;
}

}  // namespace sprung::study
