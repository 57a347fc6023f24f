#include "sprung/slider_crank.h"

#include <cmath>
#include <numbers>

namespace sprung {

double SliderCrankGeometry::PistonArea() const {
  return std::numbers::pi * bore * bore / 4.0;
}

SliderCrankState EvalSliderCrank(const SliderCrankGeometry& g, double theta) {
  const double e = g.eccentricity;
  const double sn = std::sin(theta), cs = std::cos(theta);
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
