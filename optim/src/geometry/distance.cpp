// Bounding volume hierarchy for exact point-to-triangle-mesh distance.
#include "sprung/geometry/distance.h"

#include "content_hash.h"
#include "populated_alloc.h"
#include "record_bytes.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <cstdint>
#include <numeric>
#include <cstring>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#include <string>
#include <string_view>
#include <type_traits>

namespace sprung::geometry {

struct MeshDistance::Impl {
  struct Node {
    double lo[3], hi[3];
    int first = 0;   // leaf: first triangle; inner: left child (right = left + 1)
    int count = 0;   // leaf: triangle count; inner: 0
  };
  struct Tri {
    Eigen::Vector3d a, b, c;
    int face;
    Eigen::Vector3d n = Eigen::Vector3d::Zero();  // unit normal (zero if degenerate)
    double nd = 0.0;                              // n . a: the plane is n . x = nd
  };
  // The large arrays (5 MB for the household shell) arrive with their
  // pages mapped (populated_alloc.h: a page fault costs ~10 us on a
  // virtual machine, 1 300 of them were half of the shell's build).
  template <class T>
  using Array = std::vector<T, internal::PopulatedAllocator<T>>;
  // The arrays a restored hierarchy reads in place from its disk-cache
  // record (Restore with a backing: the record's mapping, kept alive by
  // `backing`, instead of a copy into fresh pages; issue 15, session 11),
  // or from the Impl's own storage (built, or a record not aligned).
  template <class T>
  struct View {
    const T* ptr = nullptr;
    std::size_t n = 0;
    void Set(const T* p, std::size_t count) {
      ptr = p;
      n = count;
    }
    template <class V>
    void Set(const V& v) {
      Set(v.data(), v.size());
    }
    const T& operator[](std::size_t i) const { return ptr[i]; }
    std::size_t size() const { return n; }
    bool empty() const { return n == 0; }
    const T* data() const { return ptr; }
    const T* begin() const { return ptr; }
    const T* end() const { return ptr + n; }
  };
  TriMesh mesh;
  std::shared_ptr<const void> backing;  // what keeps a restored record's bytes mapped
  Array<Node> node_store;
  View<Node> nodes;
  Array<Tri> tri_store;
  View<Tri> tris;
  Array<int> face_to_tri_store;
  View<int> face_to_tri;
  Array<Eigen::Vector3d> face_normal_store;
  View<Eigen::Vector3d> face_normal;      // unit
  Array<Eigen::Vector3d> vertex_normal_store;
  View<Eigen::Vector3d> vertex_normal;    // angle weighted
  Array<std::array<Eigen::Vector3d, 3>> edge_normal_store;
  View<std::array<Eigen::Vector3d, 3>> edge_normal;  // edge k = (f[k], f[k+1])

  // The corner angle of face f at corner k (the weight of its normal in
  // the vertex pseudo-normal) and the key of the edge (f[k], f[k+1]).
  static double CornerAngle(const std::vector<Eigen::Vector3d>& V, const std::array<int, 3>& f, int k) {
    const Eigen::Vector3d e1 = V[f[(k + 1) % 3]] - V[f[k]], e2 = V[f[(k + 2) % 3]] - V[f[k]];
    const double c = e1.dot(e2) / std::max(e1.norm() * e2.norm(), 1e-300);
    return std::acos(std::clamp(c, -1.0, 1.0));
  }
  static std::uint64_t EdgeKey(const std::array<int, 3>& f, int k) {
    const auto a = static_cast<std::uint32_t>(std::min(f[k], f[(k + 1) % 3]));
    const auto b = static_cast<std::uint32_t>(std::max(f[k], f[(k + 1) % 3]));
    return (static_cast<std::uint64_t>(a) << 32) | b;
  }
  // The unit normal of face f (zero if degenerate).
  static Eigen::Vector3d FaceNormal(const std::vector<Eigen::Vector3d>& V, const std::array<int, 3>& f) {
    const Eigen::Vector3d n = (V[f[1]] - V[f[0]]).cross(V[f[2]] - V[f[0]]);
    const double len = n.norm();
    return len > 0 ? Eigen::Vector3d(n / len) : Eigen::Vector3d::Zero();
  }
  // Triangle `face` (vertices f) with its unit normal n.
  static Tri TriOf(const std::vector<Eigen::Vector3d>& V, const std::array<int, 3>& f, int face,
                   const Eigen::Vector3d& n) {
    return {V[f[0]], V[f[1]], V[f[2]], face, n, n.dot(V[f[0]])};
  }
  void FaceNormals();
  void Triangles(const std::vector<int>& order);
  // A triangle's bytes as the record holds them: its members at their
  // offsets in Tri, the padding zero (so that a record's bytes are defined
  // and the same for the same hierarchy).
  static void AppendTriBytes(std::string* out, const Tri& t) {
    // Every member of Tri is written here and checked by Restore: a new
    // member must be added to both (and BytesVersion bumped), or a
    // restored hierarchy would read it as zero unchecked.
    static_assert(sizeof(Tri) == 3 * sizeof(Eigen::Vector3d) + 2 * sizeof(int) + sizeof(Eigen::Vector3d) + sizeof(double),
                  "Tri's members: a, b, c, face (+ padding), n, nd");
    char b[sizeof(Tri)] = {};
    const char* base = reinterpret_cast<const char*>(&t);
    const auto put = [&](const auto& member) {
      std::memcpy(b + (reinterpret_cast<const char*>(&member) - base), &member, sizeof member);
    };
    put(t.a);
    put(t.b);
    put(t.c);
    put(t.face);
    put(t.n);
    put(t.nd);
    out->append(b, sizeof b);
  }
  // Version of the hierarchy's bytes (Serialize / Restore): the layout (3
  // since session 11: the face order padded to 8 bytes, then the face
  // normals, the triangles as Tri and the face -> triangle index; 4 since
  // session 12: then a 128-bit ContentHash of the vertex and edge
  // pseudo-normals, PseudoNormalDigest; bump it
  // when the bytes or the build's algorithm change), the size of a Tri and every
  // parameter of the build, so that the bytes of another build are refused
  // rather than restored as a different (still exact, but differently
  // ordered) tree.
  static std::uint64_t BytesVersion();
  // ContentHash of the vertex and edge pseudo-normals' bytes (the values
  // Restore does not recompute: the angle-weighted sums cost most of a
  // build), stored after the arrays so that a restored hierarchy's every
  // byte is checked without a checksum of the whole record.
  static void PseudoNormalDigest(const View<Eigen::Vector3d>& vertex, const View<std::array<Eigen::Vector3d, 3>>& edge,
                                 std::uint64_t out[2]) {
    internal::ContentHash c;
    c.Bytes(vertex.data(), vertex.size() * sizeof(Eigen::Vector3d));
    c.Bytes(edge.data(), edge.size() * sizeof(edge[0]));
    c.Digest(out);
  }

