#pragma once

#include <string>
#include <vector>

// Interface shared by simbody_bench.cpp (C++20, sprung) and simbody_model.cpp
// (C++17: Simbody 3.7's headers do not compile as C++20): plain C++17, no Simbody or sprung types.
namespace sbx {
constexpr double kPi = 3.14159265358979323846;
// Sampled outputs: time (s), sensor displacement d = r + A b - b (m, S) and its
// rate (m/s, only in step mode), crank speed (rpm).
struct Trace {
  std::vector<double> t, dx, dy, dz, vx, vy, vz, rpm;
};
enum class SbMethod { kRKM, kRKF, kRK3, kCPodes };
struct SbRun {
  bool ok = false;
  Trace trace;
  long steps = 0, realizations = 0;
  double wall_s = 0;   // whole run, s
  double setup_s = 0;  // building the system and its initial state, s
};
// One start/stop event of the household case in Simbody from sprung's
// equilibrium state y_eq (r, quaternion w x y z, theta), sampled at rate_hz,
// or, with rate_hz <= 0, at every accepted step and at the window edges
// (with the sensor velocity, for Hermite peak detection as sprung does).
SbRun RunSimbody(const std::string& map_csv, const std::vector<double>& y_eq, SbMethod method,
                 double accuracy, double rate_hz);
// Largest block acceleration (translational m/s^2 and angular rad/s^2 of the
// Free mobilizer) at y_eq with zero speeds, the crank locked and the motor off:
// ~0 if y_eq is a static equilibrium of the Simbody model too.
double SimbodyStaticResidual(const std::string& map_csv, const std::vector<double>& y_eq);
}  // namespace sbx
