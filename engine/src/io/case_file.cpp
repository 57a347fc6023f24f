// Case files: TOML with explicit units. See sprung/case_file.h.
//
// The document is a toml::table owned by CaseFile::Impl; CaseNode keeps an
// opaque pointer to one of its tables. Usage is tracked per node pointer
// (`used`) and the keys every table was asked for (`requested`, also the
// absent ones) feed the "did you mean" suggestions of CheckAllKeysUsed().
#include "sprung/case_file.h"

#include <toml++/toml.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <mutex>
#include <set>
#include <sstream>
#include <unordered_map>
#include <unordered_set>
#include <utility>
#include <variant>

#include "io/io_internal.h"
#include "sprung/errors.h"
#include "sprung/units.h"

namespace sprung {

struct CaseFile::Impl {
  std::filesystem::path path;
  std::string path_string;  // as given to the TOML parser (source path of nodes)
  toml::table doc;

  std::mutex mutex;  // guards the two members below (getters are const)
  std::unordered_set<const toml::node*> used;
  std::unordered_map<const toml::node*, std::vector<std::string>> requested;

  // toml++ does not copy a node's source region when it copies a node (and
  // offers no setter), so a copied document keeps the positions of the nodes
  // it copied from the file here, keyed by its own nodes (see the copy
  // constructor). Empty for a parsed document, whose nodes carry their own.
  // A vector sorted by node address (one allocation per copy; a hash map
  // allocated per node and made a DoE run's model building ~30 % slower).
  using NodePosition = std::pair<const toml::node*, toml::source_position>;
  std::vector<NodePosition> copied_positions;
  std::size_t node_count = 0;

  // While set (RecordReads), every value a CaseNode getter looks up is
  // appended here (single-threaded use only: the model builder's own copy).
  std::vector<const void*>* read_log = nullptr;  // nodes of the parsed document (to reserve copied_positions)

  static bool ByNode(const NodePosition& a, const toml::node* n) { return a.first < n; }
  std::vector<NodePosition>::const_iterator FindCopied(const toml::node* n) const {
    const auto it =
        std::lower_bound(copied_positions.begin(), copied_positions.end(), n, ByNode);
    return it != copied_positions.end() && it->first == n ? it : copied_positions.end();
  }

  // Where `n` was read from the file (1-based line and column); line 0 for a
  // node that was not (set by an override, or the root).
  toml::source_position Position(const toml::node* n) const {
    if (!copied_positions.empty()) {
      const auto it = FindCopied(n);
      if (it != copied_positions.end()) return it->second;
    }
    // The parser gives all nodes of a document one path: compare pointers first.
    const toml::source_region& src = n->source();
    if (src.begin.line > 0 && src.path &&
        (src.path == doc.source().path || *src.path == path_string)) {
      return src.begin;
    }
    return {};
  }

  void MarkUsed(const toml::node* n) {
    std::lock_guard lock(mutex);
    used.insert(n);
  }
  bool IsUsed(const toml::node* n) {
    std::lock_guard lock(mutex);
    return used.count(n) > 0;
  }
  void Request(const toml::node* table, std::string_view key) {
    std::lock_guard lock(mutex);
    auto& keys = requested[table];
    if (std::find(keys.begin(), keys.end(), key) == keys.end()) keys.emplace_back(key);
  }
  std::vector<std::string> Requested(const toml::node* table) {
    std::lock_guard lock(mutex);
    const auto it = requested.find(table);
    return it == requested.end() ? std::vector<std::string>{} : it->second;
  }
  // Forgets a node about to be replaced, and everything below it.
  void Forget(const toml::node* n) {
    std::lock_guard lock(mutex);
    ForgetLocked(n);
  }
  void ForgetLocked(const toml::node* n) {
    used.erase(n);
    requested.erase(n);
    // A new node may reuse the address: it is no longer from the file.
    if (const auto it = FindCopied(n); it != copied_positions.end()) {
      copied_positions[static_cast<std::size_t>(it - copied_positions.begin())].second = {};
    }
    if (const auto* t = n->as_table()) {
      for (auto&& [k, v] : *t) ForgetLocked(&v);
    } else if (const auto* a = n->as_array()) {
      for (const auto& v : *a) ForgetLocked(&v);
    }
  }
};

namespace {

using detail::FormatDouble;
using detail::QuoteForMessage;

// Records in `positions` the file position of every node of `from` for the
// same node of `to`, a copy of `from` (same structure).
// (Unsorted: the caller sorts.)
void CopyPositions(const CaseFile::Impl& from_impl, const toml::node& from, const toml::node& to,
                   std::vector<CaseFile::Impl::NodePosition>* positions) {
  const toml::source_position pos = from_impl.Position(&from);
  if (pos.line > 0) positions->emplace_back(&to, pos);
  if (const auto* t = from.as_table()) {
    auto it = to.as_table()->begin();
    for (auto&& [k, v] : *t) {
      CopyPositions(from_impl, v, it->second, positions);
      ++it;
    }
  } else if (const auto* a = from.as_array()) {
    const auto* b = to.as_array();
    for (std::size_t i = 0; i < a->size(); ++i) {
      CopyPositions(from_impl, *a->get(i), *b->get(i), positions);
    }
  }
}

std::size_t CountNodes(const toml::node& n) {
  std::size_t count = 1;
  if (const auto* t = n.as_table()) {
    for (auto&& [k, v] : *t) count += CountNodes(v);
  } else if (const auto* a = n.as_array()) {
    for (const auto& v : *a) count += CountNodes(v);
  }
  return count;
}

bool IsBareKey(std::string_view k) {
  if (k.empty()) return false;
  for (char c : k) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '-';
    if (!ok) return false;
  }
  return true;
}

std::string TomlString(std::string_view s) {
  // A TOML basic string with the escapes TOML requires.
  std::string out = "\"";
  for (char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    switch (ch) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      case '\r':
        out += "\\r";
        break;
      case '\b':
        out += "\\b";
        break;
      case '\f':
        out += "\\f";
        break;
      default:
        if (c < 0x20 || c == 0x7f) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out += ch;
        }
    }
  }
  return out + "\"";
}

std::string RenderKey(std::string_view k) { return IsBareKey(k) ? std::string(k) : TomlString(k); }

std::string RenderFloat(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  std::string s = FormatDouble(v);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";  // stay a float
  return s;
}

const char* TypeName(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::table:
      return "a table";
    case toml::node_type::array:
      return "an array";
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a number";
    case toml::node_type::boolean:
      return "a boolean";
    case toml::node_type::date:
      return "a date";
    case toml::node_type::time:
      return "a time";
    case toml::node_type::date_time:
      return "a date-time";
    default:
      return "nothing";
  }
}

// One-line TOML rendering of a value (inline tables and arrays included).
std::string RenderInline(const toml::node& n) {
  if (const auto* s = n.as_string()) return TomlString(s->get());
  if (const auto* f = n.as_floating_point()) return RenderFloat(f->get());
  if (const auto* i = n.as_integer()) return std::to_string(i->get());
  if (const auto* b = n.as_boolean()) return b->get() ? "true" : "false";
  if (const auto* a = n.as_array()) {
    std::string out = "[";
    for (std::size_t k = 0; k < a->size(); ++k) {
      out += k ? ", " : "";
      out += RenderInline(*a->get(k));
    }
    return out + "]";
  }
  if (const auto* t = n.as_table()) {
    std::string out = "{";
    bool first = true;
    for (auto&& [key, value] : *t) {
      out += first ? " " : ", ";
      first = false;
      out += RenderKey(key.str()) + " = " + RenderInline(value);
    }
    return out + (first ? "}" : " }");
  }
  std::ostringstream os;  // dates and times
  n.visit([&](auto&& x) { os << x; });
  return os.str();
}

// Keys of a table in document order (nodes without a source line last).
std::vector<std::pair<std::string, const toml::node*>> OrderedEntries(const CaseFile::Impl& impl,
                                                                      const toml::table& t) {
  struct Entry {
    toml::source_position pos;
    std::pair<std::string, const toml::node*> kv;
  };
  std::vector<Entry> e;
  e.reserve(t.size());
  for (auto&& [key, value] : t) e.push_back({impl.Position(&value), {std::string(key.str()), &value}});
  std::stable_sort(e.begin(), e.end(), [](const Entry& a, const Entry& b) {
    const auto la = a.pos.line, lb = b.pos.line;
    const auto ka = la == 0 ? std::numeric_limits<toml::source_index>::max() : la;
    const auto kb = lb == 0 ? std::numeric_limits<toml::source_index>::max() : lb;
    if (ka != kb) return ka < kb;
    if (a.pos.column != b.pos.column) return a.pos.column < b.pos.column;
    return a.kv.first < b.kv.first;
  });
  std::vector<std::pair<std::string, const toml::node*>> out;
  out.reserve(e.size());
  for (auto& x : e) out.push_back(std::move(x.kv));
  return out;
}

