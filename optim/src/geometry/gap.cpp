// Minimum gap over a pose sequence: brute force and pose-tree fast path.
//
// Fast path (see README-geometry.md): poses are organised in a binary tree
// over time; node n covers poses [lo, hi] and stores the reference pose m and
// the bounds A_n = max_k |T_k - T_m| (T = R c + t, c a fixed centre) and
// B_n = max_k ||R_k - R_m||_2 (bounded by min(Frobenius, sqrt(||.||_1 ||.||_inf))).
// A point at distance r from c moves by at most rho = A_n + B_n r between the
// reference pose and any pose of the node. The signed distance is 1-Lipschitz,
// so gap_k >= gap_m - rho for every pose k of the node. Nodes are expanded
// best first (key = parent's gap - rho); the node is skipped
// when gap_m - rho >= best - tolerance, and gap_m - rho enters the reported
// lower bound. Hence: reported <= exact (never optimistic) and
// reported >= exact - tolerance.
#include "sprung/geometry/gap.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <limits>
#include <numeric>
#include <mutex>
#include <optional>

#include <sys/mman.h>

#include <Eigen/Geometry>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "sprung/atomic_file.h"
#include "sprung/errors.h"
#include "sprung/reused_slot.h"
#include "sprung/geometry/distance.h"

#include "cgal_ops.h"
#include "content_hash.h"
#include "record_bytes.h"
#include "sprung/geometry/distance_field.h"

namespace sprung::geometry {
namespace gap_detail {

// One side's query points (pump vertices in B, or shell vertices in S), their
// parts and their exact gap in the reference configuration (identity pose),
// computed once per context (or read from the context's disk cache).
struct VertexSet {
  const std::vector<Eigen::Vector3d>& pts;  // the context's mesh's vertices (not a copy)
  std::vector<int> part;   // per vertex, in [0, parts)
  int parts = 1;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // centroid of the points, m
  std::vector<double> g0;  // gap at the identity pose, m
  std::vector<int> f0;     // nearest face there (query hint)
  double sign = -1.0;      // -1: pump vertices (positive inside the shell), +1: shell vertices
  bool from_cache = false;  // g0, f0 read from the disk cache

  // `target`: the other mesh's hierarchy; `sign`: -1 for pump vertices
  // (positive inside the shell), +1 for shell vertices (positive outside the pump).
  // `cached`: the bytes of a disk-cache record of g0, f0 (Bytes()), or null.
  // `mesh` must outlive the set (the context's own copy: its vertices are
  // not copied again, 0.2 MB of fresh pages for the household pump).
  VertexSet(const TriMesh& mesh, const MeshDistance& target, double side_sign, const std::string_view* cached)
      : pts(mesh.vertices), sign(side_sign) {
    const int n = static_cast<int>(pts.size());
    part.assign(n, 0);
    if (mesh.HasLabels()) {
      // Part 0: unlabelled vertices; part l + 1: label l.
      parts = static_cast<int>(mesh.label_names.size()) + 1;
      for (int i = 0; i < n; ++i) {
        const int l = i < static_cast<int>(mesh.vertex_labels.size()) ? mesh.vertex_labels[i] : -1;
        part[i] = l >= 0 && l + 1 < parts ? l + 1 : 0;
      }
    }
    for (const auto& v : pts) centre += v;
    centre /= std::max(n, 1);
    if (cached && Restore(*cached, target)) {
      from_cache = true;
      return;
    }
    g0.resize(n);
    f0.resize(n);
    const std::size_t chunks = (pts.size() + kRefChunk - 1) / kRefChunk;
    tbb::parallel_for(std::size_t(0), chunks, [&](std::size_t c) {
      int hint = -1;
      for (std::size_t i = kRefChunk * c; i < std::min(pts.size(), kRefChunk * (c + 1)); ++i) {
        const ClosestPoint q = target.SignedHint(pts[i], hint);
        hint = q.face;
        g0[i] = sign * q.distance;
        f0[i] = q.face;
      }
    });
  }
  // The record of g0, f0 for the disk cache: the count, then the values.
  std::string Bytes() const {
    std::string out;
    const std::uint64_t n = g0.size();
    internal::AppendRecordValue(&out, n);
    internal::AppendRecordValues(&out, g0.data(), n);
    for (const int f : f0) internal::AppendRecordValue(&out, static_cast<std::int32_t>(f));
    return out;
  }

 private:
  static constexpr std::size_t kRefChunk = 64;  // the hint is carried within a chunk
  // Reads a record of Bytes(); false (nothing kept) unless its count is the
  // vertex count, every face index is in range, and 8 vertices taken evenly
  // give the same value and face when queried again exactly as above (same
  // hint: bit for bit).
  bool Restore(std::string_view bytes, const MeshDistance& target) {
    const std::size_t n = pts.size();
    std::uint64_t count = 0;
    if (bytes.size() != sizeof count + n * (sizeof(double) + sizeof(std::int32_t))) return false;
    internal::TakeRecordValues(&bytes, &count);
    if (count != n) return false;
    g0.resize(n);
    f0.resize(n);
    internal::TakeRecordValues(&bytes, g0.data(), n);
    const int faces = static_cast<int>(target.mesh().faces.size());
    bool ok = true;
    for (std::size_t i = 0; i < n && ok; ++i) {
      std::int32_t v = 0;
      internal::TakeRecordValues(&bytes, &v);
      f0[i] = v;
      ok = v >= -1 && v < faces && std::isfinite(g0[i]);
    }
    for (std::size_t j = 0; j < 8 && ok && n > 0; ++j) {
      const std::size_t i = (j * n) / 8;
      const int hint = i % kRefChunk == 0 ? -1 : f0[i - 1];
      const ClosestPoint q = target.SignedHint(pts[i], hint);
      ok = sign * q.distance == g0[i] && q.face == f0[i];
    }
    if (!ok) {
      g0.clear();
      f0.clear();
    }
    return ok;
  }
};

// Each vertex's faces (compressed rows: faces[first[v] .. first[v + 1])),
// and the mesh's bounding box: what FindRegions needs of a mesh, built once
// per context so that an event's regions cost in proportion to the
// vertices it selects (a study selects a few dozen of 8.5k).
struct MeshRegionsIndex {
  std::vector<int> first, faces;
  Box3 box;
  explicit MeshRegionsIndex(const TriMesh& mesh) : first(mesh.vertices.size() + 1, 0), box(BoundingBox(mesh)) {
    for (const auto& f : mesh.faces)
      for (int k = 0; k < 3; ++k) ++first[f[k] + 1];
    for (std::size_t v = 0; v < mesh.vertices.size(); ++v) first[v + 1] += first[v];
    faces.resize(first.back());
    std::vector<int> at(first.begin(), first.end() - 1);
    for (std::size_t i = 0; i < mesh.faces.size(); ++i)
      for (int k = 0; k < 3; ++k) faces[at[mesh.faces[i][k]]++] = static_cast<int>(i);
  }
};

// The context's disk cache (GapContext(..., cache_dir)): one file per
// product, `<key>.<kind>`, key = a 128-bit hash of both meshes' content.
// A file is the header (magic, byte order, version, kind, key, data size,
// a 128-bit checksum of the data) and the data; any difference and the
// file is ignored (and rewritten). Bump kGapCacheVersion whenever what a
// product holds or how it is computed changes.
// 2: the keys and checksums of ContentHash's four lanes (session 10); 3: the
// hierarchies' records (bytes version 4) checked by Restore alone (session
// 12; a new key, so that binaries before and after never rewrite each
// other's records).
constexpr std::uint32_t kGapCacheVersion = 3;
constexpr char kGapCacheMagic[16] = {'s', 'p', 'r', 'u', 'n', 'g', ' ', 'g', 'a', 'p', ' ', 'c', 't', 'x', '\n', '\0'};

using GapCacheHash = internal::ContentHash;  // content_hash.h

// The data of `path` if it is a record of (key, kind) of this cache
// (content_hash.h: header, version, checksum); nullopt otherwise.
std::optional<internal::CacheRecordData> ReadGapCacheFile(const std::filesystem::path& path,
                                                          const std::string& key, const char* kind,
                                                          bool verify_checksum = true) {
  return internal::ReadCacheRecord(path, kGapCacheMagic, kGapCacheVersion, key, kind, verify_checksum);
}

// Writes a cache file atomically; a folder that cannot be written only
// costs the time.
void WriteGapCacheFile(const std::filesystem::path& path, const std::string& key, const char* kind,
                       const std::string& data) {
  internal::WriteCacheRecord(path, kGapCacheMagic, kGapCacheVersion, key, kind, data);
}

}  // namespace gap_detail

struct GapContext::Impl {
  TriMesh pump;
  std::filesystem::path cache_dir;  // empty: no disk cache
  std::string cache_key;            // the meshes' content key (with cache_dir)
  bool shell_hierarchy_cached = false, pump_hierarchy_cached = false;  // read from the disk cache
  MeshDistance shell_dist;
  const TriMesh& shell;    // shell_dist's copy (one copy: 0.5 MB of fresh pages less per study)
  MeshDistance pump_dist;  // empty unless shell_side
  gap_detail::VertexSet pump_set;
  std::optional<gap_detail::VertexSet> shell_set;
  // The critical regions' vertex -> faces indexes, built by the first
  // computation that asks for regions (study runs never do: GapOptions::regions).
  mutable std::once_flag regions_once;
  mutable std::optional<gap_detail::MeshRegionsIndex> pump_regions, shell_regions;
  bool shell_side = false;
  // Conservative sampled distance field of the shell (distance_field.h),
  // sampled lazily where the study mode's pump points go (once per study):
  // cell = 1/kFieldCells of the shell's bounding-box diagonal (2 mm for the
  // household shell), values clamped at kFieldCapAbove above the largest part
  // minimum of the reference gaps (a study compares each part's vertices
  // with that part's minimum; beyond that the field is not needed).
  static constexpr double kFieldCells = 150.0, kFieldCapAbove = 15e-3;  // -, m
  static constexpr int kFieldVerify = 16;  // nodes of a cached field recomputed on reading
  std::unique_ptr<LowerDistanceField> shell_field;

  static std::string Key(const TriMesh& p, const TriMesh& s) {
    gap_detail::GapCacheHash h;
    h.Word(gap_detail::kGapCacheVersion);
    h.Mesh(p, /*labels=*/true);
    h.Mesh(s, /*labels=*/true);
    return h.Hex();
  }
  std::optional<internal::CacheRecordData> Cached(const char* kind, bool verify_checksum = true) const {
    if (cache_dir.empty()) return std::nullopt;
    return gap_detail::ReadGapCacheFile(cache_dir / (cache_key + "." + kind), cache_key, kind, verify_checksum);
  }
  void Store(const char* kind, const std::string& data) const {
    if (!cache_dir.empty()) gap_detail::WriteGapCacheFile(cache_dir / (cache_key + "." + kind), cache_key, kind, data);
  }
  static const std::string_view* Ptr(const std::optional<internal::CacheRecordData>& s) {
    return s ? &s->data : nullptr;
  }
  // A mesh's distance hierarchy, from the disk cache when it holds a valid
  // one (MeshDistance::Restore: the same queries, bit for bit; the shell's
  // build was most of a warm study's setup: 60 M instructions), else built
  // and stored. A restored hierarchy keeps the record mapped and reads its
  // nodes and pseudo-normals there (no copy: 2.2 MB of fresh pages less).
  // The record's header checksum is not computed (5.1 MB for the household
  // shell, a quarter of a warm context's instructions): Restore checks
  // every byte of the data itself (MeshDistance::Restore; issue 15,
  // session 12).
  MeshDistance Hierarchy(const TriMesh& m, const char* kind, bool* from_cache) const {
    if (auto bytes = Cached(kind, /*verify_checksum=*/false)) {
      auto record = std::make_shared<const internal::CacheRecordData>(std::move(*bytes));
      if (auto restored = MeshDistance::Restore(m, record->data, record)) {
        *from_cache = true;
        return std::move(*restored);
      }
    }
    MeshDistance built(m);
    if (!cache_dir.empty()) Store(kind, built.Serialize());
    return built;
  }

  void EnsureRegions() const {
    std::call_once(regions_once, [this] {
      pump_regions.emplace(pump);
      if (shell_side) shell_regions.emplace(shell);
    });
  }

