// Equations of motion M(q) du/dt = Q(q, u, t) - h(q, u) (model.md section 3),
// derived by projected Newton-Euler (Kane) for the three parts.
#pragma once

#include <Eigen/Core>
#include <Eigen/Cholesky>
#include <vector>

#include "sprung/force_element.h"
#include "sprung/kinematics.h"
#include "sprung/model.h"

namespace sprung {

using Matrix7d = Eigen::Matrix<double, 7, 7>;
using Vector7d = Eigen::Matrix<double, 7, 1>;

/// Per-run scratch space for evaluating the dynamics of one Model. Not shared
/// between threads; the Model it refers to is.
class DynamicsWorkspace {
 public:
  explicit DynamicsWorkspace(const Model& model);
  const Model& model() const { return model_; }

  /// Full right-hand side dy/dt of the state vector (state.h) at time t (s).
  void Rhs(double t, const double* y, double* ydot);

  /// Mass matrix M (7x7, SI) and velocity terms h (7) at a state.
  void MassMatrixAndBias(const Kinematics& k, Matrix7d& M, Vector7d& h) const;
  /// Generalised forces of all elements; also fills the element state
  /// derivatives into xdot_all (size NumStates() - 15) when non-null.
  void GeneralisedForces(const Kinematics& k, const double* y, ForceAccumulator& f,
                         double* xdot_elements) const;

  /// Kinetic energy 1/2 u^T M u of a state, J.
  double KineticEnergy(double t, const double* y);
  /// Potential energy of all elements (springs, gravity, ...), J.
  double PotentialEnergy(double t, const double* y);
  /// Linear momentum (S, kg m/s) and angular momentum about the system CG
  /// (S, kg m^2/s) of the three parts.
  void Momentum(double t, const double* y, Eigen::Vector3d& linear, Eigen::Vector3d& angular);
  /// Position of the system CG in S, m.
  Eigen::Vector3d SystemCg(double t, const double* y);

  /// Last kinematics and generalised accelerations du/dt computed by Rhs().
  const Kinematics& kinematics() const { return k_; }
  const Vector7d& accelerations() const { return udot_; }
  /// The generalised forces of the last Rhs(); with a free crank without the
  /// compiled gravity (detail::GravityOf), which the equations reduced to the
  /// system CG take as the CG's acceleration g directly (SolveFreeCrank).
  const ForceAccumulator& forces() const { return forces_; }

  /// Prescribed drive mode: torque on the crank relative to the block (N m)
  /// that the drive adds to the elements' torques (motor, gas, friction) to
  /// impose the prescribed motion, at the last Rhs(); 0 in free mode.
  double drive_torque() const { return drive_torque_; }

  /// Number of Rhs() calls so far.
  long rhs_count() const { return rhs_count_; }

  /// True when kinematics() and forces() are those of the state y (size
  /// NumStates()) at time t (s): the last Rhs() was evaluated at exactly this
  /// (t, y) and no other member has overwritten them since. An observer of
  /// the accepted steps of an FSAL integrator (dp5 evaluates f at each step's
  /// end) reuses them instead of recomputing (the response recorder).
  bool HoldsState(double t, const double* y) const;

