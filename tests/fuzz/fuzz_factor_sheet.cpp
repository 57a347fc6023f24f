#include "fuzz_common.h"
#include "sprung/doe/factors.h"

FUZZ_ENTRY(FuzzFactorSheet) {
  for (const char* ext : {".csv", ".xlsx"}) {
    const auto p = sprung::fuzz::TempFile(data, size, ext);
    try {
      sprung::doe::ReadFactorSheet(p);
    } catch (const sprung::InputError&) {
    }
    try {
      sprung::doe::ReadDesignSheet(p);
    } catch (const sprung::InputError&) {
    }
    std::filesystem::remove(p);
  }
  return 0;
}
