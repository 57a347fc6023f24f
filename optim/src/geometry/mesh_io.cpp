// Mesh storage helpers, readers (STL, OFF, OBJ, PLY) and writers.
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <bit>
#include <charconv>
#include <cctype>
#include <limits>
#include <string_view>
#include <type_traits>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <string>

#include "sprung/atomic_file.h"
#include "sprung/errors.h"
#include "sprung/geometry/mesh.h"

#include "content_hash.h"
#include "record_bytes.h"

namespace sprung::geometry {

void TriMesh::Append(const TriMesh& other) {
  const int offset = static_cast<int>(vertices.size());
  const bool labelled = HasLabels() || other.HasLabels();
  if (labelled && vertex_labels.size() != vertices.size()) vertex_labels.resize(vertices.size(), -1);
  vertices.insert(vertices.end(), other.vertices.begin(), other.vertices.end());
  for (const auto& f : other.faces) faces.push_back({f[0] + offset, f[1] + offset, f[2] + offset});
  if (!labelled) return;
  std::vector<int> map(other.label_names.size(), -1);
  for (size_t i = 0; i < other.label_names.size(); ++i) {
    auto it = std::find(label_names.begin(), label_names.end(), other.label_names[i]);
    if (it == label_names.end()) {
      label_names.push_back(other.label_names[i]);
      map[i] = static_cast<int>(label_names.size()) - 1;
    } else {
      map[i] = static_cast<int>(it - label_names.begin());
    }
  }
  for (size_t i = 0; i < other.vertices.size(); ++i) {
    int l = i < other.vertex_labels.size() ? other.vertex_labels[i] : -1;
    vertex_labels.push_back(l >= 0 && l < static_cast<int>(map.size()) ? map[l] : -1);
  }
}

Box3 BoundingBox(const TriMesh& mesh) {
  Box3 b;
  for (const auto& v : mesh.vertices) {
    b.min = b.min.cwiseMin(v);
    b.max = b.max.cwiseMax(v);
  }
  return b;
}

double SignedVolume(const TriMesh& mesh) {
  double v = 0.0;
  const int n = static_cast<int>(mesh.vertices.size());
  for (const auto& f : mesh.faces) {
    if (f[0] < 0 || f[1] < 0 || f[2] < 0 || f[0] >= n || f[1] >= n || f[2] >= n) continue;
    v += mesh.vertices[f[0]].dot(mesh.vertices[f[1]].cross(mesh.vertices[f[2]]));
  }
  return v / 6.0;
}

double SurfaceArea(const TriMesh& mesh) {
  double a = 0.0;
  for (const auto& f : mesh.faces) {
    a += 0.5 * (mesh.vertices[f[1]] - mesh.vertices[f[0]])
                   .cross(mesh.vertices[f[2]] - mesh.vertices[f[0]])
                   .norm();
  }
  return a;
}

namespace {

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

[[noreturn]] void Fail(const std::filesystem::path& path, const std::string& what) {
  throw InputError("mesh '" + path.string() + "': " + what);
}

std::string ReadAll(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) Fail(path, "cannot open file");
  // One read of the file's size (a stream copy through a stringbuf cost
  // 2.8 M instructions for the household meshes); a stream without a size
  // (a pipe) the stream way.
  const std::streamoff size = in.tellg();
  if (size >= 0) {
    std::string data(static_cast<std::size_t>(size), '\0');
    in.seekg(0);
    if (in.read(data.data(), size) && in.peek() == std::char_traits<char>::eof()) return data;
    in.clear();
  }
  in.seekg(0);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void AddPolygon(const std::filesystem::path& path, int line, const std::vector<int>& poly,
                TriMesh* mesh) {
  if (poly.size() < 3) Fail(path, "line " + std::to_string(line) + ": face with fewer than 3 vertices");
  for (int idx : poly) {
    if (idx < 0 || idx >= static_cast<int>(mesh->vertices.size())) {
      Fail(path, "line " + std::to_string(line) + ": vertex index " + std::to_string(idx) +
                     " out of range (0.." + std::to_string(mesh->vertices.size()) + ")");
    }
  }
  for (size_t k = 1; k + 1 < poly.size(); ++k) mesh->faces.push_back({poly[0], poly[k], poly[k + 1]});
}

// Lines of a text (comments after '#' cut, blank lines skipped) as views.
class FastLineReader {
 public:
  explicit FastLineReader(std::string_view text) : rest_(text) {}
  bool Next(std::string_view* out) {
    while (!rest_.empty()) {
      const std::size_t nl = rest_.find('\n');
      std::string_view line = rest_.substr(0, nl);
      rest_.remove_prefix(nl == std::string_view::npos ? rest_.size() : nl + 1);
      ++line_no_;
      const std::size_t hash = line.find('#');
      if (hash != std::string_view::npos) line = line.substr(0, hash);
      if (line.find_first_not_of(" \t\r\n") == std::string_view::npos) continue;
      *out = line;
      return true;
    }
    return false;
  }
  int line() const { return line_no_; }