  static constexpr int kLeafTris = 8;  // triangles per leaf at most
  std::vector<Eigen::Vector3d> face_lo, face_hi;  // per face its box (while building)
  static constexpr int kSahBins = 16, kSahMaxDepth = 40;
  // Surface-area split (binned SAH over the three axes of the centroids'
  // box): tighter boxes than the median split for a thin shell surface, so
  // a query far from the surface opens fewer of them (the distances found
  // are the same, only the search is shorter). Below kSahMaxDepth, or when
  // no split separates the centroids, the median of the longest axis.
  // Returns the split position in [begin, end) (idx partitioned).
  int SplitSah(std::vector<int>& idx, const std::vector<Eigen::Vector3d>& centroid, int begin, int end,
               const Eigen::Vector3d& clo, const Eigen::Vector3d& chi, int depth) const {
    struct Bin {
      Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = Eigen::Vector3d::Constant(-1e300);
      int count = 0;
    };
    auto area = [](const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
      const Eigen::Vector3d e = (hi - lo).cwiseMax(0.0);
      return e.x() * e.y() + e.y() * e.z() + e.z() * e.x();
    };
    double best_cost = std::numeric_limits<double>::infinity();
    int best_axis = -1, best_bin = -1;
    if (depth < kSahMaxDepth) {
      int longest = 0;
      (chi - clo).maxCoeff(&longest);
      for (int axis = longest; axis == longest; ++axis) {
        const double extent = chi[axis] - clo[axis];
        if (!(extent > 0.0)) continue;
        Bin bins[kSahBins];
        const double scale = kSahBins / extent;
        for (int i = begin; i < end; ++i) {
          const int b = std::min(kSahBins - 1, static_cast<int>(scale * (centroid[idx[i]][axis] - clo[axis])));
          bins[b].lo = bins[b].lo.cwiseMin(face_lo[idx[i]]);
          bins[b].hi = bins[b].hi.cwiseMax(face_hi[idx[i]]);
          ++bins[b].count;
        }
        // Cost of splitting after bin b: area(left) * count(left) + area(right) * count(right).
        double right_area[kSahBins];
        int right_count[kSahBins];
        Bin acc;
        for (int b = kSahBins - 1; b > 0; --b) {
          acc.lo = acc.lo.cwiseMin(bins[b].lo);
          acc.hi = acc.hi.cwiseMax(bins[b].hi);
          acc.count += bins[b].count;
          right_area[b] = area(acc.lo, acc.hi);
          right_count[b] = acc.count;
        }
        Bin left;
        for (int b = 0; b + 1 < kSahBins; ++b) {
          left.lo = left.lo.cwiseMin(bins[b].lo);
          left.hi = left.hi.cwiseMax(bins[b].hi);
          left.count += bins[b].count;
          if (left.count == 0 || right_count[b + 1] == 0) continue;
          const double cost = area(left.lo, left.hi) * left.count + right_area[b + 1] * right_count[b + 1];
          if (cost < best_cost) {
            best_cost = cost;
            best_axis = axis;
            best_bin = b;
          }
        }
      }
    }
    if (best_axis >= 0) {
      const double scale = kSahBins / (chi[best_axis] - clo[best_axis]);
      const auto it = std::partition(idx.begin() + begin, idx.begin() + end, [&](int t) {
        return std::min(kSahBins - 1, static_cast<int>(scale * (centroid[t][best_axis] - clo[best_axis]))) <= best_bin;
      });
      const int mid = static_cast<int>(it - idx.begin());
      if (mid > begin && mid < end) return mid;
    }
    int axis = 0;
    (chi - clo).maxCoeff(&axis);
    const int mid = (begin + end) / 2;
    std::nth_element(idx.begin() + begin, idx.begin() + mid, idx.begin() + end,
                     [&](int a, int b) { return centroid[a][axis] < centroid[b][axis]; });
    return mid;
  }

