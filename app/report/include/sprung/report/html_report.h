// Self-contained HTML reports: one file with inline CSS and inline SVG figures
// that opens in any browser and can be mailed or archived as it is.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "sprung/report/table.h"

namespace sprung::report {

/// How a data table is shown in a report.
struct TableFormat {
  std::string caption;         ///< shown above the table ("" = none)
  int significant_digits = 6;  ///< for doubles (printf %g), 1..17
  /// Per-column override of significant_digits (0 = use the default); may be
  /// shorter than the number of columns.
  std::vector<int> column_digits;
  /// Show at most this many rows (0 = all) and say how many were left out.
  std::size_t max_rows = 0;
  /// Throws InputError for digits outside 1..17 (0 allowed in column_digits).
  void Validate() const;
};

/// Builds an HTML report block by block, in order. Texts are escaped (a '<' in
/// a label shows as '<'). Sections and subsections get anchors and a table of
/// contents at the top.
class HtmlReport {
 public:
  /// @param title the report title (h1 and the browser tab)
  explicit HtmlReport(std::string title);

  /// Version string for the footer, e.g. "sprung 0.1.0 (git abc123)".
  void SetProgramVersion(std::string version) { version_ = std::move(version); }
  /// Replaces the "generated at" text, which defaults to the UTC time at
  /// construction ("2026-12-13 15:41:37 UTC"); set a fixed text for
  /// byte-reproducible reports.
  void SetGeneratedAt(std::string text) { generated_at_ = std::move(text); }

  /// New section (h2, numbered "1", "2"...; listed in the table of contents).
  void AddSection(const std::string& title);
  /// New subsection (h3, numbered "1.1"...) of the current section.
  void AddSubsection(const std::string& title);
  /// A paragraph of plain text; line breaks in `text` are kept.
  void AddParagraph(const std::string& text);
  /// A two-column table of names and values (case parameters, summary
  /// figures). Put units in the names ("mass_kg") or the string values.
  void AddKeyValues(const std::vector<std::pair<std::string, Cell>>& items,
                    const std::string& caption = "", int significant_digits = 6);
  /// A data table; numbers are right-aligned. Throws InputError if the table
  /// is not rectangular or the format is invalid.
  void AddTable(const Table& table, const TableFormat& format = {});
  /// Same, default format with a caption.
  void AddTable(const Table& table, const std::string& caption);
  /// A figure from SVG text (e.g. RenderSvg output), numbered "Figure N",
  /// embedded inline (XML prologue dropped, ids made unique per figure).
  void AddFigure(const std::string& svg, const std::string& caption = "");
  /// Preformatted text (logs, case files) in a monospace box.
  void AddPreformatted(const std::string& text);
  /// A highlighted note (blue) or warning (orange).
  void AddNote(const std::string& text);
  void AddWarning(const std::string& text);
  /// Raw HTML inserted as it is: only for trusted, well-formed markup.
  void AddRawHtml(const std::string& html);

  std::size_t figure_count() const { return figures_; }

  /// The whole document (UTF-8).
  std::string Html() const;
  /// Writes Html() to `path` atomically (tmp + rename; folders created).
  /// Throws InputError if it cannot be written.
  void Write(const std::filesystem::path& path) const;

 private:
  struct TocEntry {
    int level;  // 2 or 3
    std::string number, title, id;
  };
  std::string title_;
  std::string version_;
  std::string generated_at_;
  std::vector<std::string> blocks_;  // HTML fragments in order
  std::vector<TocEntry> toc_;
  int section_ = 0;
  int subsection_ = 0;
  std::size_t figures_ = 0;
  std::size_t tables_ = 0;
};

/// Escapes text for HTML and SVG/XML (& < > " ').
std::string HtmlEscape(const std::string& text);

/// Prepares SVG text for inline use in HTML: drops everything before "<svg"
/// (XML declaration, doctype) and gnuplot's <title>, and prefixes every id
/// (and the references to it) with `id_prefix` so figures do not clash.
std::string InlineSvg(const std::string& svg, const std::string& id_prefix);

}  // namespace sprung::report