bool IsArrayOfTables(const toml::node& n) {
  const auto* a = n.as_array();
  return a && !a->empty() && a->is_array_of_tables();
}

void EmitTable(const CaseFile::Impl& impl, const toml::table& t, const std::string& prefix,
               std::string* out) {
  const auto entries = OrderedEntries(impl, t);
  for (const auto& [key, node] : entries) {
    if ((node->is_table() && !node->as_table()->is_inline()) || IsArrayOfTables(*node)) continue;
    *out += RenderKey(key) + " = " + RenderInline(*node) + "\n";
  }
  for (const auto& [key, node] : entries) {
    const std::string path = prefix.empty() ? RenderKey(key) : prefix + "." + RenderKey(key);
    if (node->is_table() && !node->as_table()->is_inline()) {
      *out += "\n[" + path + "]\n";
      EmitTable(impl, *node->as_table(), path, out);
    } else if (IsArrayOfTables(*node)) {
      for (const auto& elem : *node->as_array()) {
        *out += "\n[[" + path + "]]\n";
        EmitTable(impl, *elem.as_table(), path, out);
      }
    }
  }
}

std::string NumberForMessage(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

// ---------------------------------------------------------------------------
// Dotted paths: a.b[2].c, spring[*].axial.k, "quoted key".x

struct Segment {
  std::string key;
  std::vector<long> indices;  // -1 = '*'
};

std::vector<Segment> ParsePath(std::string_view p) {
  const auto fail = [&](const std::string& what) -> void {
    throw InputError("path " + QuoteForMessage(p) + ": " + what);
  };
  std::vector<Segment> segs;
  std::size_t i = 0;
  if (detail::Trim(p).empty()) fail("empty path");
  for (;;) {
    Segment s;
    if (i < p.size() && p[i] == '"') {
      const std::size_t end = p.find('"', i + 1);
      if (end == std::string_view::npos) fail("unterminated quoted key");
      s.key = std::string(p.substr(i + 1, end - i - 1));
      i = end + 1;
    } else {
      const std::size_t start = i;
      while (i < p.size() && p[i] != '.' && p[i] != '[') ++i;
      s.key = std::string(p.substr(start, i - start));
      if (!IsBareKey(s.key)) {
        fail(s.key.empty() ? "empty key" : "bad key " + QuoteForMessage(s.key));
      }
    }
    while (i < p.size() && p[i] == '[') {
      const std::size_t end = p.find(']', i);
      if (end == std::string_view::npos) fail("missing ']'");
      const std::string_view idx = p.substr(i + 1, end - i - 1);
      if (idx == "*") {
        s.indices.push_back(-1);
      } else {
        if (idx.empty() || idx.size() > 9 ||
            !std::all_of(idx.begin(), idx.end(), [](char c) { return c >= '0' && c <= '9'; })) {
          fail("index " + QuoteForMessage(idx) + " must be a number >= 0 or '*'");
        }
        s.indices.push_back(std::stol(std::string(idx)));
      }
      i = end + 1;
    }
    segs.push_back(std::move(s));
    if (i == p.size()) break;
    if (p[i] != '.') fail("unexpected " + QuoteForMessage(p.substr(i, 1)));
    ++i;
    if (i == p.size()) fail("ends with '.'");
  }
  return segs;
}

struct Ref {
  toml::node* node;
  std::string path;
};

std::vector<std::string> TableKeys(const toml::table& t) {
  std::vector<std::string> keys;
  for (auto&& [k, v] : t) keys.emplace_back(k.str());
  return keys;
}

// Applies one index to each ref: arrays are indexed, a single table counts
// as a one-element array.
std::vector<Ref> ApplyIndex(const std::vector<Ref>& in, long index, std::string_view full) {
  std::vector<Ref> out;
  for (const auto& r : in) {
    if (auto* a = r.node->as_array()) {
      if (index < 0) {
        for (std::size_t k = 0; k < a->size(); ++k) {
          out.push_back({a->get(k), r.path + "[" + std::to_string(k) + "]"});
        }
      } else {
        if (static_cast<std::size_t>(index) >= a->size()) {
          throw InputError("path " + QuoteForMessage(full) + ": index " + std::to_string(index) +
                           " out of range, " + r.path + " has " + std::to_string(a->size()) +
                           " elements (indices start at 0)");
        }
        out.push_back(
            {a->get(static_cast<std::size_t>(index)), r.path + "[" + std::to_string(index) + "]"});
      }
    } else if (r.node->is_table() && index <= 0) {
      out.push_back({r.node, r.path + (index < 0 ? "[*]" : "[0]")});
    } else {
      throw InputError("path " + QuoteForMessage(full) + ": " + r.path + " is " +
                       TypeName(*r.node) + ", not an array");
    }
  }
  return out;
}

// Resolves every segment but the last (creating tables if asked); returns the
// parent tables of the final key.
std::vector<Ref> ResolveParents(toml::table& doc, const std::vector<Segment>& segs,
                                std::string_view full, bool create) {
  std::vector<Ref> refs{{&doc, ""}};
  for (std::size_t s = 0; s + 1 < segs.size(); ++s) {
    std::vector<Ref> next;
    for (const auto& r : refs) {
      auto* t = r.node->as_table();
      if (!t) {
        throw InputError("path " + QuoteForMessage(full) + ": " + r.path + " is " +
                         TypeName(*r.node) + ", not a table");
      }
      const std::string child_path = r.path.empty() ? segs[s].key : r.path + "." + segs[s].key;
      toml::node* child = t->get(segs[s].key);
      if (!child) {
        if (!create || !segs[s].indices.empty()) {
          std::string msg =
              "path " + QuoteForMessage(full) + ": no key '" + segs[s].key + "' " +
              (r.path.empty() ? std::string("at the top level") : "in [" + r.path + "]");
          const std::string near = detail::NearestWord(segs[s].key, TableKeys(*t));
          if (!near.empty()) msg += " (did you mean '" + near + "'?)";
          throw InputError(msg);
        }
        child = &t->insert_or_assign(segs[s].key, toml::table{}).first->second;
      }
      std::vector<Ref> step{{child, child_path}};
      for (long idx : segs[s].indices) step = ApplyIndex(step, idx, full);
      next.insert(next.end(), step.begin(), step.end());
    }
    refs = std::move(next);
  }
  for (const auto& r : refs) {
    if (!r.node->is_table()) {
      throw InputError("path " + QuoteForMessage(full) + ": " +
                       (r.path.empty() ? std::string("the top level") : r.path) + " is " +
                       TypeName(*r.node) + ", not a table");
    }
  }
  return refs;
}

// Resolves a full path to the nodes it names (no creation).
std::vector<Ref> ResolveAll(const toml::table& doc, std::string_view full) {
  const auto segs = ParsePath(full);
  auto& mdoc = const_cast<toml::table&>(doc);  // not modified: create = false
  const auto parents = ResolveParents(mdoc, segs, full, false);
  std::vector<Ref> out;
  const Segment& last = segs.back();
  for (const auto& r : parents) {
    auto* t = r.node->as_table();
    toml::node* n = t->get(last.key);
    const std::string p = r.path.empty() ? last.key : r.path + "." + last.key;
    if (!n) {
      std::string msg = "path " + QuoteForMessage(full) + ": no key '" + last.key + "' " +
                        (r.path.empty() ? std::string("at the top level") : "in [" + r.path + "]");
      const std::string near = detail::NearestWord(last.key, TableKeys(*t));
      if (!near.empty()) msg += " (did you mean '" + near + "'?)";
      throw InputError(msg);
    }
    std::vector<Ref> step{{n, p}};
    for (long idx : last.indices) step = ApplyIndex(step, idx, full);
    out.insert(out.end(), step.begin(), step.end());
  }
  return out;
}

toml::table ParseDocument(std::string_view text, const std::string& source) {
  try {
    return toml::parse(text, std::string_view(source));
  } catch (const toml::parse_error& e) {
    const auto& b = e.source().begin;
    std::string where = source;
    if (b.line > 0) where += ":" + std::to_string(b.line) + ":" + std::to_string(b.column);
    throw InputError(where + ": TOML syntax error: " + std::string(e.description()));
  }
}

}  // namespace

