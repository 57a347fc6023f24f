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

std::vector<std::string> SplitDelimitedLine(std::string_view line, char sep, bool trim_unquoted) {
  std::vector<std::string> out;
  std::string cur;
  bool quoted = false, was_quoted = false;
  auto finish = [&] {
    out.push_back(trim_unquoted && !was_quoted ? TrimBlanks(cur) : std::move(cur));
    cur.clear();
    was_quoted = false;
  };
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"') {
        if (i + 1 < line.size() && line[i + 1] == '"') {
          cur += '"';
          ++i;
        } else {
          quoted = false;
        }
      } else {
        cur += c;
      }
    } else if (c == '"') {
      quoted = true;
      was_quoted = true;
    } else if (c == sep) {
      finish();
    } else if (c != '\r') {
      cur += c;
    }
  }
  finish();
  return out;
}

}  // namespace sprung::doe::internal