 private:
  std::string_view rest_;
  int line_no_ = 0;
};

// The same lines as a stream, for the token-wise readers (OBJ, ascii STL).
class LineReader {
 public:
  explicit LineReader(const std::string& text) : lines_(text) {}
  bool Next(std::istringstream* out) {
    std::string_view line;
    if (!lines_.Next(&line)) return false;
    out->clear();
    out->str(std::string(line));
    return true;
  }
  int line() const { return lines_.line(); }

 private:
  FastLineReader lines_;
};

// Fast ascii number scanning for the large sections of OFF and ascii PLY
// files (std::from_chars: several times faster than istream extraction,
// which was most of a study's mesh reading). Same acceptance as `is >> v`
// for the numbers these files hold: leading whitespace skipped, an optional
// '+', no inf / nan.
template <class T>
bool ScanValue(std::string_view* s, T* v) {
  std::size_t i = 0;
  while (i < s->size() && std::isspace(static_cast<unsigned char>((*s)[i]))) ++i;
  if (i < s->size() && (*s)[i] == '+') ++i;
  const auto r = std::from_chars(s->data() + i, s->data() + s->size(), *v);
  if (r.ec != std::errc()) return false;
  if constexpr (std::is_floating_point_v<T>) {
    if (!std::isfinite(*v)) return false;
  }
  s->remove_prefix(static_cast<std::size_t>(r.ptr - s->data()));
  return true;
}
bool ScanNumber(std::string_view* s, double* v) { return ScanValue(s, v); }
bool ScanInt(std::string_view* s, long* v) { return ScanValue(s, v); }

TriMesh ReadOff(const std::filesystem::path& path, const std::string& text, double scale) {
  FastLineReader reader(text);
  std::string_view ls;
  if (!reader.Next(&ls)) Fail(path, "empty file");
  const std::size_t m0 = ls.find_first_not_of(" \t\r\n\v\f");
  const std::size_t m1 = std::min(ls.size(), ls.find_first_of(" \t\r\n\v\f", m0));
  const std::string magic(ls.substr(m0, m1 - m0));
  ls.remove_prefix(m1);
  if (magic != "OFF") Fail(path, "line " + std::to_string(reader.line()) + ": expected 'OFF', got '" + magic + "'");
  long nv = -1, nf = -1;
  if (!ScanInt(&ls, &nv)) {
    if (!reader.Next(&ls)) Fail(path, "missing counts line");
    ScanInt(&ls, &nv);
  }
  if (!ScanInt(&ls, &nf) || nv < 0 || nf < 0) Fail(path, "line " + std::to_string(reader.line()) + ": expected 'nv nf ne' counts");
  TriMesh mesh;
  // (Capped by what the text can hold: a bad count gets its message below,
  // not an allocation failure.)
  const long most = static_cast<long>(text.size() / 4);
  mesh.vertices.reserve(static_cast<std::size_t>(std::min(nv, most)));
  for (long i = 0; i < nv; ++i) {
    if (!reader.Next(&ls)) Fail(path, "file ends after " + std::to_string(i) + " of " + std::to_string(nv) + " vertices");
    double x, y, z;
    if (!ScanNumber(&ls, &x) || !ScanNumber(&ls, &y) || !ScanNumber(&ls, &z))
      Fail(path, "line " + std::to_string(reader.line()) + ": expected 3 vertex coordinates");
    mesh.vertices.emplace_back(x * scale, y * scale, z * scale);
  }
  mesh.faces.reserve(static_cast<std::size_t>(std::min(nf, most)));
  std::vector<int> poly;
  for (long i = 0; i < nf; ++i) {
    if (!reader.Next(&ls)) Fail(path, "file ends after " + std::to_string(i) + " of " + std::to_string(nf) + " faces");
    long n = 0;
    if (!ScanInt(&ls, &n) || n < 3) Fail(path, "line " + std::to_string(reader.line()) + ": expected a face 'n i j k ...' with n >= 3");
    // (Each index takes at least two characters: a larger count cannot fit.)
    poly.resize(static_cast<std::size_t>(std::min<long>(n, static_cast<long>(ls.size()))));
    for (long k = 0; k < n; ++k) {
      long idx = 0;
      if (!ScanInt(&ls, &idx) || idx < std::numeric_limits<int>::min() || idx > std::numeric_limits<int>::max())
        Fail(path, "line " + std::to_string(reader.line()) + ": face has fewer than " + std::to_string(n) + " indices");
      poly[static_cast<std::size_t>(k)] = static_cast<int>(idx);
    }
    AddPolygon(path, reader.line(), poly, &mesh);
  }
  return mesh;
}

TriMesh ReadObj(const std::filesystem::path& path, const std::string& text, double scale) {
  LineReader reader(text);
  std::istringstream ls;
  TriMesh mesh;
  while (reader.Next(&ls)) {
    std::string tag;
    ls >> tag;
    if (tag == "v") {
      double x, y, z;
      if (!(ls >> x >> y >> z)) Fail(path, "line " + std::to_string(reader.line()) + ": expected 'v x y z'");
      mesh.vertices.emplace_back(x * scale, y * scale, z * scale);
    } else if (tag == "f") {
      std::vector<int> poly;
      std::string tok;
      while (ls >> tok) {
        int idx = 0;
        try {
          idx = std::stoi(tok.substr(0, tok.find('/')));
        } catch (const std::exception&) {
          Fail(path, "line " + std::to_string(reader.line()) + ": bad face index '" + tok + "'");
        }
        poly.push_back(idx > 0 ? idx - 1 : static_cast<int>(mesh.vertices.size()) + idx);
      }
      AddPolygon(path, reader.line(), poly, &mesh);
    }
  }
  return mesh;
}

TriMesh ReadStl(const std::filesystem::path& path, const std::string& data, double scale) {
  TriMesh mesh;
  std::map<std::array<double, 3>, int> index;
  auto add = [&](double x, double y, double z) {
    std::array<double, 3> key{x, y, z};
    auto [it, inserted] = index.emplace(key, static_cast<int>(mesh.vertices.size()));
    if (inserted) mesh.vertices.emplace_back(x * scale, y * scale, z * scale);
    return it->second;
  };
  bool binary = false;
  uint32_t count = 0;
  if (data.size() >= 84) {
    std::memcpy(&count, data.data() + 80, 4);
    if (data.size() == 84 + 50ull * count) binary = true;
  }
  if (binary) {
    for (uint32_t i = 0; i < count; ++i) {
      const char* rec = data.data() + 84 + 50ull * i;
      std::array<int, 3> f{};
      for (int k = 0; k < 3; ++k) {
        float xyz[3];
        std::memcpy(xyz, rec + 12 + 12 * k, 12);
        if (!std::isfinite(xyz[0]) || !std::isfinite(xyz[1]) || !std::isfinite(xyz[2])) {
          Fail(path, "facet " + std::to_string(i) + ": non-finite coordinate");
        }
        f[k] = add(xyz[0], xyz[1], xyz[2]);
      }
      mesh.faces.push_back(f);
    }
    return mesh;
  }
  if (Lower(data.substr(0, 5)) != "solid") {
    Fail(path, "neither binary STL (size " + std::to_string(data.size()) +
                   " bytes does not match 84 + 50 * facets) nor ascii STL (no 'solid')");
  }
  LineReader reader(data);
  std::istringstream ls;
  std::vector<int> corner;
  while (reader.Next(&ls)) {
    std::string tag;
    ls >> tag;
    tag = Lower(tag);
    if (tag == "vertex") {
      double x, y, z;
      if (!(ls >> x >> y >> z)) Fail(path, "line " + std::to_string(reader.line()) + ": expected 'vertex x y z'");
      corner.push_back(add(x, y, z));
    } else if (tag == "endloop") {
      if (corner.size() < 3) Fail(path, "line " + std::to_string(reader.line()) + ": facet with fewer than 3 vertices");
      AddPolygon(path, reader.line(), corner, &mesh);
      corner.clear();
    }
  }
  return mesh;
}

// PLY ------------------------------------------------------------------------
struct PlyProperty {
  std::string name, type, count_type;  // count_type non-empty for lists
};
struct PlyElement {
  std::string name;
  long count = 0;
  std::vector<PlyProperty> props;
};

int PlySize(const std::string& t) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "int" || t == "uint" || t == "float" || t == "int32" || t == "uint32" || t == "float32") return 4;
  if (t == "double" || t == "float64") return 8;
  return 0;
}