// ---------------------------------------------------------------------------
// The read tape (CaseReadTape): each public CaseNode getter starts with
//   if (TapeOn()) return Taped<T>(*this, op, key, texts, numbers, body);
// where `body` calls the same getter on a node (the tape is then off for
// the nested calls: depth > 0).

enum class TapeOp : std::uint8_t {
  kHas, kIsList, kKeys, kScalar, kScalarDefault, kScalarInRange, kScalarInRangeDefault,
  kVector3, kVector3Default, kMatrix3, kVector, kInteger, kIntegerDefault, kBool, kBoolDefault,
  kString, kStringDefault, kChoice, kChoiceDefault, kPath, kTable, kOptionalTable, kTables,
  kCheckAllKeysUsed,
};

using TapeValue =
    std::variant<std::monostate, bool, long, double, Eigen::Vector3d, Eigen::Matrix3d,
                 std::vector<double>, std::string, std::filesystem::path,
                 std::vector<std::string>, CaseNode, std::optional<CaseNode>,
                 std::vector<CaseNode>>;

struct CaseReadTape::Impl {
  struct Entry {
    TapeOp op;
    const void* table;                // the table asked (its identity)
    std::string path;                 // and its path (for a live call on another document)
    std::string key;
    std::vector<std::string> texts;   // the other arguments as given
    std::vector<double> numbers;
    TapeValue value;                  // what the getter returned
    std::vector<const void*> ids;     // the values it looked up
  };
  std::vector<Entry> entries;
  // Same call: same table, getter, key and arguments.
  static bool SameCall(const Entry& a, const Entry& b) {
    return a.table == b.table && a.op == b.op && a.key == b.key && a.texts == b.texts &&
           a.numbers.size() == b.numbers.size() &&
           std::equal(a.numbers.begin(), a.numbers.end(), b.numbers.begin(), [](double x, double y) {
             return x == y || (std::isnan(x) && std::isnan(y));
           });
  }
};

struct CaseReadTape::Memo::Impl {
  std::vector<std::pair<const CaseReadTape::Impl::Entry*, TapeValue>> answers;
};

CaseReadTape::Memo::Memo() : impl_(std::make_unique<Impl>()) {}
CaseReadTape::Memo::~Memo() = default;

namespace {

// This thread's tape (recording or replaying), if any.
struct TapeThread {
  CaseReadTape::Impl* recording = nullptr;
  const CaseReadTape::Impl* replay = nullptr;
  std::size_t next = 0;                          // replay: next entry
  const std::vector<std::size_t>* live = nullptr;
  std::size_t next_live = 0;
  const CaseFile* doc = nullptr;                 // replay: the document of the live calls
  CaseReadTape::Memo::Impl* memo = nullptr;      // replay: earlier answers of live calls
  int depth = 0;                                 // > 0 inside a taped getter
  std::vector<const void*>* ids = nullptr;       // recording: ids of the current call
};
thread_local TapeThread tl_tape;

// Thrown through the replayed code when it asks something the tape does not hold.
struct TapeMismatch {};

bool TapeOn() {
  const TapeThread& t = tl_tape;
  return t.depth == 0 && (t.recording != nullptr || t.replay != nullptr);
}

// The table at a CaseNode path ("", "a.b", "spring[2].axial") in `doc`, or nullptr.
const toml::table* TableAtNodePath(const toml::table& root, std::string_view path) {
  const toml::table* t = &root;
  while (!path.empty()) {
    const std::size_t dot = path.find('.');
    std::string_view seg = path.substr(0, dot);
    path = dot == std::string_view::npos ? std::string_view() : path.substr(dot + 1);
    long index = -1;
    if (const std::size_t br = seg.find('['); br != std::string_view::npos) {
      if (seg.back() != ']') return nullptr;
      index = 0;
      for (char c : seg.substr(br + 1, seg.size() - br - 2)) {
        if (c < '0' || c > '9') return nullptr;
        index = index * 10 + (c - '0');
      }
      seg = seg.substr(0, br);
    }
    const toml::node* n = t->get(seg);
    if (!n) return nullptr;
    if (index >= 0) {
      if (const auto* a = n->as_array()) {
        if (static_cast<std::size_t>(index) >= a->size()) return nullptr;
        n = a->get(static_cast<std::size_t>(index));
      } else if (index != 0) {
        return nullptr;
      }
    }
    t = n->as_table();
    if (!t) return nullptr;
  }
  return t;
}

}  // namespace

struct CaseNodeTape {
  // Leaves the getter's nesting level on every way out.
  struct Depth {
    Depth() { ++tl_tape.depth; }
    ~Depth() { --tl_tape.depth; }
  };

  template <class T, class Body>
  static T Taped(const CaseNode& self, TapeOp op, std::string_view key,
                 std::initializer_list<std::string_view> texts,
                 std::initializer_list<double> numbers, Body&& body,
                 const std::vector<std::string>* list = nullptr) {
    const std::size_t list_size = list ? list->size() : 0;
    TapeThread& t = tl_tape;
    if (t.recording) {
      CaseReadTape::Impl::Entry e{op, self.table_, self.path_, std::string(key), {}, {}, {}, {}};
      for (std::string_view s : texts) e.texts.emplace_back(s);
      if (list) e.texts.insert(e.texts.end(), list->begin(), list->end());
      e.numbers.assign(numbers.begin(), numbers.end());
      std::vector<const void*>* outer = t.ids;
      t.ids = &e.ids;
      struct Restore {
        TapeThread& t;
        std::vector<const void*>* outer;
        ~Restore() { t.ids = outer; }
      } restore{t, outer};
      Depth depth;
      T v = body(self);
      e.value = v;
      t.recording->entries.push_back(std::move(e));
      return v;
    }
    // Replay: the same call as recorded, or the code went another way.
    if (t.next >= t.replay->entries.size()) throw TapeMismatch{};
    const CaseReadTape::Impl::Entry& e = t.replay->entries[t.next];
    if (e.op != op || e.table != self.table_ || e.key != key ||
        e.texts.size() != texts.size() + list_size || e.numbers.size() != numbers.size())
      throw TapeMismatch{};
    std::size_t i = 0;
    for (std::string_view s : texts)
      if (e.texts[i++] != s) throw TapeMismatch{};
    for (std::size_t j = 0; j < list_size; ++j)
      if (e.texts[i++] != (*list)[j]) throw TapeMismatch{};
    i = 0;
    for (double x : numbers) {
      const double y = e.numbers[i++];
      if (!(x == y || (std::isnan(x) && std::isnan(y)))) throw TapeMismatch{};
    }
    const std::size_t position = t.next++;
    if (t.next_live < t.live->size() && (*t.live)[t.next_live] == position) {
      ++t.next_live;
      if (t.memo)
        for (const auto& [asked, answer] : t.memo->answers)
          if (CaseReadTape::Impl::SameCall(*asked, e)) return std::get<T>(answer);
      const toml::table* table = TableAtNodePath(t.doc->impl().doc, e.path);
      if (!table) throw TapeMismatch{};
      const CaseNode there(t.doc, table, e.path);
      Depth depth;
      T v = body(there);
      if (t.memo) t.memo->answers.emplace_back(&e, v);
      return v;
    }
    return std::get<T>(e.value);
  }
};

CaseReadTape::CaseReadTape() : impl_(std::make_unique<Impl>()) {}
CaseReadTape::~CaseReadTape() = default;
CaseReadTape::CaseReadTape(CaseReadTape&&) noexcept = default;
CaseReadTape& CaseReadTape::operator=(CaseReadTape&&) noexcept = default;

std::size_t CaseReadTape::size() const { return impl_->entries.size(); }

void CaseReadTape::Record(const std::function<void()>& code) {
  SPRUNG_ASSERT(!tl_tape.recording && !tl_tape.replay && tl_tape.depth == 0);
  impl_->entries.clear();
  tl_tape.recording = impl_.get();
  struct Stop {
    ~Stop() { tl_tape = TapeThread{}; }
  } stop;
  code();
}