  void Build(std::vector<int>& idx, const std::vector<Eigen::Vector3d>& centroid, int begin,
             int end, int node, int depth = 0) {
    Node& n = node_store[node];
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
    Eigen::Vector3d clo = lo, chi = hi;
    for (int i = begin; i < end; ++i) {
      lo = lo.cwiseMin(face_lo[idx[i]]);
      hi = hi.cwiseMax(face_hi[idx[i]]);
      clo = clo.cwiseMin(centroid[idx[i]]);
      chi = chi.cwiseMax(centroid[idx[i]]);
    }
    for (int k = 0; k < 3; ++k) {
      n.lo[k] = lo[k];
      n.hi[k] = hi[k];
    }
    if (end - begin <= kLeafTris) {
      n.first = begin;
      n.count = end - begin;
      return;
    }
    const int mid = SplitSah(idx, centroid, begin, end, clo, chi, depth);
    int left = static_cast<int>(node_store.size());
    node_store.emplace_back();
    node_store.emplace_back();
    node_store[node].first = left;
    node_store[node].count = 0;
    Build(idx, centroid, begin, mid, left, depth + 1);
    Build(idx, centroid, mid, end, left + 1, depth + 1);
  }

  // The squared distance from p to the box (0 inside):
  // sum_k max(lo_k - p_k, p_k - hi_k, 0)^2, summed in the order x, y, z.
  // With SSE2 (every x86-64) x and y in one register: the same values bit
  // for bit (_mm_max_pd(b, a) is b > a ? b : a, exactly std::max(a, b)
  // = a < b ? b : a, NaN and signed zeros included; 0 + e_x^2 = e_x^2), so
  // the same boxes are opened in the same order, without the compare and
  // branch GCC emits per axis for std::max(e, 0.0) (issue 15, session 11:
  // ~33 -> ~17 instructions per box; bench/README.md, part C).
  static double BoxDist2(const Node& n, const Eigen::Vector3d& p) {
#if defined(__SSE2__)
    const __m128d pxy = _mm_loadu_pd(p.data());
    const __m128d below = _mm_sub_pd(_mm_loadu_pd(n.lo), pxy), above = _mm_sub_pd(pxy, _mm_loadu_pd(n.hi));
    const __m128d e = _mm_max_pd(_mm_setzero_pd(), _mm_max_pd(above, below));
    const __m128d e2 = _mm_mul_pd(e, e);
    const double ez = std::max(std::max(n.lo[2] - p[2], p[2] - n.hi[2]), 0.0);
    return (_mm_cvtsd_f64(e2) + _mm_cvtsd_f64(_mm_unpackhi_pd(e2, e2))) + ez * ez;
#else
    double d2 = 0.0;
    for (int k = 0; k < 3; ++k) {
      const double e = std::max(std::max(n.lo[k] - p[k], p[k] - n.hi[k]), 0.0);
      d2 += e * e;
    }
    return d2;
#endif
  }