class PlyBinary {
 public:
  PlyBinary(const std::filesystem::path& path, const std::string& d, size_t pos, bool big)
      : path_(path), d_(d), pos_(pos), swap_(big != (std::endian::native == std::endian::big)) {}
  double Read(const std::string& t) {
    int n = PlySize(t);
    if (pos_ + n > d_.size()) Fail(path_, "binary PLY data ends early (byte " + std::to_string(pos_) + ")");
    unsigned char b[8];
    std::memcpy(b, d_.data() + pos_, n);
    pos_ += n;
    if (swap_) std::reverse(b, b + n);
    if (t == "char" || t == "int8") return static_cast<int8_t>(b[0]);
    if (t == "uchar" || t == "uint8") return b[0];
    if (t == "short" || t == "int16") { int16_t v; std::memcpy(&v, b, 2); return v; }
    if (t == "ushort" || t == "uint16") { uint16_t v; std::memcpy(&v, b, 2); return v; }
    if (t == "int" || t == "int32") { int32_t v; std::memcpy(&v, b, 4); return v; }
    if (t == "uint" || t == "uint32") { uint32_t v; std::memcpy(&v, b, 4); return v; }
    if (t == "float" || t == "float32") { float v; std::memcpy(&v, b, 4); return v; }
    double v;
    std::memcpy(&v, b, 8);
    return v;
  }