std::vector<std::size_t> CaseReadTape::EntriesReading(
    const std::vector<const void*>& sorted_ids) const {
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < impl_->entries.size(); ++i)
    for (const void* id : impl_->entries[i].ids)
      if (std::binary_search(sorted_ids.begin(), sorted_ids.end(), id)) {
        out.push_back(i);
        break;
      }
  return out;
}

bool CaseReadTape::Replay(const std::vector<std::size_t>& live, const CaseFile& doc,
                          const std::function<void()>& code, Memo* memo) const {
  SPRUNG_ASSERT(!tl_tape.recording && !tl_tape.replay && tl_tape.depth == 0);
  TapeThread& t = tl_tape;
  t.replay = impl_.get();
  t.next = 0;
  t.live = &live;
  t.next_live = 0;
  t.doc = &doc;
  t.memo = memo ? &memo->impl() : nullptr;
  struct Stop {
    ~Stop() { tl_tape = TapeThread{}; }
  } stop;
  try {
    code();
  } catch (const TapeMismatch&) {
    return false;
  }
  return t.next == impl_->entries.size();
}

// ---------------------------------------------------------------------------
// CaseNode

namespace {

// A value as written, on one line (control characters escaped, shortened).
std::string Shown(const toml::node& n) {
  std::string q = detail::QuoteForMessage(RenderInline(n), 100);
  return q.substr(1, q.size() - 2);
}

// The context of a CaseNode, for the helpers below.
struct Ctx {
  const CaseFile* file;
  const toml::table* table;
  const std::string& path;

  CaseFile::Impl& impl() const { return file->impl(); }
  std::string KeyPath(std::string_view key) const {
    return path.empty() ? std::string(key) : path + "." + std::string(key);
  }
  std::string TableName() const {
    return path.empty() ? std::string("at the top level") : "in [" + path + "]";
  }
  // "<file>:<line>: " for a node read from the file, "<file>: " otherwise.
  std::string Where(const toml::node* n) const {
    const auto& impl = file->impl();
    std::string s = impl.path_string;
    if (n) {
      const toml::source_position pos = impl.Position(n);
      if (pos.line > 0) {
        s += ":" + std::to_string(pos.line);
      } else if (n != &impl.doc) {
        s += " (value set by an override)";
      }
    }
    return s + ": ";
  }
  const toml::node* Lookup(std::string_view key) const {
    impl().Request(table, key);
    const toml::node* n = table->get(key);
    if (n && impl().read_log) impl().read_log->push_back(n);
    if (n && tl_tape.ids) tl_tape.ids->push_back(n);
    return n;
  }
  const toml::node* Use(std::string_view key) const {
    const toml::node* n = Lookup(key);
    if (n) impl().MarkUsed(n);
    return n;
  }
  [[noreturn]] void FailAt(std::string_view key, const toml::node* n, std::string_view what) const {
    std::string msg = Where(n) + KeyPath(key);
    if (n) msg += " = " + Shown(*n);
    throw InputError(msg + ": " + std::string(what));
  }
  [[noreturn]] void FailMissing(std::string_view key, std::string_view what) const {
    std::string msg = Where(impl().Position(table).line > 0 && !path.empty() ? table : nullptr) +
                      "missing key '" + std::string(key) + "' " + TableName() + ": " +
                      std::string(what);
    std::vector<std::string> present;
    for (auto&& [k, v] : *table) {
      if (!file->impl().IsUsed(&v)) present.emplace_back(k.str());
    }
    const std::string near = detail::NearestWord(key, present);
    if (!near.empty()) msg += " (found '" + near + "': misspelt?)";
    throw InputError(msg);
  }
};

bool PlainRatio(const detail::UnitInfo& u) {
  return u.unit.dim == Dimension{} && !u.has_angle && !u.is_offset && u.unit.factor == 1.0;
}

std::string UnitLabel(std::string_view unit) {
  const std::string_view t = detail::Trim(unit);
  return t.empty() ? std::string("1") : std::string(t);
}

std::string Expectation(std::string_view unit) {
  const detail::UnitInfo u = detail::ParseUnitInfo(unit);
  return "expected a quantity in " + UnitLabel(unit) + " (" + FormatDimension(u.unit.dim) + ")";
}

// A scalar from a string or a number node.
double ScalarOf(const Ctx& c, std::string_view key, const toml::node* n, std::string_view unit) {
  const detail::UnitInfo expected = detail::ParseUnitInfo(unit);
  if (const auto* s = n->as_string()) {
    Quantity q;
    try {
      q = ParseQuantity(s->get(), unit);
    } catch (const InputError& e) {
      c.FailAt(key, n, e.what());
    }
    if (q.rank != 0) {
      c.FailAt(key, n,
               "expected a single value in " + UnitLabel(unit) + ", got a list of " +
                   std::to_string(q.si_values.size()));
    }
    return q.si_values[0];
  }
  if (n->is_integer() || n->is_floating_point()) {
    const double v = n->is_integer() ? static_cast<double>(n->as_integer()->get())
                                     : n->as_floating_point()->get();
    if (!PlainRatio(expected)) {
      const std::string num = RenderInline(*n);
      c.FailAt(key, n,
               Expectation(unit) + "; units are required: write " + std::string(key) + " = \"" +
                   num + " " + UnitLabel(unit) + "\"");
    }
    if (!std::isfinite(v)) c.FailAt(key, n, "not a finite number");
    return v;
  }
  c.FailAt(key, n,
           Expectation(unit) + " written as a string such as \"1.5 " + UnitLabel(unit) +
               "\", got " + TypeName(*n));
}

std::vector<double> VectorOf(const Ctx& c, std::string_view key, const toml::node* n,
                             std::string_view unit) {
  if (const auto* s = n->as_string()) {
    Quantity q;
    try {
      q = ParseQuantity(s->get(), unit);
    } catch (const InputError& e) {
      c.FailAt(key, n, e.what());
    }
    if (q.rank != 1) {
      c.FailAt(key, n,
               "expected a list \"[a, b, ...] " + UnitLabel(unit) + "\", got " +
                   (q.rank == 0 ? "a single value" : "a matrix"));
    }
    return q.si_values;
  }
  if (const auto* a = n->as_array()) {
    std::vector<double> out;
    for (std::size_t k = 0; k < a->size(); ++k) {
      const toml::node* e = a->get(k);
      const std::string ek = std::string(key) + "[" + std::to_string(k) + "]";
      if (e->is_array() || e->is_table()) {
        c.FailAt(key, n,
                 "element " + std::to_string(k) + " is " + TypeName(*e) +
                     "; expected a list of quantities such as [\"60 mm\", \"55 mm\"]");
      }
      out.push_back(ScalarOf(c, ek, e, unit));
    }
    return out;
  }
  c.FailAt(key, n,
           Expectation(unit) + ": expected a list \"[a, b, ...] " + UnitLabel(unit) + "\", got " +
               TypeName(*n));
}

}  // namespace

const std::filesystem::path& CaseNode::file() const { return file_->path(); }

namespace {
const toml::table* AsTable(const void* p) { return static_cast<const toml::table*>(p); }
}  // namespace

bool CaseNode::Has(std::string_view key) const {
  if (TapeOn()) return CaseNodeTape::Taped<bool>(*this, TapeOp::kHas, key, {}, {}, [&](const CaseNode& n) { return n.Has(key); });
  Ctx c{file_, AsTable(table_), path_};
  return c.Lookup(key) != nullptr;
}

bool CaseNode::IsList(std::string_view key) const {
  if (TapeOn()) return CaseNodeTape::Taped<bool>(*this, TapeOp::kIsList, key, {}, {}, [&](const CaseNode& n) { return n.IsList(key); });
  Ctx c{file_, AsTable(table_), path_};
  const toml::node* n = c.Lookup(key);
  if (!n) return false;
  if (n->is_array()) return true;
  const auto* s = n->as_string();
  if (!s) return false;
  const std::string_view t = detail::Trim(s->get());
  return !t.empty() && (t[0] == '[' || t[0] == '(');
}

std::vector<std::string> CaseNode::Keys() const {
  if (TapeOn()) return CaseNodeTape::Taped<std::vector<std::string>>(*this, TapeOp::kKeys, "", {}, {}, [&](const CaseNode& n) { return n.Keys(); });
  std::vector<std::string> keys;
  for (const auto& [k, n] : OrderedEntries(file_->impl(), *AsTable(table_))) keys.push_back(k);
  return keys;
}

