#include "sprung/kinematics.h"

#include <cmath>

#include "fast_sincos.h"
#include "rotation_vector_internal.h"
#include "slider_crank_internal.h"

#include "sprung/model.h"
#include "sprung/state.h"

// GCC's SLP vectoriser packs this file's 3-vector scalars into SSE2 pairs with
// more shuffles than the arithmetic they save (baseline x86-64: no FMA, no
// AVX), as in dynamics.cpp (bench/README.md, seventh pass). Off for this file.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC optimize("no-tree-slp-vectorize")
#endif

namespace sprung {

Eigen::Vector3d QuaternionToRotationVector(const Eigen::Quaterniond& q_in) {
  Eigen::Vector3d phi;
  detail::RotationVectorOfQuaternion(q_in.w(), q_in.x(), q_in.y(), q_in.z(), phi.x(), phi.y(),
                                     phi.z());
  return phi;
}

Eigen::Quaterniond RotationVectorToQuaternion(const Eigen::Vector3d& phi) {
  const double angle = phi.norm();
  if (angle < 1e-12) {
    Eigen::Quaterniond q(1.0, 0.5 * phi.x(), 0.5 * phi.y(), 0.5 * phi.z());
    return q.normalized();
  }
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, phi / angle));
}

Eigen::Vector3d Kinematics::RotationVector() const { return QuaternionToRotationVector(q); }

void ComputeKinematics(const Model& model, double t, const double* y, Kinematics& k) {
  using namespace state;
  k.t = t;
  k.r = Eigen::Vector3d(y[kR], y[kR + 1], y[kR + 2]);
  // Normalised by one division and four products (Eigen's normalize()
  // divides each coefficient: latency on the right-hand side's critical path).
  const double qw = y[kQuat], qx = y[kQuat + 1], qy = y[kQuat + 2], qz = y[kQuat + 3];
  const double n2 = qw * qw + qx * qx + qy * qy + qz * qz;
  const double inv_norm = 1.0 / std::sqrt(n2);
  k.q = Eigen::Quaterniond(qw * inv_norm, qx * inv_norm, qy * inv_norm, qz * inv_norm);
  // A from the stored components with 2 / |q|^2 (the rotation matrix of a
  // quaternion of any norm), not from k.q: no square root on the way to A,
  // which every force and the solve need first (latency; the same matrix to
  // rounding as k.q.toRotationMatrix()).
  {
    const double s2 = 2.0 / n2;
    const double xx = qx * qx, yy = qy * qy, zz = qz * qz;
    const double xy = qx * qy, xz = qx * qz, yz = qy * qz;
    const double wx = qw * qx, wy = qw * qy, wz = qw * qz;
    k.A(0, 0) = 1.0 - s2 * (yy + zz);
    k.A(0, 1) = s2 * (xy - wz);
    k.A(0, 2) = s2 * (xz + wy);
    k.A(1, 0) = s2 * (xy + wz);
    k.A(1, 1) = 1.0 - s2 * (xx + zz);
    k.A(1, 2) = s2 * (yz - wx);
    k.A(2, 0) = s2 * (xz - wy);
    k.A(2, 1) = s2 * (yz + wx);
    k.A(2, 2) = 1.0 - s2 * (xx + yy);
  }
  k.theta = y[kTheta];
  k.v = Eigen::Vector3d(y[kV], y[kV + 1], y[kV + 2]);
  k.omega = Eigen::Vector3d(y[kOmegaBlock], y[kOmegaBlock + 1], y[kOmegaBlock + 2]);
  k.Omega = y[kOmegaCrank];
  if (const PrescribedDrive* drive = model.drive()) {
    // Prescribed mode: the crank angle is the given function of time.
    const DriveSample d = drive->Eval(t);
    k.theta = d.theta;
    k.Omega = d.omega;
  }

  const Parts& parts = model.parts();
  const CrankPart& c = parts.crank;
  // One sin/cos of theta for the slider-crank and the crank CG (angle
  // theta + beta by the addition theorem; cos/sin of the constant beta from
  // the model), by detail::CrankSinCos (fast_sincos.h: ~60 instructions inline
  // against glibc's ~140 at an event's crank angles).
  double sn, cs;
  detail::CrankSinCos(k.theta, sn, cs);
  k.sc = detail::EvalSliderCrankSinCos(parts.slider_crank, sn, cs);

  // The crank CG's offset e (cos beta, sin beta), e = unbalance / mass, from
  // the model (computed when it was built: no division and no cos/sin of
  // beta per call, latency on the right-hand side's critical path).
  const double ecc_cos = model.crank_cg_cos_m(), ecc_sin = model.crank_cg_sin_m();
  // e (cos, sin)(theta + beta) by the addition theorem.
  const double ex = cs * ecc_cos - sn * ecc_sin, ey = sn * ecc_cos + cs * ecc_sin;
  // Per component (an Eigen packet addition of a vector built from scalars
  // stalls on store forwarding, see ForceAccumulator).
  const Eigen::Vector3d& o = c.axis_point;
  k.p_crank = Eigen::Vector3d(o.x() + ex, o.y() + ey, o.z() + c.cg_height);
  k.dp_crank = Eigen::Vector3d(-ey, ex, 0.0);
  k.ddp_crank = Eigen::Vector3d(-ex, -ey, 0.0);

  const SliderCrankGeometry& g = parts.slider_crank;
  k.p_piston = Eigen::Vector3d(o.x() + k.sc.s, o.y() + g.pin_offset, o.z() + g.pin_height);
  k.dp_piston = Eigen::Vector3d(k.sc.ds, 0.0, 0.0);
  k.ddp_piston = Eigen::Vector3d(k.sc.dds, 0.0, 0.0);
}

}  // namespace sprung