 private:
  const std::filesystem::path& path_;
  const std::string& d_;
  size_t pos_;
  bool swap_;
};

TriMesh ReadPly(const std::filesystem::path& path, const std::string& data, double scale) {
  size_t end = data.find("end_header");
  if (data.compare(0, 3, "ply") != 0 || end == std::string::npos) Fail(path, "not a PLY file (missing 'ply' or 'end_header')");
  size_t body = data.find('\n', end);
  body = body == std::string::npos ? data.size() : body + 1;
  std::istringstream header(data.substr(0, end));
  std::string line, format;
  std::vector<PlyElement> elements;
  int line_no = 0;
  while (std::getline(header, line)) {
    ++line_no;
    std::istringstream ls(line);
    std::string tag;
    ls >> tag;
    if (tag == "format") {
      ls >> format;
    } else if (tag == "element") {
      PlyElement e;
      ls >> e.name >> e.count;
      elements.push_back(e);
    } else if (tag == "property") {
      if (elements.empty()) Fail(path, "header line " + std::to_string(line_no) + ": property before element");
      PlyProperty p;
      std::string t;
      ls >> t;
      if (t == "list") {
        ls >> p.count_type >> p.type >> p.name;
      } else {
        p.type = t;
        ls >> p.name;
      }
      if (PlySize(p.type) == 0 || (!p.count_type.empty() && PlySize(p.count_type) == 0)) {
        Fail(path, "header line " + std::to_string(line_no) + ": unknown property type in '" + line + "'");
      }
      elements.back().props.push_back(p);
    }
  }
  if (format != "ascii" && format != "binary_little_endian" && format != "binary_big_endian") {
    Fail(path, "unsupported PLY format '" + format + "' (expected ascii or binary_little/big_endian)");
  }
  TriMesh mesh;
  bool labelled = false;
  const bool is_ascii = format == "ascii";
  std::string_view ascii = is_ascii ? std::string_view(data).substr(body) : std::string_view();
  PlyBinary bin(path, data, body, format == "binary_big_endian");
  auto read = [&](const std::string& type) -> double {
    if (!is_ascii) return bin.Read(type);
    double v;
    if (!ScanNumber(&ascii, &v)) Fail(path, "ascii PLY data ends early or has a non-number");
    return v;
  };
  // What each property of an element is, decided once per element (not per
  // value: the name comparisons and two vectors per face were half of the
  // household pump's reading, issue 15 session 9).
  enum class PlyRole { kOther, kX, kY, kZ, kLabel, kIndices };
  std::vector<PlyRole> roles;
  std::vector<int> idx, poly;
  for (const auto& e : elements) {
    const bool vertex = e.name == "vertex", face = e.name == "face";
    roles.clear();
    for (const auto& prop : e.props) {
      PlyRole r = PlyRole::kOther;
      if (!prop.count_type.empty()) {
        if (face && (prop.name == "vertex_indices" || prop.name == "vertex_index")) r = PlyRole::kIndices;
      } else if (vertex) {
        if (prop.name == "x") r = PlyRole::kX;
        else if (prop.name == "y") r = PlyRole::kY;
        else if (prop.name == "z") r = PlyRole::kZ;
        else if (prop.name == "label") r = PlyRole::kLabel;
      }
      roles.push_back(r);
    }
    if (vertex) {
      mesh.vertices.reserve(mesh.vertices.size() + static_cast<std::size_t>(std::max(0L, std::min(e.count, static_cast<long>(data.size() / 4)))));
    } else if (face) {
      mesh.faces.reserve(mesh.faces.size() + static_cast<std::size_t>(std::max(0L, std::min(e.count, static_cast<long>(data.size() / 4)))));
    }
    for (long i = 0; i < e.count; ++i) {
      Eigen::Vector3d p = Eigen::Vector3d::Zero();
      int label = -1;
      poly.clear();
      for (std::size_t j = 0; j < e.props.size(); ++j) {
        const auto& prop = e.props[j];
        if (!prop.count_type.empty()) {
          int n = static_cast<int>(read(prop.count_type));
          idx.assign(static_cast<std::size_t>(std::max(n, 0)), 0);
          for (int k = 0; k < n; ++k) idx[k] = static_cast<int>(read(prop.type));
          if (roles[j] == PlyRole::kIndices) poly = idx;
        } else {
          double v = read(prop.type);
          switch (roles[j]) {
            case PlyRole::kX: p.x() = v; break;
            case PlyRole::kY: p.y() = v; break;
            case PlyRole::kZ: p.z() = v; break;
            case PlyRole::kLabel: label = static_cast<int>(v); labelled = true; break;
            default: break;
          }
        }
      }
      if (vertex) {
        mesh.vertices.push_back(p * scale);
        mesh.vertex_labels.push_back(label);
      } else if (face) {
        AddPolygon(path, static_cast<int>(i), poly, &mesh);
      }
    }
  }
  if (!labelled) {
    mesh.vertex_labels.clear();
  } else {
    // Label names are stored as "comment label <id> <name>" header lines.
    std::istringstream h2(data.substr(0, end));
    while (std::getline(h2, line)) {
      std::istringstream ls(line);
      std::string c, l;
      int id;
      if ((ls >> c >> l >> id) && c == "comment" && l == "label" && id >= 0) {
        std::string name;
        std::getline(ls, name);
        name.erase(0, name.find_first_not_of(' '));
        if (static_cast<int>(mesh.label_names.size()) <= id) mesh.label_names.resize(id + 1);
        mesh.label_names[id] = name;
      }
    }
  }
  return mesh;
}

