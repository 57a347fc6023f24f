// Static equilibrium and modal analysis of the suspension (crank locked).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "sprung/model.h"

namespace sprung {

using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

/// The static equilibrium under gravity with the crank at theta0, all speeds
/// zero, pressures equalised (model.md section 7).
struct Equilibrium {
  bool ok = false;
  std::string message;            ///< why it failed (empty when ok)
  std::vector<double> y;          ///< full state vector at equilibrium
  Eigen::Vector3d r = Eigen::Vector3d::Zero();    ///< block origin in S, m
  Eigen::Vector3d phi = Eigen::Vector3d::Zero();  ///< rotation vector of the block, rad
  Eigen::Vector3d cg_displacement = Eigen::Vector3d::Zero();  ///< of the system CG, m (sag = -z)
  double residual = 0.0;          ///< max |Q_block| at the solution, N or N m
  int iterations = 0;
};

/// Solves Q_block(r, phi) = 0 by damped Newton with a finite-difference
/// Jacobian, from the reference configuration. Never throws for
/// non-convergence: see Equilibrium::ok and message.
Equilibrium SolveEquilibrium(const Model& model);

/// One suspension mode of the linearised system (crank locked).
struct Mode {
  double frequency_hz = 0.0;     ///< undamped natural frequency, Hz
  double damping_ratio = 0.0;    ///< from the damped eigenvalue, 1
  Vector6d shape = Vector6d::Zero();  ///< (x, y, z [m], roll, pitch, yaw [rad]) about B origin, max |entry| = 1
  std::array<double, 6> energy_share{};  ///< kinetic-energy share of x, y, z, roll, pitch, yaw
  std::string label;             ///< dominant motion, e.g. "vertical z", "yaw"
};

struct ModalResult {
  bool ok = false;
  std::string message;
  std::vector<Mode> modes;       ///< sorted by frequency (6 of them)
  Matrix6d M, K, C;              ///< mass, stiffness, damping about equilibrium (SI)
};

/// Linearises about `eq` with the crank locked at theta0 and solves the
/// eigenproblems K x = w^2 M x and the damped one. Coordinates: block origin
/// translation (S) and small body-fixed rotations.
ModalResult ModalAnalysis(const Model& model, const Equilibrium& eq);

/// Names of the six modal coordinates.
const std::array<const char*, 6>& ModalCoordinateNames();

}  // namespace sprung
