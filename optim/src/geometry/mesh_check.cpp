// Mesh validity checks.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <map>
#include <numeric>
#include <unordered_map>
#include <vector>

#include "cgal_ops.h"
#include "content_hash.h"
#include "sprung/atomic_file.h"
#include "sprung/errors.h"
#include "sprung/geometry/distance.h"
#include "sprung/geometry/gap.h"
#include "sprung/geometry/mesh.h"

namespace sprung::geometry {
namespace {

int Find(std::vector<int>& parent, int x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

std::string Fmt(const char* fmt, double a) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, a);
  return buf;
}

// Validated-mesh cache (RequireValid): a record per mesh content that
// passed every check. Bump kCheckVersion whenever CheckMesh changes what it
// accepts, so that older records no longer match.
constexpr int kCheckVersion = 1;

std::string ContentKey(const TriMesh& mesh, bool per_component) {
  // A 128-bit hash (content_hash.h) of the exact numbers the checks see
  // (coordinates in m as stored, face indices), of the check's mode and of
  // the check version (until session 9 the SHA-1 of the same numbers:
  // 45 M instructions, 5 ms for the household meshes; this 0.3 ms).
  internal::ContentHash h;
  h.Word(kCheckVersion);
  h.Word(per_component ? 1 : 0);
  h.Mesh(mesh, /*labels=*/false);
  return h.Hex();
}

std::string RecordText(const TriMesh& mesh, const MeshCheck& c) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "sprung mesh check %d: passed, %zu vertices, %zu faces, volume %.9g m^3\n",
                kCheckVersion, mesh.vertices.size(), mesh.faces.size(), c.volume_m3);
  return buf;
}

}  // namespace

namespace {

// $SPRUNG_CACHE_DIR/<leaf> ("off" or empty: none), else
// $XDG_CACHE_HOME/sprung/<leaf>, else $HOME/.cache/sprung/<leaf>.
std::filesystem::path SprungCacheFolder(const char* leaf) {
  if (const char* env = std::getenv("SPRUNG_CACHE_DIR")) {
    const std::string v = env;
    if (v.empty() || v == "off") return {};
    return std::filesystem::path(v) / leaf;
  }
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg)
    return std::filesystem::path(xdg) / "sprung" / leaf;
  if (const char* home = std::getenv("HOME"); home && *home)
    return std::filesystem::path(home) / ".cache" / "sprung" / leaf;
  return {};
}

}  // namespace

std::filesystem::path MeshCheckCacheDir() { return SprungCacheFolder("mesh-checks"); }
std::filesystem::path MeshReadCacheDir() { return SprungCacheFolder("meshes"); }

// Declared in gap.h (the gap context's cache lives beside the checks').
std::filesystem::path GapCacheDir() { return SprungCacheFolder("gap-context"); }

std::vector<int> FaceComponents(const TriMesh& mesh, int* count) {
  const int nv = static_cast<int>(mesh.vertices.size());
  std::vector<int> parent(nv);
  std::iota(parent.begin(), parent.end(), 0);
  for (const auto& f : mesh.faces) {
    int a = Find(parent, f[0]);
    for (int k = 1; k < 3; ++k) {
      int b = Find(parent, f[k]);
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
      a = Find(parent, f[0]);
    }
  }
  std::vector<int> id(nv, -1), comp(mesh.faces.size());
  int n = 0;
  for (size_t i = 0; i < mesh.faces.size(); ++i) {
    int r = Find(parent, mesh.faces[i][0]);
    if (id[r] < 0) id[r] = n++;
    comp[i] = id[r];
  }
  if (count) *count = n;
  return comp;
}

