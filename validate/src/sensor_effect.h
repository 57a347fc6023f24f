// Declaration of the measurement-side effects of [sensor] (sensor_effect.cpp).
#pragma once

#include "sprung/effect_form.h"

namespace sprung::validate::internal {

/// sensor_position and sensor_orientation, as an EffectDeclaration.
const EffectDeclaration& SensorEffectDeclaration();

}  // namespace sprung::validate::internal
