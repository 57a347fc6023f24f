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

// GCC's SLP vectoriser packs this file's 3-vector arithmetic into SSE2 pairs
// with more shuffles and stores than the arithmetic it saves (the baseline
// x86-64 target has no FMA or AVX): ComputeMoments compiles to 593
// instructions with it and 410 without, Rhs to 744 and 640 (objdump of this
// file at -O3; callgrind per right-hand side in bench/README.md). Off for the
// functions of this file only.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC optimize("no-tree-slp-vectorize")
#endif

#include <algorithm>
#include <cmath>

#include "elements/element_util.h"
#include "elements/linear_forces.h"
#include "rotation_vector_internal.h"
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

DynamicsWorkspace::DynamicsWorkspace(const Model& model)
    : model_(model),
      inv_mass_(1.0 / (model.parts().block.mass + model.parts().crank.mass +
                       model.parts().reciprocating_mass)),
      rhs_element_states_(static_cast<std::size_t>(model.NumStates() - state::kNumMechanical)) {
  const Parts& parts = model.parts();
  const Eigen::Vector3d& pb = parts.block.cg;
  inertia_const_ = parts.block.inertia;
  inertia_const_.diagonal() += Eigen::Vector3d(parts.crank.inertia_transverse,
                                               parts.crank.inertia_transverse,
                                               parts.crank.inertia_polar);
  inertia_const_.noalias() -= parts.block.mass * pb * pb.transpose();
  inertia_const_.diagonal().array() += parts.block.mass * pb.squaredNorm();
  const auto& elements = model.elements();
  std::vector<detail::LinearSpring> springs;
  for (std::size_t i = 0; i < elements.size(); ++i) {
    if (elements[i]->NumStates() == 0 &&
        (detail::LinearSpringOf(*elements[i], springs) ||
         detail::LinearTubeOf(*elements[i], springs, tube_k_rot_, tube_c_rot_))) {
      continue;
    }
    if (elements[i]->NumStates() == 0 && detail::GravityOf(*elements[i], gravity_)) {
      has_gravity_ = true;
      continue;
    }
    detail::KlossMotorLaw motor;
    if (!has_motor_ && elements[i]->NumStates() == 0 && detail::KlossMotorOf(*elements[i], motor)) {
      motor_ = {motor.t_on, motor.t_off, motor.inv_sync, motor.t_b, motor.s_b, motor.torque_scale};
      has_motor_ = true;
      continue;
    }
    detail::BearingFrictionLaw friction;
    if (!has_friction_ && elements[i]->NumStates() == 0 &&
        detail::BearingFrictionOf(*elements[i], friction)) {
      friction_ = {friction.c_v, friction.t_c, friction.inv_eps};
      has_friction_ = true;
      continue;
    }
    slots_.push_back({elements[i].get(), model.StateOffset(i), elements[i]->NumStates()});
  }
  has_tube_rot_ = tube_k_rot_ != 0.0 || tube_c_rot_ != 0.0;
  weight_ = model.TotalMass() * gravity_;
  {
    // The reduced free-crank equations' constants (CgInertia in dynamics.h).
    const double mb = parts.block.mass, mc = parts.crank.mass, mr = parts.reciprocating_mass;
    const double m = mb + mc + mr;
    const Eigen::Vector3d& o = parts.crank.axis_point;
    const Eigen::Vector3d Pc(o.x(), o.y(), o.z() + parts.crank.cg_height);
    const Eigen::Vector3d Pr(o.x(), o.y() + parts.slider_crank.pin_offset,
                             o.z() + parts.slider_crank.pin_height);
    const Eigen::Vector3d c0 = (mb * pb + mc * Pc + mr * Pr) / m;
    const Eigen::Vector3d a = Pc - c0, b = Pr - c0;
    const auto G = [](const Eigen::Vector3d& d) -> Eigen::Matrix3d {
      return d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose();
    };
    Eigen::Matrix3d K0 = parts.block.inertia + mb * G(pb - c0) + mc * G(a) + mr * G(b);
    K0.diagonal() += Eigen::Vector3d(parts.crank.inertia_transverse,
                                     parts.crank.inertia_transverse, parts.crank.inertia_polar);
    const double e2 = model.crank_cg_cos_m() * model.crank_cg_cos_m() +
                      model.crank_cg_sin_m() * model.crank_cg_sin_m();
    CgInertia& g = cg_;
    g.mu_c = mc / m;
    g.mu_r = mr / m;
    g.m_c = mc;
    g.m_r = mr;
    for (int i = 0; i < 3; ++i) {
      g.c0[i] = c0(i);
      g.a[i] = a(i);
      g.b[i] = b(i);
    }
    g.kc = mc * (mb + mr) / m;
    g.kr = mr * (mb + mc) / m;
    g.kcr = mc * mr / m;
    g.kcr2 = 2.0 * g.kcr;
    g.kxx0 = K0(0, 0);
    g.kxx_ey = 2.0 * mc * a.y();
    g.kyy0 = K0(1, 1);
    g.kyy_ex = 2.0 * mc * a.x();
    g.kyy_s = 2.0 * mr * b.x();
    g.kzz_minus_yy = K0(2, 2) - K0(1, 1);
    g.kxy0 = K0(0, 1);
    g.kxy_ey = -mc * a.x();
    g.kxy_ex = -mc * a.y();
    g.kxy_s = -mr * b.y();
    g.kxz0 = K0(0, 2);
    g.kxz_ex = -mc * a.z();
    g.kxz_s = -mr * b.z();
    g.kyz0 = K0(1, 2);
    g.oy_ds = mr * b.z();
    g.ip = parts.crank.inertia_polar;
    g.q0 = g.ip + g.kc * e2;
    g.oz0 = g.q0;
    g.oz_ex = mc * a.x();
    g.oz_ey = mc * a.y();
    g.oz_ds = -mr * b.y();
  }
  // Group by axis (in model order within a group).
  std::vector<bool> done(springs.size(), false);
  for (std::size_t i = 0; i < springs.size(); ++i) {
    if (done[i]) continue;
    SpringGroup g{};
    const Eigen::Vector3d n = springs[i].n;
    for (int a = 0; a < 3; ++a) g.n[a] = n(a);
    Eigen::Matrix3d P = Eigen::Matrix3d::Zero(), Jc = Eigen::Matrix3d::Zero();
    Eigen::Matrix3d Gk = Eigen::Matrix3d::Zero(), Gc = Eigen::Matrix3d::Zero();
    Eigen::Vector3d bk = Eigen::Vector3d::Zero(), bc = Eigen::Vector3d::Zero();
    Eigen::Vector3d ab = Eigen::Vector3d::Zero(), Bk = Eigen::Vector3d::Zero(),
                    Bc = Eigen::Vector3d::Zero();
    for (std::size_t j = i; j < springs.size(); ++j) {
      const detail::LinearSpring& sp = springs[j];
      if (done[j] || sp.n != n) continue;
      done[j] = true;
      const Eigen::Vector3d& b = sp.b;
      const double dk = sp.k_axial - sp.k_lateral, dc = sp.c_axial - sp.c_lateral;
      const double alpha = sp.k_axial * sp.c0 + dk * n.dot(b);
      g.sa0 += alpha;
      g.sdk += dk;
      g.sdc += dc;
      ab += alpha * b;
      Bk += dk * b;
      Bc += dc * b;
      Gk += dk * b * b.transpose();
      Gc += dc * b * b.transpose();
      g.KL += sp.k_lateral;
      g.CL += sp.c_lateral;
      bk += sp.k_lateral * b;
      bc += sp.c_lateral * b;
      P += sp.k_lateral * b * b.transpose();
      Jc += sp.c_lateral * (b.squaredNorm() * Eigen::Matrix3d::Identity() - b * b.transpose());
    }
    const int sym[6][2] = {{0, 0}, {1, 1}, {2, 2}, {0, 1}, {0, 2}, {1, 2}};
    for (int e = 0; e < 6; ++e) {
      g.Gk[e] = Gk(sym[e][0], sym[e][1]);
      g.Gc[e] = Gc(sym[e][0], sym[e][1]);
    }
    for (int a = 0; a < 3; ++a) {
      g.ab[a] = ab(a);
      g.Bk[a] = Bk(a);
      g.Bc[a] = Bc(a);
    }
    for (int a = 0; a < 3; ++a)
      if (n(a) == 1.0 && n((a + 1) % 3) == 0.0 && n((a + 2) % 3) == 0.0) g.axis = a;
    g.diagonal = g.Gk[3] == 0.0 && g.Gk[4] == 0.0 && g.Gk[5] == 0.0 && g.Gc[3] == 0.0 &&
                 g.Gc[4] == 0.0 && g.Gc[5] == 0.0;
    for (int a = 0; a < 3; ++a) {
      g.bk[a] = bk(a);
      g.bc[a] = bc(a);
      for (int c = 0; c < 3; ++c) {
        g.P[3 * a + c] = P(a, c);
        g.Jc[3 * a + c] = Jc(a, c);
      }
    }
    spring_groups_.push_back(g);
  }
}

