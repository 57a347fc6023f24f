// One parser of a delimited text line (CSV and its ';' / tab variants),
// shared by the factor-sheet reader and the results-table reader, and the
// blank trimming of the sheet readers (CSV and XLSX).
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace sprung::doe::internal {

/// `s` without leading and trailing blanks (space, tab, CR, LF).
std::string TrimBlanks(std::string_view s);

/// Splits `line` at `sep`. Double quotes protect separators, "" inside quotes
/// is a literal quote, a '\r' outside quotes is dropped (CRLF files). With
/// `trim_unquoted`, blanks around a field that was not quoted are removed.
std::vector<std::string> SplitDelimitedLine(std::string_view line, char sep, bool trim_unquoted);

}  // namespace sprung::doe::internal