std::string Num9(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

}  // namespace

namespace {

// The checks of ReadMesh's arguments, its file's extension (lower case) and bytes.
std::string ReadMeshText(const std::filesystem::path& path, double scale, std::string* ext) {
  if (!(scale > 0.0) || !std::isfinite(scale)) {
    Fail(path, "scale " + Num9(scale) + " must be a positive number (metres per file unit, 1e-3 for mm)");
  }
  if (!std::filesystem::exists(path)) Fail(path, "file does not exist");
  *ext = Lower(path.extension().string());
  return ReadAll(path);
}

TriMesh ParseMeshText(const std::filesystem::path& path, const std::string& ext, const std::string& data,
                      double scale) {
  TriMesh mesh;
  if (ext == ".stl") mesh = ReadStl(path, data, scale);
  else if (ext == ".off") mesh = ReadOff(path, data, scale);
  else if (ext == ".obj") mesh = ReadObj(path, data, scale);
  else if (ext == ".ply") mesh = ReadPly(path, data, scale);
  else Fail(path, "unknown mesh format '" + ext + "' (expected .stl, .off, .obj or .ply)");
  if (mesh.faces.empty()) Fail(path, "no faces");
  for (const auto& v : mesh.vertices) {
    if (!v.allFinite()) Fail(path, "non-finite vertex coordinate");
  }
  return mesh;
}

// The parsed-mesh cache (ReadMeshCached): records of content_hash.h under
// a key of the file's bytes, its extension, the scale and
// kParsedMeshVersion. Bump kParsedMeshVersion whenever a reader above can
// give another mesh for the same bytes (a fix, another triangulation,
// another rounding), so that the records of the older readers no longer
// match.
constexpr std::uint32_t kParsedMeshVersion = 1;
constexpr char kParsedMeshMagic[16] = {'s', 'p', 'r', 'u', 'n', 'g', ' ', 'm', 'e', 's', 'h', ' ', 'r', 'e', 'c', '\n'};


// The mesh as bytes: the counts, then vertices (m), faces, labels and the
// label names (length, characters), native endian (the record checks the
// byte order).
std::string ParsedMeshBytes(const TriMesh& m) {
  static_assert(sizeof(m.vertices[0]) == 3 * sizeof(double) && sizeof(m.faces[0]) == 3 * sizeof(int));
  std::string out;
  const std::uint64_t head[4] = {m.vertices.size(), m.faces.size(), m.vertex_labels.size(), m.label_names.size()};
  internal::AppendRecordValues(&out, head, 4);
  internal::AppendRecordValues(&out, m.vertices.data(), m.vertices.size());
  internal::AppendRecordValues(&out, m.faces.data(), m.faces.size());
  internal::AppendRecordValues(&out, m.vertex_labels.data(), m.vertex_labels.size());
  for (const auto& name : m.label_names) {
    const std::uint64_t n = name.size();
    internal::AppendRecordValues(&out, &n, 1);
    internal::AppendRecordValues(&out, name.data(), name.size());
  }
  return out;
}

// ParsedMeshBytes' mesh, or nullopt unless the bytes are exactly that and
// the mesh is one ReadMesh can return (faces, every index in range, every
// coordinate finite, no labels or one per vertex).
std::optional<TriMesh> ParsedMeshFromBytes(std::string_view b) {
  std::uint64_t head[4];
  if (!internal::TakeRecordValues(&b, head, 4)) return std::nullopt;
  const std::uint64_t nv = head[0], nf = head[1], nl = head[2], nn = head[3];
  if (nf == 0 || nv > b.size() / 24 || nf > b.size() / 12 || (nl != 0 && nl != nv) || nn > b.size() / 8) return std::nullopt;
  if (b.size() < nv * 24 + nf * 12 + nl * sizeof(int) + nn * 8) return std::nullopt;
  TriMesh m;
  m.vertices.resize(nv);
  m.faces.resize(nf);
  m.vertex_labels.resize(nl);
  internal::TakeRecordValues(&b, m.vertices.data(), nv);
  internal::TakeRecordValues(&b, m.faces.data(), nf);
  internal::TakeRecordValues(&b, m.vertex_labels.data(), nl);
  m.label_names.resize(nn);
  for (auto& name : m.label_names) {
    std::uint64_t n = 0;
    if (!internal::TakeRecordValues(&b, &n, 1) || n > b.size()) return std::nullopt;
    name.assign(b.data(), n);
    b.remove_prefix(n);
  }
  if (!b.empty()) return std::nullopt;
  for (const auto& f : m.faces)
    for (const int v : f)
      if (v < 0 || static_cast<std::uint64_t>(v) >= nv) return std::nullopt;
  for (const auto& v : m.vertices)
    if (!v.allFinite()) return std::nullopt;
  return m;
}

}  // namespace