MeshCheck CheckMeshImpl(const TriMesh& mesh, const std::string& name, bool per_component) {
  MeshCheck c;
  const int nv = static_cast<int>(mesh.vertices.size());
  const Box3 box = BoundingBox(mesh);
  const double diag = (box.max - box.min).norm();
  std::vector<char> face_ok(mesh.faces.size(), 1);
  for (size_t i = 0; i < mesh.faces.size(); ++i) {
    const auto& f = mesh.faces[i];
    if (f[0] < 0 || f[1] < 0 || f[2] < 0 || f[0] >= nv || f[1] >= nv || f[2] >= nv) {
      ++c.bad_indices;
      face_ok[i] = 0;
      continue;
    }
    const double area2 = (mesh.vertices[f[1]] - mesh.vertices[f[0]])
                             .cross(mesh.vertices[f[2]] - mesh.vertices[f[0]])
                             .norm();
    if (f[0] == f[1] || f[1] == f[2] || f[0] == f[2] || area2 <= 2e-12 * diag * diag) {
      ++c.degenerate_faces;
    }
  }
  // Undirected edge -> (count, sum of directions: +1 for a<b traversal, -1 otherwise).
  std::unordered_map<long long, std::pair<int, int>> edges;
  edges.reserve(mesh.faces.size() * 2);
  for (size_t i = 0; i < mesh.faces.size(); ++i) {
    if (!face_ok[i]) continue;
    const auto& f = mesh.faces[i];
    for (int k = 0; k < 3; ++k) {
      int a = f[k], b = f[(k + 1) % 3];
      if (a == b) continue;
      long long key = static_cast<long long>(std::min(a, b)) * nv + std::max(a, b);
      auto& e = edges[key];
      e.first += 1;
      e.second += a < b ? 1 : -1;
    }
  }
  for (const auto& [key, e] : edges) {
    if (e.first == 1) ++c.border_edges;
    else if (e.first > 2) ++c.non_manifold_edges;
    else if (e.second != 0) ++c.inconsistent_edges;
  }
  // Vertex fans: faces around a vertex must be connected through edges at the vertex.
  {
    std::vector<std::vector<int>> vf(nv);
    for (size_t i = 0; i < mesh.faces.size(); ++i) {
      if (!face_ok[i]) continue;
      for (int k = 0; k < 3; ++k) vf[mesh.faces[i][k]].push_back(static_cast<int>(i));
    }
    for (int v = 0; v < nv; ++v) {
      const auto& fs = vf[v];
      if (fs.size() <= 1) continue;
      std::vector<int> parent(fs.size());
      std::iota(parent.begin(), parent.end(), 0);
      std::map<int, int> other_to_face;  // neighbour vertex -> first local face
      for (size_t j = 0; j < fs.size(); ++j) {
        const auto& f = mesh.faces[fs[j]];
        for (int k = 0; k < 3; ++k) {
          int o = f[k];
          if (o == v) continue;
          auto [it, inserted] = other_to_face.emplace(o, static_cast<int>(j));
          if (!inserted) {
            int a = Find(parent, it->second), b = Find(parent, static_cast<int>(j));
            if (a != b) parent[a] = b;
          }
        }
      }
      int roots = 0;
      for (size_t j = 0; j < fs.size(); ++j) roots += Find(parent, static_cast<int>(j)) == static_cast<int>(j);
      if (roots > 1) ++c.non_manifold_vertices;
    }
  }
  c.volume_m3 = SignedVolume(mesh);
  c.outward = c.volume_m3 > 0.0;
  const bool buildable = c.bad_indices == 0 && c.non_manifold_edges == 0 &&
                         c.non_manifold_vertices == 0 && c.inconsistent_edges == 0;
  if (buildable) {
    if (per_component) {
      int n = 0;
      std::vector<int> comp = FaceComponents(mesh, &n);
      c.self_intersections = 0;
      std::vector<std::vector<int>> faces(n);
      for (size_t i = 0; i < mesh.faces.size(); ++i) faces[comp[i]].push_back(static_cast<int>(i));
      for (int k = 0; k < n; ++k) {
        int s = internal::CountSelfIntersections(internal::FaceSubset(mesh, faces[k]));
        if (s < 0) { c.self_intersections = -1; break; }
        c.self_intersections += s;
      }
    } else {
      c.self_intersections = internal::CountSelfIntersections(mesh);
    }
  }
  auto add = [&](int n, const std::string& what) {
    if (n > 0) c.problems.push_back("mesh '" + name + "': " + std::to_string(n) + " " + what);
  };
  add(c.bad_indices, "faces with vertex indices out of range");
  add(c.border_edges, "border edges: not closed");
  add(c.non_manifold_edges, "non-manifold edges (shared by more than two faces)");
  add(c.non_manifold_vertices, "non-manifold vertices (faces around them do not form one fan)");
  add(c.inconsistent_edges, "edges with inconsistent orientation: flipped faces");
  add(c.degenerate_faces, "degenerate faces (repeated vertex or zero area)");
  add(c.self_intersections, "pairs of self-intersecting faces");
  if (mesh.faces.empty()) c.problems.push_back("mesh '" + name + "': no faces");
  if (c.border_edges == 0 && c.inconsistent_edges == 0 && !c.outward && !mesh.faces.empty()) {
    c.problems.push_back("mesh '" + name + "': negative enclosed volume " +
                         Fmt("%.6g", c.volume_m3 * 1e9) +
                         " mm^3: faces are oriented inward (expected outward normals)");
  }
  return c;
}