  // Ericson, Real-Time Collision Detection 5.1.5. region: 0 interior,
  // 1,2,3 vertex a,b,c; 4 edge ab, 5 edge bc, 6 edge ca.
  // Always inlined (issue 15, session 11): the same arithmetic (no FMA
  // contraction: ISO C++, baseline x86-64), but no call, no region store
  // where it is unused (Within, DistanceToFace) and the point kept in
  // registers (Nearest calls it through ClosestOnTriangleCall): FacesWithin and DistanceToFace's instructions in bench/README.md,
  // "Issue 15, session 11, part C".
  [[gnu::always_inline]] static Eigen::Vector3d ClosestOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                           const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                                           int* region) {
    const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
    const double d1 = ab.dot(ap), d2 = ac.dot(ap);
    if (d1 <= 0 && d2 <= 0) { *region = 1; return a; }
    const Eigen::Vector3d bp = p - b;
    const double d3 = ab.dot(bp), d4 = ac.dot(bp);
    if (d3 >= 0 && d4 <= d3) { *region = 2; return b; }
    const double vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) {
      *region = 4;
      return a + (d1 / (d1 - d3)) * ab;
    }
    const Eigen::Vector3d cp = p - c;
    const double d5 = ab.dot(cp), d6 = ac.dot(cp);
    if (d6 >= 0 && d5 <= d6) { *region = 3; return c; }
    const double vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0) {
      *region = 6;
      return a + (d2 / (d2 - d6)) * ac;
    }
    const double va = d3 * d6 - d5 * d4;
    if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
      *region = 5;
      return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
    }
    const double denom = 1.0 / (va + vb + vc);
    *region = 0;
    return a + ab * (vb * denom) + ac * (vc * denom);
  }

  // The same kernel as a call, for Nearest: inlined there, its branches
  // made the walk 5 % more instructions (bench_gap household-study, the
  // field's sampling: Nearest 83.9 -> 88.4 M).
  [[gnu::noinline]] static Eigen::Vector3d ClosestOnTriangleCall(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                                                 const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                                                                 int* region) {
    return ClosestOnTriangle(p, a, b, c, region);
  }

  // The distance to a triangle's plane is <= the distance to the triangle:
  // true when the plane is already beyond d2 (squared), i.e. the triangle is
  // farther. The margins (1e-12 m relative to the plane offset, 1e-9
  // relative in d^2) are far above the rounding of both computations, so no
  // triangle that the exact test would keep is skipped: results are the same
  // as without the test. (About 10 instructions instead of ClosestOnTriangle's
  // 40-60; most triangles of a leaf near a far query point are skipped.)
  static bool PlaneBeyond(const Tri& t, const Eigen::Vector3d& p, double d2) {
    const double h = std::abs(t.n.dot(p) - t.nd) - 1e-12 * (1.0 + std::abs(t.nd));
    return h > 0.0 && h * h > d2 * (1.0 + 1e-9);
  }

  // Nearest triangle with squared distance < best2; returns false if none.
  bool Nearest(const Eigen::Vector3d& p, double best2, Eigen::Vector3d* q, int* tri,
               int* region, int hint_face = -1) const {
    if (nodes.empty()) return false;
    // The stack holds each node with its box distance (computed once, when
    // its parent is opened).
    struct Pending {
      double d2;
      int node;
    };
    Pending stack[128];
    int top = 0;
    bool found = false;
    auto test = [&](int i) {
      int r;
      const Tri& t = tris[i];
      if (PlaneBeyond(t, p, best2)) return;
      const Eigen::Vector3d c = ClosestOnTriangleCall(p, t.a, t.b, t.c, &r);
      const double d2 = (c - p).squaredNorm();
      if (d2 < best2) {
        best2 = d2;
        *q = c;
        *tri = i;
        *region = r;
        found = true;
      }
    };
    if (hint_face >= 0 && hint_face < static_cast<int>(face_to_tri.size())) test(face_to_tri[hint_face]);
    const double d_root = BoxDist2(nodes[0], p);
    if (d_root < best2) stack[top++] = {d_root, 0};
    while (top > 0) {
      const Pending e = stack[--top];
      if (e.d2 >= best2) continue;
      const Node& n = nodes[e.node];
      if (n.count > 0) {
        for (int i = n.first; i < n.first + n.count; ++i) test(i);
        continue;
      }
      const int l = n.first, r = n.first + 1;
      const double dl = BoxDist2(nodes[l], p), dr = BoxDist2(nodes[r], p);
      // Push the farther child first so the nearer one is processed first.
      if (dl < dr) {
        if (dr < best2) stack[top++] = {dr, r};
        if (dl < best2) stack[top++] = {dl, l};
      } else {
        if (dl < best2) stack[top++] = {dl, l};
        if (dr < best2) stack[top++] = {dr, r};
      }
    }
    return found;
  }

  // The point, the arrays and the leaf's range in locals: the results'
  // stores (push_back) may alias them for the compiler, which otherwise
  // reloads them for every triangle (issue 15, session 11).
  void Within(const Eigen::Vector3d& p_in, double r2, std::vector<FaceDistance>* out) const {
    if (nodes.empty()) return;
    const Eigen::Vector3d p = p_in;
    const Node* const node = nodes.data();
    const Tri* const tri = tris.data();
    int stack[128];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
      const Node& n = node[stack[--top]];
      if (n.count > 0) {
        const int begin = n.first, end = n.first + n.count;
        for (int i = begin; i < end; ++i) {
          int r;
          const Tri& t = tri[i];
          const Eigen::Vector3d c = ClosestOnTriangle(p, t.a, t.b, t.c, &r);
          const double d2 = (c - p).squaredNorm();
          if (d2 < r2) out->push_back({std::sqrt(d2), c, t.face});
        }
        continue;
      }
      const int l = n.first;
      if (BoxDist2(node[l], p) < r2) stack[top++] = l;
      if (BoxDist2(node[l + 1], p) < r2) stack[top++] = l + 1;
    }
  }

  double Sign(const Eigen::Vector3d& p, const Eigen::Vector3d& q, int tri, int region) const {
    const int f = tris[tri].face;
    const auto& fv = mesh.faces[f];
    Eigen::Vector3d n;
    switch (region) {
      case 0: n = face_normal[f]; break;
      case 1: n = vertex_normal[fv[0]]; break;
      case 2: n = vertex_normal[fv[1]]; break;
      case 3: n = vertex_normal[fv[2]]; break;
      case 4: n = edge_normal[f][0]; break;
      case 5: n = edge_normal[f][1]; break;
      default: n = edge_normal[f][2]; break;
    }
    return (p - q).dot(n) >= 0.0 ? 1.0 : -1.0;
  }
};

std::uint64_t MeshDistance::Impl::BytesVersion() {
  return 4u | static_cast<std::uint64_t>(sizeof(Tri)) << 8 | static_cast<std::uint64_t>(kLeafTris) << 16 | static_cast<std::uint64_t>(kSahBins) << 32 |
         static_cast<std::uint64_t>(kSahMaxDepth) << 48;
}

// The unit face normals (zero if degenerate), as the constructor computes them.
void MeshDistance::Impl::FaceNormals() {
  const auto& V = mesh.vertices;
  const auto& F = mesh.faces;
  face_normal_store.resize(F.size());
  for (std::size_t i = 0; i < F.size(); ++i) face_normal_store[i] = FaceNormal(V, F[i]);
  face_normal.Set(face_normal_store);
}

