// Slider-crank kinematics from sin and cos of the crank angle, for callers
// that already have them (the right-hand side computes one sincos per call).
#pragma once

#include "sprung/slider_crank.h"

namespace sprung::detail {

/// EvalSliderCrank(g, theta) given sin(theta) and cos(theta).
SliderCrankState EvalSliderCrankSinCos(const SliderCrankGeometry& g, double sn, double cs);

}  // namespace sprung::detail
