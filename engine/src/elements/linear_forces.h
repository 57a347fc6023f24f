// The model compiled for the hot loop (engine-internal): linear springs,
// isotropic discharge tubes, gravity, a Kloss motor and the bearing friction,
// evaluated together by
// DynamicsWorkspace from constants built once per workspace instead of
// through one virtual call each (their elements still give the outputs and
// the potential energy).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "sprung/force_element.h"

namespace sprung::detail {

/// A spring with linear axial and lateral laws (model.md section 4): block
/// point b (B, m), unit axis n (S), installed compression c0 (m); with
/// d = r + A b - b and dd = v + A (omega x b) (S), its force on the block is
///   F = (k_a (c0 - n.d) - c_a n.dd) n - k_l (d - (n.d) n) - c_l (dd - (n.dd) n),
/// reacting on the shell.
struct LinearSpring {
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  Eigen::Vector3d n = Eigen::Vector3d::UnitZ();
  double c0 = 0.0;                   ///< m
  double k_axial = 0.0, k_lateral = 0.0;  ///< N/m
  double c_axial = 0.0, c_lateral = 0.0;  ///< N s/m
};

/// When `element` (which has no states) is such a spring, appends it to
/// `springs` and returns true; the element's AddForces is then not called in
/// the right-hand side (its outputs and energy still are). Today: the springs
/// of spring.cpp with linear axial and lateral laws.
bool LinearSpringOf(const ForceElement& element, std::vector<LinearSpring>& springs);

/// When `element` is a discharge tube (discharge_tube.cpp) with isotropic
/// translational and rotational stiffness and damping, appends its
/// translational part to `springs` (a LinearSpring with k_axial = k_lateral,
/// c_axial = c_lateral: F = -k_t d - c_t dd at its port, reacting on the
/// shell), adds its rotational stiffness (N m/rad) and damping (N m s/rad) to
/// `k_rot` and `c_rot` (moment -k_r phi - c_r omega in B axes) and returns
/// true; its AddForces is then not called in the right-hand side.
bool LinearTubeOf(const ForceElement& element, std::vector<LinearSpring>& springs, double& k_rot,
                  double& c_rot);

/// When `element` is gravity (gravity.cpp), adds its acceleration g (S, m/s^2)
/// to `g` and returns true: instead of calling the element, the free-crank
/// right-hand side adds g to the system CG's acceleration (its moment about
/// the CG is zero), the prescribed-crank one the weights from the parts' mass
/// moments it has (m g, S x A^T g, D . A^T g).
bool GravityOf(const ForceElement& element, Eigen::Vector3d& g);

/// The motor (motor.cpp) with one Kloss curve and no start winding: torque on
/// the crank T = torque_scale 2 T_b s s_b / (s^2 + s_b^2), s = 1 - Omega
/// inv_sync, powered for t_on <= t < t_off (as the element computes it).
struct KlossMotorLaw {
  double t_on = 0.0, t_off = 0.0;  ///< s
  double inv_sync = 0.0;           ///< 1 / (speed_scale omega_sync), s/rad
  double t_b = 0.0, s_b = 0.0;     ///< breakdown torque N m, breakdown slip
  double torque_scale = 1.0;
};
/// When `element` is such a motor, fills `law` and returns true: the
/// right-hand side then computes its torque without calling the element.
bool KlossMotorOf(const ForceElement& element, KlossMotorLaw& law);

/// The bearing friction (friction.cpp): torque -(c_v Omega + T_c
/// tanh(Omega inv_eps)) on the crank.
struct BearingFrictionLaw {
  double c_v = 0.0;      ///< N m s/rad
  double t_c = 0.0;      ///< N m
  double inv_eps = 0.0;  ///< 1 / Omega_eps, s/rad
};
/// When `element` is the bearing friction, fills `law` and returns true.
bool BearingFrictionOf(const ForceElement& element, BearingFrictionLaw& law);

}  // namespace sprung::detail
