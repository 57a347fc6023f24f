// Shared by the fuzz targets: each defines FUZZ_ENTRY(name) with the body
// run on one input; InputError is the expected outcome for bad input, any
// other exception or a crash is a finding.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <unistd.h>

#include "sprung/errors.h"

namespace sprung::fuzz {

/// Writes the input to a per-process temporary file with the given extension.
inline std::filesystem::path TempFile(const uint8_t* data, size_t size, const char* ext) {
  const auto p = std::filesystem::temp_directory_path() /
                 ("sprung_fuzz_" + std::to_string(::getpid()) + ext);
  std::ofstream(p, std::ios::binary).write(reinterpret_cast<const char*>(data), size);
  return p;
}

}  // namespace sprung::fuzz

#ifdef SPRUNG_FUZZ_REGRESSION
#define FUZZ_ENTRY(name) int name(const uint8_t* data, size_t size)
#else
#define FUZZ_ENTRY(name)                                                       \
  int name(const uint8_t* data, size_t size);                                  \
  extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {    \
    return name(data, size);                                                   \
  }                                                                            \
  int name(const uint8_t* data, size_t size)
#endif
