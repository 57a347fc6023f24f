// The immutable model of one case: parts, force elements, settings.
//
// A Model is built once (from a case file, see case_loader.h) and then shared
// read-only, e.g. by every thread of a sweep (std::shared_ptr<const Model>).
// Everything that changes during a run lives in the state vector and in the
// run's own workspace (dynamics.h), never in the Model.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "sprung/force_element.h"
#include "sprung/prescribed_drive.h"
#include "sprung/slider_crank.h"

namespace sprung {

/// Block assembly (block, stator, head, valve plate, muffler).
struct BlockPart {
  double mass = 0.0;                               ///< m_b, kg
  Eigen::Vector3d cg = Eigen::Vector3d::Zero();    ///< c_b in B, m
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();  ///< J_b about its CG, B axes, kg m^2
};

/// Crank assembly (crankshaft, rotor, counterweights, rotating share of the rod).
struct CrankPart {
  Eigen::Vector3d axis_point = Eigen::Vector3d::Zero();  ///< a, on the crank axis (B), m
  double mass = 0.0;                ///< m_c, kg
  double cg_height = 0.0;           ///< z_c along the crank axis from a, m
  double unbalance = 0.0;           ///< u_c, kg m (0 = balanced)
  double unbalance_angle = 0.0;     ///< beta_c from the crank pin, rad (pi = counterweight side)
  double inertia_transverse = 0.0;  ///< I_ct about its CG, kg m^2
  double inertia_polar = 0.0;       ///< I_cp about the crank axis, kg m^2
};

/// The three parts and the slider-crank linking them.
struct Parts {
  BlockPart block;
  CrankPart crank;
  SliderCrankGeometry slider_crank;
  double reciprocating_mass = 0.0;  ///< m_r, kg (point mass at the piston pin)
};

/// Run settings of the case.
struct SimulationSettings {
  double t_end = 1.6;       ///< end of the simulated event, s
  double theta0 = -3.14159265358979323846;  ///< initial crank angle, rad (BDC = -pi)
  double t_on = 0.0;        ///< motor switch-on time, s (from the [motor] table)
  double t_off = 1.0;       ///< motor switch-off time, s (the stop event)
  Eigen::Vector3d gravity = Eigen::Vector3d(0, 0, -9.81);  ///< m/s^2 (zero when switched off)
};

/// A named block point whose motion is reported.
struct NamedPoint {
  std::string name;
  Eigen::Vector3d b = Eigen::Vector3d::Zero();  ///< B coordinates, m
};

/// Which responses to compute and over which windows.
struct ResponseSettings {
  std::vector<NamedPoint> points;  ///< listed block points (the sensor point is added)
  double start_window = 0.5;       ///< start window [t_on, t_on + start_window], s
  double steady_window = 0.2;      ///< steady window [t_off - steady_window, t_off], s
  double output_rate = 5000.0;     ///< time-series sample rate of `simulate`, Hz
};

/// The accelerometer on the block (model.md section 9).
struct SensorSettings {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  ///< B, m
  double highpass_hz = 0.5;       ///< first-order AC-coupling corner, Hz
  /// Mounting error of the sensor axes: rotation vector (B, rad) from the
  /// block axes to the sensor's; the sensor reads R(orientation)^T times the
  /// specific force in B. Applied by the virtual bench (validate/fit.h).
  Eigen::Vector3d orientation = Eigen::Vector3d::Zero();
  double sample_rate_hz = 5000.0; ///< Hz
};

/// What an element factory may read while the model is being built.
struct ElementBuildContext {
  const Parts& parts;
  const SimulationSettings& simulation;
  const CaseNode& root;  ///< the whole case (for shared defaults such as [spring_law])
};

class Model {
 public:
  Model(std::string name, std::filesystem::path source, Parts parts, SimulationSettings sim,
        ResponseSettings responses, SensorSettings sensor,
        std::vector<std::unique_ptr<ForceElement>> elements,
        std::shared_ptr<const PrescribedDrive> drive = nullptr);
  /// Same with elements that may be shared with other models (elements are
  /// immutable: a DoE run's model shares those no factor changes with the
  /// study's base model, ModelTemplate in case_loader.h).
  Model(std::string name, std::filesystem::path source, Parts parts, SimulationSettings sim,
        ResponseSettings responses, SensorSettings sensor,
        std::vector<std::shared_ptr<const ForceElement>> elements,
        std::shared_ptr<const PrescribedDrive> drive = nullptr);

  /// This model with other elements (a DoE run's: ModelTemplate in
  /// case_loader.h), sharing its parts, settings and case path without
  /// copying them element by element (the path's components are not copied).
  std::shared_ptr<const Model> WithElements(std::vector<std::shared_ptr<const ForceElement>> elements) const;

  const std::string& name() const { return name_; }
  /// Case file the model was built from (empty if built in code).
  const std::filesystem::path& source() const { return *source_; }
  const Parts& parts() const { return parts_; }
  /// The crank CG's offset from the crank axis at theta = 0, e (cos beta,
  /// sin beta) with e = unbalance / mass (0 for a massless crank), m; derived
  /// from parts().crank when the model is built.
  double crank_cg_cos_m() const { return crank_cg_cos_m_; }
  double crank_cg_sin_m() const { return crank_cg_sin_m_; }
  const SimulationSettings& simulation() const { return simulation_; }
  const ResponseSettings& responses() const { return responses_; }
  const SensorSettings& sensor() const { return sensor_; }

  const std::vector<std::shared_ptr<const ForceElement>>& elements() const { return elements_; }
  /// The prescribed drive as shared (nullptr when the crank is free).
  const std::shared_ptr<const PrescribedDrive>& shared_drive() const { return drive_; }
  /// The prescribed crank motion ([drive] mode = "prescribed"), or nullptr
  /// when the crank is free (driven by the motor and the other torques).
  const PrescribedDrive* drive() const { return drive_.get(); }
  /// First element of a registered type, or nullptr.
  const ForceElement* FindElementByType(std::string_view type) const;
  /// Element with this instance name, or nullptr.
  const ForceElement* FindElement(std::string_view name) const;

  /// Size of the state vector: 15 mechanical + the elements' states.
  int NumStates() const { return num_states_; }
  /// Offset of element i's states in the state vector.
  int StateOffset(std::size_t i) const { return state_offsets_[i]; }

  /// Total mass m_b + m_c + m_r, kg.
  double TotalMass() const;
  /// Sorted times in (0, t_end) where some element (or the prescribed drive's
  /// held ends) is discontinuous in time, s.
  std::vector<double> DiscontinuityTimes() const;
  /// Sorted crank angles in [-pi, pi) (rad, every revolution) where some
  /// element's forces have a corner in theta (ForceElement::CrankAngleKinks).
  std::vector<double> CrankAngleKinks() const;

 private:
  std::string name_;
  std::shared_ptr<const std::filesystem::path> source_;  // never null; shared by WithElements
  Parts parts_;
  SimulationSettings simulation_;
  ResponseSettings responses_;
  SensorSettings sensor_;
  std::vector<std::shared_ptr<const ForceElement>> elements_;
  std::shared_ptr<const PrescribedDrive> drive_;
  std::vector<int> state_offsets_;
  int num_states_ = 0;
  double crank_cg_cos_m_ = 0.0, crank_cg_sin_m_ = 0.0;
};

}  // namespace sprung