  Impl(const TriMesh& p, const TriMesh& s, bool both, const std::filesystem::path& dir)
      : pump(p), cache_dir(dir), cache_key(dir.empty() ? std::string() : Key(p, s)),
        shell_dist(Hierarchy(s, "shell-bvh", &shell_hierarchy_cached)), shell(shell_dist.mesh()),
        pump_dist(both ? Hierarchy(p, "pump-bvh", &pump_hierarchy_cached) : MeshDistance()),
        pump_set(pump, shell_dist, -1.0, Ptr(Cached("pump-ref"))), shell_side(both) {
    if (!pump_set.from_cache) Store("pump-ref", pump_set.Bytes());
    if (both) {
      shell_set.emplace(shell, pump_dist, +1.0, Ptr(Cached("shell-ref")));
      if (!shell_set->from_cache) Store("shell-ref", shell_set->Bytes());
    }
    const Box3 box = BoundingBox(s);
    const double diag = (box.max - box.min).norm();
    std::vector<double> part_min(pump_set.parts, std::numeric_limits<double>::infinity());
    for (std::size_t i = 0; i < pump_set.g0.size(); ++i)
      part_min[pump_set.part[i]] = std::min(part_min[pump_set.part[i]], pump_set.g0[i]);
    double g_max = 0.0;
    for (double g : part_min)
      if (g < std::numeric_limits<double>::infinity()) g_max = std::max(g_max, g);
    if (diag > 0.0) {
      shell_field = std::make_unique<LowerDistanceField>(&shell_dist, box, diag / kFieldCells,
                                                         g_max + kFieldCapAbove);
      if (auto bytes = Cached("field")) {
        // The bricks in place in the record's mapping made copy on write
        // (no copy into 0.5 MB of fresh pages; distance_field.h).
        auto record = std::make_shared<internal::CacheRecordData>(std::move(*bytes));
        if (record->file.MakeCopyOnWrite()) shell_field->Restore(record->data, kFieldVerify, record);
        else shell_field->Restore(record->data, kFieldVerify);
      }
    }
  }
  // The field's nodes for later studies of these meshes, if the runs
  // computed new ones (no exception leaves: the cache only saves time).
  ~Impl() {
    try {
      if (shell_field && shell_field->sampling_queries() > 0) Store("field", shell_field->Serialize());
    } catch (...) {
    }
  }
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;
};

namespace {

// The order of candidate face lists: by distance, ties by face id (a strict
// total order: the faces of a list are distinct).
bool GapFaceNearer(const FaceDistance& a, const FaceDistance& b) {
  return a.distance < b.distance || (a.distance == b.distance && a.face < b.face);
}

constexpr double kInf = std::numeric_limits<double>::infinity();

// A new buffer's pages mapped in one system call (MADV_POPULATE_WRITE,
// Linux 5.14; ignored where refused): the whole pages of [p, p + bytes).
// A first write to a fresh page costs ~10 us on the virtual machines this
// runs on, a populated page a fraction of that (populated_alloc.h), so a
// study's first event, which writes its buffers for the first time (250
// pages for the household event), costs less: 5.5-5.8 -> 4.8 ms (doe_bench
// gap-runs, loaded host).
void GapPopulate(const void* p, std::size_t bytes) {
  constexpr std::uintptr_t kPage = 4096;
  const std::uintptr_t a = (reinterpret_cast<std::uintptr_t>(p) + kPage - 1) & ~(kPage - 1);
  const std::uintptr_t b = (reinterpret_cast<std::uintptr_t>(p) + bytes) & ~(kPage - 1);
  if (b > a) ::madvise(reinterpret_cast<void*>(a), b - a, MADV_POPULATE_WRITE);
}
// Capacity for n elements in a buffer kept from event to event
// (GapCallBuffers): grown with a quarter more when too small, so that the
// next events of a study, a few per cent longer or shorter (household runs
// 1 341-1 443 poses), find it large enough (a larger block is fresh memory:
// the sweep's later runs faulted 16-35 pages each where one event was
// longer than all before it); the first `populate` elements of a new block
// (at most 1 MB) populated (GapPopulate).
template <class V>
void GapReserveWithRoom(V& v, std::size_t n, std::size_t populate) {
  if (v.capacity() < n) {
    v.reserve(n + n / 4);
    GapPopulate(v.data(), std::min(std::min(populate, v.capacity()) * sizeof(v[0]), std::size_t{1} << 20));
  }
}
template <class V>
void GapReserveWithRoom(V& v, std::size_t n) {
  GapReserveWithRoom(v, n, n);
}

double MatrixNormBound(const Eigen::Matrix3d& m) {
  const double fro = m.norm();
  const double n1 = m.cwiseAbs().colwise().sum().maxCoeff();
  const double ninf = m.cwiseAbs().rowwise().sum().maxCoeff();
  return std::min(fro, std::sqrt(n1 * ninf));
}

// max_k ||M_k||_2 over a set of matrices, bounded by min(max_k ||M_k||_F,
// max_k sqrt(||M_k||_1 ||M_k||_inf)) (each >= every ||M_k||_2): the same two
// bounds as MatrixNormBound, without a square root per matrix (the pose
// tree's build cost is this loop).
struct MaxNormBound {
  double fro2 = 0.0, nn = 0.0;
  void Add(const Eigen::Matrix3d& m) {
    fro2 = std::max(fro2, m.squaredNorm());
    const Eigen::Matrix3d a = m.cwiseAbs();
    nn = std::max(nn, a.colwise().sum().maxCoeff() * a.rowwise().sum().maxCoeff());
  }
  double Value() const { return std::sqrt(std::min(fro2, nn)); }
};

// The pose check of ComputeGap: finite, and a rotation orthonormal within
// 1e-6 (Frobenius norm of R^T R - I). ||R^T R - I||_F^2 from the columns'
// dot products (R^T R is symmetric: the three off-diagonal products count
// twice), about 40 instructions where Eigen's product, norm and allFinite
// took ~125 per pose (issue 15, session 12); the sum is NaN or infinite
// when an entry of R is (each entry is in its column's squared norm).
bool PoseIsValid(const Pose& p) {
  const Eigen::Matrix3d& r = p.rotation;
  const Eigen::Vector3d c0 = r.col(0), c1 = r.col(1), c2 = r.col(2);
  const double d0 = c0.squaredNorm() - 1.0, d1 = c1.squaredNorm() - 1.0, d2 = c2.squaredNorm() - 1.0;
  const double o01 = c0.dot(c1), o02 = c0.dot(c2), o12 = c1.dot(c2);
  const double e2 = d0 * d0 + d1 * d1 + d2 * d2 + 2.0 * (o01 * o01 + o02 * o02 + o12 * o12);
  return e2 <= 1e-12 && p.translation.allFinite();
}
[[noreturn]] void ThrowInvalidPose(std::size_t k, const Pose& p) {
  throw InputError("gap: pose " + std::to_string(k) + " (t = " + std::to_string(p.time_s) +
                   " s) has a non-finite value or a rotation that is not orthonormal (1e-6)");
}

// Point motion p_k = R_k (x - c) + T_k.
struct Motion {
  std::vector<Eigen::Matrix3d> rot;
  std::vector<Eigen::Vector3d> trans;  // T_k
  Eigen::Vector3d centre;
  // The same poses as arrays (structure of arrays, for the direct passes'
  // loops over poses): r[3 i + j][k] = R_k(i, j), t[i][k] = T_k(i). Owned
  // by the motion (since session 12 the motion of the calling thread's
  // GapCallBuffers, marked busy for the whole call: its all-vertex modes
  // read it from TBB's threads, and a thread waiting in them may run
  // another call's task, which then takes buffers of its own), allocated without value
  // initialisation (every entry is written: no zeroing pass; a 12 x N
  // std::vector per event zeroed 3 MB at 32 000 poses).
  const double* r[9] = {};
  const double* t[3] = {};
  std::unique_ptr<double[]> packed;
  double max_translation = 0.0;  // max_k |T_k|_inf, m
  Eigen::Vector3d Apply(int k, const Eigen::Vector3d& x) const {
    return rot[k] * (x - centre) + trans[k];
  }
  // rot and trans from the poses (inverse = false, the pump side: R_k and
  // R_k c + t_k; true, the shell side: R_k^T and R_k^T (c - t_k), c =
  // centre, set before), the packed arrays r and t with the boxes of the
  // poses of every chunk of kPackChunk poses (ChunkBox), and the reference
  // displacement bound's maxima (ReferenceBound), in one pass over the
  // poses that also checks each as ValidatePoses does (issue 15, session 12:
  // the check, the copy, the packing and the reference bound were four
  // passes). Every pose: the pose tree's node boxes and motion models read
  // these arrays (until session 11 a study-mode motion packed the chunks its
  // direct passes visited, and the tree made a pass over the AoS poses per
  // node level).
  static constexpr int kPackChunk = 64;
  void Fill(const std::vector<Pose>& poses, bool inverse) {
    const std::size_t n = poses.size();
    // A motion of a thread's ComputeGap buffers (GapCallBuffers) keeps its
    // arrays for the next event: reallocated only when they are too small
    // (every entry below is written, so what they held never matters).
    GapReserveWithRoom(rot, n);
    GapReserveWithRoom(trans, n);
    rot.resize(n);
    trans.resize(n);
    if (packed_capacity_ < 12 * n) {  // with room, as GapReserveWithRoom
      packed_capacity_ = 12 * (n + n / 4);
      packed.reset(new double[packed_capacity_]);
      GapPopulate(packed.get(), 12 * n * sizeof(double));
    }
    double* out = packed.get();
    for (int a = 0; a < 9; ++a) r[a] = out + a * n;
    for (int a = 0; a < 3; ++a) t[a] = out + (9 + a) * n;
    double* __restrict o[12];
    for (int a = 0; a < 12; ++a) o[a] = out + a * n;
    double ref_a2 = 0.0;
    MaxNormBound ref_nb;
    for (std::size_t k = 0; k < n; ++k) {
      const Pose& p = poses[k];
      if (!PoseIsValid(p)) ThrowInvalidPose(k, p);
      Eigen::Matrix3d rk;
      Eigen::Vector3d tk;
      if (inverse) {
        rk = p.rotation.transpose();
        tk = rk * (centre - p.translation);
      } else {
        rk = p.rotation;
        tk = p.rotation * centre + p.translation;
      }
      rot[k] = rk;
      trans[k] = tk;
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) o[3 * i + j][k] = rk(i, j);
        o[9 + i][k] = tk[i];
      }
      ref_a2 = std::max(ref_a2, (tk - centre).squaredNorm());
      ref_nb.Add(rk - Eigen::Matrix3d::Identity());
    }
    ref_a = std::sqrt(ref_a2) * (1.0 + 1e-12) + 1e-15;
    ref_b = ref_nb.Value() * (1.0 + 1e-12);
    const std::size_t chunks = (n + kPackChunk - 1) / kPackChunk;
    if (chunk_capacity_ < 24 * chunks) {
      chunk_capacity_ = 24 * (chunks + chunks / 4);
      chunk_box_.reset(new double[chunk_capacity_]);
    }
    max_translation = 0.0;
    for (std::size_t c = 0; c < chunks; ++c) {
      const std::size_t k0 = c * kPackChunk, k1 = std::min(n, k0 + kPackChunk);
      double* box = chunk_box_.get() + 24 * c;
      for (int a = 0; a < 12; ++a) {
        const Eigen::Map<const Eigen::ArrayXd> v(o[a] + k0, static_cast<Eigen::Index>(k1 - k0));
        box[a] = v.minCoeff();
        box[12 + a] = v.maxCoeff();
      }
      // max_k |T_k|_inf: the largest of |min| and |max| of each T_i.
      for (int a = 9; a < 12; ++a)
        max_translation = std::max(max_translation, std::max(std::abs(box[a]), std::abs(box[12 + a])));
    }
  }
  // ReferenceBound's a and b (Fill): a >= max_k |T_k - c|, b >= max_k
  // ||R_k - I||_2 (MaxNormBound), with their rounding margins.
  double ref_a = 0.0, ref_b = 0.0;
  // The box of the poses of pack chunk c (poses c kPackChunk .. (c + 1)
  // kPackChunk - 1): [0, 12) the minima of R(0, 0), R(0, 1), .., R(2, 2),
  // T(0), T(1), T(2) over the chunk, [12, 24) the maxima.
  const double* ChunkBox(int c) const { return chunk_box_.get() + 24 * c; }
  // Array a of the packed poses: R(a / 3, a % 3) for a < 9, T(a - 9) else.
  const double* Packed(int a) const { return packed.get() + a * rot.size(); }

  // Clears the poses for a new event (the capacity of every array kept).
  void Reset(const Eigen::Vector3d& c) {
    rot.clear();
    trans.clear();
    centre = c;
  }

 private:
  std::unique_ptr<double[]> chunk_box_;
  std::size_t packed_capacity_ = 0, chunk_capacity_ = 0;  // doubles allocated in packed, chunk_box_
};

struct PoseNode {
  int lo, hi, ref;
  double a, b;
  int left = -1, right = -1;
  bool open = false;   // children built (PoseTree::Open)
  bool model = false;  // quadratic model and its residuals computed (PoseTree::Model)
  // Quadratic motion model over the node (index parameter s = k - ref in
  // [s_lo, s_hi]): T_k - T_ref = s t1 + s^2 t2 + e_k, R_k - R_ref = s r1 +
  // s^2 r2 + E_k, |e_k| <= eps_t, ||E_k||_2 <= eps_r (exact maxima over the
  // node's poses, so the bound is rigorous whatever the motion).
  double s_lo = 0.0, s_hi = 0.0;
  Eigen::Vector3d t1 = Eigen::Vector3d::Zero(), t2 = Eigen::Vector3d::Zero();
  Eigen::Matrix3d r1 = Eigen::Matrix3d::Zero(), r2 = Eigen::Matrix3d::Zero();
  double eps_t = 0.0, eps_r = 0.0;
  // Box of the node's pose differences w_k = (T_k - T_ref, R_k - R_ref
  // row-major): u . (p_k - p_ref) = u . dT + sum_ij u_i y_j dR_ij is linear
  // in w_k, so its minimum over the node is >= its minimum over the box
  // (exact, anisotropic: small where the node's motion is across u).
  Eigen::Matrix<double, 12, 1> w_lo = Eigen::Matrix<double, 12, 1>::Zero();
  Eigen::Matrix<double, 12, 1> w_hi = Eigen::Matrix<double, 12, 1>::Zero();
  // Interval box [lo, hi] of p_k - p_ref = dT + dR y over the node's poses
  // for a point y = x - c (interval arithmetic on the box of w_k).
  void DisplacementBox(const Eigen::Vector3d& y, Eigen::Vector3d* lo, Eigen::Vector3d* hi) const {
    *lo = w_lo.head<3>();
    *hi = w_hi.head<3>();
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        const double a = y[j] * w_lo[3 + 3 * i + j], b = y[j] * w_hi[3 + 3 * i + j];
        (*lo)[i] += std::min(a, b);
        (*hi)[i] += std::max(a, b);
      }
  }
};

// The smallest and largest residual (v_k - v_ref) - s c1 - s^2 c2, s = k -
// ref, over poses lo .. hi (and 0, the residual at ref) of one packed pose
// array: PoseTree::ComputeModel's loop, one array at a time in GCC's vector
// extensions (4 poses per step; the AVX2 clone and the SSE2 baseline, no
// FMA in either, as DirectPointsOfPoses), the same operations in the same
// order per pose as Eigen's expression on the AoS poses (s and s^2 are
// exact integers), so the same values: a minimum does not depend on the
// order (issue 15, session 11, second pass: the models were the walks'
// largest per-pose cost at 32 000 poses).
__attribute__((target_clones("avx2", "default"))) void ResidualRange(const double* __restrict v, int lo, int hi,
                                                                    int ref, double v_ref, double c1, double c2,
                                                                    double* e_lo, double* e_hi) {
  typedef double V4 __attribute__((vector_size(32)));
  V4 l = {0.0, 0.0, 0.0, 0.0}, h = l;
  int k = lo;
  const V4 step = {0.0, 1.0, 2.0, 3.0};
  for (; k + 3 <= hi; k += 4) {
    V4 x;
    std::memcpy(&x, v + k, sizeof(V4));
    const V4 s = static_cast<double>(k - ref) + step, s2 = s * s;
    const V4 e = ((x - v_ref) - s * c1) - s2 * c2;
    l = e < l ? e : l;
    h = e > h ? e : h;
  }
  double lo_v = std::min(std::min(l[0], l[1]), std::min(l[2], l[3]));
  double hi_v = std::max(std::max(h[0], h[1]), std::max(h[2], h[3]));
  for (; k <= hi; ++k) {
    const double s = k - ref, s2 = s * s;
    const double e = ((v[k] - v_ref) - s * c1) - s2 * c2;
    lo_v = std::min(lo_v, e);
    hi_v = std::max(hi_v, e);
  }
  *e_lo = lo_v;
  *e_hi = hi_v;
}

// `lazy`: a node's children are built when Open() first asks for them (a
// study-mode walk opens a small part of the deep levels; a level's boxes
// cost its nodes' ends and chunk boxes, its models a pass over the packed
// poses). A lazy tree is for single-threaded use only;
// the eager one (every node built, ids in preorder) is read-only and
// thread-safe. Nodes never move: there are exactly as many nodes as poses
// (each pose is the reference of one node) and the storage is reserved.
class PoseTree {
 public:
  // `storage` (may be null): a thread's node array (GapCallBuffers), taken
  // for this tree's nodes and given back, with its capacity and its pages,
  // when the tree ends (the nodes are cleared first: none is read before
  // it is made).
  PoseTree(const Motion& m, bool lazy, std::vector<PoseNode>* storage = nullptr)
      : m_(m), lazy_(lazy), storage_(storage) {
    if (storage_) {
      nodes_.swap(*storage_);
      nodes_.clear();
      // Populated for half the poses: a study's walks make a fraction of
      // the nodes (household events 130-480 of 1.4k).
      GapReserveWithRoom(nodes_, m.rot.size(), m.rot.size() / 2);
    }
    nodes_.reserve(m.rot.size());
    if (m.rot.empty()) return;
    if (lazy) {
      Make(0, static_cast<int>(m.rot.size()) - 1);
    } else {
      BuildAll(0, static_cast<int>(m.rot.size()) - 1);
    }
  }
  ~PoseTree() {
    if (storage_) storage_->swap(nodes_);
  }
  PoseTree(const PoseTree&) = delete;
  PoseTree& operator=(const PoseTree&) = delete;
  const PoseNode& Node(int id) const { return nodes_[id]; }
  /// Node `id` with its quadratic motion model (s_lo .. eps_r) computed: a
  /// lazy tree computes it on first use (only the exact walks of certified
  /// vertices use it).
  const PoseNode& Model(int id) const {
    if (!nodes_[id].model) {
      SPRUNG_ASSERT(lazy_);
      ComputeModel(&nodes_[id]);
    }
    return nodes_[id];
  }
  /// Node `id` with its children built.
  const PoseNode& Open(int id) const {
    if (!nodes_[id].open) {
      SPRUNG_ASSERT(lazy_);
      const PoseNode& n = nodes_[id];
      const int lo = n.lo, hi = n.hi, ref = n.ref;
      const int l = lo <= ref - 1 ? Make(lo, ref - 1) : -1;
      const int r = ref + 1 <= hi ? Make(ref + 1, hi) : -1;
      nodes_[id].left = l;
      nodes_[id].right = r;
      nodes_[id].open = true;
    }
    return nodes_[id];
  }