double CaseNode::Scalar(std::string_view key, std::string_view unit) const {
  if (TapeOn()) return CaseNodeTape::Taped<double>(*this, TapeOp::kScalar, key, {unit}, {}, [&](const CaseNode& n) { return n.Scalar(key, unit); });
  Ctx c{file_, AsTable(table_), path_};
  const toml::node* n = c.Use(key);
  if (!n) {
    c.FailMissing(key, Expectation(unit) + ", e.g. " + std::string(key) + " = \"1.5 " +
                           UnitLabel(unit) + "\"");
  }
  return ScalarOf(c, key, n, unit);
}

double CaseNode::Scalar(std::string_view key, std::string_view unit, double default_si) const {
  if (TapeOn()) return CaseNodeTape::Taped<double>(*this, TapeOp::kScalarDefault, key, {unit}, {default_si}, [&](const CaseNode& n) { return n.Scalar(key, unit, default_si); });
  Ctx c{file_, AsTable(table_), path_};
  const toml::node* n = c.Use(key);
  return n ? ScalarOf(c, key, n, unit) : default_si;
}

namespace {
void CheckRange(const Ctx& c, std::string_view key, const toml::node* n, std::string_view unit,
                double v, double min_si, double max_si) {
  if (v >= min_si && v <= max_si) return;
  const std::string u = UnitLabel(unit);
  auto shown = [&](double si) { return NumberForMessage(FromSi(si, unit)) + " " + u; };
  std::string range;
  if (std::isinf(min_si) && std::isinf(max_si)) {
    range = "a finite value";
  } else if (std::isinf(max_si) || max_si == std::numeric_limits<double>::max()) {
    range = "at least " + shown(min_si);
  } else if (std::isinf(min_si) || min_si == std::numeric_limits<double>::lowest()) {
    range = "at most " + shown(max_si);
  } else {
    range = "between " + NumberForMessage(FromSi(min_si, unit)) + " and " + shown(max_si);
  }
  c.FailAt(key, n, "expected " + range + ", got " + shown(v));
}
}  // namespace

double CaseNode::ScalarInRange(std::string_view key, std::string_view unit, double min_si,
                               double max_si) const {
  if (TapeOn()) return CaseNodeTape::Taped<double>(*this, TapeOp::kScalarInRange, key, {unit}, {min_si, max_si}, [&](const CaseNode& n) { return n.ScalarInRange(key, unit, min_si, max_si); });
  const double v = Scalar(key, unit);
  Ctx c{file_, AsTable(table_), path_};
  CheckRange(c, key, AsTable(table_)->get(key), unit, v, min_si, max_si);
  return v;
}

double CaseNode::ScalarInRange(std::string_view key, std::string_view unit, double min_si,
                               double max_si, double default_si) const {
  if (TapeOn()) return CaseNodeTape::Taped<double>(*this, TapeOp::kScalarInRangeDefault, key, {unit}, {min_si, max_si, default_si}, [&](const CaseNode& n) { return n.ScalarInRange(key, unit, min_si, max_si, default_si); });
  Ctx c{file_, AsTable(table_), path_};
  const toml::node* n = c.Use(key);
  if (!n) return default_si;
  const double v = ScalarOf(c, key, n, unit);
  CheckRange(c, key, n, unit, v, min_si, max_si);
  return v;
}

Eigen::Vector3d CaseNode::Vector3(std::string_view key, std::string_view unit) const {
  if (TapeOn()) return CaseNodeTape::Taped<Eigen::Vector3d>(*this, TapeOp::kVector3, key, {unit}, {}, [&](const CaseNode& n) { return n.Vector3(key, unit); });
  Ctx c{file_, AsTable(table_), path_};
  const toml::node* n = c.Use(key);
  if (!n) {
    c.FailMissing(key, Expectation(unit) + ", 3 values, e.g. " + std::string(key) +
                           " = \"[0, 0, 1] " + UnitLabel(unit) + "\"");
  }
  const std::vector<double> v = VectorOf(c, key, n, unit);
  if (v.size() != 3) {
    c.FailAt(key, n, "expected 3 values (x, y, z), got " + std::to_string(v.size()));
  }
  return {v[0], v[1], v[2]};
}

Eigen::Vector3d CaseNode::Vector3(std::string_view key, std::string_view unit,
                                  const Eigen::Vector3d& default_si) const {
  if (TapeOn()) return CaseNodeTape::Taped<Eigen::Vector3d>(*this, TapeOp::kVector3Default, key, {unit}, {default_si.x(), default_si.y(), default_si.z()}, [&](const CaseNode& n) { return n.Vector3(key, unit, default_si); });
  if (!AsTable(table_)->contains(key)) {
    Ctx c{file_, AsTable(table_), path_};
    c.Lookup(key);
    return default_si;
  }
  return Vector3(key, unit);
}

Eigen::Matrix3d CaseNode::Matrix3(std::string_view key, std::string_view unit) const {
  if (TapeOn()) return CaseNodeTape::Taped<Eigen::Matrix3d>(*this, TapeOp::kMatrix3, key, {unit}, {}, [&](const CaseNode& n) { return n.Matrix3(key, unit); });
  Ctx c{file_, AsTable(table_), path_};
  const toml::node* n = c.Use(key);
  const std::string example = "\"[[a, b, c], [d, e, f], [g, h, i]] " + UnitLabel(unit) + "\"";
  if (!n) c.FailMissing(key, Expectation(unit) + ", a 3x3 matrix, e.g. " + example);
  Eigen::Matrix3d m;
  if (const auto* s = n->as_string()) {
    Quantity q;
    try {
      q = ParseQuantity(s->get(), unit);
    } catch (const InputError& e) {
      c.FailAt(key, n, e.what());
    }
    if (q.rank != 2 || q.rows != 3 || q.cols != 3) {
      c.FailAt(key, n,
               "expected a 3x3 matrix " + example + ", got " +
                   (q.rank == 2 ? std::to_string(q.rows) + "x" + std::to_string(q.cols)
                                : std::to_string(q.si_values.size()) + " values"));
    }
    for (int r = 0; r < 3; ++r) {
      for (int k = 0; k < 3; ++k) m(r, k) = q.si_values[static_cast<std::size_t>(r * 3 + k)];
    }
    return m;
  }
  if (const auto* a = n->as_array()) {
    if (a->size() != 3) {
      c.FailAt(key, n, "expected 3 rows, got " + std::to_string(a->size()));
    }
    for (std::size_t r = 0; r < 3; ++r) {
      const std::vector<double> row =
          VectorOf(c, std::string(key) + "[" + std::to_string(r) + "]", a->get(r), unit);
      if (row.size() != 3) {
        c.FailAt(key, n,
                 "row " + std::to_string(r) + " has " + std::to_string(row.size()) +
                     " values, expected 3");
      }
      for (int k = 0; k < 3; ++k) m(static_cast<int>(r), k) = row[static_cast<std::size_t>(k)];
    }
    return m;
  }
  c.FailAt(key, n,
           Expectation(unit) + ": expected a 3x3 matrix " + example + ", got " + TypeName(*n));
}

std::vector<double> CaseNode::Vector(std::string_view key, std::string_view unit) const {
  if (TapeOn()) return CaseNodeTape::Taped<std::vector<double>>(*this, TapeOp::kVector, key, {unit}, {}, [&](const CaseNode& n) { return n.Vector(key, unit); });
  Ctx c{file_, AsTable(table_), path_};
  const toml::node* n = c.Use(key);
  if (!n) {
    c.FailMissing(key, Expectation(unit) + ", a list, e.g. " + std::string(key) +
                           " = \"[1, 2, 3] " + UnitLabel(unit) + "\"");
  }
  return VectorOf(c, key, n, unit);
}

long CaseNode::Integer(std::string_view key, long min, long max) const {
  if (TapeOn()) return CaseNodeTape::Taped<long>(*this, TapeOp::kInteger, key, {}, {static_cast<double>(min), static_cast<double>(max)}, [&](const CaseNode& n) { return n.Integer(key, min, max); });
  Ctx c{file_, AsTable(table_), path_};
  const toml::node* n = c.Use(key);
  const std::string range = "an integer from " + std::to_string(min) + " to " + std::to_string(max);
  if (!n) c.FailMissing(key, "expected " + range);
  const auto* i = n->as_integer();
  if (!i) c.FailAt(key, n, "expected " + range + " (written without quotes or decimals)");
  const std::int64_t v = i->get();
  if (v < min || v > max) c.FailAt(key, n, "expected " + range);
  return static_cast<long>(v);
}