TriMesh ReadMesh(const std::filesystem::path& path, double scale) {
  std::string ext;
  const std::string data = ReadMeshText(path, scale, &ext);
  return ParseMeshText(path, ext, data, scale);
}

TriMesh ReadMeshCached(const std::filesystem::path& path, double scale, const std::filesystem::path& cache_dir,
                       bool* from_cache) {
  if (from_cache) *from_cache = false;
  if (cache_dir.empty()) return ReadMesh(path, scale);
  std::string ext;
  const std::string data = ReadMeshText(path, scale, &ext);
  internal::ContentHash h;
  h.Word(kParsedMeshVersion);
  h.Word(std::bit_cast<std::uint64_t>(scale));
  h.Bytes(ext.data(), ext.size());
  h.Bytes(data.data(), data.size());
  const std::string key = h.Hex();
  const std::filesystem::path record = cache_dir / (key + ".mesh");
  if (const auto bytes = internal::ReadCacheRecord(record, kParsedMeshMagic, kParsedMeshVersion, key, "mesh")) {
    if (auto mesh = ParsedMeshFromBytes(bytes->data)) {
      if (from_cache) *from_cache = true;
      return std::move(*mesh);
    }
  }
  TriMesh mesh = ParseMeshText(path, ext, data, scale);  // only a mesh that parses is recorded
  internal::WriteCacheRecord(record, kParsedMeshMagic, kParsedMeshVersion, key, "mesh", ParsedMeshBytes(mesh));
  return mesh;
}