 private:
  const Model& model_;
  // Built once per workspace (per run) from the model, for the hot loop: the
  // state-independent part of the rotational inertia about the block origin
  // (J_b, the crank rotor, the block's m_b (|c_b|^2 I - c_b c_b^T)), kg m^2,
  // and each element with its state offset and size.
  Eigen::Matrix3d inertia_const_;
  double inv_mass_;  // 1 / (m_b + m_c + m_r), 1/kg (PartMoments::m is the same sum)
  // The free-crank equations reduced to the system CG (dynamics.cpp,
  // SolveFreeCrank), with everything that depends on the model only folded
  // here. With delta_c = (ex, ey, 0) the crank CG's offset from its place at
  // ex = ey = 0 and delta_r = (s, 0, 0) the piston's, P_c, P_r those places,
  // c0 = (m_b c_b + m_c P_c + m_r P_r) / m, a = P_c - c0, b = P_r - c0,
  // kc = m_c (1 - m_c/m), kr = m_r (1 - m_r/m), kcr = m_c m_r / m, the
  // inertia about the system CG (4x4: the Schur complement of the mass
  // matrix' translational block) is
  //   Kww = K0 + m_c L(a, delta_c) + m_r L(b, delta_r) + kc G(delta_c)
  //         + kr G(delta_r) - kcr L(delta_c, delta_r),
  //   G(d) = |d|^2 I - d d^T, L(p, d) = 2 (p.d) I - p d^T - d p^T,
  // its crank coupling and pivot polynomials in ex, ey, s, ds of the same
  // kind; the coefficients below (kg, m; kg m^2 for K0, o_z0, q0).
  struct CgInertia {
    double mu_c = 0, mu_r = 0;          // m_c / m, m_r / m
    double m_c = 0, m_r = 0;            // kg
    double c0[3] = {};                  // m, B
    double a[3] = {}, b[3] = {};        // m, B
    double kc = 0, kr = 0, kcr = 0, kcr2 = 0;  // kg (kcr2 = 2 kcr)
    double kxx0 = 0, kxx_ey = 0;        // K_xx = kxx0 + ey (kxx_ey + kc ey)
    double kyy0 = 0, kyy_ex = 0, kyy_s = 0;
    double kzz_minus_yy = 0;            // K_zz - K_yy - (K_xx - kxx0), constant
    double kxy0 = 0, kxy_ey = 0, kxy_ex = 0, kxy_s = 0;
    double kxz0 = 0, kxz_ex = 0, kxz_s = 0;  // kxz_ex = -m_c a_z, also K_yz's ey coefficient
    double kyz0 = 0;
    double oy_ds = 0;                   // m_r b_z
    double oz0 = 0, oz_ex = 0, oz_ey = 0, oz_ds = 0;
    double q0 = 0;                      // I_cp + kc e^2, kg m^2
    double ip = 0;                      // I_cp, kg m^2
  };
  CgInertia cg_;
  // Writes du/dt to udot_ and to ydot_speeds (ydot + state::kV).
  void SolveFreeCrank(const Vector7d& Q, double* ydot_speeds);
  struct ElementSlot {
    const ForceElement* element;
    int offset;  // in the state vector
    int size;    // NumStates()
  };
  std::vector<ElementSlot> slots_;  // the elements not in spring_groups_
  // The linear springs (elements/linear_forces.h), grouped by their common
  // axis n, with the sums their total force and moment need (dynamics.cpp):
  // per spring b, alpha = k_a c0 + (k_a - k_l) n.b, dk = k_a - k_l, dc = c_a - c_l;
  // per group KL = sum k_l, CL = sum c_l, bk = sum k_l b, bc = sum c_l b,
  // P = sum k_l b b^T, Jc = sum c_l (|b|^2 I - b b^T) (row-major), and for the
  // axial factors sa0 = sum alpha, sdk = sum dk, sdc = sum dc, ab = sum alpha b,
  // Bk = sum dk b, Bc = sum dc b, Gk = sum dk b b^T, Gc = sum dc b b^T
  // (symmetric: xx, yy, zz, xy, xz, yz).
  struct SpringGroup {
    double n[3], KL, CL, bk[3], bc[3], P[9], Jc[9];
    double sa0, sdk, sdc, ab[3], Bk[3], Bc[3], Gk[6], Gc[6];
    int axis = -1;  // 0, 1, 2 when n is that coordinate axis (+1), else -1
    bool diagonal = false;  // Gk and Gc diagonal (their off-diagonal sums exactly 0)
  };
  std::vector<SpringGroup> spring_groups_;
  // Isotropic rotational stiffness (N m/rad) and damping (N m s/rad) of the
  // discharge tubes compiled with the linear springs (their translational
  // part is in spring_groups_): moment -k_r phi - c_r omega (B).
  double tube_k_rot_ = 0.0, tube_c_rot_ = 0.0;
  bool has_tube_rot_ = false;
  // A Kloss motor and the bearing friction, compiled (detail::KlossMotorOf,
  // detail::BearingFrictionOf): their crank torques without a virtual call.
  struct CompiledMotor {
    double t_on, t_off, inv_sync, t_b, s_b, torque_scale;
  };
  struct CompiledFriction {
    double c_v, t_c, inv_eps;
  };
  CompiledMotor motor_{};
  CompiledFriction friction_{};
  bool has_motor_ = false, has_friction_ = false;
  void AddLinearForces(const Kinematics& k, ForceAccumulator& f) const;
  // Gravity (detail::GravityOf), compiled: the weights from the parts' mass
  // moments S = sum m p and D = sum m dp/dtheta (B, kg m and kg m/rad; D_z = 0).
  bool has_gravity_ = false;
  Eigen::Vector3d gravity_ = Eigen::Vector3d::Zero();  // m/s^2, S
  Eigen::Vector3d weight_ = Eigen::Vector3d::Zero();   // (m_b + m_c + m_r) g, N, S
  void AddGravity(const Kinematics& k, double Sx, double Sy, double Sz, double Dx, double Dy,
                  ForceAccumulator& f) const;
  // GeneralisedForces without the compiled gravity.
  void ForcesWithoutGravity(const Kinematics& k, const double* y, ForceAccumulator& f,
                            double* xdot_elements) const;
  Kinematics k_;
  Matrix7d M_;
  Vector7d h_;
  Vector7d udot_;
  ForceAccumulator forces_;
  Eigen::LLT<Eigen::Matrix<double, 6, 6>> llt6_;
  double drive_torque_ = 0.0;
  long rhs_count_ = 0;
  // (t, y) of the last Rhs(), for HoldsState(): the parts of y that k_ does
  // not hold as they are (the quaternion before normalising, theta and Omega,
  // which a prescribed drive replaces, the elements' states);
  // holds_rhs_state_ is cleared by the members that overwrite k_ otherwise.
  double rhs_quat_theta_omega_[6] = {};
  std::vector<double> rhs_element_states_;
  double rhs_t_ = 0.0;
  bool holds_rhs_state_ = false;
};

/// Straightforward sum over the parts of m J^T J and J^T c (the derivation in
/// dynamics.cpp); kept as the reference the fast form is tested against.
void MassMatrixAndBiasReference(const Model& model, const Kinematics& k, Matrix7d& M,
                                Vector7d& h);

/// Acceleration (S, m/s^2) of block point b (B, m) given the state kinematics
/// and the generalised accelerations udot = (dv/dt, domega/dt, dOmega/dt).
Eigen::Vector3d PointAcceleration(const Kinematics& k, const Vector7d& udot,
                                  const Eigen::Vector3d& b);

}  // namespace sprung
