// Writing JSON result files (summaries, run metadata, optimisation results).
#pragma once

#include <filesystem>
#include <nlohmann/json_fwd.hpp>
#include <string>

namespace sprung::report {

/// Text of `value`, pretty-printed with `indent` spaces (compact on one line if
/// indent < 0). Doubles are written in shortest round-trip form (they read back
/// bit-identical); NaN and infinities, which JSON cannot hold, become null.
/// Invalid UTF-8 in strings is replaced by U+FFFD instead of throwing.
std::string DumpJson(const nlohmann::json& value, int indent = 2);

/// Writes DumpJson(value, indent) plus a final newline to `path` atomically
/// (tmp + rename; parent folders created). Throws InputError if the file
/// cannot be written.
void WriteJson(const std::filesystem::path& path, const nlohmann::json& value, int indent = 2);

}  // namespace sprung::report
