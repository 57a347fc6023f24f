#include "fuzz_common.h"
#include "sprung/case_loader.h"

// A case text, parsed and built from the household case's folder so that its
// data files resolve.
FUZZ_ENTRY(FuzzCase) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const auto dir = std::filesystem::path(SPRUNG_SOURCE_DIR) / "cases" / "household-r600a";
    sprung::CaseFile f = sprung::CaseFile::Parse(text, dir / "fuzz.toml");
    sprung::BuildModel(f);
    (void)f.ToToml();
  } catch (const sprung::InputError&) {
  }
  return 0;
}