// The triangles in the hierarchy's order (`order[i]`: the face of triangle i).
void MeshDistance::Impl::Triangles(const std::vector<int>& order) {
  const auto& V = mesh.vertices;
  const auto& F = mesh.faces;
  const int nf = static_cast<int>(order.size());
  tri_store.resize(nf);
  face_to_tri_store.resize(nf);
  for (int i = 0; i < nf; ++i) {
    const auto& f = F[order[i]];
    tri_store[i] = TriOf(V, f, order[i], face_normal[order[i]]);
    face_to_tri_store[order[i]] = i;
  }
  tris.Set(tri_store);
  face_to_tri.Set(face_to_tri_store);
}

MeshDistance::MeshDistance(const TriMesh& mesh) {
  auto impl = std::make_shared<Impl>();
  impl->mesh = mesh;
  const auto& V = impl->mesh.vertices;
  const auto& F = impl->mesh.faces;
  const int nf = static_cast<int>(F.size());
  impl->FaceNormals();
  impl->vertex_normal_store.assign(V.size(), Eigen::Vector3d::Zero());
  impl->edge_normal_store.resize(nf);
  // Edge pseudo-normals: the sum of the normals of the faces sharing the
  // edge. The (edge, face corner) pairs sorted by edge, then by corner, so
  // each edge's normals are summed in face order (the order of the map this
  // replaces: identical values, without a tree node per edge).
  std::vector<std::pair<std::uint64_t, int>> corner_edge(3 * static_cast<std::size_t>(nf));
  std::vector<Eigen::Vector3d> centroid(nf);
  for (int i = 0; i < nf; ++i) {
    const auto& f = F[i];
    const Eigen::Vector3d& n = impl->face_normal[i];
    centroid[i] = (V[f[0]] + V[f[1]] + V[f[2]]) / 3.0;
    for (int k = 0; k < 3; ++k) {
      impl->vertex_normal_store[f[k]] += Impl::CornerAngle(V, f, k) * n;
      corner_edge[3 * i + k] = {Impl::EdgeKey(f, k), 3 * i + k};
    }
  }
  std::sort(corner_edge.begin(), corner_edge.end());
  for (std::size_t j = 0; j < corner_edge.size();) {
    std::size_t e = j;
    Eigen::Vector3d sum = impl->face_normal[corner_edge[j].second / 3];
    while (++e < corner_edge.size() && corner_edge[e].first == corner_edge[j].first)
      sum += impl->face_normal[corner_edge[e].second / 3];
    for (; j < e; ++j) impl->edge_normal_store[corner_edge[j].second / 3][corner_edge[j].second % 3] = sum;
  }
  if (nf > 0) {
    std::vector<int> idx(nf);
    std::iota(idx.begin(), idx.end(), 0);
    // (Build keeps no reference across the appends. About 0.4 nf nodes for
    // leaves of 5 triangles on average: a quarter of the 2 nf a reserve for
    // the worst case would populate.)
    impl->node_store.reserve(nf / 2 + 1);
    impl->node_store.emplace_back();
    impl->face_lo.resize(nf);
    impl->face_hi.resize(nf);
    for (int i = 0; i < nf; ++i) {
      const auto& f = F[i];
      impl->face_lo[i] = V[f[0]].cwiseMin(V[f[1]]).cwiseMin(V[f[2]]);
      impl->face_hi[i] = V[f[0]].cwiseMax(V[f[1]]).cwiseMax(V[f[2]]);
    }
    impl->Build(idx, centroid, 0, nf, 0);
    impl->face_lo = {};
    impl->face_hi = {};
    impl->Triangles(idx);
  }
  impl->nodes.Set(impl->node_store);
  impl->vertex_normal.Set(impl->vertex_normal_store);
  impl->edge_normal.Set(impl->edge_normal_store);
  impl_ = impl;
}

std::string MeshDistance::Serialize() const {
  std::string out;
  if (!impl_) return out;
  const Impl& m = *impl_;
  const std::uint64_t head[4] = {Impl::BytesVersion(), m.mesh.vertices.size(), m.mesh.faces.size(), m.nodes.size()};
  const std::size_t nf = m.tris.size();
  out.reserve(sizeof head + m.nodes.size() * sizeof(Impl::Node) + 2 * (nf + 1) * sizeof(std::int32_t) +
              (m.vertex_normal.size() + 4 * nf) * sizeof(Eigen::Vector3d) + nf * sizeof(Impl::Tri) +
              2 * sizeof(std::uint64_t));  // the whole size: one block of fresh pages (5.1 MB for the household shell)
  internal::AppendRecordValues(&out, head, 4);
  internal::AppendRecordValues(&out, m.nodes.data(), m.nodes.size());
  for (const auto& t : m.tris) {
    const std::int32_t f = t.face;
    internal::AppendRecordValues(&out, &f, 1);
  }
  if (m.tris.size() % 2 != 0) internal::AppendRecordValue(&out, std::int32_t{0});  // the normals 8-byte aligned
  internal::AppendRecordValues(&out, m.vertex_normal.data(), m.vertex_normal.size());
  internal::AppendRecordValues(&out, m.edge_normal.data(), m.edge_normal.size());
  // What the build computes from the mesh and the order, stored so that a
  // restored hierarchy reads it in place too (Restore checks it, bit for
  // bit, against the same computation).
  internal::AppendRecordValues(&out, m.face_normal.data(), m.face_normal.size());
  for (std::size_t i = 0; i < nf; ++i) Impl::AppendTriBytes(&out, m.tris[i]);
  internal::AppendRecordValues(&out, m.face_to_tri.data(), m.face_to_tri.size());
  if (nf % 2 != 0) internal::AppendRecordValue(&out, std::int32_t{0});
  std::uint64_t digest[2];
  Impl::PseudoNormalDigest(m.vertex_normal, m.edge_normal, digest);
  internal::AppendRecordValues(&out, digest, 2);
  return out;
}

