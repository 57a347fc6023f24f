#include "fuzz_common.h"
#include "sprung/geometry/mesh.h"

FUZZ_ENTRY(FuzzMesh) {
  for (const char* ext : {".off", ".stl", ".obj", ".ply"}) {
    const auto p = sprung::fuzz::TempFile(data, size, ext);
    try {
      const auto m = sprung::geometry::ReadMesh(p, 1e-3);
      if (m.faces.size() < 2000) (void)sprung::geometry::CheckMesh(m, "fuzz");
    } catch (const sprung::InputError&) {
    }
    std::filesystem::remove(p);
  }
  return 0;
}
