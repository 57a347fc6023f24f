// Force elements and effects: one physical element, one class.
//
// Every force element and every optional effect derives from ForceElement and
// overrides the private Do... hooks. The public entries are non-virtual: they
// check their arguments and call the hooks (as Drake's ForceElement does).
// Elements are immutable once built; per-run data lives in the state vector
// (the element's own states) and in the caller's workspace.
//
// Adding an effect = one .cpp file in engine/src/elements/ with the class and
// its factory, plus one registration line in engine/src/elements/registry.cpp.
// See docs/adding-an-effect.md.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "sprung/errors.h"
#include "sprung/kinematics.h"

namespace sprung {

class Model;
class CaseNode;

/// What an output channel means, so that generic responses can find it.
enum class OutputRole {
  kNone,
  kSpringForce,       ///< magnitude of a spring's total force, N
  kSpringStress,      ///< spring shear stress, Pa
  kStopperForce,      ///< contact force magnitude, N
  kStopperPenetration,///< m
  kCylinderPressure,  ///< Pa (absolute)
  kMotorTorque,       ///< N m
  kTubeForce,         ///< N
};

/// One output channel of an element: name (without unit), SI unit, role.
struct OutputInfo {
  std::string name;  ///< e.g. "spring1.force_axial"
  std::string unit;  ///< SI unit, e.g. "N"
  OutputRole role = OutputRole::kNone;
};

/// Generalised forces Q (7) accumulated by the elements, plus the force and
/// moment that the suspension transmits to the shell.
class ForceAccumulator {
 public:
  ForceAccumulator() { Reset(); }
  void Reset();

  // The additions below are per component: an Eigen packet addition of a
  // vector the caller has just built from scalars reads it back from the
  // stack as one 16-byte load over two 8-byte stores, a store-forwarding
  // stall of about a dozen cycles each (perf annotate, bench/README.md
  // seventh pass); per component the values stay in registers. Same sums.

  /// Force F (in S, N) acting on the block at block point b (B, m).
  /// `to_shell`: the reaction acts on the shell (springs, tube, stoppers).
  /// (Inline: called by every element in every right-hand side.)
  void AddForceAtBlockPoint(const Kinematics& k, const Eigen::Vector3d& b,
                            const Eigen::Vector3d& force_S, bool to_shell) {
    AddForceAtBlockOrigin(force_S, to_shell);
    AddBlockMomentInBlockAxes(b.cross(k.A.transpose() * force_S));
  }
  /// Force F (in S, N) acting at the block origin (b = 0): no moment about
  /// it, so the rotation to B and the zero cross product of
  /// AddForceAtBlockPoint are skipped (the linear springs' summed force).
  void AddForceAtBlockOrigin(const Eigen::Vector3d& force_S, bool to_shell) {
    AddForceAtBlockOrigin(force_S.x(), force_S.y(), force_S.z(), to_shell);
  }
  /// The same from its components (S, N): for a caller that has them in
  /// scalars (a Vector3d built from them would go through the stack).
  void AddForceAtBlockOrigin(double fx, double fy, double fz, bool to_shell) {
    Q_(0) += fx;
    Q_(1) += fy;
    Q_(2) += fz;
    if (to_shell) {
      suspension_force_(0) += fx;
      suspension_force_(1) += fy;
      suspension_force_(2) += fz;
    }
  }
  /// Force F (S, N) at a point p(theta) (B, m) that moves with the crank angle,
  /// with dp/dtheta (B, m/rad): contributes to block coordinates and to theta.
  void AddForceAtCrankPoint(const Kinematics& k, const Eigen::Vector3d& p,
                            const Eigen::Vector3d& dp_dtheta, const Eigen::Vector3d& force_S) {
    const Eigen::Vector3d f_B = k.A.transpose() * force_S;
    AddForceAtBlockOrigin(force_S, false);
    AddBlockMomentInBlockAxes(p.cross(f_B));
    Q_(6) += dp_dtheta.dot(f_B);
  }
  /// Moment M (in S, N m) acting on the block.
  void AddBlockMoment(const Kinematics& k, const Eigen::Vector3d& moment_S, bool /*to_shell*/) {
    AddBlockMomentInBlockAxes(k.A.transpose() * moment_S);
  }
  /// Moment M (in B axes, N m) acting on the block: AddBlockMoment without
  /// the rotation, for an element that has its moment in block axes.
  void AddBlockMomentInBlockAxes(const Eigen::Vector3d& moment_B) {
    AddBlockMomentInBlockAxes(moment_B.x(), moment_B.y(), moment_B.z());
  }
  /// The same from its components (B, N m).
  void AddBlockMomentInBlockAxes(double mx, double my, double mz) {
    Q_(3) += mx;
    Q_(4) += my;
    Q_(5) += mz;
  }
  /// Internal torque on the crank relative to the block (motor, gas, friction), N m.
  void AddCrankTorque(double torque) { Q_(6) += torque; }

  const Eigen::Matrix<double, 7, 1>& Q() const { return Q_; }
  /// Force the suspension exerts on the block, summed (S, N); the shell gets the opposite.
  const Eigen::Vector3d& SuspensionForce() const { return suspension_force_; }

 private:
  Eigen::Matrix<double, 7, 1> Q_;
  Eigen::Vector3d suspension_force_;
};

/// Everything an element may read during an evaluation.
struct ElementContext {
  const Model& model;
  const Kinematics& k;
};

class ForceElement {
 public:
  virtual ~ForceElement() = default;
  ForceElement(const ForceElement&) = delete;
  ForceElement& operator=(const ForceElement&) = delete;

