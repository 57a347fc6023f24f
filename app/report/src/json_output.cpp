#include "sprung/report/json_output.h"

#include <nlohmann/json.hpp>

#include "sprung/atomic_file.h"

namespace sprung::report {

std::string DumpJson(const nlohmann::json& value, int indent) {
  return value.dump(indent, ' ', /*ensure_ascii=*/false, nlohmann::json::error_handler_t::replace);
}

void WriteJson(const std::filesystem::path& path, const nlohmann::json& value, int indent) {
  std::string text = DumpJson(value, indent);
  text += '\n';
  WriteFileAtomic(path, text);
}

}  // namespace sprung::report
