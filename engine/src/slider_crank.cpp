#include "sprung/slider_crank.h"

#include "slider_crank_internal.h"

#include <cmath>
#include <numbers>

namespace sprung {

double SliderCrankGeometry::PistonArea() const {
  return std::numbers::pi * bore * bore / 4.0;
}

SliderCrankState EvalSliderCrank(const SliderCrankGeometry& g, double theta) {
  return detail::EvalSliderCrankSinCos(g, std::sin(theta), std::cos(theta));
}

SliderCrankState detail::EvalSliderCrankSinCos(const SliderCrankGeometry& g, double sn,
                                               double cs) {
  const double e = g.eccentricity;
  const double w = e * sn - g.pin_offset;  // lateral offset of the crank pin from the pin line
  const double dw = e * cs;
  const double ddw = -e * sn;
  const double root = std::sqrt(g.rod_length * g.rod_length - w * w);
  SliderCrankState out;
  out.s = e * cs + root;
  out.ds = -e * sn - w * dw / root;
  out.dds = -e * cs - (dw * dw + w * ddw) / root - (w * dw) * (w * dw) / (root * root * root);
  return out;
}

}  // namespace sprung
