// Projected Newton-Euler (Kane) form of the equations of motion.
//
// Generalised speeds u = (v [S], omega [B], Omega). For a part k with CG at
// p_k(theta) in B, its CG velocity in B components is
//   A^T v_k = J_k u,   J_k = [A^T, -[p_k]x, dp_k/dtheta]
// and its acceleration A^T a_k = J_k du/dt + c_k with
//   c_k = omega x (omega x p_k) + 2 Omega omega x dp_k + Omega^2 ddp_k.
// Angular velocities (B): block omega, crank omega + Omega e_z, piston none.
// The crank inertia diag(I_ct, I_ct, I_cp) is axisymmetric about z_B, so it
// is constant in B axes and Euler's equation may be written in B:
//   I_c (domega/dt + dOmega/dt e_z) + omega x (I_c (omega + Omega e_z)).
// Then M = sum m_k J_k^T J_k + J_wk^T I_k J_wk and
//      h = sum m_k J_k^T c_k + J_wk^T (omega x I_k omega_k).
#include "sprung/dynamics.h"

#include <cmath>

#include "sprung/errors.h"
#include "sprung/state.h"

namespace sprung {

namespace {

Eigen::Matrix3d Skew(const Eigen::Vector3d& p) {
  Eigen::Matrix3d s;
  s << 0, -p.z(), p.y(), p.z(), 0, -p.x(), -p.y(), p.x(), 0;
  return s;
}

// Adds a point mass m at p(theta) (B) to M and h.
void AddPointMass(const Kinematics& k, double m, const Eigen::Vector3d& p,
                  const Eigen::Vector3d& dp, const Eigen::Vector3d& ddp, Matrix7d& M,
                  Vector7d& h) {
  if (m == 0.0) return;
  Eigen::Matrix<double, 3, 7> J;
  J.block<3, 3>(0, 0) = k.A.transpose();
  J.block<3, 3>(0, 3) = -Skew(p);
  J.col(6) = dp;
  const Eigen::Vector3d& w = k.omega;
  const Eigen::Vector3d c = w.cross(w.cross(p)) + 2.0 * k.Omega * w.cross(dp) +
                            k.Omega * k.Omega * ddp;
  M.noalias() += m * J.transpose() * J;
  h.noalias() += m * J.transpose() * c;
}

}  // namespace

Eigen::Vector3d PointAcceleration(const Kinematics& k, const Vector7d& udot,
                                  const Eigen::Vector3d& b) {
  const Eigen::Vector3d dw = udot.segment<3>(3);
  const Eigen::Vector3d& w = k.omega;
  return udot.head<3>() + k.A * (dw.cross(b) + w.cross(w.cross(b)));
}

DynamicsWorkspace::DynamicsWorkspace(const Model& model) : model_(model) {
  const Parts& parts = model.parts();
  const Eigen::Vector3d& pb = parts.block.cg;
  inertia_const_ = parts.block.inertia;
  inertia_const_.diagonal() += Eigen::Vector3d(parts.crank.inertia_transverse,
                                               parts.crank.inertia_transverse,
                                               parts.crank.inertia_polar);
  inertia_const_.noalias() -= parts.block.mass * pb * pb.transpose();
  inertia_const_.diagonal().array() += parts.block.mass * pb.squaredNorm();
  const auto& elements = model.elements();
  for (std::size_t i = 0; i < elements.size(); ++i)
    slots_.push_back({elements[i].get(), model.StateOffset(i), elements[i]->NumStates()});
}

namespace {

// Mass moments and velocity terms of the three parts at a state, all in B
// axes; M and h (or the reduced system Rhs solves) are assembled from them:
// M_vv = m I, M_vw = -A [S]x, M_vO = A D, M_ww = Jw, M_wO = mwO, M_OO = M66,
// h = (A c, h_w, h_O).
struct PartMoments {
  double m = 0.0;       // m_b + m_c + m_r, kg
  Eigen::Vector3d S;    // sum m p, kg m
  Eigen::Vector3d D;    // sum m dp/dtheta, kg m/rad
  Eigen::Matrix3d Jw;   // sum m (|p|^2 I - p p^T) + J_b + crank rotor, kg m^2
  Eigen::Vector3d mwO;  // sum m p x dp + I_cp e_z, kg m^2
  double M66 = 0.0;     // sum m |dp|^2 + I_cp, kg m^2
  Eigen::Vector3d c;    // sum m c_k, N
  Eigen::Vector3d h_w;  // sum m p x c + gyroscopic, N m
  double h_O = 0.0;     // sum m dp.c + gyroscopic z, N m
};

void ComputeMoments(const Parts& parts, const Eigen::Matrix3d& inertia_const, const Kinematics& k,
                    PartMoments& pm) {
  // The derivation is MassMatrixAndBiasReference's (sum of m J^T J and
  // J^T c), regrouped by the parts' mass moments.
  const double mb = parts.block.mass, mc = parts.crank.mass, mr = parts.reciprocating_mass;
  const Eigen::Vector3d& pb = parts.block.cg;
  const Eigen::Vector3d& pc = k.p_crank;
  const Eigen::Vector3d& pr = k.p_piston;
  const Eigen::Vector3d& w = k.omega;
  const double W = k.Omega;
  const double Ip = parts.crank.inertia_polar;
  const Eigen::Vector3d mdc = mc * k.dp_crank, mdr = mr * k.dp_piston;  // kg m/rad
  pm.m = mb + mc + mr;
  pm.S = mb * pb + mc * pc + mr * pr;
  pm.D = mdc + mdr;

  Eigen::Matrix3d& Jw = pm.Jw;
  Jw = inertia_const;  // J_b, the rotor and the block's second moment
  auto add_second_moment = [&](double m, const Eigen::Vector3d& p) {
    const double pp = p.squaredNorm();
    Jw.noalias() -= m * p * p.transpose();
    Jw(0, 0) += m * pp;
    Jw(1, 1) += m * pp;
    Jw(2, 2) += m * pp;
  };
  add_second_moment(mc, pc);
  add_second_moment(mr, pr);
  pm.mwO = pc.cross(mdc) + pr.cross(mdr);
  pm.mwO.z() += Ip;
  pm.M66 = mdc.dot(k.dp_crank) + mdr.dot(k.dp_piston) + Ip;

  // Velocity terms, c_k = w x (w x p_k) + 2 W w x dp_k + W^2 ddp_k, summed by
  // the identities that make them linear in the moments above (instead of
  // per part; about a fifth of a right-hand side before, bench/README.md):
  //   sum m c_k = w x (w x S) + 2 W w x D + W^2 sum m ddp_k;
  //   sum m p x (w x (w x p)) + w x (J_b w) + w x (I_c w) = w x (Jw w) (Jacobi),
  //   the crank's gyroscopic w x (I_c (w + W e_z)) adds W I_p w x e_z, no z part;
  //   p x (w x dp) = w (p.dp) - dp (p.w);  dp.(w x dp) = 0;
  //   dp.(w x (w x p)) = (dp.w)(w.p) - (dp.p)|w|^2.
  const Eigen::Vector3d mddc = mc * k.ddp_crank, mddr = mr * k.ddp_piston;
  pm.c = w.cross(w.cross(pm.S)) + 2.0 * W * w.cross(pm.D) + W * W * (mddc + mddr);
  const double pc_w = pc.dot(w), pr_w = pr.dot(w), ww = w.squaredNorm();
  const Eigen::Vector3d p_x_wdp =
      w * (pc.dot(mdc) + pr.dot(mdr)) - mdc * pc_w - mdr * pr_w;  // sum m p x (w x dp)
  pm.h_w = w.cross(Jw * w) + 2.0 * W * p_x_wdp + W * W * (pc.cross(mddc) + pr.cross(mddr)) +
           Eigen::Vector3d(W * Ip * w.y(), -W * Ip * w.x(), 0.0);
  pm.h_O = mdc.dot(w) * pc_w + mdr.dot(w) * pr_w - (mdc.dot(pc) + mdr.dot(pr)) * ww +
           W * W * (mdc.dot(k.ddp_crank) + mdr.dot(k.ddp_piston));
}

}  // namespace

void DynamicsWorkspace::MassMatrixAndBias(const Kinematics& k, Matrix7d& M, Vector7d& h) const {
  // Same result as MassMatrixAndBiasReference, from the parts' mass moments.
  PartMoments pm;
  ComputeMoments(model_.parts(), inertia_const_, k, pm);
  M.topLeftCorner<3, 3>() = pm.m * Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d AS = -k.A * Skew(pm.S);
  M.block<3, 3>(0, 3) = AS;
  M.block<3, 3>(3, 0) = AS.transpose();
  const Eigen::Vector3d AD = k.A * pm.D;
  M.block<3, 1>(0, 6) = AD;
  M.block<1, 3>(6, 0) = AD.transpose();
  M.block<3, 3>(3, 3) = pm.Jw;
  M.block<3, 1>(3, 6) = pm.mwO;
  M.block<1, 3>(6, 3) = pm.mwO.transpose();
  M(6, 6) = pm.M66;
  h.head<3>() = k.A * pm.c;
  h.segment<3>(3) = pm.h_w;
  h(6) = pm.h_O;
}

void MassMatrixAndBiasReference(const Model& model, const Kinematics& k, Matrix7d& M,
                                 Vector7d& h) {
  const Parts& parts = model.parts();
  M.setZero();
  h.setZero();
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  // Translational parts.
  AddPointMass(k, parts.block.mass, parts.block.cg, zero, zero, M, h);
  AddPointMass(k, parts.crank.mass, k.p_crank, k.dp_crank, k.ddp_crank, M, h);
  AddPointMass(k, parts.reciprocating_mass, k.p_piston, k.dp_piston, k.ddp_piston, M, h);
  // Block rotation.
  const Eigen::Vector3d& w = k.omega;
  const Eigen::Matrix3d& Jb = parts.block.inertia;
  M.block<3, 3>(3, 3) += Jb;
  h.segment<3>(3) += w.cross(Jb * w);
  // Crank rotation (axisymmetric, constant in B).
  const double It = parts.crank.inertia_transverse, Ip = parts.crank.inertia_polar;
  const Eigen::Vector3d Ic_diag(It, It, Ip);
  M(3, 3) += It;
  M(4, 4) += It;
  M(5, 5) += Ip;
  M(5, 6) += Ip;
  M(6, 5) += Ip;
  M(6, 6) += Ip;
  const Eigen::Vector3d wc(w.x(), w.y(), w.z() + k.Omega);
  const Eigen::Vector3d gyro = w.cross(Ic_diag.cwiseProduct(wc));
  h.segment<3>(3) += gyro;
  h(6) += gyro.z();
}

void DynamicsWorkspace::GeneralisedForces(const Kinematics& k, const double* y,
                                          ForceAccumulator& f, double* xdot_elements) const {
  f.Reset();
  const ElementContext ctx{model_, k};
  for (const ElementSlot& s : slots_) {
    std::span<const double> x(y + s.offset, static_cast<std::size_t>(s.size));
    std::span<double> xdot;
    if (xdot_elements != nullptr && s.size > 0)
      xdot = std::span<double>(xdot_elements + (s.offset - state::kNumMechanical),
                               static_cast<std::size_t>(s.size));
    s.element->AddForces(ctx, x, f, xdot);
  }
}

void DynamicsWorkspace::Rhs(double t, const double* y, double* ydot) {
  using namespace state;
  ++rhs_count_;
  ComputeKinematics(model_, t, y, k_);
  const int n_extra = model_.NumStates() - kNumMechanical;
  GeneralisedForces(k_, y, forces_, n_extra > 0 ? ydot + kNumMechanical : nullptr);
  const Vector7d& Q = forces_.Q();
  if (const PrescribedDrive* drive = model_.drive()) {
    // Prescribed crank: dOmega/dt = alpha(t) is given, the crank equation is
    // dropped and the block's six equations are solved with the coupling
    // M_b,theta alpha moved to the right-hand side:
    //   M_bb du_b/dt = Q_b - h_b - M_b,theta alpha.
    MassMatrixAndBias(k_, M_, h_);
    const double alpha = drive->Eval(t).alpha;
    const Eigen::Matrix<double, 6, 1> rhs = Q.head<6>() - h_.head<6>() - M_.block<6, 1>(0, 6) * alpha;
    llt6_.compute(M_.topLeftCorner<6, 6>());
    SPRUNG_ASSERT(llt6_.info() == Eigen::Success);
    udot_.head<6>() = llt6_.solve(rhs);
    udot_(6) = alpha;
    // The torque the drive must add on the crank (relative to the block) to
    // the elements' torques for this motion: the dropped crank equation's residual.
    drive_torque_ = M_.row(6).dot(udot_) + h_(6) - Q(6);
  } else {
    // M u' = Q - h with M = [m I, A B'; B'^T A^T, C], B' = [-[S]x, D] (B axes):
    // eliminate dv/dt first. The Schur complement C - B'^T B' / m (the
    // inertia about the system CG, with the crank terms) is SPD 4x4 and needs
    // no rotation: [ Jw - (|S|^2 I - S S^T)/m, mwO - S x D/m; ., M66 - |D|^2/m ].
    // This replaced forming M and a 7x7 Cholesky, about a third of the
    // right-hand side before (bench_engine, bench/README.md).
    PartMoments pm;
    ComputeMoments(model_.parts(), inertia_const_, k_, pm);
    const double inv_m = 1.0 / pm.m;
    const Eigen::Vector3d& S = pm.S;
    const Eigen::Vector3d& D = pm.D;
    const Eigen::Vector3d r1 = k_.A.transpose() * Q.head<3>() - pm.c;  // B axes
    Eigen::Matrix4d schur;
    schur.topLeftCorner<3, 3>() = pm.Jw + inv_m * (S * S.transpose());
    const double ss = inv_m * S.squaredNorm();
    schur(0, 0) -= ss;
    schur(1, 1) -= ss;
    schur(2, 2) -= ss;
    const Eigen::Vector3d swo = pm.mwO - inv_m * S.cross(D);
    schur.block<3, 1>(0, 3) = swo;
    schur.block<1, 3>(3, 0) = swo.transpose();
    schur(3, 3) = pm.M66 - inv_m * D.squaredNorm();
    Eigen::Vector4d b2;
    b2.head<3>() = Q.segment<3>(3) - pm.h_w - inv_m * S.cross(r1);
    b2(3) = Q(6) - pm.h_O - inv_m * D.dot(r1);
    // Then the crank row (a scalar pivot, M66 - |D|^2/m > 0) and the 3x3
    // block by Eigen's closed-form inverse: cheaper than Eigen's LLT on 4x4,
    // whose generic loops cost more than the arithmetic (callgrind, bench/README.md).
    const double q = schur(3, 3);
    const Eigen::Matrix3d J3 = schur.topLeftCorner<3, 3>() - (swo * swo.transpose()) / q;
    const Eigen::Vector3d xw = J3.inverse() * (b2.head<3>() - swo * (b2(3) / q));
    const double xO = (b2(3) - swo.dot(xw)) / q;
    udot_.segment<3>(3) = xw;
    udot_(6) = xO;
    udot_.head<3>() = k_.A * (inv_m * (r1 - (xw.cross(S) + D * xO)));
  }

  // Kinematic equations.
  ydot[kR] = y[kV];
  ydot[kR + 1] = y[kV + 1];
  ydot[kR + 2] = y[kV + 2];
  // dq/dt = 1/2 q (x) (0, omega), omega in B. Uses the stored (not normalised)
  // q so that |q| is preserved to integrator accuracy.
  const double qw = y[kQuat], qx = y[kQuat + 1], qy = y[kQuat + 2], qz = y[kQuat + 3];
  const double wx = y[kOmegaBlock], wy = y[kOmegaBlock + 1], wz = y[kOmegaBlock + 2];
  ydot[kQuat] = 0.5 * (-qx * wx - qy * wy - qz * wz);
  ydot[kQuat + 1] = 0.5 * (qw * wx + qy * wz - qz * wy);
  ydot[kQuat + 2] = 0.5 * (qw * wy + qz * wx - qx * wz);
  ydot[kQuat + 3] = 0.5 * (qw * wz + qx * wy - qy * wx);
  // In prescribed mode k_.Omega is the given speed (ComputeKinematics), so the
  // state's theta and Omega follow the prescribed functions.
  ydot[kTheta] = k_.Omega;
  for (int i = 0; i < kNumSpeeds; ++i) ydot[kV + i] = udot_(i);
}

double DynamicsWorkspace::KineticEnergy(double t, const double* y) {
  ComputeKinematics(model_, t, y, k_);
  MassMatrixAndBias(k_, M_, h_);
  Vector7d u;
  for (int i = 0; i < state::kNumSpeeds; ++i) u(i) = y[state::kV + i];
  return 0.5 * u.dot(M_ * u);
}

double DynamicsWorkspace::PotentialEnergy(double t, const double* y) {
  ComputeKinematics(model_, t, y, k_);
  const ElementContext ctx{model_, k_};
  double e = 0.0;
  const auto& elements = model_.elements();
  for (std::size_t i = 0; i < elements.size(); ++i) {
    std::span<const double> x(y + model_.StateOffset(i),
                              static_cast<std::size_t>(elements[i]->NumStates()));
    e += elements[i]->PotentialEnergy(ctx, x);
  }
  return e;
}

Eigen::Vector3d DynamicsWorkspace::SystemCg(double t, const double* y) {
  ComputeKinematics(model_, t, y, k_);
  const Parts& p = model_.parts();
  const Eigen::Vector3d c = p.block.mass * k_.PointPosition(p.block.cg) +
                            p.crank.mass * k_.PointPosition(k_.p_crank) +
                            p.reciprocating_mass * k_.PointPosition(k_.p_piston);
  return c / model_.TotalMass();
}

void DynamicsWorkspace::Momentum(double t, const double* y, Eigen::Vector3d& linear,
                                 Eigen::Vector3d& angular) {
  const Eigen::Vector3d cg = SystemCg(t, y);  // also computes k_
  const Parts& p = model_.parts();
  const auto vel = [&](const Eigen::Vector3d& pk, const Eigen::Vector3d& dpk) {
    return Eigen::Vector3d(k_.v + k_.A * (k_.omega.cross(pk) + dpk * k_.Omega));
  };
  struct PartState {
    double m;
    Eigen::Vector3d x, v;
  };
  const PartState parts[3] = {
      {p.block.mass, k_.PointPosition(p.block.cg), vel(p.block.cg, Eigen::Vector3d::Zero())},
      {p.crank.mass, k_.PointPosition(k_.p_crank), vel(k_.p_crank, k_.dp_crank)},
      {p.reciprocating_mass, k_.PointPosition(k_.p_piston), vel(k_.p_piston, k_.dp_piston)}};
  linear.setZero();
  angular.setZero();
  for (const auto& ps : parts) {
    linear += ps.m * ps.v;
    angular += (ps.x - cg).cross(ps.m * ps.v);
  }
  angular += k_.A * (p.block.inertia * k_.omega);
  const double It = p.crank.inertia_transverse, Ip = p.crank.inertia_polar;
  const Eigen::Vector3d wc(k_.omega.x(), k_.omega.y(), k_.omega.z() + k_.Omega);
  angular += k_.A * Eigen::Vector3d(It * wc.x(), It * wc.y(), Ip * wc.z());
}

}  // namespace sprung
