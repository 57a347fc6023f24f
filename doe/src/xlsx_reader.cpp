// Minimal XLSX worksheet reader: libzip for the package, pugixml for the XML.
// Reads values only (no styles, no formulas evaluation: the cached value <v>
// of a formula cell is used).
#include <zip.h>

#include <charconv>
#include <cstring>
#include <map>
#include <pugixml.hpp>

#include "delimited_line.h"
#include "sheet_reader.h"
#include "sprung/errors.h"

namespace sprung::doe::internal {

namespace {

std::string_view LocalName(const char* name) {
  std::string_view n(name);
  const auto colon = n.find(':');
  return colon == std::string_view::npos ? n : n.substr(colon + 1);
}

pugi::xml_node Child(pugi::xml_node parent, std::string_view local) {
  for (pugi::xml_node n : parent.children()) {
    if (n.type() == pugi::node_element && LocalName(n.name()) == local) return n;
  }
  return {};
}

// Concatenated text of all <t> descendants except those inside <rPh>
// (phonetic runs).
void CollectText(pugi::xml_node node, std::string* out) {
  for (pugi::xml_node n : node.children()) {
    if (n.type() != pugi::node_element) continue;
    const auto ln = LocalName(n.name());
    if (ln == "t") {
      *out += n.child_value();
    } else if (ln != "rPh") {
      CollectText(n, out);
    }
  }
}

class ZipArchive {
 public:
  explicit ZipArchive(const std::filesystem::path& path) : path_(path) {
    int err = 0;
    zip_ = zip_open(path.c_str(), ZIP_RDONLY, &err);
    if (zip_ == nullptr) {
      zip_error_t ze;
      zip_error_init_with_code(&ze, err);
      std::string msg = zip_error_strerror(&ze);
      zip_error_fini(&ze);
      throw InputError(path.string() + ": cannot open as an XLSX (zip) file: " + msg);
    }
  }
  ~ZipArchive() {
    if (zip_ != nullptr) zip_discard(zip_);
  }
  ZipArchive(const ZipArchive&) = delete;
  ZipArchive& operator=(const ZipArchive&) = delete;

  bool Has(const std::string& name) const { return zip_name_locate(zip_, name.c_str(), 0) >= 0; }

  std::string Read(const std::string& name) const {
    zip_stat_t st;
    zip_stat_init(&st);
    if (zip_stat(zip_, name.c_str(), 0, &st) != 0 || !(st.valid & ZIP_STAT_SIZE)) {
      throw InputError(path_.string() + ": not a valid XLSX file: part '" + name + "' is missing");
    }
    zip_file_t* f = zip_fopen(zip_, name.c_str(), 0);
    if (f == nullptr) {
      throw InputError(path_.string() + ": cannot read part '" + name + "' of the XLSX file");
    }
    std::string data(static_cast<std::size_t>(st.size), '\0');
    std::size_t got = 0;
    while (got < data.size()) {
      const zip_int64_t n = zip_fread(f, data.data() + got, data.size() - got);
      if (n <= 0) break;
      got += static_cast<std::size_t>(n);
    }
    zip_fclose(f);
    if (got != data.size()) {
      throw InputError(path_.string() + ": truncated part '" + name + "' in the XLSX file");
    }
    return data;
  }

  pugi::xml_document ReadXml(const std::string& name) const {
    const std::string data = Read(name);
    pugi::xml_document doc;
    const pugi::xml_parse_result r =
        doc.load_buffer(data.data(), data.size(), pugi::parse_default | pugi::parse_ws_pcdata);
    if (!r) {
      throw InputError(path_.string() + ": bad XML in part '" + name + "' at offset " +
                       std::to_string(r.offset) + ": " + r.description());
    }
    return doc;
  }

