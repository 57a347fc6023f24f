// Native-endian values in the data of a disk-cache record (content_hash.h:
// the record's header checks the byte order): appended to a string, taken
// from the front of a view. Shared by the records of the parsed meshes
// (mesh_io.cpp), the distance hierarchies (distance.cpp) and the sampled
// field (distance_field.cpp).
#pragma once

#include <cstddef>
#include <cstring>
#include <string>
#include <string_view>

namespace sprung::geometry::internal {

template <class T>
void AppendRecordValues(std::string* s, const T* v, std::size_t n = 1) {
  s->append(reinterpret_cast<const char*>(v), n * sizeof(T));
}

template <class T>
void AppendRecordValue(std::string* s, const T& v) {
  AppendRecordValues(s, &v, 1);
}

// false (and nothing taken) when fewer than n values are left.
template <class T>
bool TakeRecordValues(std::string_view* s, T* v, std::size_t n = 1) {
  if (s->size() < n * sizeof(T)) return false;
  if (n > 0) std::memcpy(static_cast<void*>(v), s->data(), n * sizeof(T));
  s->remove_prefix(n * sizeof(T));
  return true;
}

}  // namespace sprung::geometry::internal
