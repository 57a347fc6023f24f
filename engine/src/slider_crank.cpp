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

}  // namespace sprung