 private:
  std::filesystem::path path_;
  zip_t* zip_ = nullptr;
};

std::string ResolveTarget(const std::string& target) {
  if (!target.empty() && target[0] == '/') return target.substr(1);
  std::string t = target;
  std::string base = "xl/";
  while (t.rfind("../", 0) == 0) {  // rare; relative to xl/
    t = t.substr(3);
    base.clear();
  }
  return base + t;
}

}  // namespace

SheetTable ReadXlsxSheet(const std::filesystem::path& path, const std::string& sheet) {
  ZipArchive zip(path);

  // Workbook: sheet names and relationship ids.
  pugi::xml_document wb = zip.ReadXml("xl/workbook.xml");
  pugi::xml_node sheets = Child(Child(wb, "workbook"), "sheets");
  std::vector<std::pair<std::string, std::string>> names_ids;
  for (pugi::xml_node s : sheets.children()) {
    if (LocalName(s.name()) != "sheet") continue;
    std::string rid;
    for (pugi::xml_attribute a : s.attributes()) {
      if (LocalName(a.name()) == "id" && std::strchr(a.name(), ':') != nullptr) rid = a.value();
    }
    names_ids.emplace_back(s.attribute("name").value(), rid);
  }
  if (names_ids.empty()) throw InputError(path.string() + ": the workbook has no worksheet");
  std::size_t chosen = 0;
  if (!sheet.empty()) {
    chosen = names_ids.size();
    for (std::size_t i = 0; i < names_ids.size(); ++i) {
      if (names_ids[i].first == sheet) chosen = i;
    }
    if (chosen == names_ids.size()) {
      std::string list;
      for (const auto& [n, id] : names_ids) list += (list.empty() ? "'" : ", '") + n + "'";
      throw InputError(path.string() + ": no worksheet named '" + sheet + "'; the workbook has " +
                       list);
    }
  }

  // Relationship -> part name.
  std::string part;
  if (zip.Has("xl/_rels/workbook.xml.rels")) {
    pugi::xml_document rels = zip.ReadXml("xl/_rels/workbook.xml.rels");
    for (pugi::xml_node r : Child(rels, "Relationships").children()) {
      if (LocalName(r.name()) == "Relationship" &&
          names_ids[chosen].second == r.attribute("Id").value()) {
        part = ResolveTarget(r.attribute("Target").value());
      }
    }
  }
  if (part.empty()) part = "xl/worksheets/sheet" + std::to_string(chosen + 1) + ".xml";

  // Shared strings.
  std::vector<std::string> shared;
  if (zip.Has("xl/sharedStrings.xml")) {
    pugi::xml_document sst = zip.ReadXml("xl/sharedStrings.xml");
    for (pugi::xml_node si : Child(sst, "sst").children()) {
      if (LocalName(si.name()) != "si") continue;
      std::string s;
      CollectText(si, &s);
      shared.push_back(std::move(s));
    }
  }

  SheetTable t;
  t.path = path;
  t.sheet = names_ids[chosen].first;
  pugi::xml_document ws = zip.ReadXml(part);
  pugi::xml_node data = Child(Child(ws, "worksheet"), "sheetData");
  std::size_t next_row = 1;
  for (pugi::xml_node row : data.children()) {
    if (LocalName(row.name()) != "row") continue;
    std::size_t row_no = row.attribute("r").as_ullong(0);
    if (row_no == 0) row_no = next_row;
    next_row = row_no + 1;
    std::vector<SheetCell> cells;
    std::size_t next_col = 0;
    for (pugi::xml_node c : row.children()) {
      if (LocalName(c.name()) != "c") continue;
      std::size_t col = next_col;
      const char* ref = c.attribute("r").value();
      if (*ref != '\0' && !ColumnFromReference(ref, &col)) {
        throw InputError(path.string() + " [" + t.sheet + "] row " + std::to_string(row_no) +
                         ": bad cell reference '" + ref + "'");
      }
      next_col = col + 1;
      const std::string type = c.attribute("t").value();
      const char* v = Child(c, "v").child_value();
      SheetCell cell;
      if (type == "s") {
        std::size_t idx = 0;
        const auto res = std::from_chars(v, v + std::strlen(v), idx);
        if (res.ec != std::errc() || idx >= shared.size()) {
          throw InputError(t.Source() + " cell " + ColumnLetters(col) + std::to_string(row_no) +
                           ": bad shared string index '" + v + "'");
        }
        cell.text = shared[idx];
      } else if (type == "inlineStr") {
        CollectText(Child(c, "is"), &cell.text);
      } else if (type == "str" || type == "e" || type == "d") {
        cell.text = v;
      } else if (type == "b") {
        cell.text = (std::strcmp(v, "1") == 0) ? "TRUE" : "FALSE";
      } else {  // "n" or absent: a number
        cell.text = v;
        if (*v != '\0') {
          double x = 0;
          const auto res = std::from_chars(v, v + std::strlen(v), x);
          if (res.ec == std::errc() && *res.ptr == '\0') {
            cell.numeric = true;
            cell.number = x;
          }
        }
      }
      cell.text = TrimBlanks(cell.text);
      if (cells.size() <= col) cells.resize(col + 1);
      cells[col] = std::move(cell);
    }
    bool all_empty = true;
    for (const auto& c : cells) all_empty = all_empty && c.text.empty();
    if (!all_empty) {
      t.rows.push_back(std::move(cells));
      t.row_number.push_back(row_no);
    }
  }
  if (t.rows.empty()) throw InputError(t.Source() + ": the sheet is empty (no header row)");
  return t;
}

}  // namespace sprung::doe::internal
