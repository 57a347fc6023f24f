// Layout of the state vector shared by the dynamics, the integrator adapter
// and every observer. Mechanical part (model.md section 1):
//   y[0..2]   r      block origin in S, m
//   y[3..6]   q      unit quaternion (w, x, y, z), rotation A from B to S
//   y[7]      theta  crank angle relative to the block, rad (0 = TDC)
//   y[8..10]  v      dr/dt in S, m/s
//   y[11..13] omega  block angular velocity in B, rad/s
//   y[14]     Omega  crank speed relative to the block, rad/s
//   y[15..]   states added by force elements/effects (gas, motor lag...)
#pragma once

namespace sprung::state {

inline constexpr int kR = 0;
inline constexpr int kQuat = 3;
inline constexpr int kTheta = 7;
inline constexpr int kV = 8;
inline constexpr int kOmegaBlock = 11;
inline constexpr int kOmegaCrank = 14;
inline constexpr int kNumMechanical = 15;
/// Generalised speeds u = (v, omega, Omega): 7 of them.
inline constexpr int kNumSpeeds = 7;

}  // namespace sprung::state
