// Slider-crank kinematics from sin and cos of the crank angle, for callers
// that already have them (the right-hand side computes one sincos per call).
#pragma once

#include <cmath>

#include "sprung/slider_crank.h"

namespace sprung::detail {

/// EvalSliderCrank(g, theta) given sin(theta) and cos(theta). (Inline: once
/// in every right-hand side's kinematics.)
inline SliderCrankState EvalSliderCrankSinCos(const SliderCrankGeometry& g, double sn,
                                              double cs) {
  const double e = g.eccentricity;
  const double w = e * sn - g.pin_offset;  // lateral offset of the crank pin from the pin line
  const double dw = e * cs;
  const double ddw = -e * sn;
  const double X = g.rod_length * g.rod_length - w * w;
  const double root = std::sqrt(X);
  // One division instead of three, and that one beside the square root
  // rather than after it (1 / root = root / X): both on the right-hand side's
  // critical path (latency, bench/README.md sixth and eighth passes).
  const double inv_root = root * (1.0 / X);
  SliderCrankState out;
  out.s = e * cs + root;
  out.ds = -e * sn - w * dw * inv_root;
  out.dds = -e * cs - (dw * dw + w * ddw) * inv_root -
            (w * dw) * (w * dw) * (inv_root * inv_root * inv_root);
  return out;
}

}  // namespace sprung::detail
