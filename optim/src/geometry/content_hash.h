// A 128-bit hash of 64-bit words for the geometry's disk caches (the
// validated-mesh records of RequireValid, the gap context's products, the
// parsed meshes): a key of a mesh's or a file's content and a checksum of
// the records against accidental change, not a cryptographic digest. Four
// independent lanes, each word xor-ed into one, multiplied by an odd
// constant and xor-shifted (each step a bijection of the lane, so a single
// changed word always changes the result), folded with splitmix64 at the
// end: about 0.6 instructions per byte (session 10; the two splitmix64
// rounds per word of session 9 cost 3, and the records of a household
// study are 4 MB, the keys hash 2 MB more). Written out because it is what
// the caches need: Boost's SHA-1 (Boost.Uuid's name generator, byte at a
// time) cost 5 ms for the household meshes, 45 M instructions per study
// (callgrind, doe_bench gap-runs, issue 15 session 9).
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <optional>
#include <ostream>
#include <string>
#include <string_view>

#include "sprung/atomic_file.h"
#include "sprung/geometry/mesh.h"

#include "populated_alloc.h"

namespace sprung::geometry::internal {

struct ContentHash {
  std::uint64_t lane[4] = {0x243F6A8885A308D3ull, 0x13198A2E03707344ull, 0x452821E638D01377ull,
                           0xBE5466CF34E90C6Cull};
  std::uint64_t n = 0;  // words so far
  static constexpr std::uint64_t kMul[4] = {0x9E3779B97F4A7C15ull, 0xC2B2AE3D27D4EB4Full, 0x165667B19E3779F9ull,
                                            0xD6E8FEB86659FD93ull};
  static std::uint64_t Mix(std::uint64_t z) {
    z += 0x9E3779B97F4A7C15ull;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  static void Round(std::uint64_t& x, std::uint64_t w, std::uint64_t mul) {
    x = (x ^ w) * mul;
    x ^= x >> 29;
  }
  void Word(std::uint64_t w) {
    Round(lane[n & 3], w, kMul[n & 3]);
    ++n;
  }
  // The bytes as 64-bit words (the lanes in turn, four at a time); the
  // last partial word with the length.
  void Bytes(const void* data, std::size_t size) {
    const auto* c = static_cast<const unsigned char*>(data);
    std::size_t i = 0;
    std::uint64_t w[4];
    for (; (n & 3) != 0 && i + 8 <= size; i += 8) {
      std::memcpy(w, c + i, 8);
      Word(w[0]);
    }
    // The lanes in locals for the main loop: the bytes are read through an
    // unsigned char pointer, which may alias the members, so with the lanes
    // in `lane` every round stored them back and loaded them again (the
    // same values).
    std::uint64_t l0 = lane[0], l1 = lane[1], l2 = lane[2], l3 = lane[3];
    const std::size_t blocks = (size - i) / 32, blocks_end = i + 32 * blocks;
    for (; i < blocks_end; i += 32) {
      std::uint64_t w0, w1, w2, w3;  // four loads (one 32-byte copy went through the stack)
      std::memcpy(&w0, c + i, 8);
      std::memcpy(&w1, c + i + 8, 8);
      std::memcpy(&w2, c + i + 16, 8);
      std::memcpy(&w3, c + i + 24, 8);
      Round(l0, w0, kMul[0]);
      Round(l1, w1, kMul[1]);
      Round(l2, w2, kMul[2]);
      Round(l3, w3, kMul[3]);
    }
    n += 4 * blocks;
    lane[0] = l0;
    lane[1] = l1;
    lane[2] = l2;
    lane[3] = l3;
    for (; i + 8 <= size; i += 8) {
      std::memcpy(w, c + i, 8);
      Word(w[0]);
    }
    std::uint64_t tail = 0;
    if (size > i) std::memcpy(&tail, c + i, size - i);
    Word(tail ^ (static_cast<std::uint64_t>(size) << 56));
  }
  // Every coordinate (m, as stored) and face index; with `labels`, the
  // vertex labels and the number of label names too.
  void Mesh(const TriMesh& m, bool labels) {
    static_assert(sizeof(m.vertices[0]) == 3 * sizeof(double), "vertices are packed triples");
    static_assert(sizeof(m.faces[0]) == 3 * sizeof(int), "faces are packed triples");
    Word(m.vertices.size());
    if (!m.vertices.empty()) Bytes(m.vertices.data(), m.vertices.size() * sizeof(m.vertices[0]));
    Word(m.faces.size());
    if (!m.faces.empty()) Bytes(m.faces.data(), m.faces.size() * sizeof(m.faces[0]));
    if (!labels) return;
    Word(m.vertex_labels.size());
    if (!m.vertex_labels.empty()) Bytes(m.vertex_labels.data(), m.vertex_labels.size() * sizeof(int));
    Word(m.label_names.size());
  }
  // The 128-bit result as two words (those Hex() prints).
  void Digest(std::uint64_t out[2]) const {
    out[0] = Mix(lane[0] ^ Mix(lane[2] ^ n));
    out[1] = Mix(lane[1] ^ Mix(lane[3] + out[0]));
  }
  // 32 hex digits.
  std::string Hex() const {
    std::uint64_t d[2];
    Digest(d);
    const std::uint64_t a = d[0], b = d[1];
    char buf[33];
    std::snprintf(buf, sizeof buf, "%016llx%016llx", static_cast<unsigned long long>(a),
                  static_cast<unsigned long long>(b));
    return buf;
  }
};

// A disk-cache record (the gap context's products, the parsed meshes): a
// header (a 16-byte magic of the cache, byte order, the cache's version,
// the record's kind, its 32-digit key, the data size, a 128-bit checksum of
// the data: ContentHash) and the data. Readers accept a record only when every field of
// the header is the one expected and the checksum matches.
struct CacheRecordHeader {
  char magic[16];
  std::uint32_t byte_order, version;
  char kind[16];
  char key[32];
  std::uint64_t size;
  char checksum[32];
};

inline CacheRecordHeader CacheRecordHeaderOf(const char (&magic)[16], std::uint32_t version, const std::string& key,
                                             const char* kind, std::string_view data) {
  CacheRecordHeader h{};
  std::memcpy(h.magic, magic, sizeof h.magic);
  h.byte_order = 0x01020304u;
  h.version = version;
  std::snprintf(h.kind, sizeof h.kind, "%s", kind);
  std::memcpy(h.key, key.data(), std::min(key.size(), sizeof h.key));
  h.size = data.size();
  ContentHash c;
  c.Bytes(data.data(), data.size());
  const std::string sum = c.Hex();
  std::memcpy(h.checksum, sum.data(), sizeof h.checksum);
  return h;
}

// A record read: its file mapped (populated_alloc.h: no copy) and its data.
struct CacheRecordData {
  MappedFile file;
  std::string_view data;
};

// The data of the record at `path` if its header is that of (magic,
// version, key, kind) and the checksum matches; nullopt otherwise
// (missing, older version, damaged, another key). `verify_checksum` false:
// the header's checksum is not computed, for a kind whose reader checks
// every byte of the data itself (MeshDistance::Restore: each value against
// its computation from the mesh, zero padding, and a checksum of its own
// over the values it cannot recompute cheaply); every other field of the
// header is checked as always.
inline std::optional<CacheRecordData> ReadCacheRecord(const std::filesystem::path& path, const char (&magic)[16],
                                                      std::uint32_t version, const std::string& key,
                                                      const char* kind, bool verify_checksum = true) {
  MappedFile file(path);
  if (!file.ok()) return std::nullopt;
  const std::string_view all = file.view();
  CacheRecordHeader h{};
  if (all.size() < sizeof h) return std::nullopt;
  std::memcpy(&h, all.data(), sizeof h);
  char want_kind[16] = {};
  std::snprintf(want_kind, sizeof want_kind, "%s", kind);
  if (std::memcmp(h.magic, magic, sizeof h.magic) != 0 || h.byte_order != 0x01020304u || h.version != version ||
      std::memcmp(h.kind, want_kind, sizeof h.kind) != 0 || key.size() != sizeof h.key ||
      std::memcmp(h.key, key.data(), sizeof h.key) != 0 || h.size != all.size() - sizeof h) {
    return std::nullopt;
  }
  const std::string_view data = all.substr(sizeof h);
  if (verify_checksum) {
    ContentHash c;
    c.Bytes(data.data(), data.size());
    if (c.Hex().compare(0, sizeof h.checksum, h.checksum, sizeof h.checksum) != 0) return std::nullopt;
  }
  return CacheRecordData{std::move(file), data};
}

// Writes a record atomically; a folder that cannot be written only costs
// the time.
inline void WriteCacheRecord(const std::filesystem::path& path, const char (&magic)[16], std::uint32_t version,
                             const std::string& key, const char* kind, std::string_view data) {
  try {
    // The header, then the data where it is (not a copy of both into one
    // string: 5 MB of fresh pages for the household shell's hierarchy).
    const CacheRecordHeader h = CacheRecordHeaderOf(magic, version, key, kind, data);
    WriteFileAtomic(path, [&](std::ostream& os) {
      os.write(reinterpret_cast<const char*>(&h), sizeof h);
      os.write(data.data(), static_cast<std::streamsize>(data.size()));
    });
  } catch (const std::exception&) {
  }
}

}  // namespace sprung::geometry::internal
