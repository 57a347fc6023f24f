// Typed parameter patches of built elements (engine-internal): a DoE run's
// model derived from the study's base model by setting the factors' values
// straight into copies of the elements they feed (ModelTemplate::Patch,
// sprung/case_loader.h), without the case document or the factory.
//
// What a key means stays with the element: each patchable element sets a
// key through the same constants (unit, range) its factory reads it with,
// and builds the copy with a constructor from the base element and the new
// parameters that recomputes the derived constants as the factory's
// constructor does and shares the base element's identity and output
// channels (ForceElement::SameIdentityAs). A key, form or value the element does not
// take as its factory would (another law type, out of range, a key it
// does not patch) gives nullptr: the caller then takes the factory's path,
// which also gives the factory's message.
#pragma once

#include <memory>
#include <span>
#include <string_view>

#include "sprung/force_element.h"

namespace sprung::detail {

/// One value for one key of an element.
struct ElementPatch {
  /// The key relative to the element's table (the shared defaults such as
  /// [spring_law] are addressed the same way): "axial.k",
  /// "installed_compression", "k_translational", "torque_scale".
  std::string_view key;
  /// The value in SI, as the factory's getter would return it; a vector key
  /// takes it for every component.
  double si = 0.0;
};

/// A copy of `element` with `patches` applied (made shared: a run's model
/// holds it so), or nullptr (see above). The
/// elements that take patches: springs (spring.cpp), the discharge tube
/// (discharge_tube.cpp), the motor (motor.cpp).
std::shared_ptr<const ForceElement> PatchedElement(const ForceElement& element,
                                                   std::span<const ElementPatch> patches);

std::shared_ptr<const ForceElement> PatchedSpring(const ForceElement& element,
                                                  std::span<const ElementPatch> patches);
std::shared_ptr<const ForceElement> PatchedDischargeTube(const ForceElement& element,
                                                         std::span<const ElementPatch> patches);
std::shared_ptr<const ForceElement> PatchedMotor(const ForceElement& element,
                                                 std::span<const ElementPatch> patches);

}  // namespace sprung::detail
