// The model compiled for the hot loop (engine-internal): linear springs,
// evaluated together by DynamicsWorkspace from constants built once per
// workspace instead of through one virtual call each.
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

}  // namespace sprung::detail
