// A 128-bit hash of 64-bit words for the geometry's disk caches (the
// validated-mesh records of RequireValid, the gap context's products): a
// key of a mesh's content and a checksum against accidental change (two
// lanes of splitmix64-mixed words), not a cryptographic digest. Written
// out because it is what the caches need at ~0.1 ns per byte: Boost's
// SHA-1 (Boost.Uuid's name generator, byte at a time) cost 5 ms for the
// household meshes, 45 M instructions per study (callgrind, doe_bench
// gap-runs, issue 15 session 9).
#pragma once

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>

#include "sprung/geometry/mesh.h"

namespace sprung::geometry::internal {

struct ContentHash {
  std::uint64_t a = 0x243F6A8885A308D3ull, b = 0x13198A2E03707344ull, n = 0;
  static std::uint64_t Mix(std::uint64_t z) {
    z += 0x9E3779B97F4A7C15ull;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  void Word(std::uint64_t w) {
    a = Mix(a ^ w);
    b = Mix(b + (w ^ 0xA4093822299F31D0ull) + ++n);
  }
  // The bytes as 64-bit words; the last partial word with the length.
  void Bytes(const void* data, std::size_t size) {
    const auto* c = static_cast<const unsigned char*>(data);
    std::size_t i = 0;
    for (; i + 8 <= size; i += 8) {
      std::uint64_t w;
      std::memcpy(&w, c + i, 8);
      Word(w);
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
  // 32 hex digits.
  std::string Hex() const {
    char buf[33];
    std::snprintf(buf, sizeof buf, "%016llx%016llx", static_cast<unsigned long long>(Mix(a ^ n)),
                  static_cast<unsigned long long>(Mix(b ^ a)));
    return buf;
  }
};

}  // namespace sprung::geometry::internal