std::optional<MeshDistance> MeshDistance::Restore(const TriMesh& mesh, std::string_view bytes,
                                                  std::shared_ptr<const void> backing) {
  static_assert(sizeof(Impl::Node) == 6 * sizeof(double) + 2 * sizeof(int), "nodes are packed");
  static_assert(sizeof(Eigen::Vector3d) == 3 * sizeof(double), "vectors are packed triples");
  std::uint64_t head[4];
  if (!internal::TakeRecordValues(&bytes, head, 4) || head[0] != Impl::BytesVersion()) return std::nullopt;
  const std::size_t nv = mesh.vertices.size(), nf = mesh.faces.size();
  if (head[1] != nv || head[2] != nf || nf == 0 || head[3] < 1 || head[3] > 2 * nf) return std::nullopt;
  const std::size_t nn = static_cast<std::size_t>(head[3]);
  const std::size_t pad = nf % 2;  // the face order padded to whole 8 bytes
  constexpr std::size_t kDigest = 2 * sizeof(std::uint64_t);
  if (bytes.size() != nn * sizeof(Impl::Node) + 2 * (nf + pad) * sizeof(std::int32_t) +
                          (nv + 4 * nf) * sizeof(Eigen::Vector3d) + nf * sizeof(Impl::Tri) + kDigest)
    return std::nullopt;
  // Padding: zero, as Serialize writes it (every byte of the record is
  // checked: the values against the mesh, the padding, the pseudo-normals
  // against their digest; the gap context reads these records without the
  // header's checksum of the whole record).
  const auto zero_pad = [&](std::size_t count) {
    std::int32_t z = 0;
    for (std::size_t k = 0; k < count; ++k) {
      std::memcpy(&z, bytes.data() + k * sizeof z, sizeof z);
      if (z != 0) return false;
    }
    return true;
  };
  auto impl = std::make_shared<Impl>();
  impl->mesh = mesh;
  const auto& V = impl->mesh.vertices;
  const auto& F = impl->mesh.faces;
  for (const auto& f : F)
    for (const int v : f)
      if (v < 0 || static_cast<std::size_t>(v) >= nv) return std::nullopt;
  static_assert(sizeof(int) == sizeof(std::int32_t));
  // The nodes and the pseudo-normals: in place when the caller keeps the
  // bytes (`backing`) and they are aligned (a record's data start 8-byte
  // aligned, every array a multiple of 8 bytes), else copied.
  const auto place = [&](auto& view, auto& store, std::size_t count) {
    using T = std::remove_cv_t<std::remove_reference_t<decltype(view[0])>>;
    if (backing && reinterpret_cast<std::uintptr_t>(bytes.data()) % alignof(T) == 0) {
      view.Set(reinterpret_cast<const T*>(bytes.data()), count);
      bytes.remove_prefix(count * sizeof(T));
    } else {
      store.resize(count);
      internal::TakeRecordValues(&bytes, store.data(), count);
      view.Set(store);
    }
  };
  std::vector<int> order(nf);
  place(impl->nodes, impl->node_store, nn);
  internal::TakeRecordValues(&bytes, order.data(), nf);
  if (!zero_pad(pad)) return std::nullopt;
  bytes.remove_prefix(pad * sizeof(std::int32_t));
  place(impl->vertex_normal, impl->vertex_normal_store, nv);
  place(impl->edge_normal, impl->edge_normal_store, nf);
  place(impl->face_normal, impl->face_normal_store, nf);
  place(impl->tris, impl->tri_store, nf);
  place(impl->face_to_tri, impl->face_to_tri_store, nf);
  if (!zero_pad(pad)) return std::nullopt;
  bytes.remove_prefix(pad * sizeof(std::int32_t));
  {
    std::uint64_t stored[2], digest[2];
    internal::TakeRecordValues(&bytes, stored, 2);
    Impl::PseudoNormalDigest(impl->vertex_normal, impl->edge_normal, digest);
    if (stored[0] != digest[0] || stored[1] != digest[1]) return std::nullopt;
  }
  impl->backing = std::move(backing);
  // The order: a permutation of the faces.
  std::vector<char> seen(std::max(nf, nn), 0);
  for (std::size_t i = 0; i < nf; ++i) {
    const int f = order[i];
    if (f < 0 || static_cast<std::size_t>(f) >= nf || seen[f]) return std::nullopt;
    seen[f] = 1;
  }
  // The tree: every node reached once from the root, children after their
  // parent (as Build appends them), leaves of 1..kLeafTris triangles
  // covering the triangles in order.
  std::fill(seen.begin(), seen.end(), 0);
  std::vector<int> stack = {0};
  std::size_t next_tri = 0, reached = 0;
  while (!stack.empty()) {
    const int i = stack.back();
    stack.pop_back();
    if (seen[i]) return std::nullopt;
    seen[i] = 1;
    ++reached;
    const Impl::Node& n = impl->nodes[i];
    if (n.count > 0) {
      if (n.count > Impl::kLeafTris || n.first < 0 || static_cast<std::size_t>(n.first) != next_tri) return std::nullopt;
      next_tri += static_cast<std::size_t>(n.count);
      if (next_tri > nf) return std::nullopt;
    } else {
      if (n.count != 0 || n.first <= i || static_cast<std::size_t>(n.first) + 1 >= nn) return std::nullopt;
      stack.push_back(n.first + 1);  // the left child first, as Build lays out the triangles
      stack.push_back(n.first);
    }
  }
  if (reached != nn || next_tri != nf) return std::nullopt;
  // The face normals, the triangles and the face -> triangle index: bit for
  // bit what FaceNormals and Triangles compute from the mesh and the order
  // (recomputed here, compared in place: no fresh memory).
  // Bit for bit, word by word (std::memcmp was a call per comparison: 1.9 M
  // instructions for the household shell).
  const auto same_bits = [](const auto& a, const auto& b) __attribute__((always_inline)) {
    static_assert(sizeof a % sizeof(std::uint64_t) == 0 && sizeof a == sizeof b);
    constexpr std::size_t kWords = sizeof a / sizeof(std::uint64_t);
    std::uint64_t x[kWords], y[kWords];
    std::memcpy(x, &a, sizeof x);
    std::memcpy(y, &b, sizeof y);
    std::uint64_t diff = 0;
    for (std::size_t w = 0; w < kWords; ++w) diff |= x[w] ^ y[w];
    return diff == 0;
  };
  for (std::size_t f = 0; f < nf; ++f)
    if (!same_bits(impl->face_normal[f], Impl::FaceNormal(V, F[f]))) return std::nullopt;
  // The padding of a Tri (after `face`, zero in Serialize's bytes).
  static_assert(sizeof(Impl::Tri) == 3 * sizeof(Eigen::Vector3d) + 2 * sizeof(int) + sizeof(Eigen::Vector3d) +
                                         sizeof(double));
  const Impl::Tri layout{};
  const std::size_t tri_pad =
      static_cast<std::size_t>(reinterpret_cast<const char*>(&layout.face) - reinterpret_cast<const char*>(&layout)) +
      sizeof(layout.face);
  for (std::size_t i = 0; i < nf; ++i) {
    const int f = order[i];
    const Impl::Tri& t = impl->tris[i];
    // TriOf's members compared one by one where they are (no Tri built on
    // the stack: the same values, the plane offset by the same expression).
    const auto& fv = F[f];
    const Eigen::Vector3d& n = impl->face_normal[f];
    const double nd = n.dot(V[fv[0]]);
    std::int32_t padding = 0;
    std::memcpy(&padding, reinterpret_cast<const char*>(&t) + tri_pad, sizeof padding);
    if (!same_bits(t.a, V[fv[0]]) || !same_bits(t.b, V[fv[1]]) || !same_bits(t.c, V[fv[2]]) || t.face != f ||
        !same_bits(t.n, n) || !same_bits(t.nd, nd) || impl->face_to_tri[f] != static_cast<int>(i) || padding != 0)
      return std::nullopt;
  }
  // Every box exactly the box of its triangles: a leaf's computed from its
  // triangles, an inner node's the union of its children's stored boxes (so,
  // by induction from the leaves, the box of all its triangles; no array of
  // computed boxes). So every query is exact whatever the bytes held, and
  // the same as the build's.
  for (std::size_t j = 0; j < nn; ++j) {
    const Impl::Node& n = impl->nodes[j];
    double l[3], h[3];
    if (n.count > 0) {
      Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
      for (int t = n.first; t < n.first + n.count; ++t) {
        const auto& tr = impl->tris[t];
        lo = lo.cwiseMin(tr.a.cwiseMin(tr.b).cwiseMin(tr.c));
        hi = hi.cwiseMax(tr.a.cwiseMax(tr.b).cwiseMax(tr.c));
      }
      for (int k = 0; k < 3; ++k) {
        l[k] = lo[k];
        h[k] = hi[k];
      }
    } else {
      const Impl::Node &a = impl->nodes[n.first], &b = impl->nodes[n.first + 1];
      for (int k = 0; k < 3; ++k) {
        l[k] = std::min(a.lo[k], b.lo[k]);
        h[k] = std::max(a.hi[k], b.hi[k]);
      }
    }
    for (int k = 0; k < 3; ++k)
      if (!(n.lo[k] == l[k]) || !(n.hi[k] == h[k])) return std::nullopt;
  }
  // Spot checks of the pseudo-normals (they set the sign): 8 vertices and
  // 8 face corners taken evenly, recomputed in one pass over the faces
  // exactly as the constructor sums them (face order): bit for bit. A mark
  // per vertex (checked vertex j: bit j; lowest vertex of a checked edge j:
  // bit j of the second byte) keeps the pass at a load and a test per corner.
  constexpr int kChecks = 8;
  int check_v[kChecks];
  std::uint64_t check_e[kChecks];
  Eigen::Vector3d sum_v[kChecks], sum_e[kChecks];
  bool started_e[kChecks];
  std::vector<std::uint16_t> mark(nv, 0);
  for (int j = 0; j < kChecks; ++j) {
    check_v[j] = static_cast<int>((j * nv) / kChecks);
    const std::size_t corner = (j * 3 * nf) / kChecks;
    check_e[j] = Impl::EdgeKey(F[corner / 3], static_cast<int>(corner % 3));
    sum_v[j] = sum_e[j] = Eigen::Vector3d::Zero();
    started_e[j] = false;
    mark[check_v[j]] |= static_cast<std::uint16_t>(1u << j);
    mark[check_e[j] >> 32] |= static_cast<std::uint16_t>(0x100u << j);
  }
  for (std::size_t i = 0; i < nf; ++i) {
    const auto& f = F[i];
    // Every mark a corner of this face reads is on one of its vertices: a
    // face with none is passed with three loads (the corner loop below, a
    // division by 3 per corner, was 1.5 M instructions for the household
    // shell; issue 15, session 12).
    if ((mark[f[0]] | mark[f[1]] | mark[f[2]]) == 0) continue;
    for (int k = 0; k < 3; ++k) {
      const unsigned m = mark[f[k]] & 0xFFu, me = mark[std::min(f[k], f[(k + 1) % 3])] >> 8;
      if (m == 0 && me == 0) continue;
      for (int j = 0; j < kChecks; ++j)
        if ((m >> j) & 1u) sum_v[j] += Impl::CornerAngle(V, f, k) * impl->face_normal[i];
      if (me == 0) continue;
      const std::uint64_t key = Impl::EdgeKey(f, k);
      for (int j = 0; j < kChecks; ++j) {
        if (key != check_e[j]) continue;
        if (started_e[j]) sum_e[j] += impl->face_normal[i];
        else sum_e[j] = impl->face_normal[i];
        started_e[j] = true;
      }
    }
  }
  for (int j = 0; j < kChecks; ++j) {
    const std::size_t corner = (j * 3 * nf) / kChecks;
    if (nv > 0 && impl->vertex_normal[check_v[j]] != sum_v[j]) return std::nullopt;
    if (impl->edge_normal[corner / 3][corner % 3] != sum_e[j]) return std::nullopt;
  }
  MeshDistance out;
  out.impl_ = impl;
  return out;
}

