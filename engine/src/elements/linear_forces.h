// The model compiled for the hot loop (engine-internal): linear springs,
// isotropic discharge tubes and gravity, evaluated together by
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
/// to `g` and returns true: the right-hand side adds the weights from the
/// parts' mass moments it already has (m g, S x A^T g, D . A^T g) instead of
/// calling the element.
bool GravityOf(const ForceElement& element, Eigen::Vector3d& g);

}  // namespace sprung::detail