long CaseNode::Integer(std::string_view key, long min, long max, long default_value) const {
  if (TapeOn()) return CaseNodeTape::Taped<long>(*this, TapeOp::kIntegerDefault, key, {}, {static_cast<double>(min), static_cast<double>(max), static_cast<double>(default_value)}, [&](const CaseNode& n) { return n.Integer(key, min, max, default_value); });
  if (!AsTable(table_)->contains(key)) {
    Ctx c{file_, AsTable(table_), path_};
    c.Lookup(key);
    return default_value;
  }
  return Integer(key, min, max);
}

bool CaseNode::Bool(std::string_view key) const {
  if (TapeOn()) return CaseNodeTape::Taped<bool>(*this, TapeOp::kBool, key, {}, {}, [&](const CaseNode& n) { return n.Bool(key); });
  Ctx c{file_, AsTable(table_), path_};
  const toml::node* n = c.Use(key);
  if (!n) c.FailMissing(key, "expected true or false");
  const auto* b = n->as_boolean();
  if (!b) c.FailAt(key, n, "expected true or false (without quotes)");
  return b->get();
}

bool CaseNode::Bool(std::string_view key, bool default_value) const {
  if (TapeOn()) return CaseNodeTape::Taped<bool>(*this, TapeOp::kBoolDefault, key, {}, {default_value ? 1.0 : 0.0}, [&](const CaseNode& n) { return n.Bool(key, default_value); });
  if (!AsTable(table_)->contains(key)) {
    Ctx c{file_, AsTable(table_), path_};
    c.Lookup(key);
    return default_value;
  }
  return Bool(key);
}

std::string CaseNode::String(std::string_view key) const {
  if (TapeOn()) return CaseNodeTape::Taped<std::string>(*this, TapeOp::kString, key, {}, {}, [&](const CaseNode& n) { return n.String(key); });
  Ctx c{file_, AsTable(table_), path_};
  const toml::node* n = c.Use(key);
  if (!n) c.FailMissing(key, "expected a string");
  const auto* s = n->as_string();
  if (!s) c.FailAt(key, n, std::string("expected a string in quotes, got ") + TypeName(*n));
  return s->get();
}

std::string CaseNode::String(std::string_view key, const std::string& default_value) const {
  if (TapeOn()) return CaseNodeTape::Taped<std::string>(*this, TapeOp::kStringDefault, key, {default_value}, {}, [&](const CaseNode& n) { return n.String(key, default_value); });
  if (!AsTable(table_)->contains(key)) {
    Ctx c{file_, AsTable(table_), path_};
    c.Lookup(key);
    return default_value;
  }
  return String(key);
}

namespace {
std::string ChoiceList(const std::vector<std::string>& choices) {
  std::string out;
  for (std::size_t i = 0; i < choices.size(); ++i) {
    out += (i ? ", '" : "'") + choices[i] + "'";
  }
  return out;
}
}  // namespace

std::string CaseNode::Choice(std::string_view key, const std::vector<std::string>& choices) const {
  if (TapeOn()) return CaseNodeTape::Taped<std::string>(*this, TapeOp::kChoice, key, {}, {}, [&](const CaseNode& n) { return n.Choice(key, choices); }, &choices);
  Ctx c{file_, AsTable(table_), path_};
  const toml::node* n = c.Use(key);
  if (!n) c.FailMissing(key, "expected one of " + ChoiceList(choices));
  const auto* s = n->as_string();
  if (!s) c.FailAt(key, n, "expected one of " + ChoiceList(choices) + " (in quotes)");
  const std::string v = s->get();
  if (std::find(choices.begin(), choices.end(), v) == choices.end()) {
    std::string msg = "expected one of " + ChoiceList(choices);
    const std::string near = detail::NearestWord(v, choices);
    if (!near.empty()) msg += "; did you mean '" + near + "'?";
    c.FailAt(key, n, msg);
  }
  return v;
}

std::string CaseNode::Choice(std::string_view key, const std::vector<std::string>& choices,
                             const std::string& default_value) const {
  if (TapeOn()) return CaseNodeTape::Taped<std::string>(*this, TapeOp::kChoiceDefault, key, {default_value}, {}, [&](const CaseNode& n) { return n.Choice(key, choices, default_value); }, &choices);
  if (!AsTable(table_)->contains(key)) {
    Ctx c{file_, AsTable(table_), path_};
    c.Lookup(key);
    return default_value;
  }
  return Choice(key, choices);
}

std::filesystem::path CaseNode::Path(std::string_view key) const {
  if (TapeOn()) return CaseNodeTape::Taped<std::filesystem::path>(*this, TapeOp::kPath, key, {}, {}, [&](const CaseNode& n) { return n.Path(key); });
  Ctx c{file_, AsTable(table_), path_};
  const toml::node* n = c.Use(key);
  if (!n) c.FailMissing(key, "expected a file path (relative to the case file's folder)");
  const auto* s = n->as_string();
  if (!s) c.FailAt(key, n, std::string("expected a file path in quotes, got ") + TypeName(*n));
  if (s->get().empty()) c.FailAt(key, n, "expected a file path, got an empty string");
  std::filesystem::path p(s->get());
  if (p.is_relative()) p = file().parent_path() / p;
  p = p.lexically_normal();
  std::error_code ec;
  if (!std::filesystem::exists(p, ec)) {
    c.FailAt(key, n,
             "file not found: " + p.string() +
                 (std::filesystem::path(s->get()).is_relative()
                      ? " (relative paths start at the case file's folder)"
                      : ""));
  }
  return p;
}

CaseNode CaseNode::Table(std::string_view key) const {
  if (TapeOn()) return CaseNodeTape::Taped<CaseNode>(*this, TapeOp::kTable, key, {}, {}, [&](const CaseNode& n) { return n.Table(key); });
  Ctx c{file_, AsTable(table_), path_};
  const toml::node* n = c.Use(key);
  if (!n) c.FailMissing(key, "expected a table [" + c.KeyPath(key) + "]");
  const auto* t = n->as_table();
  if (!t) c.FailAt(key, n, "expected a table [" + c.KeyPath(key) + "], got " + TypeName(*n));
  return CaseNode(file_, t, c.KeyPath(key));
}

std::optional<CaseNode> CaseNode::OptionalTable(std::string_view key) const {
  if (TapeOn()) return CaseNodeTape::Taped<std::optional<CaseNode>>(*this, TapeOp::kOptionalTable, key, {}, {}, [&](const CaseNode& n) { return n.OptionalTable(key); });
  if (!AsTable(table_)->contains(key)) {
    Ctx c{file_, AsTable(table_), path_};
    c.Lookup(key);
    return std::nullopt;
  }
  return Table(key);
}

std::vector<CaseNode> CaseNode::Tables(std::string_view key) const {
  if (TapeOn()) return CaseNodeTape::Taped<std::vector<CaseNode>>(*this, TapeOp::kTables, key, {}, {}, [&](const CaseNode& n) { return n.Tables(key); });
  Ctx c{file_, AsTable(table_), path_};
  const toml::node* n = c.Use(key);
  std::vector<CaseNode> out;
  if (!n) return out;
  if (const auto* t = n->as_table()) {
    out.push_back(CaseNode(file_, t, c.KeyPath(key)));
    return out;
  }
  const auto* a = n->as_array();
  if (!a) {
    c.FailAt(key, n, "expected tables [[" + c.KeyPath(key) + "]], got " + TypeName(*n));
  }
  for (std::size_t i = 0; i < a->size(); ++i) {
    const auto* t = a->get(i)->as_table();
    if (!t) {
      c.FailAt(key, n,
               "element " + std::to_string(i) + " is " + TypeName(*a->get(i)) +
                   ", expected tables [[" + c.KeyPath(key) + "]]");
    }
    file_->impl().MarkUsed(t);
    out.push_back(CaseNode(file_, t, c.KeyPath(key) + "[" + std::to_string(i) + "]"));
  }
  return out;
}

void CaseNode::Fail(std::string_view key, std::string_view what) const {
  Ctx c{file_, AsTable(table_), path_};
  const toml::node* n = AsTable(table_)->get(key);
  c.FailAt(key, n, what);
}

