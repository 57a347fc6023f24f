// Kinematic quantities of one state, computed once per right-hand side and
// handed (read-only) to every force element.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sprung/slider_crank.h"

namespace sprung {

class Model;

/// Position-level and velocity-level quantities of the three parts.
/// Frames: S shell (inertial), B block. Units SI.
struct Kinematics {
  double t = 0.0;             ///< time, s
  Eigen::Vector3d r;          ///< block origin in S, m
  Eigen::Quaterniond q;       ///< normalised orientation (B to S)
  Eigen::Matrix3d A;          ///< rotation matrix B to S
  double theta = 0.0;         ///< crank angle relative to block, rad
  Eigen::Vector3d v;          ///< block origin velocity in S, m/s
  Eigen::Vector3d omega;      ///< block angular velocity in B, rad/s
  double Omega = 0.0;         ///< crank speed relative to block, rad/s
  SliderCrankState sc;        ///< piston position s and derivatives
  // Part centres of gravity in B and their derivatives with respect to theta.
  Eigen::Vector3d p_crank, dp_crank, ddp_crank;    ///< m, m/rad, m/rad^2
  Eigen::Vector3d p_piston, dp_piston, ddp_piston; ///< m, m/rad, m/rad^2

  /// Position in S of a block point b (B coordinates), m.
  Eigen::Vector3d PointPosition(const Eigen::Vector3d& b) const { return r + A * b; }
  /// Displacement in S of a block point from its reference position: r + A b - b, m.
  Eigen::Vector3d PointDisplacement(const Eigen::Vector3d& b) const { return r + A * b - b; }
  /// Velocity in S of a block point, m/s.
  Eigen::Vector3d PointVelocity(const Eigen::Vector3d& b) const {
    return v + A * omega.cross(b);
  }
  /// Block angular velocity in S, rad/s.
  Eigen::Vector3d OmegaInShell() const { return A * omega; }
  /// Rotation vector phi of A (axis times angle, in S = in B), rad.
  Eigen::Vector3d RotationVector() const;
};

/// Fills `k` from the mechanical part of a state vector `y` (see state.h).
void ComputeKinematics(const Model& model, double t, const double* y, Kinematics& k);

/// Rotation vector (axis * angle, |angle| <= pi) of a unit quaternion, rad.
Eigen::Vector3d QuaternionToRotationVector(const Eigen::Quaterniond& q);
/// Unit quaternion of a rotation vector, rad.
Eigen::Quaterniond RotationVectorToQuaternion(const Eigen::Vector3d& phi);

}  // namespace sprung