 private:
  int BuildAll(int lo, int hi) const {
    const int id = Make(lo, hi);
    ComputeModel(&nodes_[id]);
    const int ref = nodes_[id].ref;
    if (lo <= ref - 1) {
      const int l = BuildAll(lo, ref - 1);
      nodes_[id].left = l;
    }
    if (ref + 1 <= hi) {
      const int r = BuildAll(ref + 1, hi);
      nodes_[id].right = r;
    }
    nodes_[id].open = true;
    return id;
  }
  // One node without its children.
  int Make(int lo, int hi) const {
    SPRUNG_ASSERT(nodes_.size() < nodes_.capacity());  // nodes never move
    const int id = static_cast<int>(nodes_.size());
    nodes_.push_back({lo, hi, lo + (hi - lo) / 2, 0.0, 0.0});
    const int ref = nodes_[id].ref;
    PoseNode& n = nodes_[id];
    // The box of the pose differences, min_k (w_k - w_ref) = min_k w_k -
    // w_ref exactly (rounding is monotone; k = ref gives 0), with the minima
    // and maxima of the packed poses from Motion's chunk boxes for the
    // whole chunks inside lo .. hi and the poses at both ends (a minimum
    // does not depend on the grouping: the same values as one pass over the
    // poses, which was most of the tree's cost at 32 000 poses: every node
    // level is a pass over them; issue 15, session 11, second pass).
    double w_min[12], w_max[12];
    RangeBox(lo, hi, w_min, w_max);
    for (int a = 0; a < 12; ++a) {
      const double v_ref = m_.Packed(a)[ref];
      const int w = a < 9 ? 3 + a : a - 9;  // w: T first, then R row-major
      n.w_lo[w] = w_min[a] - v_ref;
      n.w_hi[w] = w_max[a] - v_ref;
    }
    // The displacement bounds from the box: every |dT_k,i| and |dR_k,ij| is
    // at most its entry of m = max(|w_lo|, |w_hi|), so |dT_k| <= |m_T| and
    // ||dR_k||_2 <= MatrixNormBound(M_R) (Frobenius, and the 1- and inf-norms
    // are monotone in the absolute entries). Nearly as tight as the maxima
    // over the poses for a node's short, nearly straight piece of motion;
    // no per-pose norm.
    const Eigen::Matrix<double, 12, 1> mag = n.w_lo.cwiseAbs().cwiseMax(n.w_hi.cwiseAbs());
    Eigen::Matrix3d mr;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) mr(r, c) = mag[3 + 3 * r + c];
    // Safety factors for rounding in the bounds themselves.
    n.a = mag.head<3>().norm() * (1.0 + 1e-12) + 1e-15;
    n.b = MatrixNormBound(mr) * (1.0 + 1e-12);
    // Rounding margin: the products below are evaluated in floating point.
    const double pad = 1e-12 * std::max(n.w_hi.cwiseAbs().maxCoeff(), n.w_lo.cwiseAbs().maxCoeff()) + 1e-18;
    n.w_lo.array() -= pad;
    n.w_hi.array() += pad;
    return id;
  }
  // Minima and maxima of the 12 packed pose arrays over poses lo .. hi.
  static constexpr int kRangeBoxShort = 48;
  void RangeBox(int lo, int hi, double* mn, double* mx) const {
    constexpr int C = Motion::kPackChunk;
    for (int a = 0; a < 12; ++a) {
      mn[a] = kInf;
      mx[a] = -kInf;
    }
    const auto scan = [&](int k0, int k1) {
      if (k0 > k1) return;
      if (k1 - k0 < kRangeBoxShort) {
        // A short range: fixed-size min / max per pose over the AoS poses
        // (24 reductions of a packed array cost more below ~48 poses).
        Eigen::Vector3d t_lo = m_.trans[k0], t_hi = t_lo;
        Eigen::Matrix3d r_lo = m_.rot[k0], r_hi = r_lo;
        for (int k = k0 + 1; k <= k1; ++k) {
          t_lo = t_lo.cwiseMin(m_.trans[k]);
          t_hi = t_hi.cwiseMax(m_.trans[k]);
          r_lo = r_lo.cwiseMin(m_.rot[k]);
          r_hi = r_hi.cwiseMax(m_.rot[k]);
        }
        for (int i = 0; i < 3; ++i) {
          for (int j = 0; j < 3; ++j) {
            mn[3 * i + j] = std::min(mn[3 * i + j], r_lo(i, j));
            mx[3 * i + j] = std::max(mx[3 * i + j], r_hi(i, j));
          }
          mn[9 + i] = std::min(mn[9 + i], t_lo[i]);
          mx[9 + i] = std::max(mx[9 + i], t_hi[i]);
        }
        return;
      }
      for (int a = 0; a < 12; ++a) {
        const Eigen::Map<const Eigen::ArrayXd> v(m_.Packed(a) + k0, k1 - k0 + 1);
        mn[a] = std::min(mn[a], v.minCoeff());
        mx[a] = std::max(mx[a], v.maxCoeff());
      }
    };
    const int first = (lo + C - 1) / C, last = (hi + 1) / C - 1;  // the whole chunks
    if (first > last) {
      scan(lo, hi);
      return;
    }
    scan(lo, first * C - 1);
    for (int c = first; c <= last; ++c) {
      const double* box = m_.ChunkBox(c);
      for (int a = 0; a < 12; ++a) {
        mn[a] = std::min(mn[a], box[a]);
        mx[a] = std::max(mx[a], box[12 + a]);
      }
    }
    scan((last + 1) * C, hi);
  }
  // The node's quadratic motion model through its end and reference poses
  // and the exact maxima of its residuals over the node's poses (a second
  // pass over them, made when an exact walk first needs it).
  void ComputeModel(PoseNode* node) const {
    PoseNode& n = *node;
    const int lo = n.lo, hi = n.hi, ref = n.ref;
    {
      // Quadratic through the end poses and the reference pose.
      n.s_lo = lo - ref;
      n.s_hi = hi - ref;
      const Eigen::Vector3d dt_lo = m_.trans[lo] - m_.trans[ref], dt_hi = m_.trans[hi] - m_.trans[ref];
      const Eigen::Matrix3d dr_lo = m_.rot[lo] - m_.rot[ref], dr_hi = m_.rot[hi] - m_.rot[ref];
      if (lo < ref && ref < hi) {
        const double a = n.s_lo, b = n.s_hi, det = a * b * (b - a);
        n.t1 = (dt_lo * b * b - dt_hi * a * a) / det;
        n.t2 = (dt_hi * a - dt_lo * b) / det;
        n.r1 = (dr_lo * b * b - dr_hi * a * a) / det;
        n.r2 = (dr_hi * a - dr_lo * b) / det;
      } else if (hi > ref) {
        n.t1 = dt_hi / n.s_hi;
        n.r1 = dr_hi / n.s_hi;
      } else if (lo < ref) {
        n.t1 = dt_lo / n.s_lo;
        n.r1 = dr_lo / n.s_lo;
      }
    }
    // The residuals e_k = (T_k - T_ref) - s t1 - s^2 t2 and E_k = (R_k -
    // R_ref) - s r1 - s^2 r2, their boxes, and from them (as in Make)
    // |e_k| <= eps_t, ||E_k||_2 <= eps_r: fixed-size operations per pose, no
    // per-pose norm.
    // One loop per packed array (ResidualRange: the same operations in the
    // same order as Eigen's expression per pose, so the same values).
    Eigen::Vector3d et_lo, et_hi;
    Eigen::Matrix3d er_lo, er_hi;
    for (int a = 0; a < 12; ++a) {
      const double* v = m_.Packed(a);
      double c1, c2, e_lo, e_hi;
      if (a < 9) {
        c1 = n.r1(a / 3, a % 3);
        c2 = n.r2(a / 3, a % 3);
      } else {
        c1 = n.t1[a - 9];
        c2 = n.t2[a - 9];
      }
      ResidualRange(v, lo, hi, ref, v[ref], c1, c2, &e_lo, &e_hi);
      if (a < 9) {
        er_lo(a / 3, a % 3) = e_lo;
        er_hi(a / 3, a % 3) = e_hi;
      } else {
        et_lo[a - 9] = e_lo;
        et_hi[a - 9] = e_hi;
      }
    }
    n.eps_t = et_lo.cwiseAbs().cwiseMax(et_hi.cwiseAbs()).norm() * (1.0 + 1e-12) + 1e-15;
    n.eps_r = MatrixNormBound(er_lo.cwiseAbs().cwiseMax(er_hi.cwiseAbs())) * (1.0 + 1e-12) + 1e-15;
    n.model = true;
  }
  const Motion& m_;
  bool lazy_;
  std::vector<PoseNode>* storage_ = nullptr;
  mutable std::vector<PoseNode> nodes_;
};

// The reach of a vertex from its root point over every pose of the event:
// max_k |p_k - p_root| <= the smaller of rho (the isotropic a + b |y|,
// with its margin) and the corner of the root's interval box of p_k -
// p_root (PoseNode::DisplacementBox: anisotropic, smaller when the motion is
// mostly along a few directions). The root face lists use it as their
// radius beyond the root value (issue 15, session 11).
double RootReach(const PoseNode& root, const Eigen::Vector3d& y, double rho) {
  Eigen::Vector3d d_lo, d_hi;
  root.DisplacementBox(y, &d_lo, &d_hi);
  const double box = std::sqrt(d_lo.cwiseAbs2().cwiseMax(d_hi.cwiseAbs2()).sum()) * (1.0 + 1e-12) + 1e-15;
  return std::min(rho, box);
}

struct VertexResult {
  double lower = kInf;  // reported (certified lower bound)
  double best = kInf;   // best exact evaluated value
  int pose = -1;
  long long queries = 0;
};

// Gap of point p: sign = +1 for "positive outside the target mesh" (shell
// vertices vs pump), -1 for "positive inside" (pump vertices vs shell).
struct GapFunction {
  const MeshDistance* dist;
  double sign;
  double Exact(const Eigen::Vector3d& p) const { return sign * dist->Signed(p).distance; }
  double Exact(const Eigen::Vector3d& p, int* hint) const {
    ClosestPoint c = dist->SignedHint(p, *hint);
    *hint = c.face;
    return sign * c.distance;
  }
};

VertexResult BruteVertex(const Motion& m, const GapFunction& g, const Eigen::Vector3d& x) {
  VertexResult r;
  for (int k = 0; k < static_cast<int>(m.rot.size()); ++k) {
    const double v = g.Exact(m.Apply(k, x));
    ++r.queries;
    if (v < r.best) {
      r.best = v;
      r.pose = k;
    }
  }
  r.lower = r.best;
  return r;
}

// Certified vertices (the gap never changes sign over the event, so gap =
// unsigned distance d = min_T d_T over the faces T): each face distance d_T
// is convex in the point, so its supporting hyperplane at the root point p_r,
// l_T(p) = d_T(p_r) + u_T . (p - p_r) with u_T the unit vector from T's
// closest point to p_r, is a global lower bound of d_T (for a face whose
// closest point is interior, l_T is the signed distance to T's plane: exact
// wherever T's plane is nearest, e.g. everywhere inside a convex shell).
// Over a node with the quadratic motion model p_k - p_m = s v1 + s^2 v2 + res
// (|res| <= eps): l_T(p_k) >= l_T(p_m) + min_s (s u.v1 + s^2 u.v2) - eps.
// The node bound is min_T of that, each term also >= d_T(p_r) - |p_k - p_r|
// (Lipschitz from the root). Evaluating a node costs a few dot products per
// nearby face; the exact distance at the node's reference pose is computed
// only for the faces whose hyperplane value is below the best value so far.
struct LocalFace {
  Eigen::Vector3d u;   // unit gradient of d_T at p_r
  double alpha = 0.0;  // l_T(p) = alpha + u . p
  double d_root = 0.0; // d_T(p_r), m
  int face = -1;
};

double QuadraticMin(double s_lo, double s_hi, double b, double c) {
  double q = std::min(s_lo * (b + s_lo * c), s_hi * (b + s_hi * c));
  if (c > 0.0) {
    const double s_star = -b / (2.0 * c);
    if (s_star > s_lo && s_star < s_hi) q = std::min(q, -b * b / (4.0 * c));
  }
  return q;
}

// Certified walks: a node of at most kDirectPoses poses that its bounds do
// not settle is not split further: its poses are evaluated one by one
// with the hyperplanes l_T of the faces it left open (exact at each pose, no
// motion bound: as tight as the walk down to single poses) and the exact
// face distance d_T(p_k) where l_T(p_k) is below the cut; each value
// (l_T >= the cut, or d_T) bounds that face at that pose, and the faces the
// node cleared and the unlisted ones keep their bounds (`cleared`,
// `beyond`). The hyperplane of a face is first bounded over boxes of the
// node's points (the whole node, blocks of kDirectCoarse poses, blocks of
// kDirectBlock poses: its minimum over a box is at the corner its normal
// selects), so a face is evaluated pose by pose only in the blocks of
// kDirectBlock poses whose box it does not clear (issue 15, session 10:
// household event, 94 % of the (face, 8-pose block) pairs are cleared by
// their box). Most exact-walk visits were near a band vertex's minimum,
// where the bounds close only within a few poses of it (issue 15, session
// 9: direct nodes of 128 poses, 5.0 -> 3.2 ms per household event); with
// the boxes, a direct pass costs a few instructions per pose and open face
// block, and the household walks go direct at their root.
constexpr int kDirectPoses = 2048, kDirectMinPoses = 128, kDirectBlock = 8, kDirectCoarse = 64;
constexpr std::size_t kDirectSquare = std::size_t{kDirectPoses} * kDirectPoses;
constexpr int kDirectBlocks = kDirectPoses / kDirectBlock, kDirectCoarseBlocks = kDirectPoses / kDirectCoarse;
struct DirectAnchor;
struct DirectPoints {
  // The points p_k = R_k y + T_k of poses lo + j (m), from Motion's arrays
  // (the same products and sums as Motion::Apply, perhaps in another order:
  // the bounds carry a margin for it, and every exact distance is taken at
  // Motion::Apply's point).
  alignas(64) double x[kDirectPoses], y[kDirectPoses], z[kDirectPoses];
  // Boxes of the points: [a][b] = coordinate a's minimum (a < 3) or maximum
  // (a >= 3, of coordinate a - 3) over block b (m).
  // The fine boxes of a coarse block are computed when a face first
  // descends into it (FineBoxes; issue 15, session 11: household band
  // vertices descend into 8 of 22 coarse blocks), the coarse ones straight
  // from the points (the same values: a minimum does not depend on the
  // grouping).
  alignas(64) double fine[6][kDirectBlocks];
  alignas(64) double coarse[6][kDirectCoarseBlocks];
  double whole[6];
  int count = 0;
  bool fine_ready[kDirectCoarseBlocks] = {};
  // The points of coarse block cb computed (all of them after Fill; after
  // FillFromAnchor, when a face first descends into the block).
  bool points_ready[kDirectCoarseBlocks] = {};
  const Motion* motion = nullptr;
  Eigen::Vector3d vertex = Eigen::Vector3d::Zero();  // y = x - c of the points
  int first = 0;                                     // pose of point 0
  static constexpr int kCoarsePacket = 4;
  static int CoarsePadded(int coarse_blocks) { return (coarse_blocks + kCoarsePacket - 1) / kCoarsePacket * kCoarsePacket; }
  void Fill(const Motion& m, const Eigen::Vector3d& v, int lo, int hi);
  // The coarse and whole boxes of the poses lo .. hi of point y = v from an
  // anchor's boxes of the same poses (DirectAnchor); the points
  // themselves are computed per coarse block when needed (Points).
  void FillFromAnchor(const Motion& m, const Eigen::Vector3d& v, int lo, int hi, const DirectAnchor& a,
                      double max_translation);
  void FinishBoxes(int coarse_blocks);
  // The points of coarse block cb (once per Fill).
  void Points(int cb);
  // The boxes of the 8 fine blocks of coarse block cb (once per Fill), and
  // its points if they are not there yet.
  void FineBoxes(int cb) {
    if (!fine_ready[cb]) ComputeFineBoxes(cb);
  }
  // Not inlined: inlined in the direct pass's coarse scan, its body made
  // GCC keep that loop's values on the stack (the loop's instructions
  // doubled).
  [[gnu::noinline]] void ComputeFineBoxes(int cb);
};

// DirectPoints's loops, written for the compiler's vectoriser (no aliasing,
// one operation per lane) and Eigen's packet reductions (min / max, exact
// whatever the packet width). The points' loop is compiled twice, for AVX2
// (4 lanes) and for the build's baseline (SSE2, 2 lanes), the CPU picks at
// load time (GCC's function multiversioning): the same products and sums in
// the same order per lane, no FMA in either (AVX2 does not imply it; checked
// in the disassembly), so both paths give the same points (the household
// event's points agree with Motion::Apply's in the same 84 % on both, and
// its results are the same); the bounds' margin covers any order anyway.
__attribute__((target_clones("avx2", "default"))) void DirectPointsOfPoses(
    const Motion& m, int lo, int count, double v0, double v1, double v2, double* __restrict x,
    double* __restrict y, double* __restrict z) {
  const double *__restrict r0 = m.r[0] + lo, *__restrict r1 = m.r[1] + lo,
                           *__restrict r2 = m.r[2] + lo, *__restrict r3 = m.r[3] + lo,
                           *__restrict r4 = m.r[4] + lo, *__restrict r5 = m.r[5] + lo,
                           *__restrict r6 = m.r[6] + lo, *__restrict r7 = m.r[7] + lo,
                           *__restrict r8 = m.r[8] + lo, *__restrict t0 = m.t[0] + lo,
                           *__restrict t1 = m.t[1] + lo, *__restrict t2 = m.t[2] + lo;
  for (int j = 0; j < count; ++j) {
    x[j] = r0[j] * v0 + r1[j] * v1 + r2[j] * v2 + t0[j];
    y[j] = r3[j] * v0 + r4[j] * v1 + r5[j] * v2 + t1[j];
    z[j] = r6[j] * v0 + r7[j] * v1 + r8[j] * v2 + t2[j];
  }
}

