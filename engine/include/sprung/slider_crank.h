// Slider-crank kinematics (model.md section 2).
#pragma once

#include <Eigen/Core>

namespace sprung {

/// Geometry of the slider-crank, all in metres, block frame B.
struct SliderCrankGeometry {
  double eccentricity = 0.0;  ///< crank radius e, m (stroke = 2e)
  double rod_length = 0.0;    ///< connecting rod L, m (L > e + |delta|)
  double pin_offset = 0.0;    ///< piston-pin offset delta along y_B, m
  double pin_height = 0.0;    ///< z_p of the piston pin above the axis point a, m
  double bore = 0.0;          ///< cylinder bore, m
  double PistonArea() const;  ///< A_p = pi bore^2 / 4, m^2
};

/// Piston position s(theta) along x_B and its first two derivatives.
struct SliderCrankState {
  double s = 0.0;    ///< m
  double ds = 0.0;   ///< ds/dtheta, m/rad
  double dds = 0.0;  ///< d2s/dtheta2, m/rad^2
};

/// s(theta) = e cos(theta) + sqrt(L^2 - (e sin(theta) - delta)^2), theta in rad
/// (0 = top dead centre). Precondition: L > e + |delta| (checked at case load).
SliderCrankState EvalSliderCrank(const SliderCrankGeometry& g, double theta);

}  // namespace sprung
