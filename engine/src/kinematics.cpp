#include "sprung/kinematics.h"

#include <cmath>
#include <limits>

#include "slider_crank_internal.h"

#include "sprung/model.h"
#include "sprung/state.h"

namespace sprung {

Eigen::Vector3d QuaternionToRotationVector(const Eigen::Quaterniond& q_in) {
  Eigen::Quaterniond q = q_in;
  if (q.w() < 0) q.coeffs() = -q.coeffs();  // shortest rotation
  const Eigen::Vector3d v = q.vec();
  const double sn2 = v.squaredNorm();
  if (sn2 < 1e-24) return 2.0 * v;  // |v| < 1e-12: first order, exact to O(angle^3)
  if (sn2 < 1e-4 * q.w() * q.w()) {
    // Small rotation (the suspension's mrad): angle / sn = 2 atan(x) / (x w)
    // with x = sn / w <= 0.01, atan(x) / x by its series in x^2 to x^8
    // (truncation < 1e-21): no atan2 call in the right-hand side of the
    // discharge tube, no square root (x^2 = |v|^2 / w^2), one division.
    const double inv_w = 1.0 / q.w();
    const double x2 = sn2 * (inv_w * inv_w);
    const double atan_x_over_x =
        1.0 + x2 * (-1.0 / 3.0 + x2 * (1.0 / 5.0 + x2 * (-1.0 / 7.0 + x2 * (1.0 / 9.0))));
    return v * (2.0 * atan_x_over_x * inv_w);
  }
  const double sn = std::sqrt(sn2);
  const double angle = 2.0 * std::atan2(sn, q.w());
  return v * (angle / sn);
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
  const double inv_norm =
      1.0 / std::sqrt(y[kQuat] * y[kQuat] + y[kQuat + 1] * y[kQuat + 1] +
                      y[kQuat + 2] * y[kQuat + 2] + y[kQuat + 3] * y[kQuat + 3]);
  k.q = Eigen::Quaterniond(y[kQuat] * inv_norm, y[kQuat + 1] * inv_norm, y[kQuat + 2] * inv_norm,
                           y[kQuat + 3] * inv_norm);
  k.A = k.q.toRotationMatrix();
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
  // theta + beta by the addition theorem; cos/sin of the constant beta kept
  // per thread): a sincos is ~70 instructions, 4 % of a right-hand side.
  const double sn = std::sin(k.theta), cs = std::cos(k.theta);
  k.sc = detail::EvalSliderCrankSinCos(parts.slider_crank, sn, cs);

  thread_local double cached_beta = std::numeric_limits<double>::quiet_NaN();
  thread_local double cos_beta = 1.0, sin_beta = 0.0;
  if (!(c.unbalance_angle == cached_beta)) {
    cached_beta = c.unbalance_angle;
    cos_beta = std::cos(cached_beta);
    sin_beta = std::sin(cached_beta);
  }
  const double ecc = c.mass > 0 ? c.unbalance / c.mass : 0.0;
  const double ca = cs * cos_beta - sn * sin_beta, sa = sn * cos_beta + cs * sin_beta;
  k.p_crank = c.axis_point + Eigen::Vector3d(ecc * ca, ecc * sa, c.cg_height);
  k.dp_crank = Eigen::Vector3d(-ecc * sa, ecc * ca, 0.0);
  k.ddp_crank = Eigen::Vector3d(-ecc * ca, -ecc * sa, 0.0);

  const SliderCrankGeometry& g = parts.slider_crank;
  k.p_piston = c.axis_point + Eigen::Vector3d(k.sc.s, g.pin_offset, g.pin_height);
  k.dp_piston = Eigen::Vector3d(k.sc.ds, 0.0, 0.0);
  k.ddp_piston = Eigen::Vector3d(k.sc.dds, 0.0, 0.0);
}

}  // namespace sprung