namespace {

struct Unknown {
  std::size_t line;
  std::string text;  // "'key' in [table]" (+ suggestion)
  std::string where;
};

void CollectUnknown(const CaseFile* file, const toml::table* t, const std::string& path,
                    std::vector<Unknown>* out) {
  auto& impl = file->impl();
  const Ctx c{file, t, path};
  const std::vector<std::string> requested = impl.Requested(t);
  for (const auto& [key, node] : OrderedEntries(impl, *t)) {
    const std::string child = c.KeyPath(key);
    if (!impl.IsUsed(node)) {
      std::string text = "unknown key '" + key + "' " + c.TableName();
      const std::string near = detail::NearestWord(key, requested);
      if (!near.empty()) text += "; did you mean '" + near + "'?";
      out->push_back({impl.Position(node).line, text, c.Where(node)});
      continue;
    }
    if (const auto* sub = node->as_table()) {
      CollectUnknown(file, sub, child, out);
    } else if (const auto* a = node->as_array()) {
      for (std::size_t i = 0; i < a->size(); ++i) {
        const auto* et = a->get(i)->as_table();
        if (et && impl.IsUsed(et)) {
          CollectUnknown(file, et, child + "[" + std::to_string(i) + "]", out);
        }
      }
    }
  }
}

// True if every key of `t` was used, recursively as CollectUnknown goes (the
// check of every run of a sweep; the messages are built only on failure).
bool AllUsedLocked(const CaseFile::Impl& impl, const toml::table* t) {
  for (auto&& [key, node] : *t) {
    if (!impl.used.count(&node)) return false;
    if (const auto* sub = node.as_table()) {
      if (!AllUsedLocked(impl, sub)) return false;
    } else if (const auto* a = node.as_array()) {
      for (const auto& e : *a) {
        const auto* et = e.as_table();
        if (et && impl.used.count(et) && !AllUsedLocked(impl, et)) return false;
      }
    }
  }
  return true;
}

}  // namespace

void CaseNode::CheckAllKeysUsed() const {
  if (TapeOn()) {
    CaseNodeTape::Taped<std::monostate>(*this, TapeOp::kCheckAllKeysUsed, "", {}, {}, [&](const CaseNode& n) {
      n.CheckAllKeysUsed();
      return std::monostate{};
    });
    return;
  }
  {
    auto& impl = file_->impl();
    std::lock_guard lock(impl.mutex);
    if (AllUsedLocked(impl, AsTable(table_))) return;
  }
  std::vector<Unknown> unknown;
  CollectUnknown(file_, AsTable(table_), path_, &unknown);
  if (unknown.empty()) return;
  std::stable_sort(unknown.begin(), unknown.end(),
                   [](const Unknown& a, const Unknown& b) { return a.line < b.line; });
  std::string msg = unknown[0].where + unknown[0].text;
  if (unknown.size() > 1) {
    msg += " (and " + std::to_string(unknown.size() - 1) + " more unknown key" +
           (unknown.size() > 2 ? "s" : "") + ":";
    for (std::size_t i = 1; i < unknown.size() && i < 6; ++i) {
      const std::string& t = unknown[i].text;
      const auto q1 = t.find('\'');
      const auto q2 = t.find('\'', q1 + 1);
      msg += std::string(i > 1 ? "," : "") + " " + t.substr(q1, q2 - q1 + 1);
      if (unknown[i].line > 0) msg += " line " + std::to_string(unknown[i].line);
    }
    if (unknown.size() > 6) msg += ", ...";
    msg += ")";
  }
  throw InputError(msg);
}

// ---------------------------------------------------------------------------
// CaseFile

CaseFile::CaseFile() : impl_(std::make_unique<Impl>()) {}
CaseFile::~CaseFile() = default;
CaseFile::CaseFile(CaseFile&&) noexcept = default;
CaseFile& CaseFile::operator=(CaseFile&&) noexcept = default;

CaseFile::CaseFile(const CaseFile& other) : impl_(std::make_unique<Impl>()) {
  // A deep copy of the parsed document (no re-parse), with the file positions
  // of the original's nodes so that the copy's messages name the same lines;
  // the copy's key-usage tracking starts empty.
  impl_->path = other.impl_->path;
  impl_->path_string = other.impl_->path_string;
  impl_->doc = other.impl_->doc;
  auto& positions = impl_->copied_positions;
  positions.reserve(other.impl_->node_count);
  CopyPositions(*other.impl_, other.impl_->doc, impl_->doc, &positions);
  const auto by_node = [](const auto& a, const auto& b) { return a.first < b.first; };
  if (!std::is_sorted(positions.begin(), positions.end(), by_node)) {
    std::sort(positions.begin(), positions.end(), by_node);
  }
  impl_->node_count = other.impl_->node_count;
}

CaseFile& CaseFile::operator=(const CaseFile& other) {
  if (this != &other) {
    CaseFile copy(other);
    *this = std::move(copy);
  }
  return *this;
}

CaseFile CaseFile::Parse(std::string_view text, const std::filesystem::path& virtual_path) {
  CaseFile f;
  f.impl_->path = virtual_path;
  f.impl_->path_string = virtual_path.string();
  f.impl_->doc = ParseDocument(text, f.impl_->path_string);
  f.impl_->node_count = CountNodes(f.impl_->doc);
  return f;
}

CaseFile CaseFile::Load(const std::filesystem::path& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw InputError(path.string() + ": is a folder, expected a case file (.toml)");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    const int err = errno;
    throw InputError("cannot open case file '" + path.string() + "': " +
                     (std::filesystem::exists(path, ec) ? std::strerror(err) : "no such file"));
  }
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) throw InputError("cannot read case file '" + path.string() + "'");
  return Parse(buffer.str(), path);
}

CaseNode CaseFile::Root() const { return CaseNode(this, &impl_->doc, ""); }

const std::filesystem::path& CaseFile::path() const { return impl_->path; }

namespace {

// The mutation part of CaseFile::Set on `doc`; `forget` is told about every
// node about to be replaced.
template <class Forget>
void ApplySet(toml::table& doc, const std::vector<Segment>& segs, std::string_view dotted_path,
              const toml::node& value, bool create, Forget&& forget) {
  const auto parents = ResolveParents(doc, segs, dotted_path, create);
  const Segment& last = segs.back();
  if (parents.empty()) {
    throw InputError("setting " + std::string(dotted_path) + ": the path matches nothing");
  }
  // Check everything first so that a failing Set changes nothing.
  for (const auto& r : parents) {
    const auto* t = r.node->as_table();
    if (!t->contains(last.key) && (!create || !last.indices.empty())) {
      ResolveAll(doc, dotted_path);  // throws the "no key" message
    }
  }
  if (!last.indices.empty()) ResolveAll(doc, dotted_path);  // index errors
  for (const auto& r : parents) {
    auto* t = r.node->as_table();
    if (last.indices.empty()) {
      if (const toml::node* old = t->get(last.key)) forget(old);
      value.visit([&](auto&& v) { t->insert_or_assign(last.key, v); });
    } else {
      const std::string p = r.path.empty() ? last.key : r.path + "." + last.key;
      std::vector<Ref> step{{t->get(last.key), p}};
      for (std::size_t k = 0; k + 1 < last.indices.size(); ++k) {
        step = ApplyIndex(step, last.indices[k], dotted_path);
      }
      const long idx = last.indices.back();
      for (const auto& s : step) {
        auto* a = s.node->as_array();
        if (!a) {
          // A single table indexed [0] or [*]: replace the table itself.
          if (s.node->is_table() && idx <= 0 && s.node == t->get(last.key)) {
            forget(s.node);
            value.visit([&](auto&& v) { t->insert_or_assign(last.key, v); });
            continue;
          }
          throw InputError("setting " + std::string(dotted_path) + ": " + s.path + " is " +
                           TypeName(*s.node) + ", not an array");
        }
        const std::size_t begin = idx < 0 ? 0 : static_cast<std::size_t>(idx);
        const std::size_t end = idx < 0 ? a->size() : begin + 1;
        for (std::size_t k = begin; k < end; ++k) {
          forget(a->get(k));
          value.visit(
              [&](auto&& v) { a->replace(a->cbegin() + static_cast<std::ptrdiff_t>(k), v); });
        }
      }
    }
  }
}

}  // namespace