// The boxes of `blocks` whole blocks of kDirectCoarse values of a
// coordinate (min into lo[b], max into hi[b]), with GCC's vector extensions
// (4 doubles: one AVX register in the AVX2 clone, two SSE2 ones in the
// baseline) and the same clones as the points' loop: a minimum is exact in
// any order, so the values are those of Eigen's reductions, which stayed
// at the SSE2 baseline (issue 15, session 11: 7.3 k instructions per
// direct pass of 1.4k poses in the AVX2 clone; ComputeGap -2.2 M per 18
// sweep events, 0.7 %).
__attribute__((target_clones("avx2", "default"))) void DirectCoarseBoxes(const double* __restrict c, int blocks,
                                                                        double* __restrict lo,
                                                                        double* __restrict hi) {
  typedef double V4 __attribute__((vector_size(32)));
  static_assert(kDirectCoarse % 16 == 0, "four vectors of four per step");
  for (int b = 0; b < blocks; ++b) {
    const double* p = c + b * kDirectCoarse;
    V4 l[4], h[4];
    for (int q = 0; q < 4; ++q) {
      std::memcpy(&l[q], p + 4 * q, sizeof(V4));
      h[q] = l[q];
    }
    for (int j = 16; j < kDirectCoarse; j += 16) {
      for (int q = 0; q < 4; ++q) {
        V4 v;
        std::memcpy(&v, p + j + 4 * q, sizeof(V4));
        l[q] = v < l[q] ? v : l[q];
        h[q] = v > h[q] ? v : h[q];
      }
    }
    const V4 l01 = l[0] < l[1] ? l[0] : l[1], l23 = l[2] < l[3] ? l[2] : l[3];
    const V4 h01 = h[0] > h[1] ? h[0] : h[1], h23 = h[2] > h[3] ? h[2] : h[3];
    const V4 lm = l01 < l23 ? l01 : l23, hm = h01 > h23 ? h01 : h23;
    lo[b] = std::min(std::min(lm[0], lm[1]), std::min(lm[2], lm[3]));
    hi[b] = std::max(std::max(hm[0], hm[1]), std::max(hm[2], hm[3]));
  }
}

// The boxes of the 8 blocks of kDirectBlock values in one coarse block of a
// coordinate (min into lo[b], max into hi[b]): DirectCoarseBoxes's vector
// extensions and clones on blocks of 8 (the same values as Eigen's
// reductions, which were ~18 instructions per block and coordinate: 11 M
// of 282 M per 18 household sweep events; issue 15, session 12).
__attribute__((target_clones("avx2", "default"))) void DirectFineBoxes(const double* __restrict c,
                                                                      double* __restrict lo,
                                                                      double* __restrict hi) {
  typedef double V4 __attribute__((vector_size(32)));
  static_assert(kDirectBlock == 8 && kDirectCoarse == 64, "eight blocks of two vectors of four");
  // Four blocks at a time: each block's 8 values folded to one vector of
  // four, the four vectors' horizontal minima (maxima) by two transposing
  // steps of shuffles (no helper returning a vector: its ABI would differ
  // between the clones).
#define SPRUNG_FOLD4(a, b, c, d, OP, out)                                                        \
  do {                                                                                          \
    const V4 ab0 = __builtin_shufflevector(a, b, 0, 4, 2, 6), ab1 = __builtin_shufflevector(a, b, 1, 5, 3, 7); \
    const V4 cd0 = __builtin_shufflevector(c, d, 0, 4, 2, 6), cd1 = __builtin_shufflevector(c, d, 1, 5, 3, 7); \
    const V4 ab = ab0 OP ab1 ? ab0 : ab1, cd = cd0 OP cd1 ? cd0 : cd1;                          \
    const V4 e0 = __builtin_shufflevector(ab, cd, 0, 1, 4, 5), e1 = __builtin_shufflevector(ab, cd, 2, 3, 6, 7); \
    out = e0 OP e1 ? e0 : e1;                                                                   \
  } while (false)
  for (int b = 0; b < 8; b += 4) {
    V4 l[4], h[4];
    for (int q = 0; q < 4; ++q) {
      V4 u, v;
      std::memcpy(&u, c + 8 * (b + q), sizeof(V4));
      std::memcpy(&v, c + 8 * (b + q) + 4, sizeof(V4));
      l[q] = u < v ? u : v;
      h[q] = u > v ? u : v;
    }
    V4 mn, mx;
    SPRUNG_FOLD4(l[0], l[1], l[2], l[3], <, mn);
    SPRUNG_FOLD4(h[0], h[1], h[2], h[3], >, mx);
    std::memcpy(lo + b, &mn, sizeof(V4));
    std::memcpy(hi + b, &mx, sizeof(V4));
  }
#undef SPRUNG_FOLD4
}

// out[b, b + lanes of V) = ((alpha + ux cx + uy cy) + uz cz) - round (the
// operations and order of the Eigen packet expressions of the direct pass,
// no FMA), for DirectPlaneBounds (4 lanes) and DirectPlaneBelowCut8 (2).
template <typename V>
[[gnu::always_inline]] inline void DirectPlaneValues(const double* __restrict cx, const double* __restrict cy,
                                                     const double* __restrict cz, int b, const V& alpha,
                                                     const V& ux, const V& uy, const V& uz, const V& round,
                                                     double* __restrict out) {
  V vx, vy, vz;
  std::memcpy(&vx, cx + b, sizeof(V));
  std::memcpy(&vy, cy + b, sizeof(V));
  std::memcpy(&vz, cz + b, sizeof(V));
  const V v = (((alpha + ux * vx) + uy * vy) + uz * vz) - round;
  std::memcpy(out + b, &v, sizeof(V));
}

// out[b] = alpha + ux cx[b] + uy cy[b] + uz cz[b] - round, b < n: the
// direct passes' coarse bounds of a face, in the AVX2 / baseline clones
// (no FMA in either), the same operations in the same order per value as
// the Eigen packet expression it replaces (SSE2 only), so the same values.
// Returns the bits b (n <= 64, a multiple of 4) with out[b] < cut, and
// *cleared_min = the minimum of the other values (+inf if none): the
// direct pass then visits only the blocks below the cut of the scan's
// start (issue 15, session 12, part F: the scalar scan of every coarse
// value was ~12 instructions per (face, coarse block), ~10 M of
// FastVertex's 103 M per 18 household sweep events; the same values, the
// same visits in the same order, so the same results).
__attribute__((target_clones("avx2", "default"))) std::uint64_t DirectPlaneBounds(
    const double* __restrict cx, const double* __restrict cy, const double* __restrict cz, int n, double alpha,
    double ux, double uy, double uz, double round, double cut, double* __restrict out,
    double* __restrict cleared_min) {
  typedef double V4 __attribute__((vector_size(32)));
  typedef long long M4 __attribute__((vector_size(32)));
  const V4 cut4 = {cut, cut, cut, cut}, alpha4 = {alpha, alpha, alpha, alpha}, ux4 = {ux, ux, ux, ux},
           uy4 = {uy, uy, uy, uy}, uz4 = {uz, uz, uz, uz}, round4 = {round, round, round, round};
  V4 mn = {kInf, kInf, kInf, kInf};
  M4 weight = {1, 2, 4, 8}, bits = {0, 0, 0, 0};
  for (int b = 0; b < n; b += 4) {
    DirectPlaneValues(cx, cy, cz, b, alpha4, ux4, uy4, uz4, round4, out);
    V4 v;
    std::memcpy(&v, out + b, sizeof(V4));
    const M4 below = v < cut4;  // all ones where below
    const V4 kept = below ? mn : v;
    mn = kept < mn ? kept : mn;
    bits |= below & weight;
    weight <<= 4;
  }
  *cleared_min = std::min(std::min(mn[0], mn[1]), std::min(mn[2], mn[3]));
  return static_cast<std::uint64_t>(bits[0] | bits[1] | bits[2] | bits[3]);
}

// The bits b < 8 with v[b] < cut, and *cleared_min = the minimum of the
// other v[b] (+inf if none): DirectPlaneBounds's scan for the 8 fine
// blocks of a coarse block, inlined at the build's baseline (two lanes;
// a call to an AVX2 clone cost more than its lanes save on 8 values).
[[gnu::always_inline]] inline std::uint64_t DirectBelowCut8(const double* __restrict v, double cut,
                                                           double* __restrict cleared_min) {
  typedef double V2 __attribute__((vector_size(16)));
  typedef long long M2 __attribute__((vector_size(16)));
  const V2 cut2 = {cut, cut};
  V2 mn = {kInf, kInf};
  M2 weight = {1, 2}, bits = {0, 0};
  for (int b = 0; b < 8; b += 2) {
    V2 x;
    std::memcpy(&x, v + b, sizeof(V2));
    const M2 below = x < cut2;  // all ones where below
    const V2 kept = below ? mn : x;
    mn = kept < mn ? kept : mn;
    bits |= below & weight;
    weight <<= 2;
  }
  *cleared_min = std::min(mn[0], mn[1]);
  return static_cast<std::uint64_t>(bits[0] | bits[1]);
}

// The same for the values out[b] = alpha + ux cx[b] + uy cy[b] + uz cz[b]
// - round of 8 boxes, computed here (DirectPlaneValues: the values of the
// Eigen packet expression they replace).
[[gnu::always_inline]] inline std::uint64_t DirectPlaneBelowCut8(const double* __restrict cx,
                                                                const double* __restrict cy,
                                                                const double* __restrict cz, double alpha, double ux,
                                                                double uy, double uz, double round, double cut,
                                                                double* __restrict out,
                                                                double* __restrict cleared_min) {
  typedef double V2 __attribute__((vector_size(16)));
  const V2 alpha2 = {alpha, alpha}, ux2 = {ux, ux}, uy2 = {uy, uy}, uz2 = {uz, uz}, round2 = {round, round};
  for (int b = 0; b < 8; b += 2) DirectPlaneValues(cx, cy, cz, b, alpha2, ux2, uy2, uz2, round2, out);
  return DirectBelowCut8(out, cut, cleared_min);
}

void DirectPoints::Fill(const Motion& m, const Eigen::Vector3d& v, int lo, int hi) {
  count = hi - lo + 1;
  motion = &m;
  vertex = v;
  first = lo;
  DirectPointsOfPoses(m, lo, count, v.x(), v.y(), v.z(), x, y, z);
  // Padded to whole coarse blocks with the last point: the boxes and the
  // minima over fixed-size blocks are those of the poses themselves (a
  // padded fine block's box, that of the last point, is never read: the
  // scan stops at the last real block).
  const int coarse_blocks = (count + kDirectCoarse - 1) / kDirectCoarse;
  for (int j = count; j < coarse_blocks * kDirectCoarse; ++j) {
    x[j] = x[count - 1];
    y[j] = y[count - 1];
    z[j] = z[count - 1];
  }
  std::fill(fine_ready, fine_ready + coarse_blocks, false);
  std::fill(points_ready, points_ready + coarse_blocks, true);
  const double* c[3] = {x, y, z};
  for (int a = 0; a < 3; ++a) DirectCoarseBoxes(c[a], coarse_blocks, coarse[a], coarse[3 + a]);
  FinishBoxes(coarse_blocks);
}

// The whole box from the coarse ones, and the coarse ones padded to a
// whole number of packets (kCoarsePacket) with the last coarse box (values
// read by the packet bounds, never used).
void DirectPoints::FinishBoxes(int coarse_blocks) {
  for (int a = 0; a < 3; ++a) {
    whole[a] = Eigen::Map<const Eigen::ArrayXd>(coarse[a], coarse_blocks).minCoeff();
    whole[3 + a] = Eigen::Map<const Eigen::ArrayXd>(coarse[3 + a], coarse_blocks).maxCoeff();
    for (int cb = coarse_blocks; cb < CoarsePadded(coarse_blocks); ++cb) {
      coarse[a][cb] = coarse[a][coarse_blocks - 1];
      coarse[3 + a][cb] = coarse[3 + a][coarse_blocks - 1];
    }
  }
}

void DirectPoints::ComputeFineBoxes(int cb) {
  fine_ready[cb] = true;
  if (!points_ready[cb]) Points(cb);
  const double* c[3] = {x, y, z};
  for (int a = 0; a < 3; ++a)
    DirectFineBoxes(c[a] + cb * kDirectCoarse, fine[a] + cb * (kDirectCoarse / kDirectBlock),
                    fine[3 + a] + cb * (kDirectCoarse / kDirectBlock));
}

void DirectPoints::Points(int cb) {
  points_ready[cb] = true;
  const int j0 = cb * kDirectCoarse, j1 = std::min(count, j0 + kDirectCoarse);
  DirectPointsOfPoses(*motion, first + j0, j1 - j0, vertex.x(), vertex.y(), vertex.z(), x + j0, y + j0, z + j0);
  for (int j = j1; j < j0 + kDirectCoarse; ++j) {  // the last block: padded as in Fill
    x[j] = x[j1 - 1];
    y[j] = y[j1 - 1];
    z[j] = z[j1 - 1];
  }
}

// An anchor of the direct passes (issue 15, session 12): a vertex y_a whose
// direct pass over poses lo .. hi computed every point, with the coarse
// boxes of its points. For another vertex y of the same walk order, p_k(y)
// = p_k(y_a) + R_k d (d = y - y_a, exactly, a pose being affine), so over
// coarse block b its points are in box_b(y_a) + [R]_b d, [R]_b the box of
// the rotation entries over the block's poses (Motion's chunk boxes: lo is
// a multiple of their 64 poses): interval arithmetic on the small offset d
// only, where the interval boxes [R]_b y + [T]_b of the whole point (gap11d,
// session 11, dropped: most coarse blocks were descended into anyway) pay
// the rotation spread times |y| ~ 0.1 m. A neighbouring band vertex a few
// mm away gets its coarse boxes from about 40 values instead of its 1.4k
// points and their reductions, and computes the points of only the coarse
// blocks a face descends into.
struct DirectAnchor {
  int lo = -1, hi = -1;
  Eigen::Vector3d y = Eigen::Vector3d::Zero();
  double round = 0.0;  // |computed - exact| of its points' coordinates, m
  double coarse[6][kDirectCoarseBlocks];
};
// The anchors of one single-threaded sequence of walks (RunSideStudy's
// vertex order, or one chunk of the all-vertex walks in RunSide: the
// results depend on that order only), the oldest
// replaced first. A vertex takes the nearest anchor of the same direct
// node within kDirectAnchorReach (|d|_1, m): the boxes grow by about |d|
// times the rotation's spread over a block. Household sweep (callgrind,
// `doe_bench DIR 16 gap-runs`, ComputeGap per 18 events): 5 mm 277.2 M, 10
// mm 275.3 M, 20 mm 274.3 M, 50 mm 275.1 M (more passes anchored, more
// coarse blocks descended into); 8 slots.
constexpr double kDirectAnchorReach = 0.02;
struct DirectAnchors {
  static constexpr int kSlots = 8;
  DirectAnchor slot[kSlots];
  int used = 0, next = 0;
  // The anchor of poses lo .. hi nearest to y (|d|_1 at most `limit`), or null.
  const DirectAnchor* Find(int lo, int hi, const Eigen::Vector3d& y, double limit) const {
    const DirectAnchor* best = nullptr;
    double best_d = limit;
    for (int i = 0; i < used; ++i) {
      const DirectAnchor& a = slot[i];
      if (a.lo != lo || a.hi != hi) continue;
      const double d = (y - a.y).cwiseAbs().sum();
      if (d <= best_d) {
        best_d = d;
        best = &a;
      }
    }
    return best;
  }
  void Add(const DirectPoints& pts, int lo, int hi, const Eigen::Vector3d& y, double round) {
    DirectAnchor& a = slot[next];
    next = (next + 1) % kSlots;
    used = std::max(used, next == 0 ? kSlots : next);
    a.lo = lo;
    a.hi = hi;
    a.y = y;
    a.round = round;
    const int coarse_blocks = (hi - lo + 1 + kDirectCoarse - 1) / kDirectCoarse;
    for (int c = 0; c < 6; ++c) std::copy(pts.coarse[c], pts.coarse[c] + coarse_blocks, a.coarse[c]);
  }
};