void WriteMesh(const std::filesystem::path& path, const TriMesh& mesh, double scale) {
  const std::string ext = Lower(path.extension().string());
  if (ext != ".stl" && ext != ".off" && ext != ".obj" && ext != ".ply" && ext != ".vtk") {
    throw InputError("mesh '" + path.string() + "': unknown output format '" + ext +
                     "' (expected .stl, .off, .obj, .ply or .vtk)");
  }
  if (ext == ".stl") {
    std::string out(84 + 50 * mesh.faces.size(), '\0');
    std::string head = "sprung binary STL";
    std::memcpy(out.data(), head.data(), head.size());
    uint32_t n = static_cast<uint32_t>(mesh.faces.size());
    std::memcpy(out.data() + 80, &n, 4);
    for (size_t i = 0; i < mesh.faces.size(); ++i) {
      const auto& f = mesh.faces[i];
      Eigen::Vector3d nrm = (mesh.vertices[f[1]] - mesh.vertices[f[0]])
                                .cross(mesh.vertices[f[2]] - mesh.vertices[f[0]])
                                .normalized();
      float buf[12];
      for (int k = 0; k < 3; ++k) buf[k] = static_cast<float>(nrm[k]);
      for (int c = 0; c < 3; ++c) {
        for (int k = 0; k < 3; ++k) buf[3 + 3 * c + k] = static_cast<float>(mesh.vertices[f[c]][k] * scale);
      }
      std::memcpy(out.data() + 84 + 50 * i, buf, 48);
    }
    WriteFileAtomic(path, out);
    return;
  }
  WriteFileAtomic(path, [&](std::ostream& os) {
    if (ext == ".off") {
      os << "OFF\n" << mesh.vertices.size() << ' ' << mesh.faces.size() << " 0\n";
      for (const auto& v : mesh.vertices) os << Num9(v.x() * scale) << ' ' << Num9(v.y() * scale) << ' ' << Num9(v.z() * scale) << '\n';
      for (const auto& f : mesh.faces) os << "3 " << f[0] << ' ' << f[1] << ' ' << f[2] << '\n';
    } else if (ext == ".obj") {
      for (const auto& v : mesh.vertices) os << "v " << Num9(v.x() * scale) << ' ' << Num9(v.y() * scale) << ' ' << Num9(v.z() * scale) << '\n';
      for (const auto& f : mesh.faces) os << "f " << f[0] + 1 << ' ' << f[1] + 1 << ' ' << f[2] + 1 << '\n';
    } else if (ext == ".ply") {
      const bool labelled = mesh.HasLabels();
      os << "ply\nformat ascii 1.0\ncomment sprung mesh, units: " << Num9(1.0 / scale) << " m per unit\n";
      if (labelled) {
        for (size_t i = 0; i < mesh.label_names.size(); ++i) os << "comment label " << i << ' ' << mesh.label_names[i] << '\n';
      }
      os << "element vertex " << mesh.vertices.size() << "\nproperty double x\nproperty double y\nproperty double z\n";
      if (labelled) os << "property int label\n";
      os << "element face " << mesh.faces.size() << "\nproperty list uchar int vertex_indices\nend_header\n";
      for (size_t i = 0; i < mesh.vertices.size(); ++i) {
        const auto& v = mesh.vertices[i];
        os << Num9(v.x() * scale) << ' ' << Num9(v.y() * scale) << ' ' << Num9(v.z() * scale);
        if (labelled) os << ' ' << mesh.vertex_labels[i];
        os << '\n';
      }
      for (const auto& f : mesh.faces) os << "3 " << f[0] << ' ' << f[1] << ' ' << f[2] << '\n';
    } else if (ext == ".vtk") {
      os << "# vtk DataFile Version 3.0\nsprung mesh\nASCII\nDATASET POLYDATA\nPOINTS " << mesh.vertices.size() << " double\n";
      for (const auto& v : mesh.vertices) os << Num9(v.x() * scale) << ' ' << Num9(v.y() * scale) << ' ' << Num9(v.z() * scale) << '\n';
      os << "POLYGONS " << mesh.faces.size() << ' ' << 4 * mesh.faces.size() << '\n';
      for (const auto& f : mesh.faces) os << "3 " << f[0] << ' ' << f[1] << ' ' << f[2] << '\n';
    } else {
      throw InputError("mesh '" + path.string() + "': unknown output format '" + ext +
                       "' (expected .stl, .off, .obj, .ply or .vtk)");
    }
  });
}

}  // namespace sprung::geometry
