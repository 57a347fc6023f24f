#include "fuzz_common.h"
#include "sprung/validate/measurement.h"

FUZZ_ENTRY(FuzzMeasurement) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  for (bool fill : {false, true}) {
    sprung::validate::MeasurementReadOptions o;
    o.fill_gaps = fill;
    try {
      sprung::validate::ParseMeasurement(text, "fuzz_bench.csv", o);
    } catch (const sprung::InputError&) {
    }
  }
  return 0;
}