void DirectPoints::FillFromAnchor(const Motion& m, const Eigen::Vector3d& v, int lo, int hi, const DirectAnchor& a,
                                  double max_translation) {
  count = hi - lo + 1;
  motion = &m;
  vertex = v;
  first = lo;
  const int coarse_blocks = (count + kDirectCoarse - 1) / kDirectCoarse;
  std::fill(fine_ready, fine_ready + coarse_blocks, false);
  std::fill(points_ready, points_ready + coarse_blocks, false);
  // d = v - y_a is rounded (relative 2^-53), the products and the four sums
  // too: with |p_k(y_a)| <= |y_a|_1 + max |T| and |R_ij| <= 1, 1e-14 of
  // (1 + |y_a|_1 + max |T| + |d|_1) covers them; a.round covers the
  // anchor's points against the exact ones.
  const Eigen::Vector3d d = v - a.y;
  const double margin =
      a.round + 1e-14 * (1.0 + a.y.cwiseAbs().sum() + max_translation + d.cwiseAbs().sum());
  const int chunk0 = lo / Motion::kPackChunk;
  static_assert(Motion::kPackChunk == kDirectCoarse, "coarse blocks are the motion's chunks");
  for (int cb = 0; cb < coarse_blocks; ++cb) {
    const double* box = m.ChunkBox(chunk0 + cb);  // R(i, j): [3 i + j] min, [12 + 3 i + j] max
    for (int i = 0; i < 3; ++i) {
      double lo_i = a.coarse[i][cb], hi_i = a.coarse[3 + i][cb];
      for (int j = 0; j < 3; ++j) {
        const double p = box[3 * i + j] * d[j], q = box[12 + 3 * i + j] * d[j];
        lo_i += std::min(p, q);
        hi_i += std::max(p, q);
      }
      coarse[i][cb] = lo_i - margin;
      coarse[3 + i][cb] = hi_i + margin;
    }
  }
  FinishBoxes(coarse_blocks);
}

// `face_hint` (in/out, may be null): a face near the vertex's root point,
// e.g. the previous (neighbouring) vertex's nearest face; it speeds up the
// root query and never changes a result.
// `stop_above`: nodes whose bound is >= stop_above are pruned as well (the
// caller only needs to know that the vertex stays above it): then
// reported >= min(exact - tol, stop_above). kInf: resolve to tol.
// `anchors` (may be null): the direct passes' anchors of the caller's
// sequence of walks (DirectAnchors: one thread, a fixed order), read and
// added to; a pass of a node that starts at a multiple of the motion's
// chunks takes its coarse boxes from a nearby anchor's.
// `seed_pose` (>= 0): a pose where the vertex is probably near its minimum
// (e.g. a neighbouring vertex's minimum pose), evaluated exactly first so
// that the walk prunes against a tight best value from the start. It
// changes how fast the bound closes, not the guarantee; callers pass seeds
// that depend on the vertex order only (deterministic).
VertexResult FastVertex(const Motion& m, const PoseTree& tree, const GapFunction& g,
                        const Eigen::Vector3d& x, double tol, int* face_hint = nullptr,
                        double stop_above = kInf, int seed_pose = -1,
                        const double* known_root = nullptr,
                        const std::vector<FaceDistance>* pre_near = nullptr, double pre_radius = 0.0,
                        DirectAnchors* anchors = nullptr) {
  const Eigen::Vector3d y = x - m.centre;
  VertexResult r;
  const double radius = (x - m.centre).norm();
  const double max_translation = m.max_translation;
  // A direct pass costs in proportion to its poses, the walk above it about
  // the log: the larger the event (denser poses over the same motion), the
  // smaller the direct nodes (household, 1.4k poses: the whole event;
  // 8 000: 524; 32 000: 131; kDirectPoses >= kDirectSquare / kDirectPoses).
  const int direct_poses = std::clamp(static_cast<int>(kDirectSquare / std::max<std::size_t>(m.rot.size(), 1)),
                                      kDirectMinPoses, kDirectPoses);
  // Root: exact signed evaluation decides whether the sign can ever change.
  const PoseNode& root = tree.Node(0);
  int hint = face_hint ? *face_hint : -1;
  const Eigen::Vector3d p_root = m.Apply(root.ref, x);
  // `known_root`: the caller already has the exact value at the root pose.
  const double g_root = known_root ? *known_root : g.Exact(p_root, &hint);
  if (face_hint) *face_hint = hint;
  ++r.queries;
  r.best = g_root;
  r.pose = root.ref;
  // Prune below this: within tol of the best exact value, or above stop_above.
  auto cut = [&r, tol, stop_above] { return std::min(r.best - tol, stop_above); };
  const double rho_root = root.a + root.b * radius;
  const bool certified = g_root > rho_root;  // never crosses the surface
  const double root_lb = g_root - rho_root;
  if (root_lb >= cut()) {
    r.lower = std::min(r.best, root_lb);
    return r;
  }
  // Local candidate faces of a certified vertex: every face within
  // g_root + reach (+ 1 nm) of p_r, sorted by d_T(p_r). At any pose k,
  // |p_k - p_r| <= reach <= rho_root, so a face outside the list is > g_root >= best
  // at every pose: it can neither lower best nor a bound below the cut, and
  // `beyond` (> g_root) covers it wherever a bound is taken. (Until session
  // 11 the radius was g_root + 2 rho_root, so that the nearest face of
  // every pose was listed; a face between the two radii only ever gave
  // values above g_root, which enter neither best nor the reported bound:
  // household band vertices list fewer faces for the same minima, poses
  // and queries: bench/README.md, "Issue 15, session 11, part B".)
  thread_local std::vector<FaceDistance> near;
  thread_local std::vector<LocalFace> local;
  local.clear();
  // With stop_above, faces farther than stop_above + reach from p_r are
  // >= stop_above at every pose and need not be listed: every node bound is
  // then also capped at `beyond`, a lower bound of every unlisted face.
  // (reach: every pose's point is within it of p_r, RootReach.)
  const double reach = RootReach(root, y, rho_root * (1.0 + 1e-12) + 1e-15);
  double list_radius = g_root + 1e-9 + reach;
  // (1 nm above, so that `beyond` clears stop_above despite rounding.)
  if (stop_above + 1e-9 < list_radius - reach) list_radius = stop_above + 1e-9 + reach;
  const double beyond = (list_radius - reach) * (1.0 - 1e-12) - 1e-15;
  list_radius = list_radius * (1.0 + 1e-12) + 1e-12;
  if (certified) {
    // `pre_near` (optional): every face within pre_radius of p_root, which
    // the caller has already collected.
    if (pre_near && list_radius <= pre_radius) {
      near.clear();
      for (const FaceDistance& f : *pre_near)
        if (f.distance < list_radius) near.push_back(f);
    } else {
      g.dist->FacesWithin(p_root, list_radius, &near);
    }
    // Sorted through 16-byte keys (distance, face, position), then
    // gathered: the GapFaceNearer order without moving 40-byte entries.
    struct SortKey {
      double distance;
      int face, pos;
    };
    thread_local std::vector<SortKey> keys;
    keys.resize(near.size());
    for (std::size_t i = 0; i < near.size(); ++i) keys[i] = {near[i].distance, near[i].face, static_cast<int>(i)};
    std::sort(keys.begin(), keys.end(), [](const SortKey& a, const SortKey& b) {
      return a.distance < b.distance || (a.distance == b.distance && a.face < b.face);
    });
    local.resize(near.size());
    for (std::size_t i = 0; i < near.size(); ++i) {
      const FaceDistance& nf = near[keys[i].pos];
      LocalFace& f = local[i];
      f.u = (p_root - nf.point) / nf.distance;
      f.alpha = nf.distance - f.u.dot(p_root);
      f.d_root = nf.distance;
      f.face = nf.face;
    }
  }
  if (seed_pose >= 0 && seed_pose != root.ref) {
    const Eigen::Vector3d ps = m.Apply(seed_pose, x);
    ++r.queries;
    if (certified) {
      // Through the local faces (each d_T >= the gap, the nearest one listed
      // unless it is beyond stop_above): sorted by d_T(p_r), and d_T(ps) >=
      // d_T(p_r) - |ps - p_r|.
      const double dps = (ps - p_root).norm() * (1.0 + 1e-12) + 1e-15;
      for (const LocalFace& f : local) {
        if (f.d_root - dps >= r.best) break;
        if (f.alpha + f.u.dot(ps) >= r.best) continue;
        const double d = g.dist->DistanceToFace(ps, f.face).distance;
        if (d < r.best) {
          r.best = d;
          r.pose = seed_pose;
        }
      }
    } else {
      const double v = g.Exact(ps, &hint);
      if (v < r.best) {
        r.best = v;
        r.pose = seed_pose;
      }
    }
  }
  // Best-first branch and bound: nodes keyed by a lower bound of their
  // subtree (the parent's value minus the parent's displacement bound).
  // A certified walk's entry also carries the faces its parent left open:
  // `faces[first, first + count)` (indices into `local`, in its order) and
  // `cleared`, a lower bound over the node's poses of every other listed
  // face (each was shown >= the cut of its time over an ancestor's poses,
  // which contain this node's; the cut only falls, so those faces need not
  // be scanned again below it).
  struct Entry {
    double key;
    int node;
    int first = 0, count = 0;
    double cleared = kInf;
    bool operator>(const Entry& o) const { return key > o.key || (key == o.key && node > o.node); }
  };
  thread_local std::vector<Entry> heap;
  thread_local std::vector<int> faces;
  thread_local DirectPoints direct_points;
  // DirectPoints::Fill's points against Motion::Apply's: each coordinate is
  // a sum of three products and a translation, |R_ij| <= 1, so both are
  // within a few ulps of (|y|_1 + |T_k|_inf); 1e-14 of it covers both.
  const double point_round = 1e-14 * (1.0 + y.cwiseAbs().sum() + max_translation);
  heap.clear();
  faces.clear();
  auto push = [&](const Entry& e) {
    if (e.node < 0) return;
    heap.push_back(e);
    std::push_heap(heap.begin(), heap.end(), std::greater<Entry>());
  };
  if (certified) {
    for (int i = 0; i < static_cast<int>(local.size()); ++i) faces.push_back(i);
    push({root_lb, 0, 0, static_cast<int>(local.size()), kInf});
  } else {
    tree.Open(0);
    push({root_lb, root.left});
    push({root_lb, root.right});
  }
  while (!heap.empty()) {
    std::pop_heap(heap.begin(), heap.end(), std::greater<Entry>());
    const Entry e = heap.back();
    heap.pop_back();
    if (e.key >= cut()) {
      // Every remaining node has key >= e.key: all pruned with this bound.
      r.lower = std::min(r.lower, e.key);
      break;
    }
    const PoseNode& n = certified ? tree.Model(e.node) : tree.Node(e.node);
    const double rho = n.a + n.b * radius;
    const Eigen::Vector3d p = m.Apply(n.ref, x);
    ++r.queries;
    if (certified) {
      const double delta = (p - p_root).norm() * (1.0 + 1e-12) + 1e-15;
      const Eigen::Vector3d v1 = n.t1 + n.r1 * y, v2 = n.t2 + n.r2 * y;
      const double eps = n.eps_t + n.eps_r * radius;
      // Interval box of p_k - p_ref over the node for this vertex:
      // dT + dR y with dT, dR in the node's box (interval arithmetic).
      Eigen::Vector3d d_lo, d_hi;
      n.DisplacementBox(y, &d_lo, &d_hi);
      // The faces cleared above this node: >= e.cleared over its poses.
      double lb = e.cleared;
      // The node's own pose p_m, for the faces the scan below does not
      // evaluate (after its end: d_T(p_m) >= d_T(p_r) - |p_m - p_r|; the
      // cleared ones: >= e.cleared; the unlisted ones: >= beyond): once the
      // node is opened, its children do not cover p_m, so this bound enters
      // the reported value (the faces scanned are covered by best: evaluated
      // exactly, or >= their hyperplane value >= best).
      double ref_rest = std::min(beyond, e.cleared);
      double cut_now = cut();  // changes only with best (below)
      // The faces left open here (their bound below the cut) are those the
      // children scan; the others enter `cleared` with their bound.
      const int open_first = static_cast<int>(faces.size());
      double cleared = e.cleared;
      for (int fi = e.first; fi < e.first + e.count; ++fi) {
        const int face_index = faces[fi];
        const LocalFace& f = local[face_index];
        const double lip = f.d_root - delta - rho;  // d_T >= this over the node
        if (lip >= cut_now) {
          // Sorted by d_root: every further face is >= best - tol too.
          lb = std::min(lb, lip);
          cleared = std::min(cleared, lip);
          ref_rest = std::min(ref_rest, f.d_root - delta);
          break;
        }
        const double lin = f.alpha + f.u.dot(p);  // <= d_T(p)
        if (lin < r.best) {
          const FaceDistance d = g.dist->DistanceToFace(p, f.face);
          if (d.distance < r.best) {
            r.best = d.distance;
            r.pose = n.ref;
            cut_now = cut();
          }
        }
        // |p_k - p_m| <= rho: the cheap bound first, the motion model only
        // when it does not already clear best - tol.
        const double cheap = std::max(lin - rho, lip);
        if (cheap >= cut_now) {
          lb = std::min(lb, cheap);
          cleared = std::min(cleared, cheap);
          continue;
        }
        // Box bound (exact over the node's poses, anisotropic).
        const double box = f.u.x() * (f.u.x() >= 0 ? d_lo.x() : d_hi.x()) +
                           f.u.y() * (f.u.y() >= 0 ? d_lo.y() : d_hi.y()) +
                           f.u.z() * (f.u.z() >= 0 ? d_lo.z() : d_hi.z());
        const double with_box = std::max(cheap, lin + box);
        if (with_box >= cut_now) {
          lb = std::min(lb, with_box);
          cleared = std::min(cleared, with_box);
          continue;
        }
        const double q = QuadraticMin(n.s_lo, n.s_hi, f.u.dot(v1), f.u.dot(v2));
        const double bound = std::max(lin + q - eps, with_box);
        lb = std::min(lb, bound);
        if (bound >= cut_now) {
          cleared = std::min(cleared, bound);
        } else {
          faces.push_back(face_index);
        }
      }
      lb = std::min(lb, beyond);
      if (lb >= cut()) {
        r.lower = std::min(r.lower, lb);
        faces.resize(open_first);  // nothing below this node
        continue;
      }
      r.lower = std::min(r.lower, ref_rest);
      if (n.hi - n.lo < direct_poses) {
        // A node of at most direct_poses its bounds do not settle: its poses
        // one by one (its own pose too: one more valid bound) with the faces
        // it left open; every other listed face is >= `cleared` over its
        // poses, every unlisted one >= beyond.
        const int open_count = static_cast<int>(faces.size()) - open_first;
        double node_lower = std::min(cleared, beyond);
        DirectPoints& pts = direct_points;
        const bool anchorable = anchors && n.lo % kDirectCoarse == 0;
        const DirectAnchor* anchor = anchorable ? anchors->Find(n.lo, n.hi, y, kDirectAnchorReach) : nullptr;
        if (anchor) {
          pts.FillFromAnchor(m, y, n.lo, n.hi, *anchor, max_translation);
        } else {
          pts.Fill(m, y, n.lo, n.hi);
          if (anchorable) anchors->Add(pts, n.lo, n.hi, y, point_round);
        }
        const int np = pts.count, blocks = (np + kDirectBlock - 1) / kDirectBlock;
        const int coarse_blocks = (np + kDirectCoarse - 1) / kDirectCoarse;
        for (int fi = open_first; fi < open_first + open_count; ++fi) {
          const LocalFace& f = local[faces[fi]];
          // The sums' rounding, and the points' (Fill's order of the sums
          // against Motion::Apply's: a few ulps of the coordinates).
          const double round = 1e-15 * (1.0 + std::abs(f.alpha)) + point_round;
          const double ux = f.u.x(), uy = f.u.y(), uz = f.u.z();
          // The corner of a box that minimises u . p: the minima where u_a >= 0.
          const int cx = ux >= 0.0 ? 0 : 3, cy = uy >= 0.0 ? 1 : 4, cz = uz >= 0.0 ? 2 : 5;
          const double whole = f.alpha + ux * pts.whole[cx] + uy * pts.whole[cy] + uz * pts.whole[cz] - round;
          if (whole >= cut_now) {
            node_lower = std::min(node_lower, whole);
            continue;
          }
          // Then the coarse blocks, the blocks of the coarse blocks it does
          // not clear, the poses of the blocks it does not clear: each level
          // a packet expression over 8 boxes or poses (the padding repeats
          // real boxes and points), each value a lower bound of l_T >= the
          // cut or descended into.
          using Eight = Eigen::Array<double, 8, 1>;
          using EightMap = Eigen::Map<const Eight>;
          static_assert(kDirectBlock == 8 && kDirectCoarse / kDirectBlock == 8, "packets of eight");
          // The bound over every coarse box at once (one packet expression:
          // the same operations in the same order per block as a scalar
          // loop, so the same values; the loop below compares them with the
          // cut of its time). Session 11: the scalar loop was ~25
          // instructions per (face, coarse block), 19 M per 17 events.
          alignas(64) double over_coarse_all[kDirectCoarseBlocks];
          double over_cleared;
          static_assert(kDirectCoarseBlocks <= 32, "a coarse block's bit in 64 bits, padding included");
          // The values below the cut of this scan's start, in increasing
          // block order (the others are >= every later cut: the cut only
          // falls). The padding's values (FinishBoxes: copies of the last
          // block's box, so copies of its value) do not change the minimum
          // of the others; their bits are dropped.
          std::uint64_t open_blocks =
              DirectPlaneBounds(pts.coarse[cx], pts.coarse[cy], pts.coarse[cz], DirectPoints::CoarsePadded(coarse_blocks),
                                f.alpha, ux, uy, uz, round, cut_now, over_coarse_all, &over_cleared) &
              ((std::uint64_t{1} << coarse_blocks) - 1);
          node_lower = std::min(node_lower, over_cleared);
          for (; open_blocks != 0; open_blocks &= open_blocks - 1) {
            const int cb = __builtin_ctzll(open_blocks);
            const double over_coarse = over_coarse_all[cb];
            if (over_coarse >= cut_now) {
              node_lower = std::min(node_lower, over_coarse);
              continue;
            }
            const int b0 = cb * 8;
            pts.FineBoxes(cb);
            // The fine blocks below the cut of this scan's start, in order
            // (the others into node_lower at once), as the coarse ones.
            alignas(16) double over[8];
            double over_fine_cleared;
            std::uint64_t open_fine = DirectPlaneBelowCut8(pts.fine[cx] + b0, pts.fine[cy] + b0, pts.fine[cz] + b0,
                                                           f.alpha, ux, uy, uz, round, cut_now, over,
                                                           &over_fine_cleared);
            const int b1 = std::min(blocks, b0 + 8);
            if (b1 - b0 < 8) {
              // The padding blocks (the last coarse block's) out of the scan.
              std::fill(over + (b1 - b0), over + 8, kInf);
              open_fine = DirectBelowCut8(over, cut_now, &over_fine_cleared);
            }
            node_lower = std::min(node_lower, over_fine_cleared);
            for (; open_fine != 0; open_fine &= open_fine - 1) {
              const int b = b0 + __builtin_ctzll(open_fine);
              if (over[b - b0] >= cut_now) {
                node_lower = std::min(node_lower, over[b - b0]);
                continue;
              }
              const int j0 = b * 8;
              const Eight lin = f.alpha + ux * EightMap(pts.x + j0) + uy * EightMap(pts.y + j0) +
                                uz * EightMap(pts.z + j0) - round;  // <= d_T(p_k)
              const double lin_min = lin.minCoeff();
              if (lin_min >= cut_now) {
                node_lower = std::min(node_lower, lin_min);
                continue;
              }
              for (int j = j0; j < std::min(np, j0 + 8); ++j) {
                if (lin[j - j0] >= cut_now) {
                  node_lower = std::min(node_lower, lin[j - j0]);
                  continue;
                }
                const int k = n.lo + j;
                const double d = g.dist->DistanceToFace(m.Apply(k, x), f.face).distance;
                ++r.queries;  // (the hyperplane values are not counted)
                if (d < r.best) {
                  r.best = d;
                  r.pose = k;
                  cut_now = cut();
                }
                node_lower = std::min(node_lower, d);
              }
            }
          }
        }
        r.lower = std::min(r.lower, node_lower);
        faces.resize(open_first);
        continue;
      }
      tree.Open(e.node);
      const int open_count = static_cast<int>(faces.size()) - open_first;
      push({lb, n.left, open_first, open_count, cleared});
      push({lb, n.right, open_first, open_count, cleared});
      continue;
    }
    const double v = g.Exact(p, &hint);  // may cross the surface: signed query
    if (v < r.best) {
      r.best = v;
      r.pose = n.ref;
    }
    const double lb = v - rho;
    if (lb >= cut()) {
      r.lower = std::min(r.lower, lb);
      continue;
    }
    tree.Open(e.node);
    push({lb, n.left});
    push({lb, n.right});
  }
  r.lower = std::min(r.lower, r.best);
  return r;
}

