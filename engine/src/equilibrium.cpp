#include "sprung/equilibrium.h"

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "sprung/dynamics.h"
#include "sprung/state.h"

namespace sprung {

namespace {

std::vector<double> InitialStateVector(const Model& model) {
  std::vector<double> y(model.NumStates(), 0.0);
  y[state::kQuat] = 1.0;
  y[state::kTheta] = model.simulation().theta0;
  if (const PrescribedDrive* drive = model.drive()) {  // the given motion at t = 0
    const DriveSample d = drive->Eval(0.0);
    y[state::kTheta] = d.theta;
    y[state::kOmegaCrank] = d.omega;
  }
  const auto& el = model.elements();
  for (std::size_t i = 0; i < el.size(); ++i) {
    const int n = el[i]->NumStates();
    if (n > 0)
      el[i]->InitialStates(model, std::span<double>(y.data() + model.StateOffset(i), n));
  }
  return y;
}

void SetPose(std::vector<double>& y, const Eigen::Vector3d& r, const Eigen::Quaterniond& q) {
  for (int i = 0; i < 3; ++i) y[state::kR + i] = r(i);
  y[state::kQuat] = q.w();
  y[state::kQuat + 1] = q.x();
  y[state::kQuat + 2] = q.y();
  y[state::kQuat + 3] = q.z();
}

Vector6d BlockForces(DynamicsWorkspace& ws, const std::vector<double>& y) {
  Kinematics k;
  ComputeKinematics(ws.model(), 0.0, y.data(), k);
  ForceAccumulator f;
  ws.GeneralisedForces(k, y.data(), f, nullptr);
  return f.Q().head<6>();
}

}  // namespace

const std::array<const char*, 6>& ModalCoordinateNames() {
  static const std::array<const char*, 6> names = {"x", "y", "z", "roll", "pitch", "yaw"};
  return names;
}

Equilibrium SolveEquilibrium(const Model& model) {
  Equilibrium eq;
  DynamicsWorkspace ws(model);
  std::vector<double> y = InitialStateVector(model);
  Vector6d x = Vector6d::Zero();  // r, phi (absolute rotation vector)
  auto state_of = [&](const Vector6d& xx) {
    std::vector<double> yy = y;
    SetPose(yy, xx.head<3>(), RotationVectorToQuaternion(xx.tail<3>()));
    return yy;
  };
  const double weight = model.TotalMass() * 9.81 + 1.0;
  auto residual = [&](const Vector6d& xx) {
    Vector6d r = BlockForces(ws, state_of(xx));
    return r;
  };
  Vector6d R = residual(x);
  const double tol = 1e-11 * weight;
  int it = 0;
  for (; it < 100 && R.cwiseAbs().maxCoeff() > tol; ++it) {
    Matrix6d J;
    for (int j = 0; j < 6; ++j) {
      const double h = 1e-7;
      Vector6d xp = x, xm = x;
      xp(j) += h;
      xm(j) -= h;
      J.col(j) = (residual(xp) - residual(xm)) / (2 * h);
    }
    const Vector6d dx = J.fullPivLu().solve(-R);
    if (!dx.allFinite()) break;
    // Backtracking line search on |R|.
    double alpha = 1.0;
    Vector6d xn = x + dx, Rn = residual(xn);
    while (Rn.norm() > R.norm() * (1 - 1e-4 * alpha) && alpha > 1e-4) {
      alpha *= 0.5;
      xn = x + alpha * dx;
      Rn = residual(xn);
    }
    x = xn;
    R = Rn;
    if (dx.norm() * alpha < 1e-15) break;
  }
  eq.iterations = it;
  eq.residual = R.cwiseAbs().maxCoeff();
  eq.y = state_of(x);
  eq.r = x.head<3>();
  eq.phi = x.tail<3>();
  {
    std::vector<double> y0 = InitialStateVector(model);
    eq.cg_displacement = ws.SystemCg(0.0, eq.y.data()) - ws.SystemCg(0.0, y0.data());
  }
  eq.ok = eq.residual <= 1e-6 * weight && eq.y.size() > 0 && x.allFinite();
  if (!eq.ok) {
    eq.message = "static equilibrium not found: residual " + std::to_string(eq.residual) +
                 " after " + std::to_string(it) +
                 " Newton iterations (is the suspension able to carry the weight?)";
  }
  return eq;
}

ModalResult ModalAnalysis(const Model& model, const Equilibrium& eq) {
  ModalResult out;
  if (!eq.ok) {
    out.message = "no equilibrium: " + eq.message;
    return out;
  }
  DynamicsWorkspace ws(model);
  Kinematics k;
  ComputeKinematics(model, 0.0, eq.y.data(), k);
  Matrix7d M7;
  Vector7d h7;
  ws.MassMatrixAndBias(k, M7, h7);
  out.M = M7.topLeftCorner<6, 6>();

  const Eigen::Quaterniond q0 = k.q;
  auto forces = [&](const Vector6d& dx, const Vector6d& du) {
    std::vector<double> y = eq.y;
    const Eigen::Quaterniond q = (q0 * RotationVectorToQuaternion(dx.tail<3>())).normalized();
    SetPose(y, eq.r + dx.head<3>(), q);
    for (int i = 0; i < 6; ++i) y[state::kV + i] = du(i);
    y[state::kOmegaCrank] = 0.0;
    return BlockForces(ws, y);
  };
  for (int j = 0; j < 6; ++j) {
    const double h = 1e-7;
    Vector6d e = Vector6d::Zero();
    e(j) = h;
    out.K.col(j) = -(forces(e, Vector6d::Zero()) - forces(-e, Vector6d::Zero())) / (2 * h);
    out.C.col(j) = -(forces(Vector6d::Zero(), e) - forces(Vector6d::Zero(), -e)) / (2 * h);
  }
  // Undamped: eigenvalues of M^-1 K.
  // Both eigenproblems on Eigen::MatrixXd: one instantiation of the solver
  // instead of a fixed-size one per size (6 and 12), which was the heaviest
  // compile of the engine (release 38 s; sanitized -O2 -g 116 s, CI ninja
  // logs) for no measurable run-time gain (once per case).
  const Matrix6d MinvK = out.M.ldlt().solve(out.K);
  Eigen::EigenSolver<Eigen::MatrixXd> es(Eigen::MatrixXd{MinvK});
  if (es.info() != Eigen::Success) {
    out.message = "eigenvalue solver failed";
    return out;
  }
  // Damped: state-space eigenvalues.
  Eigen::MatrixXd S = Eigen::MatrixXd::Zero(12, 12);
  S.topRightCorner(6, 6).setIdentity();
  S.bottomLeftCorner(6, 6) = -MinvK;
  S.bottomRightCorner(6, 6) = -out.M.ldlt().solve(out.C);
  Eigen::EigenSolver<Eigen::MatrixXd> ess(S, false);
  std::vector<std::complex<double>> damped;
  for (int i = 0; i < 12; ++i)
    if (ess.eigenvalues()(i).imag() > 0) damped.push_back(ess.eigenvalues()(i));

  const auto& names = ModalCoordinateNames();
  for (int i = 0; i < 6; ++i) {
    Mode m;
    const double lam = es.eigenvalues()(i).real();
    m.frequency_hz = std::sqrt(std::max(0.0, lam)) / (2 * std::numbers::pi);
    Vector6d v = es.eigenvectors().col(i).real();
    const Eigen::Index imax = [&] {
      Eigen::Index idx;
      v.cwiseAbs().maxCoeff(&idx);
      return idx;
    }();
    v /= v(imax);
    m.shape = v;
    const Vector6d Mv = out.M * v;
    double total = 0;
    for (int j = 0; j < 6; ++j) total += std::abs(v(j) * Mv(j));
    for (int j = 0; j < 6; ++j) m.energy_share[j] = total > 0 ? std::abs(v(j) * Mv(j)) / total : 0;
    int dom = 0;
    for (int j = 1; j < 6; ++j)
      if (m.energy_share[j] > m.energy_share[dom]) dom = j;
    static const char* labels[6] = {"lateral x", "lateral y", "vertical z", "roll", "pitch", "yaw"};
    // Coupled modes (the second coordinate carries at least 60 % of the
    // dominant one's energy) are named by both, e.g. "pitch + roll".
    int second = dom == 0 ? 1 : 0;
    for (int j = 0; j < 6; ++j)
      if (j != dom && m.energy_share[j] > m.energy_share[second]) second = j;
    m.label = labels[dom];
    if (m.energy_share[second] >= 0.6 * m.energy_share[dom])
      m.label += std::string(" + ") + labels[second];
    (void)names;
    // Damping ratio from the damped eigenvalue closest in |lambda|.
    const double w = std::sqrt(std::max(0.0, lam));
    double best = 1e300;
    for (const auto& d : damped) {
      const double dist = std::abs(std::abs(d) - w);
      if (dist < best) {
        best = dist;
        m.damping_ratio = -d.real() / std::abs(d);
      }
    }
    out.modes.push_back(m);
  }
  std::sort(out.modes.begin(), out.modes.end(),
            [](const Mode& a, const Mode& b) { return a.frequency_hz < b.frequency_hz; });
  out.ok = true;
  return out;
}

}  // namespace sprung