MeshCheck CheckMesh(const TriMesh& mesh, const std::string& name) {
  return CheckMeshImpl(mesh, name, false);
}

void RequireValid(const TriMesh& mesh, const std::string& name, bool allow_component_overlap) {
  // A mesh whose exact content passed before (same numbers, same mode) is
  // valid again: skip the checks (the CGAL self-intersection test is most
  // of a study's setup). Only passes are recorded, so a bad mesh is always
  // checked in full; the cache never makes a check fail.
  const std::filesystem::path dir = MeshCheckCacheDir();
  std::filesystem::path record;
  if (!dir.empty()) {
    record = dir / (ContentKey(mesh, allow_component_overlap) + ".ok");
    std::ifstream in(record);
    std::string line;
    const std::string expect = "sprung mesh check " + std::to_string(kCheckVersion) + ": passed, " +
                               std::to_string(mesh.vertices.size()) + " vertices, " +
                               std::to_string(mesh.faces.size()) + " faces,";
    if (in && std::getline(in, line) && line.compare(0, expect.size(), expect) == 0) return;
  }
  MeshCheck c = CheckMeshImpl(mesh, name, allow_component_overlap);
  if (c.ok()) {
    if (!record.empty()) {
      try {
        WriteFileAtomic(record, RecordText(mesh, c));
      } catch (const std::exception&) {
        // A cache that cannot be written (read-only home) only costs time.
      }
    }
    return;
  }
  std::string msg = c.problems.front();
  for (size_t i = 1; i < c.problems.size(); ++i) {
    msg += "; " + c.problems[i].substr(c.problems[i].find(": ") + 2);
  }
  throw InputError(msg);
}

namespace internal {

TriMesh FaceSubset(const TriMesh& mesh, const std::vector<int>& faces) {
  TriMesh part;
  std::vector<int> map(mesh.vertices.size(), -1);
  for (int i : faces) {
    std::array<int, 3> f{};
    for (int j = 0; j < 3; ++j) {
      int& m = map[mesh.faces[i][j]];
      if (m < 0) {
        m = static_cast<int>(part.vertices.size());
        part.vertices.push_back(mesh.vertices[mesh.faces[i][j]]);
      }
      f[j] = m;
    }
    part.faces.push_back(f);
  }
  return part;
}

void RequireInside(const TriMesh& pump, const std::string& pump_name, const std::string& shell_name,
                   const std::function<double(std::size_t)>& outside_distance,
                   const std::function<bool()>& surfaces_intersect) {
  int outside = 0;
  double worst = -1e300;
  int worst_i = -1;
  for (size_t i = 0; i < pump.vertices.size(); ++i) {
    const double d = outside_distance(i);
    if (d >= 0.0) ++outside;
    if (d > worst) {
      worst = d;
      worst_i = static_cast<int>(i);
    }
  }
  const std::string head = "pump unit '" + pump_name + "' is not inside shell '" + shell_name +
                           "' in the reference configuration: ";
  if (outside > 0) {
    const auto& p = pump.vertices[worst_i];
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  "%d of %zu vertices outside, worst vertex %d at (%.2f, %.2f, %.2f) mm is %.3f mm "
                  "outside the shell (check units/scale and the pump's block-frame origin)",
                  outside, pump.vertices.size(), worst_i, p.x() * 1e3, p.y() * 1e3, p.z() * 1e3,
                  worst * 1e3);
    throw InputError(head + buf);
  }
  if (surfaces_intersect()) {
    throw InputError(head + "the surfaces intersect (every pump vertex is inside, but faces cross the shell)");
  }
}

}  // namespace internal

void RequirePumpInsideShell(const TriMesh& pump, const std::string& pump_name,
                            const TriMesh& shell, const std::string& shell_name) {
  const MeshDistance dist(shell);
  internal::RequireInside(
      pump, pump_name, shell_name, [&](std::size_t i) { return dist.Signed(pump.vertices[i]).distance; },
      [&] { return internal::SurfacesIntersect(pump, shell) == 1; });
}

}  // namespace sprung::geometry