// Study mode's cheap certificate for a vertex x that never crosses the
// surface (its gap is the unsigned distance): a depth-first walk of the pose
// tree with the shell's conservative field F (F <= gap): node n's poses are
// all >= F(p_ref) - rho_n (1-Lipschitz). True when every node is shown to be
// >= `stop`; then *lower (>= stop) is a lower bound of the vertex's gap over
// every pose. False as soon as one pose's field value is below `stop` (the
// field cannot certify it: the exact path decides) or after `max_visits`
// nodes. A node costs one pose transform and one field lookup (a few ns).
// `first_corner`: the corner of a node's box tried alone first by the
// corner bound (MinSquaredAtCorners: a box it fails costs one cell; which
// boxes pass, and their minimum, do not depend on it), e.g. the one
// toward the surface.
bool FieldCertifies(const Motion& m, const PoseTree& tree, const LowerDistanceField& field,
                    const Eigen::Vector3d& x, double stop, int max_visits, double* lower, int first_corner = 0) {
  const Eigen::Vector3d y = x - m.centre;
  const double radius = y.norm();
  const bool y_neg[3] = {y[0] < 0.0, y[1] < 0.0, y[2] < 0.0};
  // The depth-first stack in a local array (a thread_local vector cost
  // a thread-local address and a capacity check per node): a node of n
  // poses has children of at most n / 2, so the depth is at most 31 for
  // any int pose count and the stack holds at most one pending sibling per
  // level.
  int stack[64];
  int top = 0;
  stack[top++] = 0;
  double lo = kInf;
  int visits = 0;
  while (top > 0) {
    const int id = stack[--top];
    const PoseNode& n = tree.Node(id);
    if (++visits > max_visits) return false;
    const Eigen::Vector3d p_ref = m.Apply(n.ref, x);
    const double l = field.LowerBound(p_ref);
    if (l < stop) return false;
    // |p_k - p_ref| over the node: the isotropic bound rho = a + b |y| and
    // the corner of the interval box of p_k - p_ref (dT + dR y over the
    // node's box of pose differences, see PoseNode), whichever is smaller
    // (the box only when rho does not settle the node).
    const double rho = (n.a + n.b * radius) * (1.0 + 1e-12) + 1e-15;
    if (l - rho >= stop) {
      lo = std::min(lo, l - rho);
      continue;
    }
    // PoseNode::DisplacementBox without its min / max: y_j w_lo <= y_j
    // w_hi for y_j >= 0 and the reverse below (rounding is monotone), so
    // the entry each sign selects is the product min / max takes: the same
    // values, in the same order.
    Eigen::Vector3d d_lo = n.w_lo.head<3>(), d_hi = n.w_hi.head<3>();
    {
      const double* wl = n.w_lo.data() + 3;
      const double* wh = n.w_hi.data() + 3;
      const double* lo_of[3] = {y_neg[0] ? wh : wl, y_neg[1] ? wh : wl, y_neg[2] ? wh : wl};
      const double* hi_of[3] = {y_neg[0] ? wl : wh, y_neg[1] ? wl : wh, y_neg[2] ? wl : wh};
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
          d_lo[i] += y[j] * lo_of[j][3 * i + j];
          d_hi[i] += y[j] * hi_of[j][3 * i + j];
        }
    }
    const double box = std::sqrt(d_lo.cwiseAbs2().cwiseMax(d_hi.cwiseAbs2()).sum());
    const double b = l - (box * (1.0 + 1e-12) + 1e-15);
    if (b >= stop) {
      lo = std::min(lo, b);
      continue;
    }
    {
      // Semiconcavity over the box B = p_ref + [d_lo, d_hi], which holds
      // every p_k of the node: d^2(p) - |p - o|^2 is concave (o: B's
      // centre), so its minimum over B is at a corner c, where |c - o| = r
      // (B's half diagonal): d^2(p) >= min_c F(c)^2 - r^2. It loses about
      // r^2 / (2 d) instead of the Lipschitz bound's r.
      const Eigen::Vector3d o = p_ref + 0.5 * (d_lo + d_hi);
      const Eigen::Vector3d half = 0.5 * (d_hi - d_lo);
      const double r2 = half.squaredNorm() * (1.0 + 1e-9) + 1e-24;
      const double need = stop * stop + r2;  // every corner's F^2 must reach it
      // (One call for the 8 corners: MinSquaredAtCorners shares their
      // per-axis coordinates and cells' loads, evaluates them in vector
      // lanes after the first one alone; the same values as 8 LowerBound
      // calls.)
      const double fmin2 = stop > 0.0 ? field.MinSquaredAtCorners(o, half, need, first_corner) : 0.0;
      const bool ok = stop > 0.0 && fmin2 >= need;
      if (ok) {
        const double cb = std::sqrt(fmin2 - r2) * (1.0 - 1e-9);
        if (cb >= stop) {
          lo = std::min(lo, cb);
          continue;
        }
      }
    }
    lo = std::min(lo, l);  // the node's own pose; its children cover the rest
    tree.Open(id);
    SPRUNG_ASSERT(top + 2 <= 64);
    if (n.left >= 0) stack[top++] = n.left;
    if (n.right >= 0) stack[top++] = n.right;
  }
  *lower = lo;
  return true;
}

struct SideResult {
  std::vector<VertexResult> v;
  long long extra_queries = 0;  // queries not attributed to a vertex (cluster first level)
};

// A side's per-vertex arrays of the study mode, kept by a thread's
// GapCallBuffers for its next event (capacity and pages; every entry is
// written before it is read, so what they held never matters).
struct GapSideBuffers {
  std::vector<VertexResult> v;             // SideResult::v, given back by ComputeGap
  std::vector<std::pair<double, int>> order;  // (LB0, vertex)
  std::vector<FaceDistance> near;          // the root traversals' face lists
  DirectAnchors anchors;                   // the direct passes' anchors (reset per side)
};

// Vertices are processed in fixed chunks of kChunk, each chunk in order by
// one task: the hints carried from a vertex to the next (nearest face, seed
// pose) depend on the chunk only, so results are identical for any thread
// count.
constexpr std::size_t kChunk = 64;
template <class F>
void ForChunks(std::size_t n, std::size_t chunk, const F& f) {
  const std::size_t chunks = (n + chunk - 1) / chunk;
  tbb::parallel_for(std::size_t(0), chunks,
                    [&](std::size_t c) { f(c * chunk, std::min(n, (c + 1) * chunk)); });
}

// Displacement from the reference configuration (identity pose):
// |p_k(x) - x| = |(R_k - I)(x - c) + (T_k - c)| <= a + b |x - c| for every
// pose k (a = max_k |T_k - c|, b = max_k ||R_k - I||_2 bound).
struct ReferenceBound {
  double a = 0.0, b = 0.0;
  // (a = max_k |T_k - c|, b = the MaxNormBound of R_k - I over the poses,
  // with their margins: computed by Motion::Fill in its pass.)
  explicit ReferenceBound(const Motion& m) : a(m.ref_a), b(m.ref_b) {}
  double At(double r) const { return (a + b * r) * (1.0 + 1e-12) + 1e-15; }
};

// The same displacement from the reference configuration, anisotropic:
// p_k(x) - x = (R_k - I) y + (T_k - c), y = x - c, lies in the interval box
// of (R_k - I, T_k - c) over every pose (the union of Motion's chunk
// boxes) applied to y, so |p_k(x) - x| <= the box's farthest corner (the
// rounding margins of PoseTree::Make and RootReach). Smaller than
// ReferenceBound's a + b |y| when the motion is mostly along a few
// directions (issue 15, session 12: the LB0 of the study mode).
struct ReferenceReachBox {
  double lo[12], hi[12];  // [0, 9): R - I row-major, [9, 12): T - c
  explicit ReferenceReachBox(const Motion& m) {
    for (int a = 0; a < 12; ++a) {
      lo[a] = kInf;
      hi[a] = -kInf;
    }
    const int chunks = static_cast<int>((m.rot.size() + Motion::kPackChunk - 1) / Motion::kPackChunk);
    for (int c = 0; c < chunks; ++c) {
      const double* box = m.ChunkBox(c);
      for (int a = 0; a < 12; ++a) {
        lo[a] = std::min(lo[a], box[a]);
        hi[a] = std::max(hi[a], box[12 + a]);
      }
    }
    double big = 0.0;
    for (int a = 0; a < 12; ++a) {
      const double ref = a < 9 ? (a % 4 == 0 ? 1.0 : 0.0) : m.centre[a - 9];
      lo[a] -= ref;
      hi[a] -= ref;
      big = std::max(big, std::max(std::abs(lo[a]), std::abs(hi[a])));
    }
    const double pad = 1e-12 * big + 1e-18;
    for (int a = 0; a < 12; ++a) {
      lo[a] -= pad;
      hi[a] += pad;
    }
  }
  double Reach(const Eigen::Vector3d& y) const {
    double sum = 0.0;
    for (int i = 0; i < 3; ++i) {
      double l = lo[9 + i], h = hi[9 + i];
      for (int j = 0; j < 3; ++j) {
        const double u = y[j] * lo[3 * i + j], v = y[j] * hi[3 * i + j];
        l += std::min(u, v);
        h += std::max(u, v);
      }
      sum += std::max(l * l, h * h);
    }
    return std::sqrt(sum) * (1.0 + 1e-12) + 1e-15;
  }
};

// Root step of a vertex x whose reference gap g0 exceeds its displacement
// bound rho0 (it never crosses the surface, so its gap is the unsigned
// distance): one hierarchy traversal collects every face within
// radius = min(g0 + |p_root - x|, upper, stop_above) + 1 nm + reach of
// p_root (reach: RootReach, >= |p_k - p_root| at every pose; FastVertex's
// list radius: g_root <= g0 + |p_root - x|; `upper`: any other upper bound
// of g_root, e.g. the distance from p_root to the vertex's reference
// nearest face), the nearest one first (the rest in no order). The nearest
// face (distance <= g0 + |p_root - x| and <= upper) is among them unless it
// is beyond stop_above + reach; `near` empty means every face is >= radius
// from p_root, i.e. >= radius - reach at every pose. Returns the exact gap
// at p_root (or radius when `near` is empty).
double RootTraversal(const GapFunction& g, const Eigen::Vector3d& x, const Eigen::Vector3d& p_root,
                     double g0, double reach, double stop_above, std::vector<FaceDistance>* near,
                     double* radius, double upper = kInf) {
  const double delta = (p_root - x).norm() * (1.0 + 1e-12) + 1e-15;
  double r = std::min(g0 + delta, upper) + 1e-9 + reach;
  if (stop_above < kInf) r = std::min(r, stop_above + 1e-9 + reach);
  r = r * (1.0 + 1e-12) + 1e-12;
  *radius = r;
  g.dist->FacesWithin(p_root, r, near);
  // Only the nearest face is needed in front (FastVertex sorts the faces it
  // keeps of the list: its order does not depend on this one's), with the
  // same tie rule.
  if (near->empty()) return r;
  const auto nearest = std::min_element(near->begin(), near->end(), GapFaceNearer);
  std::iter_swap(near->begin(), nearest);
  return near->front().distance;
}

// Re-runs FastVertex with tolerance `tol` for the vertices with lower < limit.
void RefineSide(const Motion& m, const PoseTree& tree, const GapFunction& g,
                const std::vector<Eigen::Vector3d>& pts, double limit, double tol, SideResult* side) {
  ForChunks(pts.size(), kChunk, [&](std::size_t begin, std::size_t end) {
    int face_hint = -1;
    for (std::size_t i = begin; i < end; ++i) {
      VertexResult& v = side->v[i];
      if (!(v.lower < limit) || !(v.lower < v.best)) continue;
      const long long q = v.queries;
      const int seed = v.pose;
      v = FastVertex(m, tree, g, pts[i], tol, &face_hint, kInf, seed);
      v.queries += q;
    }
  });
}

