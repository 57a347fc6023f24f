#include "fuzz_common.h"
#include "sprung/csv.h"

FUZZ_ENTRY(FuzzCsv) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  for (bool missing : {false, true}) {
    sprung::CsvReadOptions o;
    o.allow_missing = missing;
    try {
      sprung::ParseCsv(text, "fuzz.csv", o);
    } catch (const sprung::InputError&) {
    }
  }
  return 0;
}