namespace {

// Set with the value already parsed (or built).
void SetValue(CaseFile::Impl& impl, const std::vector<Segment>& segs, std::string_view dotted_path,
              const toml::node& value, bool create) {
  if (create) {
    // Creating tables on the way could leave some behind if a later step
    // fails: try on a scratch copy first so that a failing Set changes nothing.
    toml::table scratch = impl.doc;
    ApplySet(scratch, segs, dotted_path, value, create, [](const toml::node*) {});
  }
  ApplySet(impl.doc, segs, dotted_path, value, create,
           [&impl](const toml::node* n) { impl.Forget(n); });
}

}  // namespace

namespace {

// A plain decimal number literal as std::to_chars writes one ("3", "-12":
// an integer; "0.25", "-2.5e-07", "1e+20": a float), read as the TOML
// parser reads it (integers exactly, floats correctly rounded, as
// from_chars does). 0 for anything else (then the parser decides), 1 for
// an integer in *i, 2 for a float in *f.
int PlainNumberLiteral(std::string_view t, std::int64_t* i, double* f) {
  const auto digit = [&t](std::size_t p) { return p < t.size() && t[p] >= '0' && t[p] <= '9'; };
  std::size_t p = 0;
  if (p < t.size() && t[p] == '-') ++p;
  const std::size_t d0 = p;
  while (digit(p)) ++p;
  if (p == d0 || (t[d0] == '0' && p - d0 > 1)) return 0;  // no digits; a leading zero
  bool is_float = false;
  if (p < t.size() && t[p] == '.') {
    const std::size_t f0 = ++p;
    while (digit(p)) ++p;
    if (p == f0) return 0;
    is_float = true;
  }
  if (p < t.size() && (t[p] == 'e' || t[p] == 'E')) {
    ++p;
    if (p < t.size() && (t[p] == '+' || t[p] == '-')) ++p;
    const std::size_t e0 = p;
    while (digit(p)) ++p;
    if (p == e0) return 0;
    is_float = true;
  }
  if (p != t.size()) return 0;
  const char* b = t.data();
  const char* e = t.data() + t.size();
  if (is_float) {
    const auto r = std::from_chars(b, e, *f);
    return r.ec == std::errc() && r.ptr == e && std::isfinite(*f) ? 2 : 0;
  }
  const auto r = std::from_chars(b, e, *i);
  return r.ec == std::errc() && r.ptr == e ? 1 : 0;
}

}  // namespace

void CaseFile::Set(std::string_view dotted_path, std::string_view toml_value, bool create) {
  const auto segs = ParsePath(dotted_path);
  // A plain number (SetCaseKey of a plain number, every run of a sweep):
  // the node the parser would make, made without it.
  std::int64_t integer = 0;
  double floating = 0.0;
  switch (PlainNumberLiteral(detail::Trim(toml_value), &integer, &floating)) {
    case 1:
      SetValue(*impl_, segs, dotted_path, toml::value<std::int64_t>(integer), create);
      return;
    case 2:
      SetValue(*impl_, segs, dotted_path, toml::value<double>(floating), create);
      return;
    default:
      break;
  }
  // Parse the literal as the value of a one-key document.
  toml::table lit;
  try {
    lit = toml::parse("v = " + std::string(toml_value) + "\n", std::string_view("<override>"));
  } catch (const toml::parse_error& e) {
    throw InputError("setting " + std::string(dotted_path) + ": " + QuoteForMessage(toml_value) +
                     " is not a TOML value (" + std::string(e.description()) +
                     "); strings need quotes, e.g. \"\\\"5 N/mm\\\"\"");
  }
  if (lit.size() != 1 || !lit.contains("v")) {
    throw InputError("setting " + std::string(dotted_path) + ": " + QuoteForMessage(toml_value) +
                     " is not a single TOML value");
  }
  SetValue(*impl_, segs, dotted_path, *lit.get("v"), create);
}

void CaseFile::SetQuantity(std::string_view dotted_path, double value, std::string_view unit,
                           bool create) {
  if (!std::isfinite(value)) {
    throw InputError("setting " + std::string(dotted_path) + ": value " + FormatDouble(value) +
                     " is not a finite number");
  }
  (void)ParseUnit(unit);  // a bad unit fails here, naming it
  const std::string u(detail::Trim(unit));
  SetString(dotted_path, u.empty() ? FormatDouble(value) : FormatDouble(value) + " " + u, create);
}

void CaseFile::SetString(std::string_view dotted_path, std::string_view text, bool create) {
  // Printable ASCII (the usual quantity "5.25 N/mm" or level "kloss") is a
  // string value as it stands: no need to go through the TOML parser, which
  // gives the same value (other text goes through it, e.g. for its UTF-8
  // check).
  const bool plain = std::all_of(text.begin(), text.end(), [](char c) { return c >= 0x20 && c < 0x7f; });
  if (!plain) {
    Set(dotted_path, TomlString(text), create);
    return;
  }
  const auto segs = ParsePath(dotted_path);
  SetValue(*impl_, segs, dotted_path, toml::value<std::string>(std::string(text)), create);
}

bool CaseFile::Exists(std::string_view dotted_path) const {
  try {
    return !ResolveAll(impl_->doc, dotted_path).empty();
  } catch (const InputError&) {
    return false;
  }
}

std::string CaseFile::Get(std::string_view dotted_path) const {
  const auto refs = ResolveAll(impl_->doc, dotted_path);
  auto text = [this](const toml::node* n) {
    if (const auto* s = n->as_string()) return s->get();
    if (const auto* t = n->as_table(); t && !t->is_inline()) {
      std::string out;
      EmitTable(*impl_, *t, "", &out);
      return out;
    }
    return RenderInline(*n);
  };
  if (refs.empty()) {
    throw InputError("path " + QuoteForMessage(dotted_path) + ": matches no value");
  }
  const std::string first = text(refs[0].node);
  for (std::size_t i = 1; i < refs.size(); ++i) {
    if (text(refs[i].node) != first) {
      throw InputError("path " + QuoteForMessage(dotted_path) + " matches " +
                       std::to_string(refs.size()) + " different values (" + refs[0].path + ", " +
                       refs[i].path + ", ...); give an index instead of [*]");
    }
  }
  return first;
}

std::string CaseFile::ToToml() const {
  std::string out;
  EmitTable(*impl_, impl_->doc, "", &out);
  // Drop the blank line before a leading table header.
  if (!out.empty() && out[0] == '\n') out.erase(0, 1);
  return out;
}

// --- For key addressing (sprung/case_key.h) ---------------------------------

CaseFile::ValueKind CaseFile::KindAt(std::string_view dotted_path) const {
  const auto refs = ResolveAll(impl_->doc, dotted_path);
  if (refs.empty()) {
    throw InputError("path " + QuoteForMessage(dotted_path) + ": matches no value");
  }
  const toml::node& n = *refs[0].node;
  if (n.is_table()) return ValueKind::kTable;
  if (const auto* a = n.as_array()) {
    return !a->empty() && a->is_array_of_tables() ? ValueKind::kTableArray : ValueKind::kArray;
  }
  if (n.is_string()) return ValueKind::kString;
  if (n.is_number()) return ValueKind::kNumber;
  if (n.is_boolean()) return ValueKind::kBool;
  return ValueKind::kOther;
}

namespace {

void CollectValuePaths(const toml::table& t, const std::string& prefix,
                       std::vector<std::string>* out) {
  for (auto&& [k, v] : t) {
    const std::string p = prefix.empty() ? RenderKey(k.str()) : prefix + "." + RenderKey(k.str());
    if (const auto* sub = v.as_table()) {
      CollectValuePaths(*sub, p, out);
    } else if (const auto* a = v.as_array(); a && !a->empty() && a->is_array_of_tables()) {
      for (std::size_t i = 0; i < a->size(); ++i) {
        CollectValuePaths(*a->get(i)->as_table(), p + "[" + std::to_string(i) + "]", out);
      }
    } else {
      out->push_back(p);
    }
  }
}

}  // namespace

std::vector<const void*> CaseFile::ValueIds(std::string_view dotted_path) const {
  std::vector<const void*> ids;
  for (const auto& r : ResolveAll(impl_->doc, dotted_path)) ids.push_back(r.node);
  return ids;
}

void CaseFile::RecordReads(std::vector<const void*>* log) const { impl_->read_log = log; }

std::vector<std::string> CaseFile::ValuePaths() const {
  std::vector<std::string> out;
  CollectValuePaths(impl_->doc, "", &out);
  return out;
}

}  // namespace sprung
