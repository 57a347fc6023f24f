// The rotation vector of a unit quaternion in plain scalars (engine-internal),
// inline for the right-hand side's compiled discharge tube
// (DynamicsWorkspace::ForcesWithoutGravity); QuaternionToRotationVector
// (kinematics.h) is the same function for every other caller.
#pragma once

#include <cmath>

namespace sprung::detail {

/// Rotation vector (axis * angle, |angle| <= pi, rad) of the unit quaternion
/// (qw, qx, qy, qz) into (px, py, pz).
inline void RotationVectorOfQuaternion(double qw, double qx, double qy, double qz, double& px,
                                       double& py, double& pz) {
  // Plain scalars: the Eigen quaternion copy and sign flip cost more than
  // the series below.
  const double sg = qw < 0 ? -1.0 : 1.0;  // shortest rotation
  const double w = sg * qw, vx = sg * qx, vy = sg * qy, vz = sg * qz;
  const double sn2 = vx * vx + vy * vy + vz * vz;
  double s;
  if (sn2 < 1e-24) {
    s = 2.0;  // |v| < 1e-12: first order, exact to O(angle^3)
  } else if (sn2 < 1e-4 * w * w) {
    // Small rotation (the suspension's mrad): angle / sn = 2 atan(x) / (x w)
    // with x = sn / w <= 0.01, atan(x) / x by its series in x^2 to x^8
    // (truncation < 1e-21): no atan2 call in the right-hand side of the
    // discharge tube, no square root (x^2 = |v|^2 / w^2), one division.
    const double inv_w = 1.0 / w;
    const double x2 = sn2 * (inv_w * inv_w);
    const double atan_x_over_x =
        1.0 + x2 * (-1.0 / 3.0 + x2 * (1.0 / 5.0 + x2 * (-1.0 / 7.0 + x2 * (1.0 / 9.0))));
    s = 2.0 * atan_x_over_x * inv_w;
  } else {
    const double sn = std::sqrt(sn2);
    s = 2.0 * std::atan2(sn, w) / sn;
  }
  px = vx * s;
  py = vy * s;
  pz = vz * s;
}

}  // namespace sprung::detail
