#include "sprung/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <fstream>
#include <sstream>

#include "sprung/errors.h"

namespace sprung {

namespace {
void FsyncPath(const std::filesystem::path& p) {
  int fd = ::open(p.c_str(), O_RDONLY);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}
}  // namespace

void CreateParentFolders(const std::filesystem::path& path) {
  if (!path.has_parent_path()) return;
  std::error_code ec;
  std::filesystem::create_directories(path.parent_path(), ec);
  if (ec) {
    throw InputError("cannot create folder '" + path.parent_path().string() + "': " + ec.message());
  }
}

namespace {
std::filesystem::path TemporaryFor(const std::filesystem::path& path) {
  std::filesystem::path tmp = path;
  tmp += ".tmp." + std::to_string(::getpid());
  return tmp;
}

// The temporary file fsync'ed and renamed over `path`, its folder fsync'ed.
void CommitTemporary(const std::filesystem::path& tmp, const std::filesystem::path& path) {
  FsyncPath(tmp);
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw InputError("cannot rename '" + tmp.string() + "' to '" + path.string() +
                     "': " + ec.message());
  }
  if (path.has_parent_path()) FsyncPath(path.parent_path());
}
}  // namespace

void WriteFileAtomic(const std::filesystem::path& path,
                     const std::function<void(std::ostream&)>& writer) {
  CreateParentFolders(path);
  const std::filesystem::path tmp = TemporaryFor(path);
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw InputError("cannot write file '" + tmp.string() + "'");
    writer(out);
    out.flush();
    if (!out) throw InputError("error while writing file '" + tmp.string() + "'");
  }
  CommitTemporary(tmp, path);
}

void CopyFileAtomic(const std::filesystem::path& from, const std::filesystem::path& to) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(from, ec))
    throw InputError("cannot read file '" + from.string() + "': " +
                     (ec ? ec.message() : std::string("not a regular file")));
  CreateParentFolders(to);
  const std::filesystem::path tmp = TemporaryFor(to);
  std::filesystem::copy_file(from, tmp, std::filesystem::copy_options::overwrite_existing, ec);
  if (ec) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw InputError("cannot copy '" + from.string() + "' to '" + tmp.string() + "': " + ec.message());
  }
  CommitTemporary(tmp, to);
}

void WriteFileAtomic(const std::filesystem::path& path, std::string_view content) {
  WriteFileAtomic(path, [&](std::ostream& out) { out.write(content.data(), content.size()); });
}

}  // namespace sprung