// The linear springs of one axis n together (elements/linear_forces.h). With
// m = A^T n, u = m x omega, per spring n.d = n.r + m.b - n.b and
// n.dd = n.v + u.b give its axial factor
//   a = k_a c0 - dk n.d - dc n.dd  (F = a n - k_l d - c_l dd),
// and the sums are exact in closed form:
//   F   = (sum a) n - KL r - CL v + bk - A (bk + omega x bc)              (S)
//   M_B = (sum a b) x m - bk x A^T r + vee(P A) - bc x A^T v - Jc omega  (B)
// with vee(X) = (X_12 - X_21, X_20 - X_02, X_01 - X_10), from
// sum k_l b x A^T b = vee(P A) and sum c_l b x (omega x b) = Jc omega.
// The sums of a over the springs are linear in m and u (below): nothing per
// spring is left. The four household springs: 916 instructions per
// right-hand side through the elements (Eigen 3-vectors, a virtual call and
// two rotations each), 667 as a flat per-spring loop of F = f0 + K d + C dd,
// 639 with a loop of two dot products per spring, 584 after the fifth pass
// (callgrind, bench/README.md).
void DynamicsWorkspace::AddLinearForces(const Kinematics& k, ForceAccumulator& f) const {
  if (spring_groups_.empty()) return;
  const Eigen::Matrix3d& A = k.A;
  const double wx = k.omega.x(), wy = k.omega.y(), wz = k.omega.z();
  const double rx = k.r.x(), ry = k.r.y(), rz = k.r.z();
  const double vx = k.v.x(), vy = k.v.y(), vz = k.v.z();
  // A^T r, A^T v (B axes)
  const double rbx = A(0, 0) * rx + A(1, 0) * ry + A(2, 0) * rz;
  const double rby = A(0, 1) * rx + A(1, 1) * ry + A(2, 1) * rz;
  const double rbz = A(0, 2) * rx + A(1, 2) * ry + A(2, 2) * rz;
  const double vbx = A(0, 0) * vx + A(1, 0) * vy + A(2, 0) * vz;
  const double vby = A(0, 1) * vx + A(1, 1) * vy + A(2, 1) * vz;
  const double vbz = A(0, 2) * vx + A(1, 2) * vy + A(2, 2) * vz;
  double fx = 0, fy = 0, fz = 0, mx = 0, my = 0, mz = 0;
  for (const SpringGroup& g : spring_groups_) {
    const double nx = g.n[0], ny = g.n[1], nz = g.n[2];
    double mnx, mny, mnz, nr, nv;  // m = A^T n, n.r, n.v
    if (g.axis >= 0) {
      // n a coordinate axis (the usual vertical springs): the same values
      // without the products with its zeros.
      const int j = g.axis;
      mnx = A(j, 0);
      mny = A(j, 1);
      mnz = A(j, 2);
      nr = k.r(j);
      nv = k.v(j);
    } else {
      mnx = A(0, 0) * nx + A(1, 0) * ny + A(2, 0) * nz;
      mny = A(0, 1) * nx + A(1, 1) * ny + A(2, 1) * nz;
      mnz = A(0, 2) * nx + A(1, 2) * ny + A(2, 2) * nz;
      nr = nx * rx + ny * ry + nz * rz;
      nv = nx * vx + ny * vy + nz * vz;
    }
    const double ux = mny * wz - mnz * wy, uy = mnz * wx - mnx * wz, uz = mnx * wy - mny * wx;
    // sum a = sa0 - sdk n.r - Bk.m - sdc n.v - Bc.u and
    // sum a b = ab - n.r Bk - Gk m - n.v Bc - Gc u: the per-spring dot
    // products summed once at build (64 against 92 flops for the four
    // household springs, and the same for any number of springs).
    const double* Gk = g.Gk;
    const double* Gc = g.Gc;
    const double sa = g.sa0 - g.sdk * nr - (g.Bk[0] * mnx + g.Bk[1] * mny + g.Bk[2] * mnz) -
                      g.sdc * nv - (g.Bc[0] * ux + g.Bc[1] * uy + g.Bc[2] * uz);
    double sbx, sby, sbz;
    if (g.diagonal) {
      // Gk and Gc diagonal (springs placed symmetrically about their axis
      // with equal laws, as the household's four): the same sums without
      // the products with their zero off-diagonal entries (bit-identical).
      sbx = g.ab[0] - nr * g.Bk[0] - Gk[0] * mnx - nv * g.Bc[0] - Gc[0] * ux;
      sby = g.ab[1] - nr * g.Bk[1] - Gk[1] * mny - nv * g.Bc[1] - Gc[1] * uy;
      sbz = g.ab[2] - nr * g.Bk[2] - Gk[2] * mnz - nv * g.Bc[2] - Gc[2] * uz;
    } else {
      sbx = g.ab[0] - nr * g.Bk[0] - (Gk[0] * mnx + Gk[3] * mny + Gk[4] * mnz) - nv * g.Bc[0] -
            (Gc[0] * ux + Gc[3] * uy + Gc[4] * uz);
      sby = g.ab[1] - nr * g.Bk[1] - (Gk[3] * mnx + Gk[1] * mny + Gk[5] * mnz) - nv * g.Bc[1] -
            (Gc[3] * ux + Gc[1] * uy + Gc[5] * uz);
      sbz = g.ab[2] - nr * g.Bk[2] - (Gk[4] * mnx + Gk[5] * mny + Gk[2] * mnz) - nv * g.Bc[2] -
            (Gc[4] * ux + Gc[5] * uy + Gc[2] * uz);
    }
    // q = bk + omega x bc, rotated: A q
    const double qx = g.bk[0] + wy * g.bc[2] - wz * g.bc[1];
    const double qy = g.bk[1] + wz * g.bc[0] - wx * g.bc[2];
    const double qz = g.bk[2] + wx * g.bc[1] - wy * g.bc[0];
    fx += sa * nx - g.KL * rx - g.CL * vx + g.bk[0] - (A(0, 0) * qx + A(0, 1) * qy + A(0, 2) * qz);
    fy += sa * ny - g.KL * ry - g.CL * vy + g.bk[1] - (A(1, 0) * qx + A(1, 1) * qy + A(1, 2) * qz);
    fz += sa * nz - g.KL * rz - g.CL * vz + g.bk[2] - (A(2, 0) * qx + A(2, 1) * qy + A(2, 2) * qz);
    // (P A)_bc = sum_d P_bd A_dc, the six off-diagonal entries
    const double* P = g.P;
    const auto pa = [&](int b, int c) {
      return P[3 * b] * A(0, c) + P[3 * b + 1] * A(1, c) + P[3 * b + 2] * A(2, c);
    };
    const double* J = g.Jc;
    mx += sby * mnz - sbz * mny - (g.bk[1] * rbz - g.bk[2] * rby) + (pa(1, 2) - pa(2, 1)) -
          (g.bc[1] * vbz - g.bc[2] * vby) - (J[0] * wx + J[1] * wy + J[2] * wz);
    my += sbz * mnx - sbx * mnz - (g.bk[2] * rbx - g.bk[0] * rbz) + (pa(2, 0) - pa(0, 2)) -
          (g.bc[2] * vbx - g.bc[0] * vbz) - (J[3] * wx + J[4] * wy + J[5] * wz);
    mz += sbx * mny - sby * mnx - (g.bk[0] * rby - g.bk[1] * rbx) + (pa(0, 1) - pa(1, 0)) -
          (g.bc[0] * vby - g.bc[1] * vbx) - (J[6] * wx + J[7] * wy + J[8] * wz);
  }
  f.AddForceAtBlockOrigin(fx, fy, fz, true);
  f.AddBlockMomentInBlockAxes(mx, my, mz);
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
  // J^T c), regrouped by the parts' mass moments. Plain scalars, with the
  // zeros of the kinematics spelled out (kinematics.cpp: the crank CG's
  // derivatives dp_c, ddp_c lie in the x_B y_B plane, the piston's dp_r,
  // ddp_r along x_B): Eigen 3-vectors here went through memory and multiplied
  // those zeros (about 600 instructions per call before, bench/README.md).
  // FastMassMatrixEqualsReferenceDerivation (test_dynamics) checks it.
  const double mb = parts.block.mass, mc = parts.crank.mass, mr = parts.reciprocating_mass;
  const double Ip = parts.crank.inertia_polar;
  const Eigen::Vector3d& pb = parts.block.cg;
  const double pcx = k.p_crank.x(), pcy = k.p_crank.y(), pcz = k.p_crank.z();
  const double prx = k.p_piston.x(), pry = k.p_piston.y(), prz = k.p_piston.z();
  const double wx = k.omega.x(), wy = k.omega.y(), wz = k.omega.z();
  const double W = k.Omega;
  const double dcx = mc * k.dp_crank.x(), dcy = mc * k.dp_crank.y();    // m_c dp_c, kg m/rad
  const double ecx = mc * k.ddp_crank.x(), ecy = mc * k.ddp_crank.y();  // m_c ddp_c
  const double drx = mr * k.dp_piston.x();                              // m_r dp_r
  const double erx = mr * k.ddp_piston.x();                             // m_r ddp_r
  pm.m = mb + mc + mr;
  const double Sx = mb * pb.x() + mc * pcx + mr * prx;
  const double Sy = mb * pb.y() + mc * pcy + mr * pry;
  const double Sz = mb * pb.z() + mc * pcz + mr * prz;
  pm.S = Eigen::Vector3d(Sx, Sy, Sz);
  const double Dx = dcx + drx, Dy = dcy;
  pm.D = Eigen::Vector3d(Dx, Dy, 0.0);

  // Jw = inertia_const + sum m (|p|^2 I - p p^T), symmetric.
  const double j00 = inertia_const(0, 0) + mc * (pcy * pcy + pcz * pcz) + mr * (pry * pry + prz * prz);
  const double j11 = inertia_const(1, 1) + mc * (pcx * pcx + pcz * pcz) + mr * (prx * prx + prz * prz);
  const double j22 = inertia_const(2, 2) + mc * (pcx * pcx + pcy * pcy) + mr * (prx * prx + pry * pry);
  const double j01 = inertia_const(0, 1) - mc * pcx * pcy - mr * prx * pry;
  const double j02 = inertia_const(0, 2) - mc * pcx * pcz - mr * prx * prz;
  const double j12 = inertia_const(1, 2) - mc * pcy * pcz - mr * pry * prz;
  pm.Jw << j00, j01, j02, j01, j11, j12, j02, j12, j22;
  // mwO = p_c x m_c dp_c + p_r x m_r dp_r + I_p e_z.
  pm.mwO = Eigen::Vector3d(-pcz * dcy, pcz * dcx + prz * drx, pcx * dcy - pcy * dcx - pry * drx + Ip);
  pm.M66 = dcx * k.dp_crank.x() + dcy * k.dp_crank.y() + drx * k.dp_piston.x() + Ip;

  // Velocity terms, c_k = w x (w x p_k) + 2 W w x dp_k + W^2 ddp_k, summed by
  // the identities that make them linear in the moments above (instead of
  // per part; about a fifth of a right-hand side before, bench/README.md):
  //   sum m c_k = w x (w x S) + 2 W w x D + W^2 sum m ddp_k;
  //   sum m p x (w x (w x p)) + w x (J_b w) + w x (I_c w) = w x (Jw w) (Jacobi),
  //   the crank's gyroscopic w x (I_c (w + W e_z)) adds W I_p w x e_z, no z part;
  //   p x (w x dp) = w (p.dp) - dp (p.w);  dp.(w x dp) = 0;
  //   dp.(w x (w x p)) = (dp.w)(w.p) - (dp.p)|w|^2.
  const double W2 = W * W, W2x = 2.0 * W;
  const double ax = wy * Sz - wz * Sy, ay = wz * Sx - wx * Sz, az = wx * Sy - wy * Sx;  // w x S
  pm.c = Eigen::Vector3d(wy * az - wz * ay - W2x * wz * Dy + W2 * (ecx + erx),
                         wz * ax - wx * az + W2x * wz * Dx + W2 * ecy,
                         wx * ay - wy * ax + W2x * (wx * Dy - wy * Dx));
  const double jwx = j00 * wx + j01 * wy + j02 * wz;  // Jw w
  const double jwy = j01 * wx + j11 * wy + j12 * wz;
  const double jwz = j02 * wx + j12 * wy + j22 * wz;
  const double pc_w = pcx * wx + pcy * wy + pcz * wz, pr_w = prx * wx + pry * wy + prz * wz;
  const double p_dp = pcx * dcx + pcy * dcy + prx * drx;  // sum m p.dp
  // sum m p x (w x dp) = w (p.dp) - m dp_c (p_c.w) - m dp_r (p_r.w)
  const double qx = wx * p_dp - dcx * pc_w - drx * pr_w, qy = wy * p_dp - dcy * pc_w,
               qz = wz * p_dp;
  pm.h_w = Eigen::Vector3d(
      wy * jwz - wz * jwy + W2x * qx + W2 * (-pcz * ecy) + W * Ip * wy,
      wz * jwx - wx * jwz + W2x * qy + W2 * (pcz * ecx + prz * erx) - W * Ip * wx,
      wx * jwy - wy * jwx + W2x * qz + W2 * (pcx * ecy - pcy * ecx - pry * erx));
  const double ww = wx * wx + wy * wy + wz * wz;
  pm.h_O = (dcx * wx + dcy * wy) * pc_w + drx * wx * pr_w - p_dp * ww +
           W2 * (dcx * k.ddp_crank.x() + dcy * k.ddp_crank.y() + drx * k.ddp_piston.x());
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

void DynamicsWorkspace::AddGravity(const Kinematics& k, double Sx, double Sy, double Sz,
                                   double Dx, double Dy, ForceAccumulator& f) const {
  // The three weights as one force m g at the system CG S/m, which moves with
  // theta as D/m: Q = (m g, S x A^T g, D . A^T g), as the gravity element
  // (gravity.cpp) computes it, from the moments the right-hand side has.
  const Eigen::Matrix3d& A = k.A;
  const double gx = gravity_.x(), gy = gravity_.y(), gz = gravity_.z();
  const double ax = A(0, 0) * gx + A(1, 0) * gy + A(2, 0) * gz;  // A^T g
  const double ay = A(0, 1) * gx + A(1, 1) * gy + A(2, 1) * gz;
  const double az = A(0, 2) * gx + A(1, 2) * gy + A(2, 2) * gz;
  f.AddForceAtBlockOrigin(weight_, false);
  f.AddBlockMomentInBlockAxes(Sy * az - Sz * ay, Sz * ax - Sx * az, Sx * ay - Sy * ax);
  f.AddCrankTorque(Dx * ax + Dy * ay);
}

void DynamicsWorkspace::GeneralisedForces(const Kinematics& k, const double* y,
                                          ForceAccumulator& f, double* xdot_elements) const {
  ForcesWithoutGravity(k, y, f, xdot_elements);
  if (has_gravity_) {
    const Parts& p = model_.parts();
    const double mb = p.block.mass, mc = p.crank.mass, mr = p.reciprocating_mass;
    const Eigen::Vector3d& cb = p.block.cg;
    AddGravity(k, mb * cb.x() + mc * k.p_crank.x() + mr * k.p_piston.x(),
               mb * cb.y() + mc * k.p_crank.y() + mr * k.p_piston.y(),
               mb * cb.z() + mc * k.p_crank.z() + mr * k.p_piston.z(),
               mc * k.dp_crank.x() + mr * k.dp_piston.x(), mc * k.dp_crank.y(), f);
  }
}

void DynamicsWorkspace::ForcesWithoutGravity(const Kinematics& k, const double* y,
                                             ForceAccumulator& f, double* xdot_elements) const {
  f.Reset();
  AddLinearForces(k, f);
  if (has_tube_rot_) {
    // The compiled tubes' moment -k_r phi - c_r omega (B axes; A^T phi = phi
    // and A^T omega_S = omega), as DischargeTube::DoAddForces.
    double px, py, pz;
    detail::RotationVectorOfQuaternion(k.q.w(), k.q.x(), k.q.y(), k.q.z(), px, py, pz);
    f.AddBlockMomentInBlockAxes(-(tube_k_rot_ * px + tube_c_rot_ * k.omega.x()),
                                -(tube_k_rot_ * py + tube_c_rot_ * k.omega.y()),
                                -(tube_k_rot_ * pz + tube_c_rot_ * k.omega.z()));
  }
  // The compiled motor and friction, the same expressions as their elements
  // (Motor::TorqueAt, BearingFriction::Torque).
  if (has_motor_ && !(k.t < motor_.t_on || k.t >= motor_.t_off)) {
    const double s = 1.0 - k.Omega * motor_.inv_sync;
    f.AddCrankTorque(motor_.torque_scale *
                     (2.0 * motor_.t_b * s * motor_.s_b / (s * s + motor_.s_b * motor_.s_b)));
  }
  if (has_friction_)
    f.AddCrankTorque(-(friction_.c_v * k.Omega +
                       friction_.t_c * detail::SaturatingTanh(k.Omega * friction_.inv_eps)));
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

bool DynamicsWorkspace::HoldsState(double t, const double* y) const {
  using namespace state;
  if (!holds_rhs_state_ || t != rhs_t_) return false;
  for (int i = 0; i < 3; ++i)
    if (y[kR + i] != k_.r(i) || y[kV + i] != k_.v(i) || y[kOmegaBlock + i] != k_.omega(i))
      return false;
  for (int i = 0; i < 4; ++i)
    if (y[kQuat + i] != rhs_quat_theta_omega_[i]) return false;
  return y[kTheta] == rhs_quat_theta_omega_[4] && y[kOmegaCrank] == rhs_quat_theta_omega_[5] &&
         std::equal(rhs_element_states_.begin(), rhs_element_states_.end(), y + kNumMechanical);
}

// Free crank: M u' = Q - h (M = [m I, A B'; B'^T A^T, C], B' = [-[S]x, D] in
// B axes) with dv/dt eliminated first, i.e. the equations about the system
// CG c = S / m: the inertia about the CG and the crank coupling (the 4x4
// Schur complement K = C - B'^T B' / m, SPD) from the polynomials of
// CgInertia, the velocity terms relative to the CG, then
//   K (domega/dt, dOmega/dt) = (Q_w - c x A^T Q_v - H_w, Q_O - D/m . A^T Q_v - H_O),
//   A^T dv/dt = A^T Q_v / m - (domega/dt x c + D/m dOmega/dt + a_c) + A^T g,
// with H_w, H_O the velocity terms about the CG and a_c the CG's. Gravity
// drops out of the moment equations about the CG (its moment S x A^T g and
// crank torque D . A^T g equal c x and D/m . the weight): it is the g added to
// dv/dt, not a generalised force. Derivation: the sums of MassMatrixAndBias
// (ComputeMoments) about c with sum m_k (p_k - c) = 0, and for the
// 3x3 Schur block the parallel-axis expansion of CgInertia; the solve by the
// 3x3 cofactors of J' = q Kww - o o^T (one division on the critical path, the
// pivot's 1/q beside it) instead of eliminating with 1/q first. Against the
// sums about the block origin (ComputeMoments, a 4x4 Schur complement and
// gravity as an element-like force): 2 106 -> 1 940 instructions per
// right-hand side (bench/README.md, eighth pass). Eigen's fixed-size solvers
// on the same 4x4 K (formed as a Matrix4d): ldlt().solve() 2 620 instead of
// 1 873 Ir per right-hand side and 2.0x the probe's time (its pivoting and
// sequential divisions), inverse() * b (closed-form cofactors) 1 995 Ir and
// 1.2-1.5x the time (bench_engine "" 1 rhs, interleaved, eighth pass).
// RhsMatchesReferenceEquations (test_dynamics) checks it against the
// reference mass matrix, velocity terms and element forces.
void DynamicsWorkspace::SolveFreeCrank(const Vector7d& Q, double* ydot_speeds) {
  const CgInertia& g = cg_;
  const Kinematics& k = k_;
  const Eigen::Matrix3d& A = k.A;
  // delta_c = (ex, ey, 0) from dp_c = (-ey, ex, 0); delta_r = (s, 0, 0).
  const double ex = k.dp_crank.y(), ey = -k.dp_crank.x();
  const double s = k.sc.s, ds = k.sc.ds, dds = k.sc.dds;
  const double wx = k.omega.x(), wy = k.omega.y(), wz = k.omega.z();
  const double W = k.Omega;
  // System CG (B, m) and the crank's and piston's CGs relative to it.
  const double shx = g.mu_c * ex + g.mu_r * s, shy = g.mu_c * ey;
  const double cx = g.c0[0] + shx, cy = g.c0[1] + shy, cz = g.c0[2];
  const double rcx = g.a[0] + ex - shx, rcy = g.a[1] + ey - shy, rcz = g.a[2];
  const double rrx = g.b[0] + s - shx, rry = g.b[1] - shy, rrz = g.b[2];
  // Inertia about the CG (kg m^2), crank coupling o and pivot q.
  const double dxx = ey * (g.kxx_ey + g.kc * ey);
  const double exs = ex * s;
  const double Kxx = g.kxx0 + dxx;
  const double Kyy = g.kyy0 + ex * (g.kyy_ex + g.kc * ex) + s * (g.kyy_s + g.kr * s) - g.kcr2 * exs;
  const double Kzz = Kyy + dxx + g.kzz_minus_yy;
  const double Kxy =
      g.kxy0 + g.kxy_ey * ey + g.kxy_ex * ex + g.kxy_s * s + ey * (g.kcr * s - g.kc * ex);
  const double Kxz = g.kxz0 + g.kxz_ex * ex + g.kxz_s * s;
  const double Kyz = g.kyz0 + g.kxz_ex * ey;
  const double ox = g.kxz_ex * ex, oy = g.kxz_ex * ey + g.oy_ds * ds;
  const double oz = g.oz0 + g.oz_ex * ex + g.oz_ey * ey + g.oz_ds * ds - g.kcr * (exs - ey * ds);
  const double q = g.q0 + ds * (g.kr * ds + g.kcr2 * ey);
  // Velocity terms about the CG: m dp/dtheta of crank and piston (kg m/rad),
  // alpha = sum m (p - c).dp, gamma = sum m (p - c) x ddp, beta = sum m (dp - D/m).ddp.
  const double dcx = -g.m_c * ey, dcy = g.m_c * ex, drx = g.m_r * ds;
  const double pcw = rcx * wx + rcy * wy + rcz * wz, prw = rrx * wx + rry * wy + rrz * wz;
  const double alpha_c = dcx * rcx + dcy * rcy;
  const double alpha = alpha_c + drx * rrx;
  const double gx = -g.kxz_ex * ey, gy = g.kxz_ex * ex + g.oy_ds * dds,
               gz = alpha_c - g.m_r * rry * dds;
  const double beta = g.kr * ds * dds + g.kcr * (ey * dds + ex * ds);
  const double kwx = Kxx * wx + Kxy * wy + Kxz * wz;
  const double kwy = Kxy * wx + Kyy * wy + Kyz * wz;
  const double kwz = Kxz * wx + Kyz * wy + Kzz * wz;
  const double W2x = 2.0 * W, W2 = W * W, WIp = W * g.ip;
  const double Hwx = wy * kwz - wz * kwy + W2x * (wx * alpha - dcx * pcw - drx * prw) + W2 * gx +
                     WIp * wy;
  const double Hwy = wz * kwx - wx * kwz + W2x * (wy * alpha - dcy * pcw) + W2 * gy - WIp * wx;
  const double Hwz = wx * kwy - wy * kwx + W2x * (wz * alpha) + W2 * gz;
  const double ww = wx * wx + wy * wy + wz * wz;
  const double HO = (dcx * wx + dcy * wy) * pcw + drx * wx * prw - alpha * ww + W2 * beta;
  // A^T Q_v (B, N), D / m (m/rad) and the right-hand side about the CG.
  const double Q0 = Q(0), Q1 = Q(1), Q2 = Q(2);
  const double fbx = A(0, 0) * Q0 + A(1, 0) * Q1 + A(2, 0) * Q2;
  const double fby = A(0, 1) * Q0 + A(1, 1) * Q1 + A(2, 1) * Q2;
  const double fbz = A(0, 2) * Q0 + A(1, 2) * Q1 + A(2, 2) * Q2;
  const double Dbx = g.mu_r * ds - g.mu_c * ey, Dby = g.mu_c * ex;
  const double bx = Q(3) - (cy * fbz - cz * fby) - Hwx;
  const double by = Q(4) - (cz * fbx - cx * fbz) - Hwy;
  const double bz = Q(5) - (cx * fby - cy * fbx) - Hwz;
  const double bO = Q(6) - (Dbx * fbx + Dby * fby) - HO;
  // K x = b: x_w = J'^-1 (q b_w - o b_O) with J' = q Kww - o o^T (the 3x3
  // Schur complement of q, times q), then x_O = (b_O - o.x_w) / q.
  const double inv_q = 1.0 / q;
  const double j00 = q * Kxx - ox * ox, j11 = q * Kyy - oy * oy, j22 = q * Kzz - oz * oz;
  const double j01 = q * Kxy - ox * oy, j02 = q * Kxz - ox * oz, j12 = q * Kyz - oy * oz;
  const double ux = q * bx - ox * bO, uy = q * by - oy * bO, uz = q * bz - oz * bO;
  const double c00 = j11 * j22 - j12 * j12, c01 = j02 * j12 - j01 * j22,
               c02 = j01 * j12 - j02 * j11;
  const double c11 = j00 * j22 - j02 * j02, c12 = j01 * j02 - j00 * j12,
               c22 = j00 * j11 - j01 * j01;
  const double inv_det = 1.0 / (j00 * c00 + j01 * c01 + j02 * c02);
  const double xwx = (c00 * ux + c01 * uy + c02 * uz) * inv_det;
  const double xwy = (c01 * ux + c11 * uy + c12 * uz) * inv_det;
  const double xwz = (c02 * ux + c12 * uy + c22 * uz) * inv_det;
  const double xO = (bO - (ox * xwx + oy * xwy + oz * xwz)) * inv_q;
  udot_(3) = xwx;
  udot_(4) = xwy;
  udot_(5) = xwz;
  udot_(6) = xO;
  // The CG's acceleration, B axes: omega x (omega x c) + 2 W omega x D/m +
  // W^2 sum m ddp / m (a_c), plus domega/dt x c + D/m dOmega/dt.
  // omega x (omega x c) = omega (omega.c) - c |omega|^2.
  const double wc = wx * cx + wy * cy + wz * cz;
  const double Ebx = g.mu_r * dds - g.mu_c * ex, Eby = -g.mu_c * ey;
  const double inv_m = inv_mass_;
  const double ax = fbx * inv_m - (wx * wc - cx * ww - W2x * wz * Dby + W2 * Ebx) -
                    (xwy * cz - xwz * cy) - Dbx * xO;
  const double ay = fby * inv_m - (wy * wc - cy * ww + W2x * wz * Dbx + W2 * Eby) -
                    (xwz * cx - xwx * cz) - Dby * xO;
  const double az = fbz * inv_m - (wz * wc - cz * ww + W2x * (wx * Dby - wy * Dbx)) -
                    (xwx * cy - xwy * cx);
  udot_(0) = A(0, 0) * ax + A(0, 1) * ay + A(0, 2) * az + gravity_.x();
  udot_(1) = A(1, 0) * ax + A(1, 1) * ay + A(1, 2) * az + gravity_.y();
  udot_(2) = A(2, 0) * ax + A(2, 1) * ay + A(2, 2) * az + gravity_.z();
  for (int i = 0; i < state::kNumSpeeds; ++i) ydot_speeds[i] = udot_(i);
}

void DynamicsWorkspace::Rhs(double t, const double* y, double* ydot) {
  using namespace state;
  ++rhs_count_;
  ComputeKinematics(model_, t, y, k_);
  const int n_extra = model_.NumStates() - kNumMechanical;
  for (int i = 0; i < 4; ++i) rhs_quat_theta_omega_[i] = y[kQuat + i];
  rhs_quat_theta_omega_[4] = y[kTheta];
  rhs_quat_theta_omega_[5] = y[kOmegaCrank];
  if (n_extra > 0) std::copy_n(y + kNumMechanical, n_extra, rhs_element_states_.data());
  rhs_t_ = t;
  holds_rhs_state_ = true;
  const PrescribedDrive* drive = model_.drive();
  double* xdot_elements = n_extra > 0 ? ydot + kNumMechanical : nullptr;
  // Free crank: gravity enters SolveFreeCrank as the CG's acceleration g.
  if (drive != nullptr)
    GeneralisedForces(k_, y, forces_, xdot_elements);
  else
    ForcesWithoutGravity(k_, y, forces_, xdot_elements);
  const Vector7d& Q = forces_.Q();
  if (drive != nullptr) {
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
    SolveFreeCrank(Q, ydot + kV);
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
  if (drive != nullptr)
    for (int i = 0; i < kNumSpeeds; ++i) ydot[kV + i] = udot_(i);
}

double DynamicsWorkspace::KineticEnergy(double t, const double* y) {
  holds_rhs_state_ = false;
  ComputeKinematics(model_, t, y, k_);
  MassMatrixAndBias(k_, M_, h_);
  Vector7d u;
  for (int i = 0; i < state::kNumSpeeds; ++i) u(i) = y[state::kV + i];
  return 0.5 * u.dot(M_ * u);
}

double DynamicsWorkspace::PotentialEnergy(double t, const double* y) {
  holds_rhs_state_ = false;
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
  holds_rhs_state_ = false;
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