SideResult RunSide(const Motion& m, const PoseTree& tree, const GapFunction& g,
                   const gap_detail::VertexSet& set, const GapOptions& opt) {
  const std::vector<Eigen::Vector3d>& pts = set.pts;
  SideResult out;
  out.v.resize(pts.size());
  const ReferenceBound ref(m);
  const PoseNode& root = tree.Node(0);
  ForChunks(pts.size(), kChunk, [&](std::size_t begin, std::size_t end) {
    int face_hint = -1, seed = -1;
    std::vector<FaceDistance> near;
    // The direct passes' anchors, per chunk (the results do not depend on
    // the thread count).
    DirectAnchors anchors;
    for (std::size_t i = begin; i < end; ++i) {
      const Eigen::Vector3d& x = pts[i];
      if (!opt.fast) {
        out.v[i] = BruteVertex(m, g, x);
        continue;
      }
      const double r = (x - m.centre).norm();
      if (set.g0[i] > ref.At(r)) {
        // One traversal for the root value and the walk's face list, within
        // the list's radius g_root + reach (FastVertex keeps the faces
        // within it) from an upper bound of g_root: the distance at p_root to
        // the vertex's reference nearest face and to the previous vertex's
        // nearest face (usually the nearest at p_root, or next to it; a
        // margin of 1e-12 relative for the two distance computations'
        // rounding). The list FastVertex keeps is the same; the traversal
        // returned 2.2x as many faces with g0 + |p_root - x| (household,
        // issue 15, session 12).
        const Eigen::Vector3d p_root = m.Apply(root.ref, x);
        const double rho_root = (root.a + root.b * r) * (1.0 + 1e-12) + 1e-15;
        double radius = 0.0;
        double upper = g.dist->DistanceToFace(p_root, set.f0[i]).distance;
        if (face_hint >= 0 && face_hint != set.f0[i])
          upper = std::min(upper, g.dist->DistanceToFace(p_root, face_hint).distance);
        upper = upper * (1.0 + 1e-12) + 1e-15;
        // An upper bound of the vertex's minimum: its distance at the seed
        // pose (the previous vertex's minimum pose, which FastVertex
        // evaluates first) to the same two faces. FastVertex's stop_above:
        // faces farther than it + reach from p_root are >= it at every pose
        // and are not listed; the cut is min(best - tol, stop) = best - tol
        // once the seed is evaluated (best <= this bound: the faces that
        // give it are listed), so the guarantee is that of stop = kInf:
        // reported >= min(exact - tol, stop) = exact - tol, as exact <= stop.
        double stop = kInf;
        if (seed >= 0 && seed != root.ref) {
          const Eigen::Vector3d p_seed = m.Apply(seed, x);
          double u = g.dist->DistanceToFace(p_seed, set.f0[i]).distance;
          if (face_hint >= 0 && face_hint != set.f0[i])
            u = std::min(u, g.dist->DistanceToFace(p_seed, face_hint).distance);
          stop = u * (1.0 + 1e-12) + 1e-15;
        }
        const double g_root = RootTraversal(g, x, p_root, set.g0[i], RootReach(root, x - m.centre, rho_root),
                                            stop, &near, &radius, upper);
        SPRUNG_ASSERT(!near.empty());  // the nearest face is within radius
        face_hint = near.front().face;
        out.v[i] = FastVertex(m, tree, g, x, opt.tolerance_m, &face_hint, stop, seed, &g_root, &near, radius,
                              &anchors);
      } else {
        out.v[i] = FastVertex(m, tree, g, x, opt.tolerance_m, &face_hint, kInf, seed);
      }
      seed = out.v[i].pose;
    }
  });
  return out;
}

// The corner of a box (bits x, y, z: at +half) in the direction of the
// outward normal of `face` of the (shell) mesh: for a pump vertex whose
// nearest shell face at the reference is `face`, the corner of its
// displacement box nearest the surface, where a failing corner bound
// fails first (issue 15, session 11: the failing corner bounds were most
// of the field walks' corner values). A heuristic of the order only.
int TowardSurfaceCorner(const TriMesh& mesh, int face) {
  if (face < 0 || face >= static_cast<int>(mesh.faces.size())) return 0;
  const auto& f = mesh.faces[face];
  const Eigen::Vector3d& a = mesh.vertices[f[0]];
  const Eigen::Vector3d n = (mesh.vertices[f[1]] - a).cross(mesh.vertices[f[2]] - a);
  return (n.x() > 0.0 ? 1 : 0) | (n.y() > 0.0 ? 2 : 0) | (n.z() > 0.0 ? 4 : 0);
}

// Study mode (GapOptions::all_vertices = false) for one side.
//  1. Cheap first level, no query: the context holds the exact gap g0(x) of
//     every vertex in the reference configuration (identity pose). For any
//     pose k, |p_k(x) - x| = |(R_k - I)(x - c) + (T_k - c)| <= A0 + B0 |x - c|
//     =: rho0(x) (A0 = max_k |T_k - c|, B0 = max_k ||R_k - I||_2), and the gap
//     is 1-Lipschitz, so gap_k(x) >= g0(x) - rho0(x) =: LB0(x).
//  2. Second level, one query: gap_k(x) >= g(p_m(x)) - rho_root(x) (m: the
//     root pose of the tree).
//  3. Vertices are taken in increasing LB0, one after the other. Part P's
//     threshold T_P = max(up_P - tol, g_up + band), where up_P and g_up are
//     the best exact values found so far in P and anywhere (upper bounds of
//     the part and global minima that only fall, so a vertex pruned against
//     the current T_P is above the final one too). A vertex whose bound is
//     >= T_P reports it; the others are resolved with FastVertex(tol,
//     stop_above = T_P): reported >= min(exact - tol, T_P).
// Before 2, a vertex that never crosses the surface tries FieldCertifies
// (nanoseconds per node, no query) against T_P.
// One thread, fixed order: the result does not depend on the thread count
// (a study runs its runs in parallel instead).
constexpr int kFieldVisits = 512;  // node budget of FieldCertifies per vertex
SideResult RunSideStudy(const Motion& m, const PoseTree& tree, const GapFunction& g,
                        const gap_detail::VertexSet& set, const GapOptions& opt, double g_up_other,
                        const LowerDistanceField* field, GapSideBuffers* buffers = nullptr) {
  const std::vector<Eigen::Vector3d>& pts = set.pts;
  const std::size_t n = pts.size();
  GapSideBuffers own;
  GapSideBuffers& buf = buffers ? *buffers : own;
  SideResult out;
  out.v.swap(buf.v);
  GapReserveWithRoom(out.v, n);
  out.v.assign(n, VertexResult{});
  const double tol = opt.tolerance_m;
  const PoseNode& root = tree.Node(0);
  const ReferenceBound ref(m);
  const ReferenceReachBox ref_box(m);
  std::vector<std::pair<double, int>>& order = buf.order;
  GapReserveWithRoom(order, n);
  order.resize(n);  // every entry written here
  for (std::size_t i = 0; i < n; ++i) {
    order[i] = {set.g0[i] - ref.At((pts[i] - m.centre).norm()), static_cast<int>(i)};
  }
  std::vector<double> part_up(set.parts, kInf);
  double g_up = g_up_other;
  auto threshold = [&](int p) { return std::max(part_up[p] - tol, g_up + opt.far_band_m); };
  int seed = -1;
  std::vector<Eigen::Vector3d> seed_points;  // the vertices walked exactly, and their minimum poses
  std::vector<int> seed_poses;
  std::vector<FaceDistance>& near = buf.near;  // FacesWithin clears it
  // The direct passes' anchors of this sequence of walks (FastVertex).
  DirectAnchors& anchors = buf.anchors;
  anchors.used = anchors.next = 0;
  // The vertices in increasing LB0, sorted a block at a time: after each
  // block, every vertex left that is at or above its part's threshold
  // (which only falls) is pruned with its LB0 at once, exactly as the
  // processing in sorted order would prune it when reached (pruning changes
  // no threshold), and only the others stay for the next blocks: the
  // vertices processed, their order and every result are those of a full
  // sort. (A full sort of the 8.5k household vertices was 3 % of an event;
  // until session 11, blocks of n / 4 and the rest pruned only when all of
  // it could be: three blocks, 6.4k vertices sorted per household event.)
  const std::size_t block = 512;
  std::size_t live = n;  // order[begin, live): neither processed nor pruned yet
  for (std::size_t begin = 0; begin < live;) {
    const std::size_t end = std::min(live, begin + block);
    if (end < live) std::nth_element(order.begin() + begin, order.begin() + end, order.begin() + live);
    std::sort(order.begin() + begin, order.begin() + end);
    for (std::size_t o = begin; o < end; ++o) {
      const auto [lb0_iso, i] = order[o];
      const int p = set.part[i];
      VertexResult& v = out.v[i];
      if (lb0_iso >= threshold(p)) {
        v.lower = lb0_iso;
        v.best = kInf;
        v.pose = -1;
        continue;
      }
      const Eigen::Vector3d& x = pts[i];
      // The anisotropic reference reach (ReferenceReachBox) for the
      // vertices the isotropic LB0 does not prune (the order stays by the
      // isotropic one; ~50 instructions a vertex, so not for all of them):
      // household events prune ~20 % of the field walks with it.
      const double lb0 = std::max(lb0_iso, set.g0[i] - ref_box.Reach(x - m.centre));
      if (lb0 >= threshold(p)) {
        v.lower = lb0;
        v.best = kInf;
        v.pose = -1;
        continue;
      }
      const double r = (x - m.centre).norm();
      double field_lower = 0.0;
      if (field && set.g0[i] > ref.At(r) &&
          FieldCertifies(m, tree, *field, x, threshold(p), kFieldVisits, &field_lower,
                         TowardSurfaceCorner(g.dist->mesh(), set.f0[i]))) {
        v.lower = std::max(lb0, field_lower);
        v.best = kInf;
        v.pose = -1;
        continue;
      }
      int face_hint = set.f0[i];
      const Eigen::Vector3d p_root = m.Apply(root.ref, x);
      const double rho_root = (root.a + root.b * r) * (1.0 + 1e-12) + 1e-15;
      double g_root;
      bool have_near = false;
      double near_radius = 0.0;
      if (set.g0[i] > ref.At(r)) {
        // Never crosses the surface: one traversal (RootTraversal) for the
        // root value and the walk's face list.
        const double reach = RootReach(root, x - m.centre, rho_root);
        // The distance from p_root to the reference nearest face is >= the
        // gap there (the gap is the distance to the nearest face) and
        // usually much below g0 + |p_root - x|: a smaller traversal, the
        // same root value and the same list for FastVertex (every face
        // within min(g_root, T) + reach). Household events: 46 -> ~36
        // faces per traversal (issue 15, session 12).
        const double upper = set.f0[i] >= 0 ? g.dist->DistanceToFace(p_root, set.f0[i]).distance : kInf;
        g_root = RootTraversal(g, x, p_root, set.g0[i], reach, threshold(p), &near, &near_radius, upper);
        if (near.empty()) {
          // Every face is >= near_radius from p_root: >= T at every pose.
          v.lower = std::max(lb0, (near_radius - reach) * (1.0 - 1e-12) - 1e-15);
          v.best = kInf;
          v.pose = -1;
          v.queries = 1;
          continue;
        }
        face_hint = near.front().face;
        have_near = true;
      } else {
        g_root = g.Exact(p_root, &face_hint);
      }
      part_up[p] = std::min(part_up[p], g_root);
      g_up = std::min(g_up, g_root);
      const double lb = g_root - rho_root;
      if (lb >= threshold(p)) {
        v.lower = std::max(lb, lb0);
        v.best = g_root;
        v.pose = root.ref;
        v.queries = 1;
        continue;
      }
      if (!seed_points.empty()) {
        // The minimum pose of the nearest vertex walked so far (nearby
        // vertices reach their minima at nearby poses): a tight best from
        // the start (issue 15, session 12: was the previous walked
        // vertex's pose, in LB0 order often another part of the mesh).
        double d2_best = kInf;
        for (std::size_t w = 0; w < seed_points.size(); ++w) {
          const double d2 = (seed_points[w] - x).squaredNorm();
          if (d2 < d2_best) {
            d2_best = d2;
            seed = seed_poses[w];
          }
        }
      }
      v = FastVertex(m, tree, g, x, tol, &face_hint, threshold(p), seed, &g_root, have_near ? &near : nullptr,
                     near_radius, &anchors);
      if (v.pose >= 0) {
        seed = v.pose;
        seed_points.push_back(x);
        seed_poses.push_back(v.pose);
      }
      part_up[p] = std::min(part_up[p], v.best);
      g_up = std::min(g_up, v.best);
    }
    begin = end;
    std::size_t keep = begin;
    for (std::size_t o = begin; o < live; ++o) {
      const auto [lb0, i] = order[o];
      if (lb0 >= threshold(set.part[i])) {
        VertexResult& v = out.v[i];
        v.lower = lb0;
        v.best = kInf;
        v.pose = -1;
      } else {
        order[keep++] = order[o];
      }
    }
    live = keep;
  }
  return out;
}

void FillVertexGaps(const SideResult& s, const std::vector<Pose>& poses, VertexGaps* out) {
  const size_t n = s.v.size();
  out->min_gap_m.resize(n);
  out->pose.resize(n);
  out->time_s.resize(n);
  for (size_t i = 0; i < n; ++i) {
    out->min_gap_m[i] = s.v[i].lower;
    out->pose[i] = s.v[i].pose;
    out->time_s[i] = s.v[i].pose >= 0 ? poses[s.v[i].pose].time_s : 0.0;
  }
}

// ConnectedVertexRegions of the selected vertices through the faces of
// each (index.faces): the same edges (those whose two ends are selected),
// the same union-find roots (the smallest vertex of a region) and so the
// same ids, without a pass over every face.
std::vector<int> SelectedVertexRegions(const TriMesh& mesh, const gap_detail::MeshRegionsIndex& index,
                                       const std::vector<char>& selected, int* count) {
  const int n = static_cast<int>(mesh.vertices.size());
  std::vector<int> parent(n, -1), picked;
  for (int i = 0; i < n; ++i)
    if (selected[i]) {
      parent[i] = i;
      picked.push_back(i);
    }
  auto find = [&](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (const int v : picked) {
    for (int j = index.first[v]; j < index.first[v + 1]; ++j) {
      const auto& f = mesh.faces[index.faces[j]];
      for (int k = 0; k < 3; ++k) {
        const int w = f[k];
        if (w == v || !selected[w]) continue;
        const int ra = find(v), rb = find(w);
        if (ra != rb) parent[std::max(ra, rb)] = std::min(ra, rb);
      }
    }
  }
  std::vector<int> id(n, -1), root_id(n, -1);
  int c = 0;
  for (const int i : picked) {
    const int r = find(i);
    if (root_id[r] < 0) root_id[r] = c++;
    id[i] = root_id[r];
  }
  if (count) *count = c;
  return id;
}

void FindRegions(const TriMesh& mesh, const gap_detail::MeshRegionsIndex& index, VertexGaps* gaps,
                 const std::vector<Pose>& poses, double threshold, int max_regions) {
  std::vector<char> sel(mesh.vertices.size());
  for (size_t i = 0; i < sel.size(); ++i) sel[i] = gaps->min_gap_m[i] <= threshold;
  int count = 0;
  std::vector<int> id = SelectedVertexRegions(mesh, index, sel, &count);
  std::vector<GapRegion> regions(count);
  std::vector<std::vector<int>> label_votes(count, std::vector<int>(mesh.label_names.size(), 0));
  for (size_t i = 0; i < id.size(); ++i) {
    if (id[i] < 0) continue;
    GapRegion& r = regions[id[i]];
    if (r.vertex < 0 || gaps->min_gap_m[i] < r.min_gap_m) {
      r.vertex = static_cast<int>(i);
      r.min_gap_m = gaps->min_gap_m[i];
    }
    ++r.vertex_count;
    r.centroid += mesh.vertices[i];
    if (mesh.HasLabels() && mesh.vertex_labels[i] >= 0 &&
        mesh.vertex_labels[i] < static_cast<int>(mesh.label_names.size())) {
      ++label_votes[id[i]][mesh.vertex_labels[i]];
    }
  }
  const Box3& box = index.box;
  for (int k = 0; k < count; ++k) {
    GapRegion& r = regions[k];
    r.centroid /= std::max(r.vertex_count, 1);
    r.pose = gaps->pose[r.vertex];
    r.time_s = gaps->time_s[r.vertex];
    std::string loc = LocationName(r.centroid, box);
    if (mesh.HasLabels()) {
      const auto& votes = label_votes[k];
      auto it = std::max_element(votes.begin(), votes.end());
      if (it != votes.end() && *it > 0) {
        r.name = mesh.label_names[it - votes.begin()] + " (" + loc + ")";
        continue;
      }
    }
    r.name = loc;
  }
  std::stable_sort(regions.begin(), regions.end(), [](const GapRegion& a, const GapRegion& b) {
    return a.min_gap_m < b.min_gap_m || (a.min_gap_m == b.min_gap_m && a.vertex < b.vertex);
  });
  if (static_cast<int>(regions.size()) > max_regions) regions.resize(max_regions);
  gaps->regions = std::move(regions);
}

}  // namespace

void GapOptions::Validate() const {
  if (!(tolerance_m >= 0.0) || tolerance_m > 1e-3) {
    throw InputError("gap options: tolerance_m = " + std::to_string(tolerance_m) +
                     " m must be in [0, 1e-3]");
  }
  if (!(region_margin_m > 0.0)) {
    throw InputError("gap options: region_margin_m = " + std::to_string(region_margin_m) +
                     " m must be > 0");
  }
  if (max_regions < 1) throw InputError("gap options: max_regions must be >= 1");
  if (!(far_tolerance_m >= 0.0) || far_tolerance_m > 1e-3) {
    throw InputError("gap options: far_tolerance_m = " + std::to_string(far_tolerance_m) +
                     " m must be in [0, 1e-3]");
  }
  if (!(far_band_m > 0.0)) throw InputError("gap options: far_band_m must be > 0");
}

