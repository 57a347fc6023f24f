// The blank trimming of the sheet readers (CSV and XLSX). Lines are split by
// the engine's one CSV splitter (sprung::SplitCsvLine, csv.h).
#pragma once

#include <string>
#include <string_view>

namespace sprung::doe::internal {

/// `s` without leading and trailing blanks (space, tab, CR, LF).
std::string TrimBlanks(std::string_view s);

}  // namespace sprung::doe::internal
