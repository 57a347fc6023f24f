// One start/stop event: equilibrium, integration, responses, time series.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "sprung/equilibrium.h"
#include "sprung/model.h"
#include "sprung/ode.h"

namespace sprung {

struct SimulationOptions {
  IntegratorOptions integrator;
  /// Record the time series of model.md section 7 at `output_rate_hz`.
  bool time_series = false;
  /// Sample rate of the time series, Hz (0 = the case's responses.output_rate).
  double output_rate_hz = 0.0;
  /// Record the block pose at every accepted step (for envelope and gap).
  bool record_poses = false;
  /// Called about every 0.5 s of wall time with the simulated time (s) and t_end.
  std::function<void(double t, double t_end)> progress;
  /// The scalar responses with their names and descriptions
  /// (SimulationResult::responses). false: their values alone
  /// (SimulationResult::response_values), in the same order, which depends
  /// only on the model's response points (ResponseSettings::points): for
  /// sweeps, which name them once per study and not per run.
  bool name_responses = true;
  void Validate() const;
};

/// A scalar response: name carries its unit as a suffix ("sensor_start_pp_z_mm"),
/// value is in that unit.
struct Response {
  std::string name;
  double value = 0.0;
  std::string description;
};

/// Columns named with unit suffixes ("t_s", "theta_deg", "sensor_d_z_mm").
struct TimeSeries {
  std::vector<std::string> names;
  std::vector<std::vector<double>> columns;  ///< columns[i][sample]
  std::size_t size() const { return columns.empty() ? 0 : columns[0].size(); }
  /// Column by name; throws std::out_of_range if absent.
  const std::vector<double>& operator[](std::string_view name) const;
  int Find(std::string_view name) const;
};

/// Block pose at one step: x_S = R x_B + r.
struct Pose {
  double t = 0.0;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d r = Eigen::Vector3d::Zero();
};

struct SimulationResult {
  bool ok = false;                   ///< integration reached t_end
  std::string status = "failed";     ///< "ok" or "failed"
  std::string message;               ///< why it failed
  Equilibrium equilibrium;
  std::vector<Response> responses;   ///< empty if !ok or !options.name_responses
  /// With !options.name_responses, the values of `responses` alone, in their
  /// order (empty if !ok).
  std::vector<double> response_values;
  TimeSeries series;                 ///< when options.time_series
  std::vector<Pose> poses;           ///< when options.record_poses
  std::vector<double> final_state;  ///< state vector at the last time reached
  IntegrationStats stats;
  long rhs_evals_total = 0;          ///< incl. output evaluations
  double wall_time_s = 0.0;
  /// Value of a response by name (NaN if absent).
  double Get(std::string_view name) const;
};

class DynamicsWorkspace;

/// The model seen as an ODE (for the integrator adapters and for tests that
/// integrate from a state of their own). Typical scales: mm, mrad, rad, ...
class ModelOde final : public OdeSystem {
 public:
  ModelOde(const Model& model, DynamicsWorkspace& ws);
  int Size() const override;
  void Rhs(double t, const double* y, double* ydot) override;
  void TypicalScale(double* s) const override;
  /// Ends a step on the next crank-angle corner of the model
  /// (Model::CrankAngleKinks), with theta over the step predicted from theta,
  /// Omega and dOmega/dt at its start (free crank; none in prescribed mode).
  double LimitStep(double t, const double* y, const double* f, double h,
                   int* corner) const override;
  /// The states of the elements with ForceElement::HasStiffStates().
  std::vector<int> StiffComponents() const override;
  /// Their derivatives from those elements alone, on the kinematics of (t, y)
  /// (kept while same_nonstiff).
  void StiffRhs(double t, const double* y, double* ydot_stiff, bool same_nonstiff) override;

 private:
  const Model& model_;
  DynamicsWorkspace& ws_;
  std::vector<double> kinks_;  // rad in [0, 2 pi), in the order of Model::CrankAngleKinks()
  // The elements with stiff states: index and state offset.
  struct StiffSlot {
    const ForceElement* element;
    int offset, size;
  };
  std::vector<StiffSlot> stiff_;
  Kinematics stiff_k_;  // kinematics of the last StiffRhs with same_nonstiff == false
};

/// Runs the start/stop event of the model. Never throws for numerical
/// failure: the result carries status "failed" and a message.
SimulationResult Simulate(const Model& model, const SimulationOptions& options);

/// Specific force seen by an accelerometer at block point b (B axes, m/s^2):
/// A^T (a_P - g), without the sensor's high-pass (applied on sampled data).
Eigen::Vector3d SpecificForce(const Kinematics& k, const Eigen::Matrix<double, 7, 1>& udot,
                              const Eigen::Vector3d& b, const Eigen::Vector3d& g);

}  // namespace sprung
