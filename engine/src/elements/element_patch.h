// Typed parameter patches of built elements (engine-internal): a DoE run's
// model derived from the study's base model by setting the factors' values
// straight into copies of the elements they feed (ModelTemplate::Patch and
// PatchInto, sprung/case_loader.h), without the case document or the factory.
//
// What a key means stays with the element: each patchable element sets a
// key through the same constants (unit, range) its factory reads it with,
// and builds the copy with a constructor from the base element that shares
// the base element's identity and output channels
// (ForceElement::SameIdentityAs), then sets the parameters into it and
// recomputes the derived constants as the factory's constructor does. A key, form or value the element does not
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

/// Writes `patches` into `copy`, a copy of `element` (a run's model holds
/// it shared): a new copy when `copy` is empty; else a copy this function
/// made of `element` before (a thread's run model reused run after run,
/// ModelTemplate::PatchInto), whose parameters are then set in place to
/// `element`'s with `patches` applied and its derived constants recomputed
/// as the constructor does, without allocation: the same numbers as a new
/// copy. `element` (a base model's) is only read. false when refused (see
/// above); `copy` then holds unspecified parameters until patched again.
/// The elements that take patches: springs (spring.cpp), the discharge
/// tube (discharge_tube.cpp), the motor (motor.cpp).
bool PatchElement(const ForceElement& element, std::span<const ElementPatch> patches,
                  std::shared_ptr<ForceElement>& copy);

bool PatchSpring(const ForceElement& element, std::span<const ElementPatch> patches,
                 std::shared_ptr<ForceElement>& copy);
bool PatchDischargeTube(const ForceElement& element, std::span<const ElementPatch> patches,
                        std::shared_ptr<ForceElement>& copy);
bool PatchMotor(const ForceElement& element, std::span<const ElementPatch> patches,
                std::shared_ptr<ForceElement>& copy);

}  // namespace sprung::detail
