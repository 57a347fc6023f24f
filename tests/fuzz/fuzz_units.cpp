#include "fuzz_common.h"
#include "sprung/units.h"

FUZZ_ENTRY(FuzzUnits) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  for (const char* unit : {"N/m", "kg m^2", "1", "rad/s", "Pa"}) {
    try {
      sprung::ParseQuantity(text, unit);
    } catch (const sprung::InputError&) {
    }
  }
  try {
    sprung::ParseUnit(text);
  } catch (const sprung::InputError&) {
  }
  return 0;
}
