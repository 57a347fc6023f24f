// The measurement-side effects of the [sensor] section, declared through the
// same data structure as the engine's effects (sprung/effect_form.h): the
// accelerometer sits away from its stated point, or its axes are tilted
// against the block's (the virtual sensor of measurement.cpp reads
// sensor.point and sensor.orientation).
#include "sensor_effect.h"

#include <string>
#include <vector>

#include "sprung/case_file.h"

namespace sprung::validate::internal {

namespace {

namespace ef = effect_form;

std::vector<double> SensorPoint(const CaseFile& base) {
  return base.Exists("sensor.point") ? ef::Values(base, "sensor.point", "m")
                                     : std::vector<double>{0, 0, 0};
}

std::vector<CaseAssignment> AssignPosition(const CaseFile& base, std::span<const double> x,
                                           bool display) {
  const std::vector<double> p0 = SensorPoint(base);
  const std::vector<double> p = {p0[0] + x[0], p0[1] + x[1], p0[2] + x[2]};
  return {{"sensor.point", ef::Quoted(ef::VectorText(p, "mm")), true,
           display ? "# was " + ef::VectorText(p0, "mm") : ""}};
}

std::string AdaptOrientation(const CaseFile& base, EffectForm& form) {
  if (!base.Exists("sensor.orientation")) return "";
  const auto o0 = ef::Values(base, "sensor.orientation", "rad");
  for (std::size_t i = 0; i < 3; ++i) {
    EffectParameter& p = form.parameters[i];
    p.start = o0[i];
    p.lower = o0[i] - 0.2;
    p.upper = o0[i] + 0.2;
    p.plausible_low = o0[i] - 0.1;
    p.plausible_high = o0[i] + 0.1;
  }
  form.refit = true;
  return "";
}

std::vector<CaseAssignment> AssignOrientation(const CaseFile&, std::span<const double> x, bool) {
  return {{"sensor.orientation", ef::Quoted(ef::VectorText(x, "deg"))}};
}

EffectDeclaration Declare() {
  EffectDeclaration d;
  d.section = "sensor";
  d.models = "the accelerometer on the block: where it sits and how its axes are turned";
  d.keys = {{"point", "m", "", "\"[45, 40, 20] mm\"", "accelerometer position on the block (B)"},
            {"orientation", "rad", "\"[0, 0, 0] deg\"", "",
             "rotation vector of the sensor axes against the block's"}};
  EffectForm pos;
  pos.name = "sensor_position";
  pos.description = "accelerometer position error: offset (dx, dy, dz) from the nominal point in B";
  pos.order = 100;
  // A sensor placed by hand on a marked point: within 5 mm.
  for (const char* n : {"dx", "dy", "dz"})
    pos.parameters.push_back({n, "mm", 0, -0.01, 0.01, -0.005, 0.005,
                              "a sensor placed by hand on a marked point, within 5 mm"});
  pos.assign = &AssignPosition;
  EffectForm ori;
  ori.name = "sensor_orientation";
  ori.description =
      "accelerometer mounting error: rotation (rx, ry, rz) of its axes against the block's";
  ori.order = 110;
  // A sensor glued or screwed by hand sits within a few degrees.
  for (const char* n : {"rx", "ry", "rz"})
    ori.parameters.push_back({n, "deg", 0, -0.2, 0.2, -0.1, 0.1,
                              "glued or screwed by hand: within 0.1 rad of the case's value"});
  ori.adapt = &AdaptOrientation;
  ori.assign = &AssignOrientation;
  d.forms = {pos, ori};
  return d;
}

}  // namespace

const EffectDeclaration& SensorEffectDeclaration() {
  static const EffectDeclaration declaration = Declare();
  return declaration;
}

}  // namespace sprung::validate::internal