std::vector<Pose> ToGeometryPoses(const std::vector<::sprung::Pose>& poses) {
  std::vector<Pose> out;
  ToGeometryPoses(poses, &out);
  return out;
}

void ToGeometryPoses(const std::vector<::sprung::Pose>& poses, std::vector<Pose>* out) {
  out->clear();
  GapReserveWithRoom(*out, poses.size());
  for (const auto& p : poses) {
    Pose g;
    g.time_s = p.t;
    g.rotation = p.R;
    g.translation = p.r;
    out->push_back(g);
  }
}

double PoseDisplacementBound(const Pose& a, const Pose& b, const Eigen::Vector3d& centre,
                             double radius) {
  const Eigen::Vector3d ta = a.rotation * centre + a.translation;
  const Eigen::Vector3d tb = b.rotation * centre + b.translation;
  return (ta - tb).norm() + MatrixNormBound(a.rotation - b.rotation) * radius;
}

std::vector<Pose> SyntheticEventPoses(int count, double duration_s, double amplitude_m,
                                      double amplitude_rad, unsigned long long seed) {
  unsigned long long state = seed;
  auto uniform = [&]() {  // SplitMix64 -> [-1, 1)
    unsigned long long z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return 2.0 * static_cast<double>(z >> 11) * 0x1.0p-53 - 1.0;
  };
  double phase[6], freq[6];
  for (int d = 0; d < 6; ++d) {
    phase[d] = M_PI * uniform();
    freq[d] = 2.0 * M_PI * (18.0 + 8.0 * uniform());
  }
  Eigen::Matrix<double, 6, 1> walk = Eigen::Matrix<double, 6, 1>::Zero();
  std::vector<Pose> poses(std::max(count, 0));
  for (int k = 0; k < count; ++k) {
    const double t = count > 1 ? duration_s * k / (count - 1) : 0.0;
    const double env = std::exp(-3.0 * t / std::max(duration_s, 1e-12)) * std::min(1.0, 20.0 * t / std::max(duration_s, 1e-12));
    Eigen::Matrix<double, 6, 1> q;
    for (int d = 0; d < 6; ++d) {
      walk[d] += 0.02 * uniform();
      walk[d] *= 0.995;
      q[d] = env * std::sin(freq[d] * t + phase[d]) + 0.1 * walk[d];
    }
    poses[k].time_s = t;
    poses[k].translation = amplitude_m * q.head<3>();
    const Eigen::Vector3d w = amplitude_rad * q.tail<3>();
    poses[k].rotation = w.norm() > 0 ? Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix()
                                     : Eigen::Matrix3d::Identity();
  }
  return poses;
}

std::vector<int> ConnectedVertexRegions(const TriMesh& mesh, const std::vector<char>& selected,
                                        int* count) {
  const int n = static_cast<int>(mesh.vertices.size());
  std::vector<int> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (const auto& f : mesh.faces) {
    for (int k = 0; k < 3; ++k) {
      int a = f[k], b = f[(k + 1) % 3];
      if (!selected[a] || !selected[b]) continue;
      int ra = find(a), rb = find(b);
      if (ra != rb) parent[std::max(ra, rb)] = std::min(ra, rb);
    }
  }
  std::vector<int> id(n, -1), root_id(n, -1);
  int c = 0;
  for (int i = 0; i < n; ++i) {
    if (!selected[i]) continue;
    int r = find(i);
    if (root_id[r] < 0) root_id[r] = c++;
    id[i] = root_id[r];
  }
  if (count) *count = c;
  return id;
}

std::string LocationName(const Eigen::Vector3d& p, const Box3& box) {
  const double az = std::atan2(p.y(), p.x()) * 180.0 / M_PI;
  const double h = box.max.z() - box.min.z();
  std::string where;
  if (p.z() > box.max.z() - 0.15 * h) where = "top";
  else if (p.z() < box.min.z() + 0.15 * h) where = "bottom";
  else if (az >= -45 && az < 45) where = "side +x";
  else if (az >= 45 && az < 135) where = "side +y";
  else if (az >= -135 && az < -45) where = "side -y";
  else where = "side -x";
  char buf[128];
  std::snprintf(buf, sizeof buf, "%s, az %.0f deg, z %.0f mm", where.c_str(), az, p.z() * 1e3);
  return buf;
}

namespace {

void RequirePoses(const std::vector<Pose>& poses) {
  if (poses.empty()) throw InputError("gap: the pose sequence is empty (need at least one pose)");
}

void ValidatePoses(const std::vector<Pose>& poses) {
  RequirePoses(poses);
  for (size_t k = 0; k < poses.size(); ++k) {
    if (!PoseIsValid(poses[k])) ThrowInvalidPose(k, poses[k]);
  }
}

// What ComputeGap allocates per event, kept by the thread that ran it for
// its next call (issue 15, session 12): the motions (poses, packed arrays,
// chunk boxes), the pose trees' nodes and the study mode's per-vertex
// arrays, with their capacity and their pages. A first write to a fresh
// page costs ~10 us on the virtual machines this runs on, and glibc gives
// freed blocks of this size back (mmap, heap trim), so that a study's
// first events faulted 120-220 pages each (~2 ms of a 2 ms event). Every
// buffer is overwritten before it is read (Motion::Pack, the trees' nodes
// made from the poses, `assign` of the per-vertex results), so a result
// never depends on an earlier event (test
// GeometryGap.ThreadBuffersDoNotChangeResults). A call that finds its
// thread's buffers in use (a nested call: a thread waiting in TBB inside an
// all-vertex ComputeGap may run a task that calls ComputeGap) takes its
// own. Held until the thread ends: as much as the largest event the
// thread computed (household study event ~1.5 MB, a 32 000-pose event's
// node array 15 MB reserved, what its walks touched mapped).
struct GapCallBuffers {
  Motion pump_motion, shell_motion;
  std::vector<PoseNode> pump_nodes, shell_nodes;
  GapSideBuffers pump_side, shell_side;
};

}  // namespace

GapContext::GapContext(const TriMesh& pump, const TriMesh& shell, bool shell_side)
    : impl_(std::make_shared<const Impl>(pump, shell, shell_side, std::filesystem::path())) {}
GapContext::GapContext(const TriMesh& pump, const TriMesh& shell, bool shell_side,
                       const std::filesystem::path& cache_dir)
    : impl_(std::make_shared<const Impl>(pump, shell, shell_side, cache_dir)) {}
GapContext::CacheStats GapContext::cache_stats() const {
  CacheStats s;
  s.pump_reference = impl_->pump_set.from_cache;
  s.shell_reference = impl_->shell_set && impl_->shell_set->from_cache;
  s.shell_hierarchy = impl_->shell_hierarchy_cached;
  s.pump_hierarchy = impl_->pump_hierarchy_cached;
  return s;
}
const TriMesh& GapContext::pump() const { return impl_->pump; }
const TriMesh& GapContext::shell() const { return impl_->shell; }
bool GapContext::has_shell_side() const { return impl_->shell_side; }
GapContext::FieldStats GapContext::field_stats() const {
  FieldStats s;
  if (const LowerDistanceField* f = impl_->shell_field.get()) {
    s.bricks = f->bricks();
    s.bytes = f->memory_bytes();
    s.queries = f->sampling_queries();
    s.cell_m = f->cell_m();
    s.cap_m = f->cap_m();
    s.restored = f->restored_nodes();
  }
  return s;
}

void RequirePumpInsideShell(const GapContext& context, const std::string& pump_name,
                            const std::string& shell_name) {
  const GapContext::Impl& ctx = context.impl();
  const TriMesh& pump = ctx.pump;
  const std::vector<double>& g0 = ctx.pump_set.g0;  // > 0 inside the shell
  // The surface test without CGAL for the faces it can certify: the distance
  // to the shell's surface is 1-Lipschitz, so a face every point of which is
  // within r of a point at distance d > r from the surface cannot reach it.
  // First with the vertex gaps the context already has (r: the vertex's
  // longest edge in the face), then with one query at the centroid (r: the
  // farthest vertex); only the faces left go to CGAL's exact test. The
  // margin (1 nm per metre of mesh) covers the rounding of the distances.
  const Box3 box = BoundingBox(pump);
  const double eps = 1e-9 * std::max(1.0, (box.max - box.min).norm());
  std::vector<int> left;
  for (std::size_t i = 0; i < pump.faces.size(); ++i) {
    const auto& f = pump.faces[i];
    bool clear = false;
    for (int k = 0; k < 3 && !clear; ++k) {
      const Eigen::Vector3d& v = pump.vertices[f[k]];
      const double r = std::max((pump.vertices[f[(k + 1) % 3]] - v).norm(),
                                (pump.vertices[f[(k + 2) % 3]] - v).norm());
      clear = g0[f[k]] > r + eps;
    }
    if (!clear) {
      const Eigen::Vector3d c =
          (pump.vertices[f[0]] + pump.vertices[f[1]] + pump.vertices[f[2]]) / 3.0;
      double r = 0.0;
      for (int k = 0; k < 3; ++k) r = std::max(r, (pump.vertices[f[k]] - c).norm());
      clear = std::abs(ctx.shell_dist.Signed(c).distance) > r + eps;
    }
    if (!clear) left.push_back(static_cast<int>(i));
  }
  internal::RequireInside(
      pump, pump_name, shell_name, [&](std::size_t i) { return -g0[i]; },
      [&] {
        if (left.empty()) return false;
        const int r = internal::SurfacesIntersect(internal::FaceSubset(pump, left), ctx.shell);
        // A subset of faces CGAL cannot build (a vertex joining two fans):
        // the whole pump, as RequirePumpInsideShell does.
        return (r < 0 ? internal::SurfacesIntersect(pump, ctx.shell) : r) == 1;
      });
}

GapResult ComputeGap(const TriMesh& pump, const TriMesh& shell, const std::vector<Pose>& poses,
                     const GapOptions& options) {
  options.Validate();
  ValidatePoses(poses);
  return ComputeGap(GapContext(pump, shell, options.shell_side), poses, options);
}

GapResult ComputeGap(const GapContext& context, const std::vector<Pose>& poses,
                     const GapOptions& options) {
  options.Validate();
  RequirePoses(poses);  // each pose is checked by Motion::Fill
  const GapContext::Impl& ctx = context.impl();
  if (options.shell_side && !ctx.shell_side) {
    throw InputError("gap: options.shell_side = true but the gap context was built without the shell side");
  }
  const TriMesh& pump = ctx.pump;
  const TriMesh& shell = ctx.shell;
  GapResult res;
  const MeshDistance& shell_dist = ctx.shell_dist;
  const MeshDistance& pump_dist = ctx.pump_dist;
  // The thread's buffers (GapCallBuffers), or this call's own when they are
  // in use by a call further up this thread's stack.
  thread_local ReusedSlot<GapCallBuffers> thread_buffers;
  ReusedSlotLease<GapCallBuffers> lease(thread_buffers);
  GapCallBuffers& buf = *lease;
  // Pump side: p_k = R_k x + t_k, centre = pump centroid (B).
  Motion& pm = buf.pump_motion;
  pm.Reset(ctx.pump_set.centre);
  pm.Fill(poses, /*inverse=*/false);
  // The study mode walks one vertex after the other (one thread): lazy
  // trees, only the nodes the walks open are built.
  const bool study = options.fast && !options.all_vertices;
  const PoseTree ptree(pm, study, &buf.pump_nodes);
  const GapFunction pump_gap{&shell_dist, -1.0};
  const bool two_tier = options.fast && !study && options.far_tolerance_m > options.tolerance_m;
  GapOptions first = options;
  if (two_tier) first.tolerance_m = options.far_tolerance_m;
  SideResult ps = study ? RunSideStudy(pm, ptree, pump_gap, ctx.pump_set, options, kInf, ctx.shell_field.get(),
                                       &buf.pump_side)
                        : RunSide(pm, ptree, pump_gap, ctx.pump_set, first);
  // Shell side: q_k = R_k^T (v - t_k), centre = shell centroid (S).
  Motion& sm = buf.shell_motion;
  SideResult ss;
  std::optional<PoseTree> stree;
  const GapFunction shell_gap{&pump_dist, +1.0};
  if (options.shell_side) {
    sm.Reset(ctx.shell_set->centre);
    sm.Fill(poses, /*inverse=*/true);
    stree.emplace(sm, study, &buf.shell_nodes);
    if (study) {
      double g_up = kInf;
      for (const auto& r : ps.v) g_up = std::min(g_up, r.best);
      ss = RunSideStudy(sm, *stree, shell_gap, *ctx.shell_set, options, g_up, nullptr, &buf.shell_side);
    } else {
      ss = RunSide(sm, *stree, shell_gap, *ctx.shell_set, first);
    }
  }
  if (two_tier) {
    // Every vertex whose exact minimum may lie within the band is refined.
    double g0 = kInf;
    for (const auto& r : ps.v) g0 = std::min(g0, r.best);
    for (const auto& r : ss.v) g0 = std::min(g0, r.best);
    RefineSide(pm, ptree, pump_gap, pump.vertices, g0 + options.far_band_m, options.tolerance_m, &ps);
    if (options.shell_side) {
      RefineSide(sm, *stree, shell_gap, shell.vertices, g0 + options.far_band_m, options.tolerance_m, &ss);
    }
  }
  // Global minimum: refine every vertex whose lower bound is below the best
  // exact value found anywhere, with tolerance 0 (exact).
  double g_up = kInf;
  for (const auto& r : ps.v) g_up = std::min(g_up, r.best);
  for (const auto& r : ss.v) g_up = std::min(g_up, r.best);
  if (options.fast) {
    for (size_t i = 0; i < ps.v.size(); ++i) {
      if (ps.v[i].lower < g_up && ps.v[i].lower < ps.v[i].best) {
        long long q = ps.v[i].queries;
        ps.v[i] = FastVertex(pm, ptree, pump_gap, pump.vertices[i], 0.0, nullptr, kInf, ps.v[i].pose);
        ps.v[i].queries += q;
      }
    }
    if (options.shell_side) {
      for (size_t i = 0; i < ss.v.size(); ++i) {
        if (ss.v[i].lower < g_up && ss.v[i].lower < ss.v[i].best) {
          long long q = ss.v[i].queries;
          ss.v[i] = FastVertex(sm, *stree, shell_gap, shell.vertices[i], 0.0, nullptr, kInf, ss.v[i].pose);
          ss.v[i].queries += q;
        }
      }
    }
  }
  FillVertexGaps(ps, poses, &res.pump);
  if (options.shell_side) FillVertexGaps(ss, poses, &res.shell);
  res.distance_queries = ps.extra_queries + ss.extra_queries;
  for (const auto& r : ps.v) res.distance_queries += r.queries;
  for (const auto& r : ss.v) res.distance_queries += r.queries;
  // Global minimum in a fixed order: pump vertices, then shell vertices.
  int best_side = -1, best_i = -1;
  double best = kInf;
  for (size_t i = 0; i < ps.v.size(); ++i) {
    if (ps.v[i].best < best) { best = ps.v[i].best; best_side = 0; best_i = static_cast<int>(i); }
  }
  for (size_t i = 0; i < ss.v.size(); ++i) {
    if (ss.v[i].best < best) { best = ss.v[i].best; best_side = 1; best_i = static_cast<int>(i); }
  }
  if (best_side >= 0) {
    res.min_gap_m = best;
    res.penetration = best < 0.0;
    if (best_side == 0) {
      res.min_pose = ps.v[best_i].pose;
      const Pose& p = poses[res.min_pose];
      res.min_point_pump_b = pump.vertices[best_i];
      res.min_point_pump = p.rotation * pump.vertices[best_i] + p.translation;
      res.min_point_shell = shell_dist.Signed(res.min_point_pump).point;
    } else {
      res.min_pose = ss.v[best_i].pose;
      const Pose& p = poses[res.min_pose];
      res.min_point_shell = shell.vertices[best_i];
      const Eigen::Vector3d q = p.rotation.transpose() * (shell.vertices[best_i] - p.translation);
      res.min_point_pump_b = pump_dist.Signed(q).point;
      res.min_point_pump = p.rotation * res.min_point_pump_b + p.translation;
    }
    res.min_time_s = poses[res.min_pose].time_s;
  }
  const double threshold = res.min_gap_m + options.region_margin_m;
  if (options.regions) {
    ctx.EnsureRegions();
    FindRegions(pump, *ctx.pump_regions, &res.pump, poses, threshold, options.max_regions);
    if (options.shell_side)
      FindRegions(shell, *ctx.shell_regions, &res.shell, poses, threshold, options.max_regions);
  }
  // The per-vertex arrays back to the thread's buffers (the study mode's;
  // RunSide's are its own).
  if (study) {
    buf.pump_side.v.swap(ps.v);
    if (options.shell_side) buf.shell_side.v.swap(ss.v);
  }
  return res;
}

}  // namespace sprung::geometry