  /// Instance name from the case ("spring1", "discharge_tube", "motor").
  const std::string& name() const { return name_; }
  /// Registered type name ("spring", "stopper", "gas.map"...).
  const std::string& type() const { return type_; }

  /// Number of states this element adds to the state vector (>= 0).
  int NumStates() const { return num_states_; }

  /// Initial values of this element's states (size NumStates()).
  void InitialStates(const Model& model, std::span<double> x0) const;

  /// Adds the element's generalised forces for the state `ctx.k`, given its
  /// own states `x` (size NumStates()); writes their time derivatives to
  /// `xdot` (size NumStates(); may be empty when NumStates() == 0).
  /// (Inline: the hot loop of every right-hand side calls it once per element.)
  void AddForces(const ElementContext& ctx, std::span<const double> x, ForceAccumulator& f,
                 std::span<double> xdot) const {
    SPRUNG_ASSERT(static_cast<int>(x.size()) == num_states_);
    SPRUNG_ASSERT(xdot.empty() || static_cast<int>(xdot.size()) == num_states_);
    DoAddForces(ctx, x, f, xdot);
  }

  /// True when the element's states relax fast (stiff: the thermo cylinder's
  /// gas behind an open valve) and their derivatives depend on the kinematics
  /// and these states only: the IMEX integrator ("imex") treats them implicitly.
  bool HasStiffStates() const { return DoHasStiffStates(); }

  /// Output channels, in the order Outputs() writes them.
  const std::vector<OutputInfo>& OutputChannels() const { return *outputs_; }
  /// Evaluates the output channels (SI) for a state; `out` has OutputChannels().size().
  void Outputs(const ElementContext& ctx, std::span<const double> x, std::span<double> out) const;

  /// Potential energy stored in the element, J (0 for non-conservative ones).
  /// Used by the energy verification.
  double PotentialEnergy(const ElementContext& ctx, std::span<const double> x) const;

  /// Times (s) at which the element's forces are discontinuous in time
  /// (motor switch on/off): the integrator restarts there.
  std::vector<double> DiscontinuityTimes() const { return DoDiscontinuityTimes(); }

  /// Crank angles (rad, in [-pi, pi), repeating every revolution) at which the
  /// element's forces have a corner in theta: a jump in slope, such as the
  /// valve corners of a linearly interpolated pressure map. The dp5 integrator
  /// ends its steps there (soft breakpoints in the state, ModelOde::LimitStep):
  /// a step across a corner gets a low-order error estimate and is rejected
  /// several times. Optional; default none.
  std::vector<double> CrankAngleKinks() const { return DoCrankAngleKinks(); }

  /// Short human description with its parameters (units), for reports.
  std::string Describe() const { return DoDescribe(); }

 protected:
  ForceElement(std::string type, std::string name, int num_states = 0);
  /// The identity of an element made from `element` with other parameters
  /// that change neither its states nor its output channels (a DoE run's
  /// patched copy, engine/src/elements/element_patch.h): the same type,
  /// name and number of states, and the output channels of `element`
  /// shared with it, not declared again (the copy calls no DeclareOutput).
  struct SameIdentityAs {
    const ForceElement& element;
  };
  explicit ForceElement(SameIdentityAs of);
  /// Declares an output channel (call from the constructor).
  void DeclareOutput(std::string name, std::string unit, OutputRole role = OutputRole::kNone);

 private:
  virtual void DoInitialStates(const Model& model, std::span<double> x0) const;
  virtual void DoAddForces(const ElementContext& ctx, std::span<const double> x,
                           ForceAccumulator& f, std::span<double> xdot) const = 0;
  virtual void DoOutputs(const ElementContext& ctx, std::span<const double> x,
                         std::span<double> out) const;
  virtual double DoPotentialEnergy(const ElementContext& ctx, std::span<const double> x) const;
  virtual std::vector<double> DoDiscontinuityTimes() const { return {}; }
  virtual std::vector<double> DoCrankAngleKinks() const { return {}; }
  virtual bool DoHasStiffStates() const { return false; }
  virtual std::string DoDescribe() const { return type_ + " '" + name_ + "'"; }

  std::string type_;
  std::string name_;
  int num_states_ = 0;
  // Never null; shared by the copies made with SameIdentityAs (filled by
  // DeclareOutput in the constructor of the one that declared them).
  std::shared_ptr<std::vector<OutputInfo>> outputs_;
};

/// Builds an element from its case-file table. `node` is the table; `model`
/// gives access to the already-parsed parts (and the case folder through node).
/// `index` is the position within an array of tables ([[spring]]), 0-based.
struct ElementBuildContext;
using ElementFactory = std::unique_ptr<ForceElement> (*)(const CaseNode& node, int index,
                                                         const ElementBuildContext& ctx);

/// Registry of element types by case-file section name.
class ElementRegistry {
 public:
  struct Entry {
    std::string section;      ///< case-file table name, e.g. "spring", "effect.block_damping"
    std::string description;  ///< one line for `sprung effects` and the docs
    ElementFactory factory;
  };
  /// The built-in registry (all elements of engine/src/elements/).
  static const ElementRegistry& Builtin();
  void Register(Entry e);
  const Entry* Find(std::string_view section) const;
  const std::vector<Entry>& entries() const { return entries_; }

 private:
  std::vector<Entry> entries_;
};

}  // namespace sprung
