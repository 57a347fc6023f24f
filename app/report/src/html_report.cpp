#include "sprung/report/html_report.h"

#include <algorithm>
#include <cctype>
#include <ctime>
#include <set>
#include <sstream>

#include "sprung/atomic_file.h"
#include "sprung/errors.h"

namespace sprung::report {

namespace {

const char kCss[] = R"css(
:root { --fg:#1d2330; --muted:#5b6472; --line:#d9dde3; --accent:#1f5fa8; }
* { box-sizing: border-box; }
body { font-family: "Segoe UI", Helvetica, Arial, sans-serif; color: var(--fg);
       max-width: 1100px; margin: 0 auto; padding: 24px 28px 40px; line-height: 1.45;
       font-size: 15px; background: #ffffff; }
h1 { font-size: 26px; margin: 0 0 4px; }
h2 { font-size: 20px; margin: 32px 0 10px; padding-bottom: 4px; border-bottom: 2px solid var(--line); }
h3 { font-size: 16px; margin: 22px 0 8px; }
.meta { color: var(--muted); font-size: 13px; margin-bottom: 18px; }
nav.toc { background: #f6f7f9; border: 1px solid var(--line); border-radius: 6px;
          padding: 10px 18px; margin: 12px 0 20px; font-size: 14px; }
nav.toc ul { margin: 4px 0; padding-left: 20px; }
nav.toc a { color: var(--accent); text-decoration: none; }
nav.toc a:hover { text-decoration: underline; }
.tablewrap { overflow-x: auto; margin: 8px 0 16px; }
table { border-collapse: collapse; font-size: 13.5px; }
caption { caption-side: top; text-align: left; font-weight: 600; padding: 4px 0; color: var(--muted); }
th, td { border: 1px solid var(--line); padding: 3px 9px; vertical-align: top; }
th { background: #eef1f5; text-align: left; font-weight: 600; white-space: nowrap; }
tbody tr:nth-child(even) td { background: #fafbfc; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap;
         font-family: "DejaVu Sans Mono", Consolas, monospace; font-size: 12.5px; }
table.kv th { width: 1%; }
.more { color: var(--muted); font-size: 13px; font-style: italic; }
figure { margin: 14px 0 22px; text-align: center; }
figure svg { max-width: 100%; height: auto; }
figcaption { color: var(--muted); font-size: 13.5px; margin-top: 4px; }
pre { background: #f6f7f9; border: 1px solid var(--line); border-radius: 4px; padding: 8px 12px;
      overflow-x: auto; font-size: 12.5px; line-height: 1.35; }
.note, .warning { border-left: 5px solid; border-radius: 3px; padding: 8px 12px; margin: 10px 0; }
.note { background: #eef5fd; border-color: #3b82c4; }
.warning { background: #fff4e5; border-color: #e08a00; }
.note b, .warning b { margin-right: 6px; }
footer { margin-top: 40px; padding-top: 8px; border-top: 1px solid var(--line);
         color: var(--muted); font-size: 12.5px; }
@media print { nav.toc { display: none; } body { max-width: none; } h2 { page-break-after: avoid; }
               figure { page-break-inside: avoid; } }
)css";

std::string NowUtc() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[64];
  std::strftime(buf, sizeof(buf), "%Y-%m-%d %H:%M:%S UTC", &tm);
  return buf;
}

// Escaped text with line breaks as <br>.
std::string EscapeLines(const std::string& text) {
  std::string e = HtmlEscape(text);
  std::string out;
  out.reserve(e.size());
  for (char c : e) {
    if (c == '\n') {
      out += "<br>\n";
    } else if (c != '\r') {
      out += c;
    }
  }
  return out;
}

bool IsNumber(const Cell& c) {
  return std::holds_alternative<double>(c) || std::holds_alternative<long long>(c);
}

bool IdChar(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.' ||
         c == ':';
}

}  // namespace

std::string HtmlEscape(const std::string& text) {
  std::string out;
  out.reserve(text.size() + text.size() / 8);
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string InlineSvg(const std::string& svg, const std::string& id_prefix) {
  std::string s;
  const std::size_t start = svg.find("<svg");
  s = start == std::string::npos ? svg : svg.substr(start);
  if (const std::size_t t = s.find("<title>Gnuplot</title>"); t != std::string::npos) {
    s.erase(t, 22);
  }
  // Collect ids.
  std::set<std::string> ids;
  for (std::size_t pos = 0; (pos = s.find("id=", pos)) != std::string::npos; pos += 3) {
    if (pos == 0 || !std::isspace(static_cast<unsigned char>(s[pos - 1]))) continue;
    const char q = pos + 3 < s.size() ? s[pos + 3] : '\0';
    if (q != '\'' && q != '"') continue;
    const std::size_t end = s.find(q, pos + 4);
    if (end == std::string::npos) break;
    ids.insert(s.substr(pos + 4, end - pos - 4));
  }
  if (ids.empty() || id_prefix.empty()) return s;
  // Rewrite definitions (id='x') and references ('#x', "#x", (#x)).
  std::string out;
  out.reserve(s.size() + ids.size() * id_prefix.size() * 4);
  for (std::size_t i = 0; i < s.size();) {
    const bool def = s.compare(i, 3, "id=") == 0 && i > 0 &&
                     std::isspace(static_cast<unsigned char>(s[i - 1])) && i + 3 < s.size() &&
                     (s[i + 3] == '\'' || s[i + 3] == '"');
    const bool ref =
        s[i] == '#' && i > 0 && (s[i - 1] == '\'' || s[i - 1] == '"' || s[i - 1] == '(');
    if (def || ref) {
      const std::size_t name_start = def ? i + 4 : i + 1;
      std::size_t name_end = name_start;
      while (name_end < s.size() && IdChar(s[name_end])) ++name_end;
      const std::string name = s.substr(name_start, name_end - name_start);
      if (ids.count(name)) {
        out.append(s, i, name_start - i);
        out += id_prefix;
        out += name;
        i = name_end;
        continue;
      }
    }
    out += s[i];
    ++i;
  }
  return out;
}

void TableFormat::Validate() const {
  if (significant_digits < 1 || significant_digits > 17) {
    throw InputError("table format: significant_digits = " + std::to_string(significant_digits) +
                     ", expected 1 to 17");
  }
  for (std::size_t i = 0; i < column_digits.size(); ++i) {
    if (column_digits[i] < 0 || column_digits[i] > 17) {
      throw InputError("table format: column_digits[" + std::to_string(i) +
                       "] = " + std::to_string(column_digits[i]) + ", expected 0 (default) to 17");
    }
  }
}

HtmlReport::HtmlReport(std::string title) : title_(std::move(title)), generated_at_(NowUtc()) {}

void HtmlReport::AddSection(const std::string& title) {
  ++section_;
  subsection_ = 0;
  const std::string number = std::to_string(section_);
  const std::string id = "sec-" + number;
  toc_.push_back({2, number, title, id});
  blocks_.push_back("<h2 id=\"" + id + "\">" + number + "&nbsp;&nbsp;" + HtmlEscape(title) +
                    "</h2>\n");
}

void HtmlReport::AddSubsection(const std::string& title) {
  if (section_ == 0) section_ = 1;  // a subsection before any section: number it 1.x
  ++subsection_;
  const std::string number = std::to_string(section_) + "." + std::to_string(subsection_);
  const std::string id = "sec-" + std::to_string(section_) + "-" + std::to_string(subsection_);
  toc_.push_back({3, number, title, id});
  blocks_.push_back("<h3 id=\"" + id + "\">" + number + "&nbsp;&nbsp;" + HtmlEscape(title) +
                    "</h3>\n");
}

void HtmlReport::AddParagraph(const std::string& text) {
  blocks_.push_back("<p>" + EscapeLines(text) + "</p>\n");
}

void HtmlReport::AddKeyValues(const std::vector<std::pair<std::string, Cell>>& items,
                              const std::string& caption, int significant_digits) {
  if (significant_digits < 1 || significant_digits > 17) {
    throw InputError("key-value table: significant_digits = " + std::to_string(significant_digits) +
                     ", expected 1 to 17");
  }
  std::ostringstream s;
  s << "<div class=\"tablewrap\"><table class=\"kv\">\n";
  if (!caption.empty()) s << "<caption>" << HtmlEscape(caption) << "</caption>\n";
  s << "<tbody>\n";
  for (const auto& [key, value] : items) {
    s << "<tr><th>" << HtmlEscape(key) << "</th><td" << (IsNumber(value) ? " class=\"num\"" : "")
      << ">" << EscapeLines(CellToDisplayText(value, significant_digits)) << "</td></tr>\n";
  }
  s << "</tbody></table></div>\n";
  blocks_.push_back(s.str());
}

void HtmlReport::AddTable(const Table& table, const std::string& caption) {
  TableFormat format;
  format.caption = caption;
  AddTable(table, format);
}

void HtmlReport::AddTable(const Table& table, const TableFormat& format) {
  table.Validate();
  format.Validate();
  ++tables_;
  std::ostringstream s;
  s << "<div class=\"tablewrap\"><table class=\"data\">\n";
  if (!format.caption.empty()) {
    s << "<caption>Table " << tables_ << ": " << HtmlEscape(format.caption) << "</caption>\n";
  }
  s << "<thead><tr>";
  for (std::size_t c = 0; c < table.columns.size(); ++c) {
    s << "<th>" << HtmlEscape(table.columns[c]) << "</th>";
  }
  s << "</tr></thead>\n<tbody>\n";
  const std::size_t shown =
      format.max_rows == 0 ? table.rows.size() : std::min(format.max_rows, table.rows.size());
  for (std::size_t r = 0; r < shown; ++r) {
    s << "<tr>";
    for (std::size_t c = 0; c < table.columns.size(); ++c) {
      const Cell& cell = table.rows[r][c];
      int digits = format.significant_digits;
      if (c < format.column_digits.size() && format.column_digits[c] > 0) {
        digits = format.column_digits[c];
      }
      s << (IsNumber(cell) ? "<td class=\"num\">" : "<td>")
        << HtmlEscape(CellToDisplayText(cell, digits)) << "</td>";
    }
    s << "</tr>\n";
  }
  s << "</tbody></table>\n";
  if (shown < table.rows.size()) {
    const std::size_t hidden = table.rows.size() - shown;
    s << "<p class=\"more\">" << hidden << (hidden == 1 ? " more row" : " more rows")
      << " not shown (" << shown << " of " << table.rows.size() << " shown).</p>\n";
  }
  s << "</div>\n";
  blocks_.push_back(s.str());
}

void HtmlReport::AddFigure(const std::string& svg, const std::string& caption) {
  ++figures_;
  const std::string prefix = "fig" + std::to_string(figures_) + "-";
  std::string html = "<figure id=\"figure-" + std::to_string(figures_) + "\">\n";
  html += InlineSvg(svg, prefix);
  html += "\n<figcaption>Figure " + std::to_string(figures_);
  if (!caption.empty()) html += ": " + HtmlEscape(caption);
  html += "</figcaption>\n</figure>\n";
  blocks_.push_back(std::move(html));
}

void HtmlReport::AddPreformatted(const std::string& text) {
  blocks_.push_back("<pre>" + HtmlEscape(text) + "</pre>\n");
}

void HtmlReport::AddNote(const std::string& text) {
  blocks_.push_back("<div class=\"note\"><b>Note</b>" + EscapeLines(text) + "</div>\n");
}

void HtmlReport::AddWarning(const std::string& text) {
  blocks_.push_back("<div class=\"warning\"><b>Warning</b>" + EscapeLines(text) + "</div>\n");
}

void HtmlReport::AddRawHtml(const std::string& html) { blocks_.push_back(html + "\n"); }

std::string HtmlReport::Html() const {
  std::ostringstream s;
  s << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
    << "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
    << "<meta name=\"generator\" content=\"" << HtmlEscape(version_.empty() ? "sprung" : version_)
    << "\">\n"
    << "<title>" << HtmlEscape(title_) << "</title>\n<style>" << kCss << "</style>\n</head>\n"
    << "<body>\n<header>\n<h1>" << HtmlEscape(title_) << "</h1>\n"
    << "<div class=\"meta\">Generated " << HtmlEscape(generated_at_);
  if (!version_.empty()) s << " by " << HtmlEscape(version_);
  s << "</div>\n</header>\n";
  if (!toc_.empty()) {
    s << "<nav class=\"toc\"><b>Contents</b>\n<ul>\n";
    bool in_sub = false;
    for (std::size_t i = 0; i < toc_.size(); ++i) {
      const TocEntry& e = toc_[i];
      if (e.level == 3 && !in_sub) {
        s << "<ul>\n";
        in_sub = true;
      } else if (e.level == 2 && in_sub) {
        s << "</li>\n</ul></li>\n";
        in_sub = false;
      } else if (i > 0) {
        s << "</li>\n";
      }
      s << "<li><a href=\"#" << e.id << "\">" << e.number << "&nbsp;&nbsp;" << HtmlEscape(e.title)
        << "</a>";
    }
    if (in_sub) s << "</li>\n</ul>";
    s << "</li>\n</ul>\n</nav>\n";
  }
  s << "<main>\n";
  for (const auto& b : blocks_) s << b;
  s << "</main>\n<footer>" << HtmlEscape(title_) << " &middot; generated "
    << HtmlEscape(generated_at_);
  if (!version_.empty()) s << " &middot; " << HtmlEscape(version_);
  s << "</footer>\n</body>\n</html>\n";
  return s.str();
}

void HtmlReport::Write(const std::filesystem::path& path) const { WriteFileAtomic(path, Html()); }

}  // namespace sprung::report