ClosestPoint MeshDistance::Signed(const Eigen::Vector3d& p) const {
  return SignedWithin(p, std::numeric_limits<double>::infinity());
}

ClosestPoint MeshDistance::SignedWithin(const Eigen::Vector3d& p, double cutoff) const {
  ClosestPoint out;
  Eigen::Vector3d q;
  int tri = -1, region = 0;
  const double best2 = std::isinf(cutoff) ? cutoff : cutoff * cutoff;
  if (!impl_ || !impl_->Nearest(p, best2, &q, &tri, &region)) {
    out.distance = 0.0;
    return out;
  }
  out.point = q;
  out.face = impl_->tris[tri].face;
  out.distance = impl_->Sign(p, q, tri, region) * (p - q).norm();
  return out;
}

ClosestPoint MeshDistance::UnsignedWithin(const Eigen::Vector3d& p, double cutoff) const {
  ClosestPoint out;
  Eigen::Vector3d q;
  int tri = -1, region = 0;
  if (!impl_ || !impl_->Nearest(p, cutoff * cutoff, &q, &tri, &region)) {
    out.distance = cutoff;
    return out;
  }
  out.point = q;
  out.face = impl_->tris[tri].face;
  out.distance = (p - q).norm();
  return out;
}

ClosestPoint MeshDistance::SignedHint(const Eigen::Vector3d& p, int hint_face) const {
  ClosestPoint out;
  Eigen::Vector3d q;
  int tri = -1, region = 0;
  if (!impl_ || !impl_->Nearest(p, std::numeric_limits<double>::infinity(), &q, &tri, &region, hint_face)) {
    return out;
  }
  out.point = q;
  out.face = impl_->tris[tri].face;
  out.distance = impl_->Sign(p, q, tri, region) * (p - q).norm();
  return out;
}

