// Memory that arrives with its pages mapped: a std::vector allocator whose
// large blocks (>= 256 kB) are anonymous mappings populated in one system
// call (mmap MAP_POPULATE), and a read-only buffer of a whole file mapped
// the same way. Why: on the hosts this runs on (virtual machines) a page
// fault costs about 10 us (a first write to fresh memory, 4 kB at a time),
// a populated page about 0.7 us (measured on this host: 8 MB, 2048 pages,
// 21 ms touched page by page, 1.3-1.5 ms populated); a household study's
// gap context writes 6-7 MB of fresh memory (the shell's hierarchy and its
// triangles, the cache records read), i.e. ~1 600 faults, 16 ms: more than
// its instructions. Small blocks come from the ordinary allocator.
#pragma once

#include <cstddef>
#include <cstring>
#include <filesystem>
#include <memory>
#include <new>
#include <string_view>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

namespace sprung::geometry::internal {

inline constexpr std::size_t kPopulatedMinBytes = 256 * 1024;

template <class T>
struct PopulatedAllocator {
  using value_type = T;
  PopulatedAllocator() = default;
  template <class U>
  PopulatedAllocator(const PopulatedAllocator<U>&) noexcept {}
  T* allocate(std::size_t n) {
    const std::size_t bytes = n * sizeof(T);
    if (bytes < kPopulatedMinBytes) return std::allocator<T>().allocate(n);
    void* p = ::mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS | MAP_POPULATE, -1, 0);
    if (p == MAP_FAILED) throw std::bad_alloc();
    return static_cast<T*>(p);
  }
  void deallocate(T* p, std::size_t n) noexcept {
    const std::size_t bytes = n * sizeof(T);
    if (bytes < kPopulatedMinBytes) std::allocator<T>().deallocate(p, n);
    else ::munmap(p, bytes);
  }
  template <class U>
  bool operator==(const PopulatedAllocator<U>&) const noexcept { return true; }
};

// The bytes of a file, mapped read-only and populated (the page cache's
// pages, no copy, no zeroing); empty if the file cannot be read.
class MappedFile {
 public:
  explicit MappedFile(const std::filesystem::path& path) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) return;
    struct stat st{};
    if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0) {
      void* p = ::mmap(nullptr, static_cast<std::size_t>(st.st_size), PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
      if (p != MAP_FAILED) {
        data_ = static_cast<const char*>(p);
        size_ = static_cast<std::size_t>(st.st_size);
      }
    }
    ::close(fd);
  }
  ~MappedFile() {
    if (data_) ::munmap(const_cast<char*>(data_), size_);
  }
  MappedFile(MappedFile&& o) noexcept : data_(o.data_), size_(o.size_) { o.data_ = nullptr; o.size_ = 0; }
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;
  MappedFile& operator=(MappedFile&&) = delete;
  bool ok() const { return data_ != nullptr; }
  std::string_view view() const { return {data_, size_}; }
  // Makes the mapping writable, copy on write (a private mapping: a page
  // written is copied for this process, the file never changes); false if
  // the system refuses.
  bool MakeCopyOnWrite() {
    return data_ && ::mprotect(const_cast<char*>(data_), size_, PROT_READ | PROT_WRITE) == 0;
  }

 private:
  const char* data_ = nullptr;
  std::size_t size_ = 0;
};

}  // namespace sprung::geometry::internal
