// The built-in element registry. To add an effect: write
// engine/src/elements/<effect>.cpp ending with SPRUNG_ELEMENT_FACTORY(<id>, Make...)
// and SPRUNG_ELEMENT_DECLARATION(<id>, Declare...), and add ONE line
// X(<id>, "<case section>") below. The declaration says what the element models,
// its keys and its fit forms (sprung/effect_form.h).
#include "elements/registry.h"

namespace sprung {

// clang-format off
#define SPRUNG_ELEMENT_LIST(X)                                                                 \
  X(gravity, "gravity") \
  X(spring, "spring") \
  X(discharge_tube, "discharge_tube") \
  X(stopper, "stopper") \
  X(motor, "motor") \
  X(friction, "friction") \
  X(friction_ripple, "friction_ripple") \
  X(gas, "gas") \
  X(motor_pulsation, "motor_pulsation") \
  X(motor_buildup, "motor_buildup") \
  X(oil_damping, "oil_damping") \
  X(placebo_force, "placebo_force") \
  X(placebo_drift, "placebo_drift")
// clang-format on

#define SPRUNG_DECLARE_FACTORY(id, section)                                       \
  std::unique_ptr<ForceElement> ElementFactory_##id(const CaseNode&, int,         \
                                                    const ElementBuildContext&);  \
  const EffectDeclaration& ElementDeclaration_##id();
SPRUNG_ELEMENT_LIST(SPRUNG_DECLARE_FACTORY)
#undef SPRUNG_DECLARE_FACTORY

const ElementRegistry& ElementRegistry::Builtin() {
  static const ElementRegistry registry = [] {
    ElementRegistry r;
#define SPRUNG_REGISTER(id, section) \
  r.Register({section, ElementDeclaration_##id().models, &ElementFactory_##id});
    SPRUNG_ELEMENT_LIST(SPRUNG_REGISTER)
#undef SPRUNG_REGISTER
    return r;
  }();
  return registry;
}

std::vector<const EffectDeclaration*> EngineEffectDeclarations() {
  std::vector<const EffectDeclaration*> out;
#define SPRUNG_DECLARATION(id, section) out.push_back(&ElementDeclaration_##id());
  SPRUNG_ELEMENT_LIST(SPRUNG_DECLARATION)
#undef SPRUNG_DECLARATION
  for (const auto& d : CoreEffectDeclarations()) out.push_back(&d);
  return out;
}

}  // namespace sprung