ClosestPoint MeshDistance::UnsignedWithinHint(const Eigen::Vector3d& p, double cutoff,
                                              int hint_face) const {
  ClosestPoint out;
  Eigen::Vector3d q;
  int tri = -1, region = 0;
  if (!impl_ || !impl_->Nearest(p, cutoff * cutoff, &q, &tri, &region, hint_face)) {
    out.distance = cutoff;
    return out;
  }
  out.point = q;
  out.face = impl_->tris[tri].face;
  out.distance = (p - q).norm();
  return out;
}

void MeshDistance::FacesWithin(const Eigen::Vector3d& p, double radius,
                               std::vector<FaceDistance>* out) const {
  out->clear();
  if (!impl_ || !(radius > 0.0)) return;
  impl_->Within(p, std::isinf(radius) ? radius : radius * radius, out);
}

FaceDistance MeshDistance::DistanceToFace(const Eigen::Vector3d& p, int face) const {
  const auto& t = impl_->tris[impl_->face_to_tri[face]];
  int r;
  const Eigen::Vector3d c = Impl::ClosestOnTriangle(p, t.a, t.b, t.c, &r);
  return {(c - p).norm(), c, face};
}

const TriMesh& MeshDistance::mesh() const {
  static const TriMesh kEmpty;
  return impl_ ? impl_->mesh : kEmpty;
}

}  // namespace sprung::geometry
