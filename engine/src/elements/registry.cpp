// The built-in element registry. To add an effect: write
// engine/src/elements/<effect>.cpp ending with SPRUNG_ELEMENT_FACTORY(<id>, Make...)
// and add ONE line X(<id>, "<case section>", "<description>") below.
#include "elements/registry.h"

namespace sprung {

// clang-format off
#define SPRUNG_ELEMENT_LIST(X)                                                                 \
  X(gravity,        "gravity",        "gravity on the three parts; g vector (default 9.81 m/s^2 down)") \
  X(spring,         "spring",         "helical suspension spring [[spring]]: axial and lateral laws (linear, exponential, table), damping, stress") \
  X(discharge_tube, "discharge_tube", "discharge tube: translational and rotational stiffness and damping at a block port") \
  X(stopper,        "stopper",        "stopper [[stopper]]: radial or planar clearance, Hunt-Crossley contact") \
  X(motor,          "motor",          "induction motor: Kloss or tabulated torque-speed curve, on/off times, scale factors") \
  X(friction,       "friction",       "bearing friction: viscous and regularised Coulomb torque on the crank") \
  X(gas,            "gas",            "cylinder pressure on the piston: prescribed time series, indicator-diagram map, or thermo (ideal-gas cylinder, valves, plenum)") \
  X(motor_pulsation, "motor_pulsation", "effect: double-line-frequency pulsating torque of a single-phase motor, a T_m cos(4 pi f_line t + phase)") \
  X(motor_buildup,  "motor_buildup",  "effect: electrical torque build-up at switch-on, T_m (1 - exp(-(t - t_on)/tau))") \
  X(oil_damping,    "oil_damping",    "viscous damping of the block by the oil sump (effect, off unless present)") \
  X(placebo_force,  "placebo_force",  "placebo (non-physical, for diagnose): seeded band-limited random force a s(t) on the block CG along a fixed direction") \
  X(placebo_drift,  "placebo_drift",  "placebo (non-physical, for diagnose): force a t on the block CG growing linearly in time along a fixed direction")
// clang-format on

#define SPRUNG_DECLARE_FACTORY(id, section, description)                          \
  std::unique_ptr<ForceElement> ElementFactory_##id(const CaseNode&, int,         \
                                                    const ElementBuildContext&);
SPRUNG_ELEMENT_LIST(SPRUNG_DECLARE_FACTORY)
#undef SPRUNG_DECLARE_FACTORY

const ElementRegistry& ElementRegistry::Builtin() {
  static const ElementRegistry registry = [] {
    ElementRegistry r;
#define SPRUNG_REGISTER(id, section, description) r.Register({section, description, &ElementFactory_##id});
    SPRUNG_ELEMENT_LIST(SPRUNG_REGISTER)
#undef SPRUNG_REGISTER
    return r;
  }();
  return registry;
}

}  // namespace sprung
