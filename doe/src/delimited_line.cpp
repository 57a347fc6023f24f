#include "delimited_line.h"

namespace sprung::doe::internal {

namespace {
bool IsDelimitedBlank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }
}  // namespace

std::string TrimBlanks(std::string_view s) {
  std::size_t b = 0, e = s.size();
  while (b < e && IsDelimitedBlank(s[b])) ++b;
  while (e > b && IsDelimitedBlank(s[e - 1])) --e;
  return std::string(s.substr(b, e - b));
}

}  // namespace sprung::doe::internal
